// `comanip roa`: bad input, byte-identical output whatever the thread count or
// MPI rank count, and a sweep killed with SIGKILL that resumes to the same bytes.
#include "cli/cli_fixture.hpp"

namespace {

using namespace comanip_cli_test;

const std::string sweep = "roa --samples 3000 --set integrator.horizon=60";

TEST_F(Cli, RoaRejectsBadInput) {
  expect_bad_input("roa --samples 0 --out R.csv", "roa.samples");
  expect_bad_input(sweep + " --eps1-deg 10:-10 --out R.csv", "roa.eps1");
  expect_bad_input(sweep + " --eps2-deg nan:1 --out R.csv", "roa.eps2");
  expect_bad_input(sweep + " --d-hat 0:1 --out R.csv", "roa.d_hat");
  expect_bad_input(sweep + " --sampler halton --out R.csv", "sampler");
  expect_bad_input(sweep + " --sampler grid --grid 4,4 --out R.csv", "--grid");
  expect_bad_input(sweep + " --set plant.d=-1 --out R.csv", "plant.d");
  expect_bad_input(sweep + " --out /nonexistent-dir/R.csv", "/nonexistent-dir/R.csv");
  expect_bad_input(sweep + " --resume --out R.csv", "--resume");
}

// --resume re-reads the partial file's rows for the summary: a row whose number
// does not parse is a clear error naming it, and the partial file is left as it was.
TEST_F(Cli, RoaResumeNamesAGarbledRow) {
  const std::string small = "roa --samples 40 --set integrator.horizon=5";
  ASSERT_EQ(run(small + " --out G.csv").status, 0);
  std::string csv = slurp(dir / "G.csv");
  const std::size_t row = csv.find("\n0,");
  ASSERT_NE(row, std::string::npos);
  const std::size_t cell = row + 3, end = csv.find(',', cell);
  csv.replace(cell, end - cell, "1.5e");
  csv.resize(csv.find('\n', csv.find("\n5,") + 1) + 1);  // the first six rows: a partial file
  write("G.csv.partial", csv);
  expect_bad_input(small + " --resume --out G.csv", "not a number '1.5e'");
  EXPECT_EQ(slurp(dir / "G.csv.partial"), csv);
}

TEST_F(Cli, RoaIsIdenticalForOneAndTwoThreads) {
  const Outcome a = shell("OMP_NUM_THREADS=1 '" COMANIP_BINARY "' " + sweep + " --out A.csv");
  const Outcome b = run(sweep + " --out B.csv");  // OpenMP default: both cores
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_EQ(slurp(dir / "A.csv"), slurp(dir / "B.csv"));
  EXPECT_EQ(slurp(dir / "A.csv.summary.md"), slurp(dir / "B.csv.summary.md"));
  EXPECT_FALSE(fs::exists(dir / "A.csv.partial"));
  EXPECT_NE(slurp(dir / "A.csv").find("\n# certified.refine: nlopt "), std::string::npos);  // BOBYQA's result
}

// The SIMD lanes (odeint): 9000 samples = three 4096-sample chunks, the threads
// sharing each chunk's queue; the bytes do not depend on the thread count, and
// the metadata names the kernel.
const std::string lanes_sweep = "roa --samples 9000 --set integrator.horizon=60 --set run.integrator=odeint";

TEST_F(Cli, RoaLanesAreIdenticalForOneAndTwoThreads) {
  const Outcome a = shell("OMP_NUM_THREADS=1 '" COMANIP_BINARY "' " + lanes_sweep + " --out A.csv");
  const Outcome b = run(lanes_sweep + " --out B.csv");
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_EQ(slurp(dir / "A.csv"), slurp(dir / "B.csv"));
  EXPECT_EQ(slurp(dir / "A.csv.summary.md"), slurp(dir / "B.csv.summary.md"));
  const std::string csv = slurp(dir / "A.csv");
  const bool named = csv.find("\n# roa.lanes: avx512 x8\n") != std::string::npos ||
                     csv.find("\n# roa.lanes: avx2 x4\n") != std::string::npos ||
                     csv.find("\n# roa.lanes: off\n") != std::string::npos;
  EXPECT_TRUE(named) << csv.substr(0, 2000);
  ASSERT_EQ(run(lanes_sweep + " --no-lanes --out S.csv").status, 0);
  EXPECT_NE(slurp(dir / "S.csv").find("\n# roa.lanes: off\n"), std::string::npos);
}

TEST_F(Cli, RoaKilledMidwayResumesToTheSameBytes) {
  const std::string big = "roa --samples 12000 --set integrator.horizon=60";
  ASSERT_EQ(run(big + " --out REF.csv").status, 0);
  // Start the same sweep, SIGKILL it once some chunks are on disk, then resume.
  const std::string script =
      "'" COMANIP_BINARY "' " + big + " --out K.csv & pid=$!; "
      "for i in $(seq 1 400); do "
      "  n=$(grep -c -v '^#' K.csv.partial 2>/dev/null || echo 0); "
      "  [ \"$n\" -gt 2048 ] && break; sleep 0.01; "
      "done; kill -9 $pid; wait $pid; true";
  shell(script);
  ASSERT_FALSE(fs::exists(dir / "K.csv")) << "the sweep finished before it was killed";
  ASSERT_TRUE(fs::exists(dir / "K.csv.partial"));
  const Outcome r = run(big + " --resume --out K.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("starting at "), std::string::npos);
  EXPECT_EQ(r.err.find("starting at 0\n"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "K.csv"), slurp(dir / "REF.csv"));
  EXPECT_EQ(slurp(dir / "K.csv.summary.md"), slurp(dir / "REF.csv.summary.md"));
  EXPECT_FALSE(fs::exists(dir / "K.csv.partial"));
}

#ifdef COMANIP_TEST_MPI
TEST_F(Cli, RoaOverTwoMpiRanksEqualsTheThreadedRun) {
  const Outcome t = run(sweep + " --out T.csv");
  ASSERT_EQ(t.status, 0) << t.err;
  const std::string mpi = "env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1 '" COMANIP_MPIEXEC
                          "' -np 2 --oversubscribe '" COMANIP_BINARY "' " + sweep + " --out M.csv";
  const Outcome m = shell(mpi);
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_NE(m.err.find("on 2 process(es)"), std::string::npos) << m.err;
  EXPECT_EQ(slurp(dir / "M.csv"), slurp(dir / "T.csv"));
  EXPECT_EQ(slurp(dir / "M.csv.summary.md"), slurp(dir / "T.csv.summary.md"));
}

TEST_F(Cli, RoaLanesOverTwoMpiRanksEqualTheThreadedRun) {
  const Outcome t = run(lanes_sweep + " --out T.csv");
  ASSERT_EQ(t.status, 0) << t.err;
  const std::string mpi = "env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1 '" COMANIP_MPIEXEC
                          "' -np 2 --oversubscribe '" COMANIP_BINARY "' " + lanes_sweep + " --out M.csv";
  const Outcome m = shell(mpi);
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_EQ(slurp(dir / "M.csv"), slurp(dir / "T.csv"));
}
#endif

}  // namespace
