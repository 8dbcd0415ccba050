// Hardening of the `comanip` program (issue 8): simulate, reproduce, roa and
// tune really killed with SIGINT, SIGTERM and SIGKILL leave no file under a final name that differs
// from an uninterrupted run's, resumable runs resume to the same bytes;
// numerical faults are reported in the exit status, on stderr and in the CSV;
// output is byte-identical across repeated runs and thread counts; every file
// of the committed fuzz corpus gives exit 0, 1 or 2 with the promised message.
#include <fcntl.h>
#include <signal.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <map>
#include <thread>

#include "cli/cli_fixture.hpp"

namespace {

using namespace comanip_cli_test;

/// A `comanip` child process started with fork/exec (not through a shell: a
/// shell's background job would have SIGINT ignored), in `cwd`. Its stderr goes
/// to a file beside `cwd` (not in it: the tests list what a run leaves there),
/// one per child, removed with the child; a child still running then (a test
/// that failed before waiting) is killed first.
struct Child {
  pid_t pid = -1;
  fs::path err;

  Child(const fs::path& cwd, const std::vector<std::string>& args, const std::map<std::string, std::string>& env = {})
      : err(cwd.string() + ".child-stderr." + std::to_string(++count())) {
    pid = ::fork();
    if (pid == 0) {
      if (::chdir(cwd.c_str()) != 0) ::_exit(127);
      for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
      const int devnull = ::open("/dev/null", O_WRONLY);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(devnull, 1);
      ::dup2(e, 2);
      // Default dispositions and an empty mask, whatever the test runner set.
      for (int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, SIG_DFL);
      sigset_t none;
      sigemptyset(&none);
      ::sigprocmask(SIG_SETMASK, &none, nullptr);
      std::vector<char*> argv{const_cast<char*>(COMANIP_BINARY)};
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(COMANIP_BINARY, argv.data());
      ::_exit(127);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (pid > 0 && alive()) {
      ::kill(pid, SIGKILL);
      wait();
    }
    std::error_code ec;
    fs::remove(err, ec);
  }
  /// Waits; returns the wait status.
  int wait() {
    if (reaped) return status;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    reaped = true;
    return status;
  }
  /// Still running (reaps the child, keeping its status, once it has ended).
  bool alive() {
    if (reaped) return false;
    if (::waitpid(pid, &status, WNOHANG) != pid) return true;
    reaped = true;
    return false;
  }

 private:
  static int& count() {
    static int n = 0;
    return n;
  }
  bool reaped = false;
  int status = 0;
};

/// Polls `ready` every 5 ms for at most `seconds`; true once it holds.
template <class F>
bool poll_until(F ready, double seconds = 120) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

/// Files under root (recursive), relative paths, sorted.
std::vector<std::string> tree(const fs::path& root) {
  std::vector<std::string> v;
  if (!fs::exists(root)) return v;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) v.push_back(fs::relative(e.path(), root).string());
  std::sort(v.begin(), v.end());
  return v;
}

bool is_temporary(const std::string& name) { return name.find(".tmp.") != std::string::npos; }

/// metrics.csv rows carry wall times; everything else must match byte for byte.
std::string without_wall_times(const std::string& text) {
  std::istringstream s(text);
  std::string out;
  for (std::string line; std::getline(s, line);)
    if (line.find("wall_seconds") == std::string::npos) out += line + "\n";
  return out;
}

std::string comparable(const fs::path& p) {
  const std::string t = slurp(p);
  return p.filename() == "metrics.csv" ? without_wall_times(t) : t;
}

const char* signal_name(int sig) { return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "SIGKILL"; }

class Interrupted : public Cli, public ::testing::WithParamInterface<int> {
 protected:
  /// The child ended because of the signal, not by finishing first.
  void expect_killed_by(int wait_status, int sig) {
    ASSERT_TRUE(WIFSIGNALED(wait_status)) << "the run finished (status " << WEXITSTATUS(wait_status)
                                          << ") before it was interrupted";
    EXPECT_EQ(WTERMSIG(wait_status), sig);
  }

