#pragma once
// The message of the std::invalid_argument f() throws, or "no exception".
#include <stdexcept>
#include <string>

namespace comanip::testing {

template <class F>
std::string message_of(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

}  // namespace comanip::testing
