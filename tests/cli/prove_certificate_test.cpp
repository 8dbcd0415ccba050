// `comanip prove --certificate` and `comanip check` on it: the certificate checks,
// a tampered one exits 1 naming the box and step, a truncated one or a foreign
// configuration exits 2. `comanip prove --resume` continues a partial file to the
// same bytes. Ideal sensing keeps the c_lo proof and its certificate small.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_fixture.hpp"

namespace {

using namespace comanip_cli_test;

constexpr double deg = std::numbers::pi / 180;

/// A hex float one ulp up.
std::string fmt_ulp_up(const std::string& hex) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", std::nextafter(std::strtod(hex.c_str(), nullptr), HUGE_VAL));
  return buf;
}

constexpr const char* prove_small =
    "prove --scenario fig8 --ideal-sensing --eps1-deg 12:20 --eps2-deg 12:20 --d-hat 0.6:0.8 --depth 0 --horizon 30";

TEST_F(Cli, ProveCertificateChecks) {
  const Outcome a = run(std::string(prove_small) + " --out P.csv --certificate P.cert");
  ASSERT_EQ(a.status, 0) << a.err;
  const Outcome b = run("check P.cert");
  EXPECT_EQ(b.status, 0) << b.err;
  EXPECT_NE(b.out.find("holds: 1 boxes"), std::string::npos) << b.out;
  EXPECT_NE(b.out.find("converges 1 boxes (volume fraction 1)"), std::string::npos) << b.out;
  EXPECT_EQ(run("check P.cert --scenario fig8").status, 0);
  expect_bad_input("check P.cert --scenario fig8 --set adapt.k_eps1=0.6", "other parameters: k_eps1");
  // the last step's set, one ulp narrower
  const std::string text = slurp(dir / "P.cert");
  const auto step = text.rfind("\nstep ");
  ASSERT_NE(step, std::string::npos);
  const auto r = text.find(" R ", step) + 3;
  const auto r_end = text.find(' ', r);
  std::string bad = text;
  bad.replace(r, r_end - r, fmt_ulp_up(text.substr(r, r_end - r)));
  write("T.cert", bad);
  const Outcome t = run("check T.cert");
  EXPECT_EQ(t.status, 1);
  EXPECT_NE(t.err.find("REJECTED T.cert: box 0 "), std::string::npos) << t.err;
  EXPECT_NE(t.err.find("step "), std::string::npos) << t.err;
  write("H.cert", text.substr(0, text.rfind("end certificate")));
  expect_bad_input("check H.cert", "truncated");
}

TEST_F(Cli, ProveCertificateRejectsAnUnwritablePath) {
  expect_bad_input(std::string(prove_small) + " --out P.csv --certificate no/such/dir/P.cert", "no/such/dir");
}

TEST_F(Cli, ProveResumesAPartialFileToTheSameBytes) {
  const std::string region =
      "prove --scenario fig8 --ideal-sensing --eps1-deg 12:30 --eps2-deg 12:30 --d-hat 0.6:0.8 --depth 2 --horizon 30";
  ASSERT_EQ(run(region + " --out REF.csv --threads 2").status, 0);
  EXPECT_FALSE(fs::exists(dir / "REF.csv.partial"));
  // an interrupted run: its header (the output's metadata and column names), the root and
  // its lower half split, and a torn line (killed while writing it)
  const std::string ref = slurp(dir / "REF.csv");
  const std::string head = ref.substr(0, ref.find("\n0,") + 1);
  write("K.csv.partial", head + "split r\nsplit r0\nleaf r00 conv");
  const Outcome r = run(region + " --resume --out K.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(slurp(dir / "K.csv"), ref);
  EXPECT_FALSE(fs::exists(dir / "K.csv.partial"));
  // other settings, no partial file, a certificate: bad input
  write("K.csv.partial", head + "split r\n");
  expect_bad_input(region + " --order 6 --resume --out K.csv", "other settings");
  fs::remove(dir / "K.csv.partial");
  expect_bad_input(region + " --resume --out K.csv", "no partial file");
  expect_bad_input(region + " --resume --out K.csv --certificate K.cert", "--resume cannot write a --certificate");
}

/// --timing: one line per node of the tree as it finishes; its leaves are the CSV's leaves
/// (the same depths and fates), their volume fractions add up to 1, and the time stamps
/// never decrease.
TEST_F(Cli, ProveTimingStampsEveryNode) {
  const Outcome a = run(
      "prove --scenario fig8 --ideal-sensing --eps1-deg 12:30 --eps2-deg 12:30 --d-hat 0.6:0.8 --depth 2 --horizon 30 "
      "--out P.csv --timing T.csv");
  ASSERT_EQ(a.status, 0) << a.err;
  std::multiset<std::string> csv_leaves, timed_leaves;
  {
    std::istringstream in(slurp(dir / "P.csv"));
    std::string line;
    while (std::getline(in, line) && line.rfind("index,", 0) != 0) {}
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::istringstream ls(line);
      for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
      ASSERT_GE(f.size(), 10u) << line;
      csv_leaves.insert(f[1] + " " + f[9]);  // depth fate
    }
  }
  std::istringstream in(slurp(dir / "T.csv"));
  std::string line;
  while (std::getline(in, line) && line.rfind("path,", 0) != 0) EXPECT_EQ(line[0], '#') << line;
  EXPECT_EQ(line,
            "path,depth,node,fate,volume_fraction,wall_s,cpu_s,eps1_lo,eps1_hi,eps2_lo,eps2_hi,d_hat_lo,d_hat_hi");
  double fraction = 0, wall = 0, cpu = 0;
  long nodes = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::istringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    if (f.size() == 12u && line.back() == ',') f.emplace_back();  // a split's empty box (getline drops the last)
    ASSERT_EQ(f.size(), 13u) << line;
    ++nodes;
    EXPECT_EQ(f[0].size(), std::stoul(f[1]) + 1) << line;  // "r" and one digit per level
    const double w = std::stod(f[5]), c = std::stod(f[6]);
    EXPECT_GE(w, wall) << line;
    EXPECT_GE(c, cpu) << line;
    wall = w;
    cpu = c;
    if (f[2] == "leaf") {
      timed_leaves.insert(f[1] + " " + f[3]);
      fraction += std::stod(f[4]);
      double volume = 1;  // its box's volume over the root's (0.3142 rad square, 0.2 m)
      for (int i = 0; i < 3; ++i) volume *= std::stod(f[8 + 2 * i]) - std::stod(f[7 + 2 * i]);
      EXPECT_NEAR(std::stod(f[4]), volume / (18 * deg * 18 * deg * 0.2), 1e-12) << line;
    } else {
      EXPECT_EQ(f[2], "split");
      EXPECT_EQ(f[7], "") << line;
    }
  }
  EXPECT_EQ(timed_leaves, csv_leaves);
  EXPECT_GT(nodes, static_cast<long>(csv_leaves.size()));  // the splits too
  EXPECT_NEAR(fraction, 1.0, 1e-12);
  EXPECT_GT(cpu, 0.0);
}

