// libFuzzer target: the checker of certificates of proven boxes (verify/reach_checker.hpp,
// comanip check P.cert after comanip prove --certificate) on arbitrary bytes, from the
// seeds in fuzz/corpus/reach_certificate/ (two small ideal-sensing certificates, a point
// at t = 0 and a box with two steps), with the contract of fuzz/checker_contract.hpp.
#include "checker_contract.hpp"
#include "comanip/verify/reach_checker.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return comanip_fuzz::check_contract("reach_certificate_fuzz", data, size,
                                      [](std::istream& in) { return comanip::verify::check_reach_certificate(in); });
}