  /// Starts `args`, waits until it has a temporary output file, lets it write
  /// for 100 ms, then sends `sig` and expects the child to die of it.
  void interrupt_while_writing(const std::vector<std::string>& args, int sig) {
    Child c(dir, args);
    const bool started = poll_until([&] {
      for (const auto& f : listing())
        if (is_temporary(f)) return true;
      return !c.alive();
    });
    ASSERT_TRUE(started);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ::kill(c.pid, sig);
    expect_killed_by(c.wait(), sig);
  }
};

// A long simulate (20000 s of the full model at tight tolerances) is
// interrupted while it integrates; its output exists only as a temporary file.
const std::vector<std::string> long_simulate{
    "simulate", "--scenario", "fig8", "--model", "full", "--set", "integrator.horizon=20000", "--set",
    "integrator.dt_out=5", "--set", "integrator.rtol=1e-12", "--set", "integrator.atol=1e-14", "--out", "X.csv"};

TEST_P(Interrupted, SimulateLeavesNothingUnderTheFinalNameAndRerunsToTheSameBytes) {
  const int sig = GetParam();
  interrupt_while_writing(long_simulate, sig);
  if (HasFatalFailure()) return;
  EXPECT_FALSE(fs::exists(dir / "X.csv")) << signal_name(sig);
  for (const auto& f : listing()) {
    EXPECT_NE(f, "X.csv");
    // SIGINT and SIGTERM remove the temporary file; SIGKILL cannot be caught.
    if (sig != SIGKILL) {
      EXPECT_FALSE(is_temporary(f)) << signal_name(sig) << " left " << f;
    }
  }
  for (const auto& f : listing())
    if (is_temporary(f)) fs::remove(dir / f);
  // The interrupted work is redone from scratch and gives an uninterrupted run's bytes.
  Child again(dir, long_simulate);
  const int w = again.wait();
  ASSERT_TRUE(WIFEXITED(w) && WEXITSTATUS(w) == 0) << slurp(again.err);
  auto reference = long_simulate;
  reference.back() = "REF.csv";
  Child ref(dir, reference);
  ASSERT_EQ(ref.wait(), 0);
  EXPECT_EQ(slurp(dir / "X.csv"), slurp(dir / "REF.csv"));
  EXPECT_NE(slurp(dir / "X.csv").find("# status: completed\n"), std::string::npos);
}

// reproduce writes each study's files atomically as it finishes the study; an
// interruption after the first study leaves those files complete and nothing else.
// After fig8 the run goes on with fig9 and tune (0.4 s of CPU at -O3, 2 s under ASan),
// long enough to be interrupted; it was the experiment study (1.8 s, 24 s under ASan),
// whose three runs made this the longest test of the asan preset.
const std::vector<std::string> small_reproduce{"reproduce", "--only", "fig8", "--only",    "fig9",
                                               "--only",    "tune", "--no-plots", "--out", "out"};

TEST_P(Interrupted, ReproduceKeepsOnlyCompleteFilesAndRerunsToTheSameBytes) {
  const int sig = GetParam();
  Child c(dir, small_reproduce);
  const bool first_done = poll_until([&] { return fs::exists(dir / "out/fig8/metrics.csv") || !c.alive(); });
  ASSERT_TRUE(first_done);
  ::kill(c.pid, sig);
  expect_killed_by(c.wait(), sig);
  const std::vector<std::string> left = tree(dir / "out");
  EXPECT_EQ(std::count(left.begin(), left.end(), "report.md"), 0) << "report.md is written last";

  auto reference = small_reproduce;
  reference.back() = "ref";
  Child ref(dir, reference);
  ASSERT_EQ(ref.wait(), 0) << slurp(ref.err);
  std::size_t complete = 0;
  for (const auto& f : left) {
    if (is_temporary(f)) {
      EXPECT_EQ(sig, SIGKILL) << signal_name(sig) << " left the temporary " << f;
      continue;
    }
    ASSERT_TRUE(fs::exists(dir / "ref" / f)) << f;
    EXPECT_EQ(comparable(dir / "out" / f), comparable(dir / "ref" / f)) << f << " is not the uninterrupted run's";
    ++complete;
  }
  EXPECT_GE(complete, 3u) << "fig8's reduced.csv, full.csv and metrics.csv were on disk";

  Child again(dir, small_reproduce);
  ASSERT_EQ(again.wait(), 0) << slurp(again.err);
  std::vector<std::string> now = tree(dir / "out");
  EXPECT_EQ(now, tree(dir / "ref"));
  for (const auto& f : now)
    if (f != "report.md") {
      EXPECT_EQ(comparable(dir / "out" / f), comparable(dir / "ref" / f)) << f;
    }
}

// roa streams to OUT.partial; SIGINT and SIGTERM (SIGKILL: roa_test.cpp) mid-sweep,
// then --resume, give the uninterrupted sweep's bytes.
TEST_P(Interrupted, RoaResumesToTheSameBytes) {
  const int sig = GetParam();
  if (sig == SIGKILL) GTEST_SKIP() << "Cli.RoaKilledMidwayResumesToTheSameBytes covers SIGKILL";
  const std::vector<std::string> sweep{"roa", "--samples", "12000", "--set", "integrator.horizon=60", "--out", "K.csv"};
  Child c(dir, sweep);
  const bool some = poll_until([&] {
    if (!c.alive()) return true;
    std::ifstream in(dir / "K.csv.partial");
    std::size_t rows = 0;
    for (std::string l; std::getline(in, l);) rows += l.rfind("#", 0) != 0;
    return rows > 2048;
  });
  ASSERT_TRUE(some);
  ::kill(c.pid, sig);
  expect_killed_by(c.wait(), sig);
  ASSERT_FALSE(fs::exists(dir / "K.csv"));
  ASSERT_TRUE(fs::exists(dir / "K.csv.partial"));
  for (const auto& f : listing()) EXPECT_FALSE(is_temporary(f)) << f;

  auto resume = sweep;
  resume.push_back("--resume");
  Child r(dir, resume);
  ASSERT_EQ(r.wait(), 0) << slurp(r.err);
  const std::string log = slurp(r.err);
  EXPECT_NE(log.find("starting at "), std::string::npos) << log;
  EXPECT_EQ(log.find("starting at 0\n"), std::string::npos) << log;
  auto reference = sweep;
  reference.back() = "REF.csv";
  Child ref(dir, reference);
  ASSERT_EQ(ref.wait(), 0);
  EXPECT_EQ(slurp(dir / "K.csv"), slurp(dir / "REF.csv"));
  EXPECT_EQ(slurp(dir / "K.csv.summary.md"), slurp(dir / "REF.csv.summary.md"));
  EXPECT_FALSE(fs::exists(dir / "K.csv.partial"));
}

// tune writes its three CSVs at the end; an interrupted search leaves none of
// them, and the rerun gives the uninterrupted search's bytes.
TEST_P(Interrupted, TuneLeavesNothingUnderTheFinalNamesAndRerunsToTheSameBytes) {
  const int sig = GetParam();
  const std::vector<std::string> search{"tune", "--max-evals", "40", "--no-validate", "--quiet", "--out", "T.csv"};
  interrupt_while_writing(search, sig);
  if (HasFatalFailure()) return;
  for (const auto& f : listing()) {
    EXPECT_TRUE(is_temporary(f)) << f << " exists under a final name";
    if (sig != SIGKILL) {
      EXPECT_FALSE(is_temporary(f)) << signal_name(sig) << " left " << f;
    }
    fs::remove(dir / f);
  }
  Child again(dir, search);
  ASSERT_EQ(again.wait(), 0) << slurp(again.err);
  auto reference = search;
  reference.back() = "REF.csv";
  Child ref(dir, reference);
  ASSERT_EQ(ref.wait(), 0) << slurp(ref.err);
  for (const char* suffix : {".csv", "-best.csv", "-pareto.csv"}) {
    const std::string t = slurp(dir / (std::string("T") + suffix));
    EXPECT_FALSE(t.empty()) << suffix;
    EXPECT_EQ(t, slurp(dir / (std::string("REF") + suffix))) << suffix;
  }
}

INSTANTIATE_TEST_SUITE_P(Signals, Interrupted, ::testing::Values(SIGINT, SIGTERM, SIGKILL),
                         [](const auto& info) { return std::string(signal_name(info.param)); });

// Ctrl-C mid-search (a global algorithm with a budget of hours) and mid-sweep (--grid):
// tune dies of SIGINT as roa does, within a second, its temporaries removed and nothing
// under a final name (the Python module stops NLopt instead: tests/python/test_interrupt.py).
TEST_F(Cli, TuneSigintMidSearchAndMidSweepDiesWithinASecondLeavingNothing) {
  const std::vector<std::vector<std::string>> runs{
      {"tune", "--algorithm", "crs2", "--max-evals", "1000000", "--no-certified", "--out", "T.csv"},
      {"tune", "--grid", "k_eps1=0.5:2:100", "--grid", "k_delta=1:1000:100", "--no-certified", "--out", "T.csv"}};
  for (const auto& args : runs) {
    Child c(dir, args);
    const bool started = poll_until([&] { return slurp(c.err).find("comanip tune: ") != std::string::npos || !c.alive(); });
    ASSERT_TRUE(started);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ASSERT_TRUE(c.alive()) << slurp(c.err);
    const auto sent = std::chrono::steady_clock::now();
    ::kill(c.pid, SIGINT);
    const int w = c.wait();
    const double latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
    ASSERT_TRUE(WIFSIGNALED(w)) << args[1] << ": exit status " << WEXITSTATUS(w);
    EXPECT_EQ(WTERMSIG(w), SIGINT);
    EXPECT_LT(latency, 1.0) << args[1];
    EXPECT_EQ(listing(), std::vector<std::string>{}) << args[1];
    std::printf("%s: died of SIGINT %.3f s after it was sent\n", args[1].c_str(), latency);
  }
}

// --- numerical faults: exit status 1, stderr and the CSV's status lines say which ---

struct Fault {
  const char* name;
  const char* args;  ///< scenario and settings
  const char* status;
  const char* detail;
};

class Faults : public Cli, public ::testing::WithParamInterface<std::tuple<Fault, const char*>> {};

TEST_P(Faults, ReportedInExitStatusStderrAndCsv) {
  const auto& [f, backend] = GetParam();
  const Outcome r = run(std::string("simulate --integrator ") + backend + " " + f.args + " --out X.csv");
  EXPECT_EQ(r.status, f.status == std::string("singular_set") ? 0 : 1) << r.err;
  const std::string csv = slurp(dir / "X.csv");
  EXPECT_NE(csv.find(std::string("# status: ") + f.status + "\n"), std::string::npos) << csv.substr(0, 200);
  EXPECT_NE(r.err.find(std::string(": ") + f.status + " at t = "), std::string::npos) << r.err;
  const std::string detail = std::string(backend) == "cvode" ? f.detail : "";
  const auto msg = csv.find("# status_message: ");
  ASSERT_NE(msg, std::string::npos) << "the CSV says why";
  EXPECT_NE(csv.find(detail, msg), std::string::npos) << csv.substr(msg, 200);
}

const Fault kFaults[] = {
    {"step_limit", "--scenario fig8 --set integrator.max_steps=5", "step_limit", "max_steps = 5 reached"},
    {"solver_failure", "--scenario fig8 --set integrator.rtol=1e-300 --set integrator.atol=1e-300",
     "solver_failure", "CV_TOO_MUCH_ACC"},
    {"non_finite", "--scenario fig8 --set force.k_p1=1e300 --set force.k_p2=1e300", "non_finite",
     "CV_RHSFUNC_FAIL"},
    {"singular_set", "--scenario fig5 --set initial.d_hat=0.6 --set integrator.horizon=60", "singular_set", ""},
};

INSTANTIATE_TEST_SUITE_P(SimulateFaults, Faults,
                         ::testing::Combine(::testing::ValuesIn(kFaults), ::testing::Values("cvode", "odeint", "dop853")),
                         [](const auto& info) {
                           return std::string(std::get<0>(info.param).name) + "_" + std::get<1>(info.param);
                         });

// --- determinism: byte-identical CSV across repeated runs and thread counts ---

TEST_F(Cli, SimulateIsByteIdenticalAcrossRepeatsAndThreadCounts) {
  for (const char* model : {"reduced", "full", "compliant"}) {
    for (const char* backend : {"cvode", "odeint", "dop853"}) {
      const std::string args = std::string("simulate --scenario fig9 --set integrator.horizon=20 --model ") + model +
                               " --integrator " + backend;
      ASSERT_EQ(shell("OMP_NUM_THREADS=1 '" COMANIP_BINARY "' " + args + " --out A.csv").status, 0) << args;
      ASSERT_EQ(shell("OMP_NUM_THREADS=2 '" COMANIP_BINARY "' " + args + " --out B.csv").status, 0) << args;
      ASSERT_EQ(run(args + " --out C.csv").status, 0) << args;
      const std::string a = slurp(dir / "A.csv");
      EXPECT_GT(a.size(), 1000u);
      EXPECT_EQ(a, slurp(dir / "B.csv")) << args;
      EXPECT_EQ(a, slurp(dir / "C.csv")) << args;
    }
  }
}

TEST_F(Cli, ForcemapIsByteIdenticalAcrossRepeatsAndThreadCounts) {
  const std::string args = "forcemap --eps1-deg -80:80:41 --eps2-deg -80:80:41 --kp1 0.005,0.01 --kp2 0.005";
  ASSERT_EQ(shell("OMP_NUM_THREADS=1 '" COMANIP_BINARY "' " + args + " --out A.csv").status, 0);
  ASSERT_EQ(shell("OMP_NUM_THREADS=2 '" COMANIP_BINARY "' " + args + " --out B.csv").status, 0);
  ASSERT_EQ(run(args + " --out C.csv").status, 0);
  for (const char* suffix : {".csv", "_zeroset.csv", "_gainsplit.csv"}) {
    const std::string a = slurp(dir / (std::string("A") + suffix));
    EXPECT_FALSE(a.empty()) << suffix;
    EXPECT_EQ(a, slurp(dir / (std::string("B") + suffix))) << suffix;
    EXPECT_EQ(a, slurp(dir / (std::string("C") + suffix))) << suffix;
  }
}

TEST_F(Cli, ReproduceIsByteIdenticalAcrossThreadCounts) {
  const std::string args = "reproduce --only fig7 --only fig8 --no-plots";
  ASSERT_EQ(shell("OMP_NUM_THREADS=1 '" COMANIP_BINARY "' " + args + " --out a").status, 0);
  ASSERT_EQ(shell("OMP_NUM_THREADS=2 '" COMANIP_BINARY "' " + args + " --out b").status, 0);
  const auto files = tree(dir / "a");
  EXPECT_GE(files.size(), 5u);
  EXPECT_EQ(files, tree(dir / "b"));
  for (const auto& f : files)
    if (f != "report.md") {
      EXPECT_EQ(comparable(dir / "a" / f), comparable(dir / "b" / f)) << f;
    }
}

// --- the committed fuzz corpus, through the real program ---

TEST_F(Cli, ConfigFuzzCorpusGivesAResultOrOneLineOfBadInput) {
  const fs::path corpus = fs::path(COMANIP_SOURCE_DIR) / "fuzz/corpus/config";
  std::size_t files = 0, accepted = 0, rejected = 0;
  for (const auto& e : fs::directory_iterator(corpus)) {
    ++files;
    fs::copy_file(e.path(), dir / "c.toml", fs::copy_options::overwrite_existing);
    const Outcome r = run("simulate --config c.toml --set integrator.horizon=0.5 --out X.csv");
    const std::string name = e.path().filename().string();
    ASSERT_TRUE(r.status == 0 || r.status == 1 || r.status == 2) << name << ": " << r.status << "\n" << r.err;
    if (r.status == 2) {
      ++rejected;
      EXPECT_EQ(r.err_lines().size(), 1u) << name << ":\n" << r.err;
      EXPECT_EQ(r.err.rfind("comanip simulate: error: ", 0), 0u) << name << ": " << r.err;
      EXPECT_FALSE(fs::exists(dir / "X.csv")) << name << ": bad input wrote a file";
    } else {
      ++accepted;
      EXPECT_NE(slurp(dir / "X.csv").find("# status: "), std::string::npos) << name;
      fs::remove(dir / "X.csv");
    }
  }
  EXPECT_GE(files, 20u);
  EXPECT_GT(accepted, 0u);
  EXPECT_GT(rejected, 0u);
}

TEST_F(Cli, ControlCharactersInArgumentsStayOnOneLine) {
  expect_bad_input("simulate --scenario \"$(printf 'fig8\\nfig9')\" --out X.csv", "fig8 fig9");
  expect_bad_input("simulate --set \"$(printf 'plant.d=1\\n2')\" --out X.csv", "plant.d");
  expect_bad_input("\"$(printf 'frob\\nnicate')\"", "frob nicate");
}

}  // namespace
