// `comanip tune`: bad input (exit 2, one line naming the field, nothing written),
// a small search writing its three CSVs with metadata, the same bytes for one
// and two threads, and a --grid sweep.
#include <fmt/format.h>

#include "cli/cli_fixture.hpp"

namespace {

using namespace comanip_cli_test;

const std::string small = "tune --no-certified --set integrator.horizon=60";

TEST_F(Cli, TuneRejectsBadInput) {
  expect_bad_input(small + " --bound k_delta=1000:1 --out T.csv", "k_delta");
  expect_bad_input(small + " --bound k_delta=1000:1 --out T.csv", "lower bound");
  expect_bad_input(small + " --bound k_delta=1 --out T.csv", "--bound");
  expect_bad_input(small + " --bound k_delta=a:2 --out T.csv", "'a'");
  expect_bad_input(small + " --bound k_gamma=1:2 --out T.csv", "unknown gain 'k_gamma'");
  expect_bad_input(small + " --free k_eps1,k_gamma --out T.csv", "unknown gain 'k_gamma'");
  expect_bad_input(small + " --algorithm newton --out T.csv", "unknown algorithm 'newton'");
  expect_bad_input(small + " --algorithm mlsl --local crs2 --out T.csv", "local algorithm 'crs2'");
  expect_bad_input(small + " --max-evals 0 --out T.csv", "tune.max_evals");
  expect_bad_input(small + " --starts 2 --algorithm direct-l --out T.csv", "tune.starts");
  expect_bad_input(small + " --max-df -1 --out T.csv", "tune.max_df");
  expect_bad_input(small + " --robust-d 0.2,x --out T.csv", "--robust-d");
  expect_bad_input(small + " --robust-ratio 0.5,-1 --out T.csv", "tune.robust_ratio");
  expect_bad_input(small + " --grid k_eps1=2:1:3 --out T.csv", "--grid k_eps1");
  expect_bad_input(small + " --set adapt.k_delta=-1 --out T.csv", "adapt.k_delta");
  expect_bad_input(small + " --out /nonexistent-dir/T.csv", "/nonexistent-dir/T");
}

TEST_F(Cli, TuneWritesEvaluationsBestAndPareto) {
  const Outcome r = run(small + " --max-evals 8 --out T.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(listing(), (std::vector<std::string>{"T-best.csv", "T-pareto.csv", "T.csv"}));
  const std::string evals = slurp(dir / "T.csv"), best = slurp(dir / "T-best.csv"), pareto = slurp(dir / "T-pareto.csv");
  for (const std::string* f : {&evals, &best, &pareto}) {
    EXPECT_NE(f->find("# command: tune\n"), std::string::npos);
    EXPECT_NE(f->find("# tune.algorithm: bobyqa\n"), std::string::npos);
    EXPECT_NE(f->find("# adapt.k_delta: 33"), std::string::npos);
    EXPECT_NE(f->find("# git_revision: "), std::string::npos);
  }
  const auto rows = data_lines(evals);
  ASSERT_GE(rows.size(), 3u);  // header + evaluations
  EXPECT_EQ(rows[0].rfind("index,start,k_eps1,k_eps2,k_delta,k_p,excitation,objective,merit,t2,", 0), 0u) << rows[0];
  EXPECT_LE(rows.size() - 1, 8u);
  EXPECT_NE(evals.find(fmt::format("# tune.evaluations: {}\n", rows.size() - 1)), std::string::npos);
  EXPECT_EQ(rows[1].rfind("0,0,0.5,0.5,33,", 0), 0u) << rows[1];  // the first evaluation: the config's gains
  EXPECT_EQ(evals.find("nan,"), std::string::npos);
  // Best: the search row plus re-validation on three models and the emulation objective, for the best
  // and for the config's gains.
  const auto b = data_lines(best);
  ASSERT_EQ(b.size(), 1u + 5u + 4u) << best;
  EXPECT_EQ(b[2].rfind("best,reduced,", 0), 0u);
  EXPECT_EQ(b[3].rfind("best,full,", 0), 0u);
  EXPECT_EQ(b[4].rfind("best,experiment,", 0), 0u);
  EXPECT_EQ(b[5].rfind("best,emulation,", 0), 0u);
  EXPECT_EQ(b[6].rfind("config,reduced,0.5,0.5,33,", 0), 0u);
  EXPECT_GE(data_lines(pareto).size(), 2u);
  EXPECT_NE(r.out.find("re-validation"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("evaluations, best feasible J"), std::string::npos) << r.err;
}

TEST_F(Cli, TuneIsIdenticalForOneAndTwoThreads) {
  const std::string cmd = small + " --algorithm sbplx --starts 2 --max-evals 10 --no-validate --quiet";
  const Outcome a = shell("OMP_NUM_THREADS=1 '" COMANIP_BINARY "' " + cmd + " --out A.csv");
  const Outcome b = run(cmd + " --out B.csv");
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_EQ(slurp(dir / "A.csv"), slurp(dir / "B.csv"));
  EXPECT_EQ(slurp(dir / "A-pareto.csv"), slurp(dir / "B-pareto.csv"));
}

TEST_F(Cli, TuneGridSweepsTiedGains) {
  const Outcome r = run(small + " --grid k_eps1=0.1:10:3 --tie-k-eps --no-validate --out G.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto rows = data_lines(slurp(dir / "G.csv"));
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[1].rfind("0,0,0.1,0.1,33,", 0), 0u) << rows[1];
  EXPECT_EQ(rows[2].rfind("1,0,1,1,33,", 0), 0u) << rows[2];
  EXPECT_EQ(rows[3].rfind("2,0,10,10,33,", 0), 0u) << rows[3];
  EXPECT_NE(slurp(dir / "G.csv").find("# tune.mode: sweep\n"), std::string::npos);
}

TEST_F(Cli, TuneReportsWhyEachStartStopped) {
  // The budget: BOBYQA on three gains needs more than 8 evaluations to converge.
  const Outcome r = run(small + " --max-evals 8 --no-validate --quiet --out T.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(slurp(dir / "T.csv").find("\n# tune.stop_reasons: maxeval_reached\n"), std::string::npos);
  EXPECT_NE(r.out.find("  stop: maxeval_reached\n"), std::string::npos) << r.out;
  // NLopt refuses the problem (bounds narrower than BOBYQA's initial step) before any evaluation:
  // a failed run (exit 1) that still writes its files and says why.
  const Outcome f = run(small + " --bound k_delta=33:33.0000001 --quiet --out F.csv");
  EXPECT_EQ(f.status, 1) << f.out << f.err;
  const std::string text = slurp(dir / "F.csv");
  EXPECT_NE(text.find("\n# tune.stop_reasons: failed: insufficient space between the bounds"), std::string::npos) << text;
  EXPECT_NE(text.find("\n# tune.evaluations: 0\n"), std::string::npos) << text;
  EXPECT_NE(f.out.find("  stop: failed: insufficient space between the bounds"), std::string::npos) << f.out;
  EXPECT_NE(f.err.find("comanip tune: failed: no evaluation (NLopt: failed: insufficient space"), std::string::npos)
      << f.err;
  EXPECT_TRUE(fs::exists(dir / "F-best.csv"));
}

}  // namespace
