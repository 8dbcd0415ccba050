// The built `comanip` program: exit codes, one-line errors, and no files left
// behind on bad input. Each test runs in a fresh temporary directory.
#include "cli/cli_fixture.hpp"

namespace {

using namespace comanip_cli_test;

// The revision the program names is the source tree's HEAD at its build: stamped at
// build time (cmake/revision.cmake), not when CMake last configured.
TEST_F(Cli, VersionNamesTheBuiltRevision) {
  const Outcome git = shell("git -C '" COMANIP_SOURCE_DIR "' rev-parse --short=12 HEAD 2>/dev/null");
  if (git.status != 0 || git.out.size() < 12) GTEST_SKIP() << "the source tree is not a git checkout";
  const Outcome r = run("--version");
  ASSERT_EQ(r.status, 0) << r.err;
  std::string want = "(";  // (not "(" + string: GCC 12's -Wstringop-overflow misfires on it)
  want += git.out.substr(0, 12);
  want += ')';
  EXPECT_NE(r.out.find(want), std::string::npos) << r.out << " vs HEAD " << git.out;
}

TEST_F(Cli, SimulateFig8WritesTheCsv) {
  const Outcome r = run("simulate --scenario fig8 --out X.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(listing(), std::vector<std::string>{"X.csv"});
  const std::string csv = slurp(dir / "X.csv");
  std::istringstream s(csv);
  std::string line, header;
  std::size_t rows = 0;
  bool saw_status = false;
  while (std::getline(s, line)) {
    if (line.rfind("# ", 0) == 0) {
      saw_status = saw_status || line == "# status: completed";
      EXPECT_TRUE(header.empty()) << "metadata after the header: " << line;
      continue;
    }
    if (header.empty()) header = line;
    else ++rows;
  }
  EXPECT_TRUE(saw_status);
  EXPECT_EQ(header.rfind("t,eps1,eps2,d_hat,", 0), 0u) << header;
  for (const char* col : {",f,", ",V,"}) EXPECT_NE(header.find(col), std::string::npos) << col << " in " << header;
  EXPECT_EQ(rows, 2401u);  // fig8: horizon 120 s / dt_out 0.05 s + the initial row
}

TEST_F(Cli, ListAndHelp) {
  const Outcome l = run("simulate --list");
  EXPECT_EQ(l.status, 0) << l.err;
  for (const char* n : {"fig5:", "fig7:", "fig8:", "fig9:"}) EXPECT_NE(l.out.find(n), std::string::npos) << n;
  EXPECT_TRUE(listing().empty());
  for (const char* args : {"--help", "simulate --help"}) {
    const Outcome h = run(args);
    EXPECT_EQ(h.status, 0) << args;
    EXPECT_NE(h.out.find("simulate"), std::string::npos) << args;
  }
  EXPECT_TRUE(listing().empty());
}

TEST_F(Cli, UnknownSubcommand) {
  const Outcome r = run("frobnicate");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(listing().empty());
  expect_bad_input("frobnicate", "frobnicate");
}

TEST_F(Cli, BadCommandLine) {
  expect_bad_input("simulate --frobnicate --out X.csv", "--frobnicate");
  expect_bad_input("simulate --scenario fig6 --out X.csv", "fig6");
  expect_bad_input("simulate --model rigid --out X.csv", "rigid");
  expect_bad_input("simulate --integrator euler --out X.csv", "euler");
  expect_bad_input("simulate --out /nonexistent-dir/x.csv", "/nonexistent-dir/x.csv");
}

TEST_F(Cli, BadConfigValues) {
  expect_bad_input("simulate --set plant.dd=1 --out X.csv", "plant.dd");
  expect_bad_input("simulate --set plant.d=nan --out X.csv", "plant.d");
  expect_bad_input("simulate --set plant.d=abc --out X.csv", "plant.d");
  for (const char* kv : {"plant.d=0", "initial.d_hat=-1", "force.k_p1=0", "adapt.k_delta=-1", "integrator.rtol=0",
                         "integrator.horizon=0", "integrator.dt_out=0"}) {
    const std::string s(kv);
    expect_bad_input("simulate --set " + s + " --out X.csv", s.substr(0, s.find('=')));
  }
}

TEST_F(Cli, BadConfigFiles) {
  write("unknown.toml", "[plant]\ndd = 1\n");
  expect_bad_input("simulate --config unknown.toml --out X.csv", "plant.dd");
  write("malformed.toml", "[plant\nd = 1\n");
  expect_bad_input("simulate --config malformed.toml --out X.csv", "malformed.toml");
  write("range.toml", "[force]\nk_p1 = 0\n");
  expect_bad_input("simulate --config range.toml --out X.csv", "force.k_p1");
  expect_bad_input("simulate --config missing.toml --out X.csv", "missing.toml");
}

TEST_F(Cli, SetAndTomlGiveByteIdenticalCsvs) {
  write("c.toml", "[force]\nk_p1 = 0.002\n[integrator]\nhorizon = 5\n");
  ASSERT_EQ(run("simulate --scenario fig9 --set force.k_p1=0.002 --set integrator.horizon=5 --out a.csv").status, 0);
  ASSERT_EQ(run("simulate --scenario fig9 --config c.toml --out b.csv").status, 0);
  ASSERT_EQ(run("simulate --scenario fig9 --config c.toml --out c.csv").status, 0);
  const std::string a = slurp(dir / "a.csv");
  EXPECT_NE(a.find("# force.k_p1: 0.002\n"), std::string::npos);
  EXPECT_NE(a.find("# integrator.horizon: 5\n"), std::string::npos);
  EXPECT_EQ(a, slurp(dir / "b.csv"));
  EXPECT_EQ(slurp(dir / "b.csv"), slurp(dir / "c.csv"));  // two identical runs
}

TEST_F(Cli, NumericalFailureExitsOne) {
  const Outcome r = run("simulate --scenario fig8 --set integrator.max_steps=5 --out X.csv");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(slurp(dir / "X.csv").find("# status: step_limit"), std::string::npos);
}

TEST_F(Cli, SingularSetIsDataNotFailure) {
  const Outcome r =
      run("simulate --scenario fig5 --set initial.d_hat=0.6 --set integrator.horizon=60 --out X.csv");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(slurp(dir / "X.csv").find("# status: singular_set"), std::string::npos);
}

}  // namespace
