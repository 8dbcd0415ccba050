// libFuzzer target: the TOML config loader (apply_toml_string) on arbitrary
// bytes, starting from every built-in scenario in turn, then Config::validate().
// Contract: a file is either accepted, or rejected with std::invalid_argument
// whose message is one non-empty line; anything else (another exception, a
// crash, a sanitizer report, a hang) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "comanip/io/config.hpp"
#include "comanip/io/scenarios.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "config_fuzz: %s: %s\n", what, detail.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<std::string> names = comanip::scenario_names();
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string& name = names[size % names.size()];
  comanip::Config c = comanip::scenario(name);
  try {
    comanip::apply_toml_string(c, text, "fuzz.toml");
    c.validate();
    (void)comanip::describe(c);  // metadata of an accepted config must be printable
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    if (m.empty()) finding("empty rejection message", text);
    if (m.find('\n') != std::string::npos) finding("multi-line rejection message", m);
  } catch (const std::exception& e) {
    finding("not std::invalid_argument", e.what());
  }
  return 0;
}
