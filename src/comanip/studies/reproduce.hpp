#pragma once
// `comanip reproduce` as a library call (the CLI and the Python module's
// reproduce() both run it): every study under a studies/ directory (one per
// paper figure), each written as OUT/<study>/<run>.csv + metrics.csv + a PNG drawn
// by the study's plot script from those CSVs, and one OUT/report.md, written last.
// Every file is written under a temporary name and renamed (io/csv.hpp), so an
// interrupted run leaves complete files of the studies it finished and no
// report.md. A failing study is reported and the others still run.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "comanip/analysis/progress.hpp"

namespace comanip::studies {

/// Where the studies and plot scripts are: `override_dir` if given; else `installed_rel` relative to
/// `anchor_dir` (the directory of the running program or module: an installed comanip's
/// <prefix>/share/comanip/studies) if that is a directory; else `source_dir` (the source tree the build
/// was configured from) if that is one; else ./studies.
std::filesystem::path locate_studies(const std::string& override_dir, const std::filesystem::path& anchor_dir,
                                     const std::string& installed_rel, const std::string& source_dir);

struct ReproduceSpec {
  std::string out;                         ///< output directory (created); required unless listing
  std::string studies;                     ///< the study directory (see locate_studies)
  std::vector<std::string> only;           ///< run only these studies (empty: all)
  std::string python = "/usr/bin/python3"; ///< Python with matplotlib for the plot scripts
  std::string references;                  ///< also write downsampled regression references here (empty: no)
  bool no_plots = false;                   ///< skip the plot scripts
};

/// The study files to run, in report order (each study's `order`, then its name);
/// throws std::invalid_argument for a name in `only` that is not in the directory.
std::vector<std::string> reproduce_files(const std::string& studies_dir, const std::vector<std::string>& only);

struct ReproduceSection {
  std::string name, title, body, png;  ///< png relative to OUT ("" if not drawn)
  bool failed = false;
  std::string why;
};

struct ReproduceResult {
  std::vector<ReproduceSection> sections;  ///< one per study, in report order
  int failures = 0;
  double seconds = 0;                      ///< wall time
  std::string report;                      ///< OUT/report.md
};

/// One progress line (ending in a newline): the CLI prints them all, the module with progress=True.
using ReproduceLog = std::function<void(const std::string&)>;

/// Runs the studies. `cancel` is polled before each study and each of its runs and after each plot
/// script; a plot script ended by SIGINT (Ctrl-C in a terminal reaches it too) counts as a
/// cancellation. Cancelled is thrown with the finished studies' files in place and no report.md.
/// Throws std::invalid_argument for a bad spec (unknown --only name, no --out) before writing anything.
ReproduceResult reproduce(const ReproduceSpec& spec, const ReproduceLog& log = {}, const Cancel& cancel = {});

}  // namespace comanip::studies
