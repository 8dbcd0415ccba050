// `comanip reproduce --out DIR`: every study under studies/ (one per paper figure),
// each written as DIR/<study>/<run>.csv + metrics.csv + a PNG drawn by the study's
// plot script from those CSVs, and one DIR/report.md. A failing study is reported
// and the others still run; exit status 1 if any failed.
// `--write-references DIR` also writes the downsampled regression references.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>

#include "comanip/io/csv.hpp"
#include "comanip/studies/study.hpp"
#include "comanip/version.hpp"
#include "common.hpp"

namespace comanip::cli {
namespace {

namespace fs = std::filesystem;

struct ReproduceOptions {
  std::string out, studies, python = "/usr/bin/python3", references;
  std::vector<std::string> only;
  bool no_plots = false, list = false;
};

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct Section {
  std::string name, title, body, png;
  bool failed = false;
  std::string why;
};

std::string report(const std::vector<Section>& sections, double seconds) {
  std::string r = fmt::format(
      "# comanip: reproduction of the paper's figures\n\n"
      "comanip {} ({}), `comanip reproduce`, {:.1f} s wall time. Sign convention: **f > 0 compresses the "
      "object, f < 0 pulls it** (the paper's text says the opposite; see docs/paper-notes.md). Each study's "
      "CSV tables and metrics.csv are in its directory; the plots are drawn from those CSVs only.\n\n",
      version, git_revision, seconds);
  for (const auto& s : sections)
    r += fmt::format("- [{}](#{}){}\n", s.title, s.name, s.failed ? " — **FAILED**" : "");
  for (const auto& s : sections) {
    r += fmt::format("\n<a id=\"{}\"></a>\n## {}\n\n", s.name, s.title);
    if (s.failed) r += fmt::format("**FAILED:** {}\n\n", s.why);
    if (!s.png.empty()) r += fmt::format("![{}]({})\n\n", s.title, s.png);
    r += s.body;
    if (!s.body.empty() && s.body.back() != '\n') r += "\n";
  }
  return r;
}

int run_reproduce(const ReproduceOptions& o) {
  const fs::path dir = studies_dir(o.studies);
  std::vector<std::string> files = studies::study_files(dir.string());
  if (!o.only.empty()) {
    std::vector<std::string> picked;
    for (const auto& name : o.only) {
      const auto it = std::find_if(files.begin(), files.end(),
                                   [&](const std::string& f) { return fs::path(f).stem() == name; });
      if (it == files.end()) throw std::invalid_argument(fmt::format("--only: no study '{}' in {}", name, dir.string()));
      picked.push_back(*it);
    }
    files = picked;
  }
  {  // report order: the study's `order`, then its name; a study that does not load keeps its place by name
    std::vector<std::pair<int, std::string>> keyed;
    for (const auto& f : files) {
      int order = 100;
      try {
        order = studies::load_study(f).order;
      } catch (const std::invalid_argument&) {
      }
      keyed.emplace_back(order, f);
    }
    std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t i = 0; i < files.size(); ++i) files[i] = keyed[i].second;
  }
  if (o.list) {
    for (const auto& f : files) fmt::print("{}: {}\n", fs::path(f).stem().string(), studies::load_study(f).title);
    return 0;
  }
  if (o.out.empty()) throw std::invalid_argument("--out DIR is required");
  fs::create_directories(o.out);
  fmt::print(stderr, "comanip reproduce: {} stud{} from {}\n", files.size(), files.size() == 1 ? "y" : "ies", dir.string());
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  std::vector<Section> sections;
  int failures = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    Section sec;
    sec.name = fs::path(files[i]).stem().string();
    sec.title = sec.name;
    fmt::print(stderr, "comanip reproduce: [{}/{}] {} ... (elapsed {:.1f} s)\n", i + 1, files.size(), sec.name, elapsed());
    try {
      const studies::Study s = studies::load_study(files[i]);
      sec.title = s.title;
      const studies::StudyResult r = studies::evaluate(s);
      const fs::path sdir = fs::path(o.out) / s.name;
      fs::create_directories(sdir);
      for (const auto& out : r.outputs) {
        write_csv((sdir / (out.name + ".csv")).string(), out.meta, out.table);
        if (out.failed()) {
          sec.failed = true;
          sec.why += fmt::format("run {}: {} ({}). ", out.name, to_string(out.status), out.message);
        }
      }
      {
        AtomicFile m((sdir / "metrics.csv").string());
        m.write(studies::metrics_csv(r));
        m.commit();
      }
      if (!o.references.empty()) {
        const fs::path rdir = fs::path(o.references) / s.name;
        fs::create_directories(rdir);
        for (const auto& out : r.outputs) {
          Metadata meta{{"reference", fmt::format("{}/{} downsampled: every {}-th row and the last", s.name, out.name,
                                                  s.reference.every)},
                        {"regenerate", "./build/bin/comanip reproduce --out out --no-plots --write-references data"},
                        {"tolerance", fmt::format("|now - reference| <= atol(column) + rtol |reference|, rtol = {}",
                                                  s.reference.rtol)}};
          for (const auto& [c, a] : s.reference.atol) meta.emplace_back("tolerance.atol." + c, fmt::format("{}", a));
          for (const auto& [k, v] : out.meta)
            if (k == "comanip_version" || k == "git_revision" || k == "status" || k == "status_message")
              meta.emplace_back(k, v);
          write_csv((rdir / (out.name + ".csv")).string(), meta, studies::downsample(out.table, s.reference));
        }
      }
      sec.body = studies::fill(s.report, r);
      if (!s.plot.empty() && !o.no_plots) {
        const std::string cmd = fmt::format("PYTHONDONTWRITEBYTECODE=1 MPLBACKEND=Agg {} {} {} 1>&2", quote(o.python), quote((dir / s.plot).string()),
                                            quote(sdir.string()));
        const int rc = std::system(cmd.c_str());
        if (rc != 0) {
          sec.failed = true;
          sec.why += fmt::format("plot script {} exited with status {}. ", s.plot, rc);
        } else {
          sec.png = s.name + "/" + s.name + ".png";
        }
      }
    } catch (const std::exception& e) {
      sec.failed = true;
      sec.why += e.what();
    }
    if (sec.failed) {
      ++failures;
      fmt::print(stderr, "comanip reproduce: [{}/{}] {} FAILED: {}\n", i + 1, files.size(), sec.name, sec.why);
    } else {
      fmt::print(stderr, "comanip reproduce: [{}/{}] {} ok (elapsed {:.1f} s)\n", i + 1, files.size(), sec.name,
                 elapsed());
    }
    sections.push_back(std::move(sec));
  }
  AtomicFile rep((fs::path(o.out) / "report.md").string());
  rep.write(report(sections, elapsed()));
  rep.commit();
  fmt::print(stderr, "comanip reproduce: {} of {} studies ok in {:.1f} s -> {}\n", files.size() - failures,
             files.size(), elapsed(), (fs::path(o.out) / "report.md").string());
  return failures ? 1 : 0;
}

}  // namespace

std::function<int()> add_reproduce(CLI::App& app) {
  auto* sub = app.add_subcommand("reproduce", "run every study under studies/: CSV, plots and report.md");
  auto o = std::make_shared<ReproduceOptions>();
  sub->add_option("--out", o->out, "output directory (created)");
  sub->add_option("--only", o->only, "run only this study (repeatable)");
  sub->add_option("--studies", o->studies, "study directory (default: the installed share/comanip/studies, else the source tree's studies/)");
  sub->add_option("--python", o->python, "Python with matplotlib for the plot scripts")->capture_default_str();
  sub->add_option("--write-references", o->references, "also write downsampled regression references here (data)");
  sub->add_flag("--no-plots", o->no_plots, "skip the plot scripts");
  sub->add_flag("--list", o->list, "list the studies");
  return [o] { return run_reproduce(*o); };
}

}  // namespace comanip::cli
