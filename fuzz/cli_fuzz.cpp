// libFuzzer target: the `comanip` command-line parser in-process
// (run_command_line with parse_only, so no subcommand runs). The input is
// argv[1..] separated by NUL bytes. Contract: exit status 0 (parsed, help or
// version) or 2 (bad input) with exactly one non-empty stderr line starting
// "comanip"; any other status, an exception, a crash or a hang is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace comanip::cli {
int run_command_line(int argc, char** argv, bool parse_only);
}

namespace {

std::FILE* captured = nullptr;  // stderr is redirected here, read back after each input

std::string take_stderr() {
  std::fflush(stderr);
  std::string s;
  std::rewind(captured);
  for (int ch; (ch = std::fgetc(captured)) != EOF;) s.push_back(static_cast<char>(ch));
  std::rewind(captured);
  if (::ftruncate(::fileno(captured), 0) != 0) std::abort();
  return s;
}

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "cli_fuzz: %s: %s\n", what, detail.c_str());  // the real stderr again
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  captured = std::tmpfile();
  if (!captured) std::abort();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return -1;  // command lines are short; keep the search there
  std::vector<std::string> args{"comanip"};
  std::string cur;
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] == 0) {
      args.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(static_cast<char>(data[i]));
    }
  }
  if (!cur.empty()) args.push_back(cur);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  std::fflush(stderr);
  const int saved = ::dup(2);
  ::dup2(::fileno(captured), 2);
  int status = -1;
  try {
    status = comanip::cli::run_command_line(static_cast<int>(args.size()), argv.data(), true);
  } catch (...) {
    ::dup2(saved, 2);
    ::close(saved);
    finding("exception escaped the parser", std::to_string(args.size()) + " arguments");
  }
  const std::string err = take_stderr();
  ::dup2(saved, 2);
  ::close(saved);
  std::string joined;
  for (std::size_t i = 1; i < args.size(); ++i) joined += (i > 1 ? " | " : "") + args[i];
  if (status != 0 && status != 2) finding("exit status neither 0 nor 2", joined);
  if (status == 2) {
    const auto nl = err.find('\n');
    if (err.rfind("comanip", 0) != 0 || nl == std::string::npos || nl + 1 != err.size() || nl < 10)
      finding("bad input without exactly one 'comanip...' line on stderr", joined + " -> " + err);
  }
  return 0;
}
