#pragma once
// The contract both certificate-checker fuzz targets hold (certificate_fuzz.cpp,
// reach_certificate_fuzz.cpp): a certificate is accepted, rejected with a
// non-empty one-line message naming what failed, or refused as malformed with
// std::invalid_argument whose message is one non-empty line; anything else
// (another exception, a crash, a sanitizer report, a hang) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace comanip_fuzz {

[[noreturn]] inline void finding(const char* target, const char* what, const std::string& detail) {
  std::fprintf(stderr, "%s: %s: %s\n", target, what, detail.c_str());
  std::abort();
}

/// Runs check(std::istream&) (returning a result with ok and message) on the bytes.
template <class Check>
int check_contract(const char* target, const std::uint8_t* data, std::size_t size, Check&& check) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const auto r = check(in);
    if (!r.ok && r.message.empty()) finding(target, "rejection without a message", "");
    if (r.message.find('\n') != std::string::npos) finding(target, "multi-line message", r.message);
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    if (m.empty()) finding(target, "empty refusal message", "");
    if (m.find('\n') != std::string::npos) finding(target, "multi-line refusal message", m);
  } catch (const std::exception& e) {
    finding(target, "not std::invalid_argument", e.what());
  }
  return 0;
}

}  // namespace comanip_fuzz
