// `comanip roa --model narm` and `comanip forcemap --model narm` (issue 18): the
// metadata says which coordinates are swept and that there is no certified set, the
// sweep's bytes do not depend on the thread count, and bad input exits 2 with one line.
#include <gtest/gtest.h>

#include <string>

#include "cli_fixture.hpp"

namespace comanip_cli_test {
namespace {

const std::string narm_sweep = "roa --model narm --scenario narm-triangle --samples 12 --set integrator.horizon=30";

TEST_F(Cli, NArmRoaSaysWhatItSweepsAndIsThreadIndependent) {
  const Outcome a = shell("OMP_NUM_THREADS=1 '" COMANIP_BINARY "' " + narm_sweep + " --out A.csv");
  const Outcome b = run(narm_sweep + " --out B.csv");
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  const std::string csv = slurp(dir / "A.csv");
  EXPECT_EQ(csv, slurp(dir / "B.csv"));
  EXPECT_EQ(slurp(dir / "A.csv.summary.md"), slurp(dir / "B.csv.summary.md"));
  for (const char* line : {"\n# roa.model: narm\n", "\n# roa.arms: 3\n", "\n# roa.axes: eps1_deg = arm 1's eps_1(0)",
                           "\n# certified.method: none: no proven invariant set for the N-arm model",
                           "\n# certified.level: 0\n", "\n# roa.lanes: off\n"})
    EXPECT_NE(csv.find(line), std::string::npos) << line;
  long rows = 0;
  for (std::size_t p = csv.find("\nindex,"); p != std::string::npos; p = csv.find('\n', p + 1)) ++rows;
  EXPECT_EQ(rows - 2, 12);  // the header line and the final newline
  EXPECT_NE(slurp(dir / "A.csv.summary.md").find("N = 3 arms"), std::string::npos);
}

TEST_F(Cli, NArmRoaRejectsBadInput) {
  expect_bad_input(narm_sweep + " --eps1-deg -95:10 --out R.csv", "arm[1].eps0_deg");
  expect_bad_input(narm_sweep + " --model full --out R.csv", "--model");
  expect_bad_input(narm_sweep + " --certificate C.txt --out R.csv", "--certificate");
}

TEST_F(Cli, NArmForcemapWritesTheMapWithItsAxes) {
  const Outcome r =
      run("forcemap --model narm --scenario narm-triangle --eps1-deg -20:20:5 --eps2-deg -10:10:3 --out M.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string csv = slurp(dir / "M.csv");
  for (const char* line : {"\n# forcemap.model: narm\n", "\n# forcemap.arms: 3\n", "\n# forcemap.axes: eps1 = arm 1's",
                           "\n# forcemap.zeroset: not computed for narm", "\neps1,eps2,f1_x,f1_y,df1,dft1,"})
    EXPECT_NE(csv.find(line), std::string::npos) << line;
  long rows = 0;
  for (std::size_t p = csv.find("\neps1,eps2,"); p != std::string::npos; p = csv.find('\n', p + 1)) ++rows;
  EXPECT_EQ(rows - 2, 15);
  EXPECT_FALSE(fs::exists(dir / "M_zeroset.csv"));
}

TEST_F(Cli, NArmForcemapRejectsBadInput) {
  const std::string map = "forcemap --model narm --scenario narm-triangle --eps2-deg 0:0:1 --out M.csv";
  expect_bad_input(map + " --eps1-deg -95:0:3", "forcemap.eps1");
  expect_bad_input(map + " --kp1 0.002", "--kp1");
  expect_bad_input(map + " --plot", "--plot");
}

}  // namespace
}  // namespace comanip_cli_test
