#pragma once
// Shared by the CLI tests: runs the built `comanip` in a fresh temporary
// directory and checks exit codes, one-line errors and files left behind.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace comanip_cli_test {

namespace fs = std::filesystem;


inline std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct Outcome {
  int status = -1;
  std::string out, err;
  std::vector<std::string> err_lines() const {
    std::vector<std::string> v;
    std::istringstream s(err);
    for (std::string l; std::getline(s, l);) v.push_back(l);
    return v;
  }
};

class Cli : public ::testing::Test {
 protected:
  fs::path dir;
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "comanip-cli-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir = tmpl;
  }
  void TearDown() override { fs::remove_all(dir); }

  /// Runs a shell command in dir; stdout/stderr go to files outside the listing checks.
  Outcome shell(const std::string& command) {
    const fs::path o = dir.string() + ".stdout", e = dir.string() + ".stderr";
    const std::string cmd = "cd '" + dir.string() + "' && { " + command + " ; } >'" + o.string() + "' 2>'" + e.string() + "'";
    const int w = std::system(cmd.c_str());
    Outcome r;
    r.status = WIFEXITED(w) ? WEXITSTATUS(w) : -1;
    r.out = slurp(o);
    r.err = slurp(e);
    fs::remove(o);
    fs::remove(e);
    return r;
  }
  /// Runs `comanip ARGS` in dir.
  Outcome run(const std::string& args) { return shell("'" COMANIP_BINARY "' " + args); }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir / name) << text; }
  std::vector<std::string> listing() const {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
  }

  /// Bad input: exit 2, exactly one line on stderr containing `needle`, no new files.
  void expect_bad_input(const std::string& args, const std::string& needle) {
    const auto before = listing();
    const Outcome r = run(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    const auto lines = r.err_lines();
    EXPECT_EQ(lines.size(), 1u) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": stderr does not name '" << needle << "':\n" << r.err;
    EXPECT_EQ(listing(), before) << args << ": left a file behind";
  }
};

/// The data rows of a CSV text (its '#' metadata lines dropped).
inline std::vector<std::string> data_lines(const std::string& text) {
  std::vector<std::string> v;
  std::istringstream s(text);
  for (std::string l; std::getline(s, l);)
    if (!l.empty() && l[0] != '#') v.push_back(l);
  return v;
}

/// The comma-separated fields of one CSV row.
inline std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> v;
  std::istringstream s(line);
  for (std::string f; std::getline(s, f, ',');) v.push_back(f);
  return v;
}

}  // namespace comanip_cli_test
