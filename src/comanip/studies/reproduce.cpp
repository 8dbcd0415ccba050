#include "comanip/studies/reproduce.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fmt/format.h>
#include <stdexcept>

#include "comanip/io/csv.hpp"
#include "comanip/studies/study.hpp"
#include "comanip/version.hpp"

namespace comanip::studies {
namespace {

namespace fs = std::filesystem;

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string report(const std::vector<ReproduceSection>& sections, double seconds) {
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

/// A shell's status for a child ended by SIGINT: killed by it, or the shell's 128 + 2.
bool interrupted(int rc) {
  return rc != -1 && ((WIFSIGNALED(rc) && WTERMSIG(rc) == SIGINT) || (WIFEXITED(rc) && WEXITSTATUS(rc) == 128 + SIGINT));
}

}  // namespace

fs::path locate_studies(const std::string& override_dir, const fs::path& anchor_dir, const std::string& installed_rel,
                        const std::string& source_dir) {
  if (!override_dir.empty()) return override_dir;
  std::error_code ec;
  if (!anchor_dir.empty() && !installed_rel.empty()) {
    const fs::path installed = anchor_dir / installed_rel;
    if (fs::is_directory(installed, ec)) return fs::weakly_canonical(installed, ec);
  }
  if (!source_dir.empty() && fs::is_directory(source_dir, ec)) return source_dir;
  return "studies";
}

std::vector<std::string> reproduce_files(const std::string& dir, const std::vector<std::string>& only) {
  std::vector<std::string> files = study_files(dir);
  if (!only.empty()) {
    std::vector<std::string> picked;
    for (const auto& name : only) {
      const auto it =
          std::find_if(files.begin(), files.end(), [&](const std::string& f) { return fs::path(f).stem() == name; });
      if (it == files.end()) throw std::invalid_argument(fmt::format("--only: no study '{}' in {}", name, dir));
      picked.push_back(*it);
    }
    files = picked;
  }
  // report order: the study's `order`, then its name; a study that does not load keeps its place by name
  std::vector<std::pair<int, std::string>> keyed;
  for (const auto& f : files) {
    int order = 100;
    try {
      order = load_study(f).order;
    } catch (const std::invalid_argument&) {
    }
    keyed.emplace_back(order, f);
  }
  std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t i = 0; i < files.size(); ++i) files[i] = keyed[i].second;
  return files;
}

ReproduceResult reproduce(const ReproduceSpec& o, const ReproduceLog& log_line, const Cancel& cancel) {
  const fs::path dir = o.studies.empty() ? fs::path("studies") : fs::path(o.studies);
  const std::vector<std::string> files = reproduce_files(dir.string(), o.only);
  if (o.out.empty()) throw std::invalid_argument("--out DIR is required");
  auto log = [&](const std::string& line) {
    if (log_line) log_line(line);
  };
  auto poll = [&] {
    if (cancel && cancel()) throw Cancelled();
  };
  poll();
  fs::create_directories(o.out);
  log(fmt::format("comanip reproduce: {} stud{} from {}\n", files.size(), files.size() == 1 ? "y" : "ies", dir.string()));
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  ReproduceResult res;
  for (std::size_t i = 0; i < files.size(); ++i) {
    poll();
    ReproduceSection sec;
    sec.name = fs::path(files[i]).stem().string();
    sec.title = sec.name;
    log(fmt::format("comanip reproduce: [{}/{}] {} ... (elapsed {:.1f} s)\n", i + 1, files.size(), sec.name, elapsed()));
    try {
      const Study s = load_study(files[i]);
      sec.title = s.title;
      const StudyResult r = evaluate(s, cancel);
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
        m.write(metrics_csv(r));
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
          write_csv((rdir / (out.name + ".csv")).string(), meta, downsample(out.table, s.reference));
        }
      }
      sec.body = fill(s.report, r);
      if (!s.plot.empty() && !o.no_plots) {
        const std::string cmd = fmt::format("PYTHONDONTWRITEBYTECODE=1 MPLBACKEND=Agg {} {} {} 1>&2", quote(o.python),
                                            quote((dir / s.plot).string()), quote(sdir.string()));
        const int rc = std::system(cmd.c_str());  // SIGINT is ignored here while the script runs
        if (interrupted(rc)) throw Cancelled();
        poll();
        if (rc != 0) {
          sec.failed = true;
          sec.why += fmt::format("plot script {} exited with status {}. ", s.plot, rc);
        } else {
          sec.png = s.name + "/" + s.name + ".png";
        }
      }
    } catch (const Cancelled&) {
      throw;
    } catch (const std::exception& e) {
      sec.failed = true;
      sec.why += e.what();
    }
    if (sec.failed) {
      ++res.failures;
      log(fmt::format("comanip reproduce: [{}/{}] {} FAILED: {}\n", i + 1, files.size(), sec.name, sec.why));
    } else {
      log(fmt::format("comanip reproduce: [{}/{}] {} ok (elapsed {:.1f} s)\n", i + 1, files.size(), sec.name, elapsed()));
    }
    res.sections.push_back(std::move(sec));
  }
  poll();
  res.report = (fs::path(o.out) / "report.md").string();
  res.seconds = elapsed();
  AtomicFile rep(res.report);
  rep.write(report(res.sections, res.seconds));
  rep.commit();
  log(fmt::format("comanip reproduce: {} of {} studies ok in {:.1f} s -> {}\n", files.size() - static_cast<std::size_t>(res.failures),
                  files.size(), res.seconds, res.report));
  return res;
}

}  // namespace comanip::studies
