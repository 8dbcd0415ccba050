// libFuzzer target: the certificate checker (verify/checker.hpp, comanip check)
// on arbitrary bytes, with the contract of fuzz/checker_contract.hpp.
#include "checker_contract.hpp"
#include "comanip/verify/checker.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return comanip_fuzz::check_contract("certificate_fuzz", data, size,
                                      [](std::istream& in) { return comanip::verify::check_certificate(in); });
}
