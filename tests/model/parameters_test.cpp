#include <gtest/gtest.h>

#include "problems/messages.hpp"

#include <cmath>
#include <limits>

#include "comanip/model/parameters.hpp"

namespace comanip {
namespace {

using testing::message_of;

TEST(Parameters, DefaultsValidate) { EXPECT_NO_THROW(ModelParams{}.validate()); }

TEST(Parameters, MessagesNameFieldAndValue) {
  ModelParams p;
  p.adapt.k_delta = -1;
  EXPECT_EQ(message_of([&] { p.validate(); }), "adapt.k_delta must be finite and > 0, got -1");
  p = {};
  p.plant.d = 0;
  EXPECT_EQ(message_of([&] { p.validate(); }), "plant.d must be finite and > 0, got 0");
  p = {};
  p.force.f_d = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(message_of([&] { p.validate(); }), "force.f_d must be finite, got nan");
  Initial ini;
  ini.d_hat = -0.2;
  EXPECT_EQ(message_of([&] { ini.validate(); }), "initial.d_hat must be finite and > 0, got -0.2");
}

}  // namespace
}  // namespace comanip
