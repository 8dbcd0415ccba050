// `comanip reproduce --out DIR`: every study under studies/ (one per paper figure),
// each written as DIR/<study>/<run>.csv + metrics.csv + a PNG drawn by the study's
// plot script from those CSVs, and one DIR/report.md (studies/reproduce.hpp, which
// the Python module's reproduce() runs too). A failing study is reported and the
// others still run; exit status 1 if any failed.
// `--write-references DIR` also writes the downsampled regression references.
#include <csignal>
#include <filesystem>
#include <fmt/format.h>

#include "comanip/studies/reproduce.hpp"
#include "comanip/studies/study.hpp"
#include "common.hpp"

namespace comanip::cli {
namespace {

namespace fs = std::filesystem;

struct ReproduceOptions {
  studies::ReproduceSpec spec;
  std::string studies;
  bool list = false;
};

int run_reproduce(ReproduceOptions o) {
  o.spec.studies = studies_dir(o.studies).string();
  if (o.list) {
    for (const auto& f : studies::reproduce_files(o.spec.studies, o.spec.only))
      fmt::print("{}: {}\n", fs::path(f).stem().string(), studies::load_study(f).title);
    return 0;
  }
  try {
    const auto res = studies::reproduce(o.spec, [](const std::string& line) { fmt::print(stderr, "{}", line); });
    return res.failures ? 1 : 0;
  } catch (const Cancelled&) {
    // A plot script ended by Ctrl-C (system() ignored SIGINT here meanwhile): end as roa does on
    // SIGINT, by the signal, through AtomicFile's handler if one is installed.
    std::raise(SIGINT);
    throw;
  }
}

}  // namespace

std::function<int()> add_reproduce(CLI::App& app) {
  auto* sub = app.add_subcommand("reproduce", "run every study under studies/: CSV, plots and report.md");
  auto o = std::make_shared<ReproduceOptions>();
  sub->add_option("--out", o->spec.out, "output directory (created)");
  sub->add_option("--only", o->spec.only, "run only this study (repeatable)");
  sub->add_option("--studies", o->studies, "study directory (default: the installed share/comanip/studies, else the source tree's studies/)");
  sub->add_option("--python", o->spec.python, "Python with matplotlib for the plot scripts")->capture_default_str();
  sub->add_option("--write-references", o->spec.references, "also write downsampled regression references here (data)");
  sub->add_flag("--no-plots", o->spec.no_plots, "skip the plot scripts");
  sub->add_flag("--list", o->list, "list the studies");
  return [o] { return run_reproduce(*o); };
}

}  // namespace comanip::cli
