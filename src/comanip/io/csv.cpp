#include "comanip/io/csv.hpp"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fmt/format.h>
#include <mutex>
#include <stdexcept>
#include <unistd.h>

namespace comanip {
namespace {

// Temporary files open right now, readable from a signal handler: a fixed table
// of lock-free slots (0 free, 1 being filled, 2 holds a path to unlink).
constexpr int kSlots = 64;
constexpr std::size_t kPathMax = 4096;
struct Slot {
  std::atomic<int> state{0};
  char path[kPathMax];
};
Slot slots[kSlots];
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void remove_temporaries(int sig) {
  for (auto& s : slots)
    if (s.state.load() == 2) ::unlink(s.path);  // async-signal-safe
  ::raise(sig);  // SA_RESETHAND restored the default action: terminate as the signal would
}

void install_handlers() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) != 0 || (old.sa_flags & SA_SIGINFO) || old.sa_handler != SIG_DFL)
      continue;  // ignored, or someone else's handler: leave it alone
    struct sigaction sa {};
    sa.sa_handler = remove_temporaries;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    ::sigaction(sig, &sa, nullptr);
  }
}

int register_temporary(const std::string& path) {
  static std::once_flag once;
  std::call_once(once, install_handlers);
  if (path.size() >= kPathMax) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (slots[i].state.compare_exchange_strong(expected, 1)) {
      std::memcpy(slots[i].path, path.c_str(), path.size() + 1);
      slots[i].state.store(2);
      return i;
    }
  }
  return -1;  // more than kSlots files open at once: this one is only removed by the destructor
}

void unregister_temporary(int slot) {
  if (slot >= 0) slots[slot].state.store(0);
}

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  tmp_ = fmt::format("{}.tmp.{}", path_, static_cast<long>(::getpid()));
  slot_ = register_temporary(tmp_);
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) {
    unregister_temporary(slot_);
    throw std::invalid_argument(fmt::format("cannot write output file '{}': {}", path_, std::strerror(errno)));
  }
}

AtomicFile::~AtomicFile() {
  if (f_) {
    std::fclose(f_);
    std::remove(tmp_.c_str());
  }
  unregister_temporary(slot_);
}

void AtomicFile::write(const std::string& s) {
  if (f_ && std::fwrite(s.data(), 1, s.size(), f_) != s.size()) ok_ = false;
}

void AtomicFile::commit() {
  if (!f_) throw std::runtime_error("AtomicFile::commit called twice");
  ok_ = ok_ && std::fflush(f_) == 0 && ::fsync(::fileno(f_)) == 0;
  ok_ = std::fclose(f_) == 0 && ok_;
  f_ = nullptr;
  if (!ok_ || std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    std::remove(tmp_.c_str());
    unregister_temporary(slot_);
    slot_ = -1;
    throw std::runtime_error(fmt::format("writing '{}' failed: {}", path_, err));
  }
  unregister_temporary(slot_);  // after the rename: a signal in between unlinks a name that is gone
  slot_ = -1;
}

std::size_t Table::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  throw std::out_of_range("no column " + name);
}

std::string to_csv(const Metadata& meta, const Table& t) {
  fmt::memory_buffer b;
  for (const auto& [k, v] : meta) fmt::format_to(std::back_inserter(b), "# {}: {}\n", k, v);
  for (std::size_t i = 0; i < t.columns.size(); ++i)
    fmt::format_to(std::back_inserter(b), "# unit.{}: {}\n", t.columns[i], i < t.units.size() ? t.units[i] : "");
  for (std::size_t i = 0; i < t.columns.size(); ++i)
    fmt::format_to(std::back_inserter(b), "{}{}", i ? "," : "", t.columns[i]);
  b.push_back('\n');
  const std::size_t n = t.columns.size();
  for (std::size_t r = 0; r < t.rows(); ++r) {
    for (std::size_t i = 0; i < n; ++i) fmt::format_to(std::back_inserter(b), "{}{:.12g}", i ? "," : "", t.data[r * n + i]);
    b.push_back('\n');
  }
  return fmt::to_string(b);
}

void write_csv(const std::string& path, const Metadata& meta, const Table& t) {
  AtomicFile f(path);
  f.write(to_csv(meta, t));
  f.commit();
}

}  // namespace comanip
