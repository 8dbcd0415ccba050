// libFuzzer target: the checker of certificates of proven boxes (verify/reach_checker.hpp,
// comanip check P.cert after comanip prove --certificate) on arbitrary bytes, from the
// seeds in fuzz/corpus/reach_certificate/ (two small ideal-sensing certificates, a point
// at t = 0 and a box with two steps). Contract: a certificate is accepted, rejected with a
// non-empty message naming what failed, or refused as malformed with
// std::invalid_argument whose message is one non-empty line; anything else
// (another exception, a crash, a sanitizer report, a hang) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

#include "comanip/verify/reach_checker.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "reach_certificate_fuzz: %s: %s\n", what, detail.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const comanip::verify::ReachCheckResult r = comanip::verify::check_reach_certificate(in);
    if (!r.ok && r.message.empty()) finding("rejection without a message", "");
    if (r.message.find('\n') != std::string::npos) finding("multi-line message", r.message);
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    if (m.empty()) finding("empty refusal message", "");
    if (m.find('\n') != std::string::npos) finding("multi-line refusal message", m);
  } catch (const std::exception& e) {
    finding("not std::invalid_argument", e.what());
  }
  return 0;
}
