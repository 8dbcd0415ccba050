// Papercuts of issue 16: `simulate --list` prints degrees as given;
// `forcemap --no-zeroset` writes no OUT_zeroset.csv.
#include <sstream>

#include "cli_fixture.hpp"

namespace comanip_cli_test {
namespace {

TEST_F(Cli, ListPrintsDegreesAsGiven) {
  const Outcome r = run("simulate --list");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("    initial.eps1_deg = 30 deg\n"), std::string::npos) << r.out;
  // Only the angles are stored in radians and printed back in degrees; other
  // values (the polygon scenarios' computed grasp positions) print their own
  // shortest round-trip form, which may well have 16 digits.
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);)
    if (line.find("_deg = ") != std::string::npos) {
      EXPECT_EQ(line.find("99999999"), std::string::npos) << line;
      EXPECT_EQ(line.find("00000001"), std::string::npos) << line;
    }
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
