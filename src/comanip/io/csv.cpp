#include "comanip/io/csv.hpp"

#include <cerrno>
#include <cstring>
#include <fmt/format.h>
#include <stdexcept>
#include <unistd.h>

namespace comanip {

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  tmp_ = fmt::format("{}.tmp.{}", path_, static_cast<long>(::getpid()));
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) throw std::invalid_argument(fmt::format("cannot write output file '{}': {}", path_, std::strerror(errno)));
}

AtomicFile::~AtomicFile() {
  if (f_) {
    std::fclose(f_);
    std::remove(tmp_.c_str());
  }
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
    throw std::runtime_error(fmt::format("writing '{}' failed: {}", path_, err));
  }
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
