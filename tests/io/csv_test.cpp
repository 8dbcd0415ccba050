// CSV text format and the atomic writer.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include "comanip/io/csv.hpp"

namespace comanip {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "comanip-csv-XXXXXX").string();
    path = ::mkdtemp(tmpl.data());
  }
  ~TempDir() { fs::remove_all(path); }
  std::size_t entries() const { return static_cast<std::size_t>(std::distance(fs::directory_iterator(path), {})); }
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(Csv, Format) {
  Table t;
  t.columns = {"t", "eps1"};
  t.units = {"s", "rad"};
  t.data = {0.0, 0.5, 0.05, 1.0 / 3};
  EXPECT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.column("eps1"), 1u);
  EXPECT_THROW(t.column("nope"), std::out_of_range);
  const std::string csv = to_csv({{"scenario", "fig8"}, {"status", "completed"}}, t);
  EXPECT_EQ(csv,
            "# scenario: fig8\n"
            "# status: completed\n"
            "# unit.t: s\n"
            "# unit.eps1: rad\n"
            "t,eps1\n"
            "0,0.5\n"
            "0.05,0.333333333333\n");  // {:.12g}
}

TEST(Csv, EmptyTableHasNoHeaderRows) {
  EXPECT_EQ(to_csv({{"k", "v"}}, Table{}), "# k: v\n\n");
}

TEST(Csv, AtomicFileCommitLeavesOnlyTheFinalFile) {
  TempDir d;
  const auto out = d.path / "x.csv";
  {
    AtomicFile f(out.string());
    EXPECT_EQ(f.path(), out.string());
    f.write("a,b\n");
    EXPECT_FALSE(fs::exists(out));  // not visible under its final name before commit
    EXPECT_EQ(d.entries(), 1u);     // only the temporary sibling
    f.write("1,2\n");
    f.commit();
    EXPECT_THROW(f.commit(), std::runtime_error);
  }
  EXPECT_EQ(slurp(out), "a,b\n1,2\n");
  EXPECT_EQ(d.entries(), 1u);
}

TEST(Csv, AtomicFileWithoutCommitLeavesNothing) {
  TempDir d;
  {
    AtomicFile f((d.path / "x.csv").string());
    f.write("partial");
  }
  EXPECT_EQ(d.entries(), 0u);
}

TEST(Csv, AtomicFileKeepsAnOldFileUntilCommit) {
  TempDir d;
  const auto out = d.path / "x.csv";
  std::ofstream(out) << "old";
  {
    AtomicFile f(out.string());
    f.write("new");
  }
  EXPECT_EQ(slurp(out), "old");
  write_csv(out.string(), {{"k", "v"}}, Table{});
  EXPECT_EQ(slurp(out), "# k: v\n\n");
  EXPECT_EQ(d.entries(), 1u);
}

TEST(Csv, UnwritablePathThrowsInvalidArgumentNamingIt) {
  try {
    AtomicFile f("/nonexistent-dir/x.csv");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cannot write output file '/nonexistent-dir/x.csv'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(write_csv("/nonexistent-dir/x.csv", {}, Table{}), std::invalid_argument);
}

}  // namespace
}  // namespace comanip
