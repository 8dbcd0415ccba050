// Keys stored in radians and given in degrees (`*_deg`) print the degrees the
// user gave: the shortest decimal that reads back through --set to the same
// double, not the quotient rad / (pi/180) (29.999999999999996 for 30).
#include <gtest/gtest.h>

#include <numbers>
#include <string>

#include "comanip/io/config.hpp"
#include "comanip/io/scenarios.hpp"

namespace comanip {
namespace {

std::string described(const Config& c, const std::string& key) {
  for (const auto& [k, v, u] : describe(c))
    if (k == key) return v;
  return "missing";
}

TEST(ConfigDegrees, ScenarioDegreesPrintAsWritten) {
  const Config c = scenario("fig7");  // rad(30.0), rad(-15.0) in scenarios.cpp
  EXPECT_EQ(described(c, "initial.eps1_deg"), "30");
  EXPECT_EQ(described(c, "initial.eps2_deg"), "-15");
}

TEST(ConfigDegrees, EveryGivenValueReadsBackToTheSameDouble) {
  for (const char* given : {"30", "-30", "60", "15", "0.1", "59.5", "0.001", "89.99", "-79.123456789", "1e-7", "0"}) {
    Config a = scenario("fig8");
    apply_assignment(a, std::string("initial.eps1_deg=") + given);
    const std::string printed = described(a, "initial.eps1_deg");
    EXPECT_EQ(std::stod(printed), std::stod(given)) << given << " printed as " << printed;
    Config b = scenario("fig8");
    apply_assignment(b, "initial.eps1_deg=" + printed);
    EXPECT_EQ(a.initial.eps1, b.initial.eps1) << given;  // the same double through --set again
  }
  // A value with no short decimal in degrees still round-trips (17 digits at most).
  Config c = scenario("fig8");
  c.initial.eps1 = 0.1;  // rad
  Config d = scenario("fig8");
  apply_assignment(d, "initial.eps1_deg=" + described(c, "initial.eps1_deg"));
  EXPECT_EQ(d.initial.eps1, 0.1);
}

}  // namespace
}  // namespace comanip