/// --box-order best proves the pending boxes whose parent's enclosure lasted longest first:
/// the same leaves and output bytes as breadth first (every unresolved box above --depth is
/// split in either order), in another order (at depth 4 the pool outgrows a round of 8).
TEST_F(Cli, ProveBestFirstOrderGivesTheSameLeavesInAnotherOrder) {
  const std::string region =
      "prove --scenario fig8 --ideal-sensing --eps1-deg -40:40 --eps2-deg -40:40 --d-hat 0.5:1.0 --depth 4 --horizon 1";
  ASSERT_EQ(run(region + " --out A.csv --timing A-t.csv").status, 0);
  ASSERT_EQ(run(region + " --box-order best --out B.csv --timing B-t.csv").status, 0);
  EXPECT_EQ(slurp(dir / "B.csv"), slurp(dir / "A.csv"));
  auto nodes = [&](const char* file) {  // the node paths in the order they finished
    std::vector<std::string> paths;
    std::istringstream in(slurp(dir / file));
    for (std::string line; std::getline(in, line);)
      if (line.rfind("r", 0) == 0) paths.push_back(line.substr(0, line.find(',')));
    return paths;
  };
  const auto a = nodes("A-t.csv"), b = nodes("B-t.csv");
  EXPECT_EQ(std::multiset<std::string>(a.begin(), a.end()), std::multiset<std::string>(b.begin(), b.end()));
  EXPECT_NE(a, b) << "best first proved the boxes in the breadth-first order";
  EXPECT_NE(slurp(dir / "B-t.csv").find("# order: best\n"), std::string::npos);
  expect_bad_input(region + " --box-order depth --out C.csv", "--box-order");
}

#ifdef COMANIP_TEST_MPI
/// Under mpirun the boxes of each depth are shared out by rank (box i to rank i % N) and
/// every rank's outcomes gathered after each depth: the leaves, the CSV and its bytes are
/// the threaded run's, for 2 and 3 ranks; a partial file resumes under mpirun to the same
/// bytes; a certificate (whose chains stay on their rank) is refused.
TEST_F(Cli, ProveOverMpiRanksEqualsTheThreadedRun) {
  const std::string region =
      "prove --scenario fig8 --ideal-sensing --eps1-deg 12:30 --eps2-deg 12:30 --d-hat 0.6:0.8 --depth 2 --horizon 30";
  ASSERT_EQ(run(region + " --out T.csv --threads 2").status, 0);
  auto mpirun = [&](int np, const std::string& args) {
    return shell("env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1 '" COMANIP_MPIEXEC
                 "' -np " + std::to_string(np) + " --oversubscribe '" COMANIP_BINARY "' " + args);
  };
  for (int np : {2, 3}) {
    const Outcome m = mpirun(np, region + " --out M.csv");
    ASSERT_EQ(m.status, 0) << m.err;
    EXPECT_NE(m.err.find("on " + std::to_string(np) + " process(es)"), std::string::npos) << m.err;
    EXPECT_EQ(slurp(dir / "M.csv"), slurp(dir / "T.csv")) << np << " ranks";
    EXPECT_FALSE(fs::exists(dir / "M.csv.partial"));
  }
  const std::string ref = slurp(dir / "T.csv");
  write("K.csv.partial", ref.substr(0, ref.find("\n0,") + 1) + "split r\nsplit r0\nleaf r00 conv");
  const Outcome r = mpirun(2, region + " --resume --out K.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(slurp(dir / "K.csv"), ref);
  const Outcome c = mpirun(2, region + " --out C.csv --certificate C.cert");
  EXPECT_EQ(c.status, 2) << c.err;
  EXPECT_NE(c.err.find("--certificate needs a single process"), std::string::npos) << c.err;
  EXPECT_FALSE(fs::exists(dir / "C.cert"));
}
#endif

}  // namespace
