// Papercuts of issue 16: `simulate --list` prints degrees as given;
// `forcemap --no-zeroset` writes no OUT_zeroset.csv.
#include "cli_fixture.hpp"

namespace comanip_cli_test {
namespace {

TEST_F(Cli, ListPrintsDegreesAsGiven) {
  const Outcome r = run("simulate --list");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("    initial.eps1_deg = 30 deg\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("99999999"), std::string::npos) << r.out;
}

TEST_F(Cli, ForcemapNoZerosetWritesNoZerosetFile) {
  const Outcome r = run("forcemap --eps1-deg -20:20:5 --eps2-deg -20:20:5 --no-zeroset --out F.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(listing(), (std::vector<std::string>{"F.csv", "F_gainsplit.csv"}));
  const Outcome with = run("forcemap --eps1-deg -20:20:5 --eps2-deg -20:20:5 --out G.csv");
  ASSERT_EQ(with.status, 0) << with.err;
  EXPECT_TRUE(fs::exists(dir / "G_zeroset.csv"));
}

}  // namespace
}  // namespace comanip_cli_test
