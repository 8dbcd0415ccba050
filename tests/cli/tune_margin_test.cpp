// `comanip tune` robust to gain error and on the emulated loop (issue 17): bad
// margin, objective and quantile input (exit 2, one line, nothing written), the
// margin columns of the best-gains CSV, and the emulation objective's CSV the
// same bytes for one and two threads.
#include "cli/cli_fixture.hpp"

namespace {

using namespace comanip_cli_test;

const std::string small = "tune --no-certified --set integrator.horizon=10";

TEST_F(Cli, TuneRejectsBadMarginAndObjective) {
  expect_bad_input(small + " --margin -0.1 --out T.csv", "tune.margin must be in [0, 1), got -0.1");
  expect_bad_input(small + " --margin 2 --out T.csv", "tune.margin must be in [0, 1), got 2");
  expect_bad_input(small + " --margin-eval 1.5 --out T.csv", "tune.margin_eval");
  expect_bad_input(small + " --margin-points 1 --out T.csv", "tune.margin_points");
  expect_bad_input(small + " --objective hardware --out T.csv", "unknown objective 'hardware'");
  expect_bad_input(small + " --objective emulation --quantile 0 --out T.csv", "tune.quantile");
  expect_bad_input(small + " --objective emulation --realisations 0 --out T.csv", "tune.realisations");
}

TEST_F(Cli, TuneBestCsvHasTheMarginColumns) {
  const Outcome r = run(small + " --grid k_eps1=1.64:1.64:1 --tie-k-eps --set adapt.k_delta=1000 --margin-points 2"
                                " --no-validate --quiet --out M.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto b = data_lines(slurp(dir / "M-best.csv"));
  ASSERT_EQ(b.size(), 2u);
  const auto head = fields(b[0]), row = fields(b[1]);
  ASSERT_EQ(head.size(), row.size()) << b[0] << "\n" << b[1];
  auto at = [&](const std::string& name) {
    const auto it = std::find(head.begin(), head.end(), name);
    EXPECT_NE(it, head.end()) << name;
    return it == head.end() ? std::string() : row[static_cast<std::size_t>(it - head.begin())];
  };
  EXPECT_EQ(at("label"), "best");
  EXPECT_EQ(at("model"), "search");
  EXPECT_EQ(at("margin"), "0.1");
  EXPECT_GE(std::stod(at("t2_margin_worst")), std::stod(at("t2")));
  for (const char* n : {"objective_margin_worst", "worst_k_eps1", "worst_k_eps2", "worst_k_delta", "sens_t2_k_eps1",
                        "sens_t2_k_eps2", "sens_t2_k_delta"})
    EXPECT_NE(at(n), "nan") << n;
  EXPECT_NE(r.out.find("gain margin +-10 % (8 points)"), std::string::npos) << r.out;
}

TEST_F(Cli, TuneEmulationIsIdenticalForOneAndTwoThreads) {
  const std::string cmd = small + " --objective emulation --realisations 2 --grid k_eps1=1:3:2 --tie-k-eps"
                                  " --set adapt.k_delta=1000 --margin-eval 0 --no-validate --quiet";
  const Outcome a = shell("OMP_NUM_THREADS=1 '" COMANIP_BINARY "' " + cmd + " --out A.csv");
  const Outcome b = run(cmd + " --out B.csv");
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_EQ(slurp(dir / "A.csv"), slurp(dir / "B.csv"));
  EXPECT_EQ(slurp(dir / "A-best.csv"), slurp(dir / "B-best.csv"));
  EXPECT_NE(slurp(dir / "A.csv").find("# tune.objective: emulation\n"), std::string::npos);
}

}  // namespace
