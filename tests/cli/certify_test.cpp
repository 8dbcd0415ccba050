// `comanip certify` and `comanip check`: a certificate that checks, tampered and
// foreign certificates rejected, bad input as one line with exit status 2.
#include "cli/cli_fixture.hpp"

namespace {

using namespace comanip_cli_test;

TEST_F(Cli, CertifyWritesACertificateThatChecks) {
  const Outcome a = run("certify --out C.cert");
  ASSERT_EQ(a.status, 0) << a.err;
  EXPECT_NE(a.out.find("binding force"), std::string::npos) << a.out;
  const Outcome b = run("check C.cert");
  EXPECT_EQ(b.status, 0) << b.err;
  EXPECT_NE(b.out.find("holds"), std::string::npos) << b.out;
  // against the configuration it was made for, and against another one
  EXPECT_EQ(run("check C.cert --scenario fig8").status, 0);
  expect_bad_input("check C.cert --set plant.d=0.3", "other parameters: d");
  expect_bad_input("check C.cert --set adapt.k_delta=1", "other parameters: k_delta");
  // a tampered bound: exit 1, the leaf named
  const std::string text = slurp(dir / "C.cert");
  const auto at = text.find("\nleaf mean_value ");
  ASSERT_NE(at, std::string::npos);
  std::string bad = text;
  bad.replace(at + 17, bad.find(' ', at + 17) - (at + 17), "0x1p+0");
  write("T.cert", bad);
  const Outcome t = run("check T.cert");
  EXPECT_EQ(t.status, 1);
  EXPECT_NE(t.err.find("REJECTED"), std::string::npos) << t.err;
  EXPECT_NE(t.err.find("leaf at line"), std::string::npos) << t.err;
  // truncated after a whole line: bad input, named so; cut inside a line: bad input too
  write("H.cert", text.substr(0, text.rfind('\n', text.size() / 3) + 1));
  expect_bad_input("check H.cert", "truncated");
  write("L.cert", text.substr(0, text.rfind('\n', text.size() / 3) + 5));
  expect_bad_input("check L.cert", "line");
}

TEST_F(Cli, CertifyAndCheckRejectBadInput) {
  expect_bad_input("certify --rel-gap 0 --out C.cert", "--rel-gap");
  expect_bad_input("certify --set plant.d=nan --out C.cert", "plant.d");
  expect_bad_input("certify --set adapt.t_on=500 --out C.cert", "adaptation window");
  expect_bad_input("certify --set adapt.t_off=50 --out C.cert", "adapt.t_off");
  expect_bad_input("certify --out /nonexistent-dir/C.cert", "/nonexistent-dir/C.cert");
  expect_bad_input("check missing.cert", "missing.cert");
  write("J.cert", "hello\n");
  expect_bad_input("check J.cert", "not a comanip certificate");
}

TEST_F(Cli, RoaRecordsTheProvenLevelAndWritesItsCertificate) {
  const Outcome a = run("roa --samples 64 --set integrator.horizon=20 --certificate R.cert --out R.csv");
  ASSERT_EQ(a.status, 0) << a.err;
  const std::string csv = slurp(dir / "R.csv");
  for (const char* key : {"\n# certified.level: ", "\n# certified.upper: ", "\n# certified.gap: ", "\n# certified.boxes: ",
                          "\n# certified.method: interval branch and bound (MPFI", "\n# certified.certificate: R.cert\n",
                          "\n# certified.binding: force\n"})
    EXPECT_NE(csv.find(key), std::string::npos) << key;
  EXPECT_EQ(run("check R.cert").status, 0);
}

}  // namespace
