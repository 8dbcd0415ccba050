#pragma once
// CSV output: `# key: value` metadata lines, one header row, then data.
// Files are written under a temporary name in the target directory and renamed
// on commit(), so the final name never holds a truncated file. SIGINT, SIGTERM
// and SIGHUP (where their disposition is the default) remove the temporary
// files still open and then terminate the process as the signal would have.
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace comanip {

class AtomicFile {
 public:
  /// Opens path's temporary sibling; throws std::invalid_argument if it cannot be written.
  explicit AtomicFile(std::string path);
  ~AtomicFile();  ///< removes the temporary file unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const std::string& s);
  /// Flushes, syncs and renames to the final path; throws std::runtime_error on failure.
  void commit();
  const std::string& path() const { return path_; }

 private:
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
  bool ok_ = true;
  int slot_ = -1;  ///< registration of tmp_ for removal on a terminating signal
};

/// A table of doubles with named columns and units.
struct Table {
  std::vector<std::string> columns;
  std::vector<std::string> units;
  std::vector<double> data;  ///< row-major
  std::size_t rows() const { return columns.empty() ? 0 : data.size() / columns.size(); }
  double at(std::size_t row, std::size_t col) const { return data[row * columns.size() + col]; }
  std::size_t column(const std::string& name) const;  ///< throws std::out_of_range
};

using Metadata = std::vector<std::pair<std::string, std::string>>;

/// The whole CSV text: metadata, `# unit.<column>: <unit>` lines, header, rows.
std::string to_csv(const Metadata& meta, const Table& t);
/// Writes to_csv() atomically.
void write_csv(const std::string& path, const Metadata& meta, const Table& t);

}  // namespace comanip
