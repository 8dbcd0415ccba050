// `comanip prove`: proven fates of boxes of initial states (eps1(0), eps2(0), d_hat(0))
// by validated integration of the reduced closed loop (39) into the proven certified
// set (verify/reach.hpp, docs/prove.md). Writes the leaf boxes of the bisection with
// their fates and volumes; --trace writes the root box's enclosure step by step;
// --timing a wall-clock and CPU time stamp for every node of the bisection as it finishes.
#include <fmt/format.h>

#include <unistd.h>

#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>

#include "comanip/analysis/roa.hpp"
#include "comanip/io/csv.hpp"
#include "comanip/model/geometry.hpp"
#include "comanip/simulate.hpp"
#include "comanip/verify/prover.hpp"
#include "comanip/verify/reach.hpp"
#include "comanip/version.hpp"
#include "common.hpp"
#include "ranks.hpp"

namespace comanip::cli {
namespace {

struct ProveOptions {
  ConfigOptions config;
  StartBoxOptions box;
  std::string out = "prove.csv", trace, certificate, timing, box_order = "breadth";
  double horizon = 300, h_max = 0.5, max_width = 4, after_touch = 5;
  int order = 8, depth = 6, threads = 1;
  bool ideal_sensing = false, resume = false;
};

/// Whether a partial file starts with these metadata lines around the two certified.* lines.
void same_settings(const std::string& partial, const std::string& before_level, const std::string& after_level) {
  std::ifstream in(partial, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  bool same = text.compare(0, before_level.size(), before_level) == 0;
  std::size_t at = before_level.size();
  for (const char* key : {"# certified.level: ", "# certified.method: "}) {
    same = same && text.compare(at, std::strlen(key), key) == 0;
    at = same ? text.find('\n', at) + 1 : 0;
    same = same && at > 0;
  }
  if (!same || text.compare(at, after_level.size(), after_level) != 0)
    throw std::invalid_argument(fmt::format("--resume: '{}' was written with other settings", partial));
}

/// A box's outcome on one line (the journal's and the ranks' format; t and width in hex floats, exact).
std::string format_outcome(const verify::BoxOutcome& b) {
  std::string reason = b.reason;
  for (char& ch : reason)
    if (ch == '\n') ch = ' ';
  return fmt::format("{} {:a} {} {} {:a} {}", to_string(b.fate), b.t, b.steps, b.rejected, b.width_end, reason);
}

/// Reads format_outcome's fields from l into b; false if malformed.
bool parse_outcome(std::istream& l, verify::BoxOutcome& b) {
  std::string fate, t, width;
  if (!(l >> fate >> t >> b.steps >> b.rejected >> width)) return false;
  if (fate == "converges") b.fate = verify::BoxFate::converges;
  else if (fate == "fails") b.fate = verify::BoxFate::fails;
  else if (fate == "unresolved") b.fate = verify::BoxFate::unresolved;
  else return false;
  b.t = std::strtod(t.c_str(), nullptr);
  b.width_end = std::strtod(width.c_str(), nullptr);
  std::getline(l, b.reason);
  if (!b.reason.empty() && b.reason[0] == ' ') b.reason.erase(0, 1);
  return true;
}

/// The finished nodes in a partial file written with the same settings (head); a torn
/// last line (no newline: the run was killed while writing it) is ignored, and with
/// cut_torn_line cut off the file (by the process that appends to it).
std::map<std::string, std::optional<verify::BoxOutcome>> read_journal(const std::string& partial, const std::string& head,
                                                                       bool cut_torn_line) {
  std::ifstream in(partial, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (text.compare(0, head.size(), head) != 0)
    throw std::invalid_argument(fmt::format("--resume: '{}' was written with other settings", partial));
  std::size_t keep = text.rfind('\n');
  keep = keep == std::string::npos || keep < head.size() ? head.size() : keep + 1;
  std::map<std::string, std::optional<verify::BoxOutcome>> known;
  std::istringstream lines(text.substr(head.size(), keep - head.size()));
  long line_no = 0;
  for (std::string line; std::getline(lines, line);) {
    ++line_no;
    std::istringstream l(line);
    std::string kind, path;
    verify::BoxOutcome b;
    l >> kind >> path;
    auto bad = [&] {
      return std::invalid_argument(fmt::format("--resume: '{}' line {} after the header is malformed", partial, line_no));
    };
    if (path.empty() || path[0] != 'r') throw bad();
    path.erase(0, 1);
    if (kind == "split") {
      known[path] = std::nullopt;
      continue;
    }
    if (kind != "leaf" || !parse_outcome(l, b)) throw bad();
    known[path] = b;
  }
  if (cut_torn_line && keep < text.size() && ::truncate(partial.c_str(), static_cast<off_t>(keep)) != 0)
    throw std::runtime_error(fmt::format("cannot truncate '{}'", partial));
  return known;
}

/// The CPU time of this process so far [s] (every thread).
double process_cpu_seconds() {
  timespec ts{};
  if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts) != 0) return std::nan("");
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

int run_prove(const ProveOptions& o) {
  const Ranks ranks;
  const bool writer = ranks.rank == 0;  // rank 0 writes every file and prints
  const auto command_start = std::chrono::steady_clock::now();
  const double cpu_start = process_cpu_seconds();
  auto since_start = [&] {
    return std::pair<double, double>{
        std::chrono::duration<double>(std::chrono::steady_clock::now() - command_start).count(),
        process_cpu_seconds() - cpu_start};
  };
  const Config c = o.config.build();
  verify::ReachOptions ro;
  ro.horizon = o.horizon;
  ro.max_width = o.max_width;
  ro.after_touch = o.after_touch;
  ro.ideal_sensing = o.ideal_sensing;
  ro.max_depth = o.depth;
  ro.integrator.order = o.order;
  ro.integrator.h_max = o.h_max;
  ro.record_chain = !o.certificate.empty();
  ro.threads = o.threads;
  ro.order = o.box_order == "best" ? verify::ReachOptions::Order::best : verify::ReachOptions::Order::breadth;
  ro.validate();
  verify::InitialBox root;
  const auto ranges = o.box.parse();
  const std::array<const char*, 3> names{"--eps1-deg", "--eps2-deg", "--d-hat"};
  const std::array<const std::string*, 3> given{&o.box.eps1, &o.box.eps2, &o.box.d_hat};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(ranges[i][0] <= ranges[i][1]))
      throw std::invalid_argument(fmt::format("{} range is reversed: '{}'", names[i], *given[i]));
    root.lo[i] = ranges[i][0];
    root.hi[i] = ranges[i][1];
  }
  if (!(root.lo[2] > 0)) throw std::invalid_argument(fmt::format("--d-hat must be > 0, got '{}'", o.box.d_hat));
  const verify::ReducedSeriesProblem problem(c.params);
  if (ranks.size > 1 && !o.certificate.empty())
    throw std::invalid_argument(fmt::format(
        "--certificate needs a single process, got {} (mpirun): each rank keeps its boxes' enclosure chains", ranks.size));
  std::unique_ptr<AtomicFile> file;
  if (writer) file = std::make_unique<AtomicFile>(o.out);
  std::unique_ptr<AtomicFile> trace_file;
  if (writer && !o.trace.empty()) trace_file = std::make_unique<AtomicFile>(o.trace);
  std::unique_ptr<AtomicFile> certificate_file;
  if (!o.certificate.empty()) certificate_file = std::make_unique<AtomicFile>(o.certificate);
  const std::string partial = o.out + ".partial";
  if (o.resume && !o.certificate.empty())
    throw std::invalid_argument("--resume cannot write a --certificate: the partial file keeps no enclosure chains");
  if (o.resume && !std::ifstream(partial)) throw std::invalid_argument(fmt::format("--resume: no partial file '{}'", partial));

  // The output's metadata and column names, around the proven level's two lines; a partial
  // file for --resume must have been written with the same (checked before the c_lo proof).
  Metadata meta{{"comanip_version", version}, {"git_revision", git_revision}, {"command", "prove"},
                {"scenario", c.scenario}, {"prove.eps1_deg", o.box.eps1}, {"prove.eps2_deg", o.box.eps2},
                {"prove.d_hat", o.box.d_hat}, {"prove.horizon", fmt::format("{}", ro.horizon)},
                {"prove.max_depth", std::to_string(ro.max_depth)}, {"prove.order", std::to_string(ro.integrator.order)},
                {"prove.h_max", fmt::format("{}", ro.integrator.h_max)},
                {"prove.max_width", fmt::format("{}", ro.max_width)},
                {"prove.after_touch", fmt::format("{}", ro.after_touch)},
                {"prove.ideal_sensing", o.ideal_sensing ? "true" : "false"},
                {"prove.arithmetic", verify::arithmetic_description()}};
  std::string before_level, after_level;
  for (const auto& [k, v] : meta) before_level += fmt::format("# {}: {}\n", k, v);
  for (const auto& [k, v, u] : describe(c)) after_level += fmt::format("# {}: {}\n", k, v);
  after_level += "index,depth,eps1_lo,eps1_hi,eps2_lo,eps2_hi,d_hat_lo,d_hat_hi,volume,fate,t,steps,rejected,width_end,reason\n";
  if (o.resume) same_settings(partial, before_level, after_level);

  // the proven level over the motion's whole range (a full period of a sinusoid)
  double horizon_c = c.integrator.horizon;
  const Signal& w = c.params.motion.phi_dot;
  if (w.kind == Signal::Kind::sinusoid && w.omega != 0) horizon_c = std::max(horizon_c, 2 * std::numbers::pi / std::abs(w.omega) + 1);
  if (writer) fmt::print(stderr, "comanip prove: proving c_lo (sensing {}) ...\n", o.ideal_sensing ? "ideal" : "(44)");
  const CertifiedSet cert = certified_set(c.params, horizon_c, o.ideal_sensing);  // on every rank (deterministic)
  if (!(cert.level > 0)) throw std::invalid_argument(fmt::format("no certified set to reach: {}", cert.method));
  if (writer) fmt::print(stderr, "comanip prove: c_lo = {:.9g}; boxes on {} process(es) ...\n", cert.level, ranks.size);
  // --timing: every node of the tree proved in this run, as it finishes (flushed line by line,
  // so a run stopped early keeps its time stamps); times from the start of the command
  std::FILE* timing = nullptr;
  if (writer && !o.timing.empty()) {
    timing = std::fopen(o.timing.c_str(), "wb");
    if (!timing) throw std::invalid_argument(fmt::format("cannot write '{}'", o.timing));
    const auto [wall, cpu] = since_start();
    std::fputs(fmt::format("# comanip prove --timing: one line per node of the bisection proved in this run, in the "
                           "order they finished\n# threads: {}\n# processes: {}\n# order: {}\n# c_lo proof done: wall_s {:.6f}, cpu_s {:.6f}\n"
                           "# wall_s, cpu_s: wall-clock and process CPU seconds since the command started\n"
                           "# eps1_lo .. d_hat_hi: a leaf's box (rad, rad, m), as in --out\n"
                           "path,depth,node,fate,volume_fraction,wall_s,cpu_s,eps1_lo,eps1_hi,eps2_lo,eps2_hi,d_hat_lo,"
                           "d_hat_hi\n",
                           ro.threads, ranks.size, o.box_order, wall, cpu)
                   .c_str(),
               timing);
    std::fflush(timing);
  }

  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  if (trace_file) {
    std::string text = "t0,t1,eps1_lo,eps1_hi,eps2_lo,eps2_hi,delta_hat_lo,delta_hat_hi,width_max\n";
    verify::ReachOptions single = ro;
    verify::prove_box(problem, root, cert.level, single, [&](const verify::StepEnclosure<3>& s) {
      double wmax = 0;
      for (const auto& v : s.end) wmax = std::max(wmax, verify::width(v));
      text += fmt::format("{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.6g}\n", s.t0, s.t1, s.end[0].lo(),
                          s.end[0].hi(), s.end[1].lo(), s.end[1].hi(), s.end[2].lo(), s.end[2].hi(), wmax);
    });
    trace_file->write(text);
  }
  std::string text = before_level;
  text += fmt::format("# certified.level: {}\n# certified.method: {}\n", cert.level, cert.method);
  text += after_level;
  // Every finished node of the tree goes to OUT.partial as it finishes (--resume reads it back).
  const std::string head = text;
  verify::RegionJournal journal;
  if (o.resume) journal.known = read_journal(partial, head, writer);  // every rank resumes from it
  std::FILE* jf = nullptr;
  if (writer) {
    jf = std::fopen(partial.c_str(), o.resume ? "ab" : "wb");
    if (!jf) throw std::invalid_argument(fmt::format("cannot write '{}'", partial));
    if (!o.resume) std::fputs(head.c_str(), jf);
  }
  if (writer) journal.record = [&](const std::string& path, const verify::ProvenBox* leaf) {
    if (timing) {
      const auto [wall, cpu] = since_start();
      std::string box = ",,,,,";
      if (leaf) {
        const auto& b = leaf->box;
        box = fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}", b.lo[0], b.hi[0], b.lo[1], b.hi[1], b.lo[2],
                          b.hi[2]);
      }
      std::fputs(fmt::format("r{},{},{},{},{:.17g},{:.6f},{:.6f},{}\n", path, path.size(), leaf ? "leaf" : "split",
                             leaf ? to_string(leaf->outcome.fate) : "unresolved",
                             leaf && root.volume() > 0 ? leaf->box.volume() / root.volume() : 0.0, wall, cpu, box)
                     .c_str(),
                 timing);
      std::fflush(timing);
    }
    if (!leaf) std::fprintf(jf, "split r%s\n", path.c_str());
    else std::fputs(fmt::format("leaf r{} {}\n", path, format_outcome(leaf->outcome)).c_str(), jf);
    std::fflush(jf);
  };
  // Under mpirun: each round's outcomes, one line per box ("index outcome", or "error message"),
  // gathered from every rank in rank order and handed to all.
  verify::RegionRanks region_ranks{ranks.rank, ranks.size, {}};
  long round = 0;
  region_ranks.share = [&](const std::vector<std::pair<long, verify::BoxOutcome>>& mine, const std::string& error) {
    std::string text;
    if (!error.empty()) {
      std::string e = error;
      for (char& ch : e)
        if (ch == '\n') ch = ' ';
      text += "error " + e + "\n";
    }
    for (const auto& [i, b] : mine) text += fmt::format("{} {}\n", i, format_outcome(b));
    const std::string all = ranks.all_gather(text, static_cast<int>(round++ % 1000000));
    std::pair<std::vector<std::pair<long, verify::BoxOutcome>>, std::string> out;
    std::istringstream lines(all);
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind("error ", 0) == 0) {
        if (out.second.empty()) out.second = line.substr(6);
        continue;
      }
      std::istringstream l(line);
      long i = -1;
      verify::BoxOutcome b;
      if (!(l >> i) || !parse_outcome(l, b)) throw std::runtime_error("prove: a rank sent a malformed outcome: " + line);
      out.first.emplace_back(i, std::move(b));
    }
    return out;
  };
  double last_report = 0;
  const auto leaves = verify::prove_region(problem, root, cert.level, ro, [&](const std::vector<verify::ProvenBox>& done) {
    if (writer && seconds() - last_report >= 2) {  // a line every 2 s at most, after a leaf
      last_report = seconds();
      double v[3]{};
      for (const auto& b : done) v[static_cast<int>(b.outcome.fate)] += b.box.volume();
      const double total = root.volume() > 0 ? root.volume() : 1;
      fmt::print(stderr, "  {} leaves, {:.1f} s: converges {:.4f}, fails {:.4f}, unresolved {:.4f} of the box volume\n",
                 done.size(), seconds(), v[0] / total, v[1] / total, v[2] / total);
    }
  }, &journal, &region_ranks);
  if (!writer) return 0;
  if (std::fclose(jf) != 0) throw std::runtime_error(fmt::format("writing '{}' failed", partial));
  if (timing && std::fclose(timing) != 0) throw std::runtime_error(fmt::format("writing '{}' failed", o.timing));
  const double elapsed = seconds();

  double vol[3]{};
  long count[3]{}, steps = 0;
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const auto& b = leaves[i];
    std::string reason = b.outcome.reason;
    for (char& ch : reason)
      if (ch == ',' || ch == '\n') ch = ';';
    text += fmt::format("{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.9g},{},{},{},{},{:.6g},{}\n", i,
                        b.depth, b.box.lo[0], b.box.hi[0], b.box.lo[1], b.box.hi[1], b.box.lo[2], b.box.hi[2],
                        b.box.volume(), to_string(b.outcome.fate), b.outcome.t, b.outcome.steps, b.outcome.rejected,
                        b.outcome.width_end, reason);
    vol[static_cast<int>(b.outcome.fate)] += b.box.volume();
    ++count[static_cast<int>(b.outcome.fate)];
    steps += b.outcome.steps;
  }
  file->write(text);
  if (certificate_file) {
    if (!cert.proof) throw std::invalid_argument(fmt::format("no c_lo certificate to embed: {}", cert.method));
    std::ostringstream level, body;
    verify::write_certificate(*cert.proof, level);
    verify::write_reach_certificate({&problem, ro, root, cert.level, level.str()}, leaves, body);
    certificate_file->write(body.str());
  }
  file->commit();
  if (trace_file) trace_file->commit();
  if (certificate_file) certificate_file->commit();
  std::remove(partial.c_str());
  const double total = root.volume();
  auto frac = [&](int k) { return total > 0 ? vol[k] / total : (count[k] > 0 ? 1.0 : 0.0); };
  fmt::print("c_lo {:.9g}\nleaves {}\nconverges {} boxes, volume fraction {:.6g}\nfails {} boxes, volume fraction {:.6g}\n"
             "unresolved {} boxes, volume fraction {:.6g}\nvalidated steps {}\ntime {:.3g} s ({:.3g} steps/s, loaded "
             "machine)\nout {}\n",
             cert.level, leaves.size(), count[0], frac(0), count[1], frac(1), count[2], frac(2), steps, elapsed,
             elapsed > 0 ? steps / elapsed : 0.0, o.out);
  return 0;
}

}  // namespace

std::function<int()> add_prove(CLI::App& app) {
  auto* sub = app.add_subcommand("prove", "prove the fates of boxes of initial states by validated integration");
  auto o = std::make_shared<ProveOptions>();
  o->config.add_to(*sub, "fig9");
  o->box.add_to(*sub);
  sub->add_option("--horizon", o->horizon, "longest validated integration per box [s]")->capture_default_str();
  sub->add_option("--depth", o->depth, "bisection depth limit")->capture_default_str();
  sub->add_option("--order", o->order, "Taylor order")->capture_default_str();
  sub->add_option("--threads", o->threads, "boxes proved in parallel (the output does not depend on it)")
      ->capture_default_str();
  sub->add_option("--box-order", o->box_order,
                  "breadth: one depth after another; best: first the boxes whose parent's enclosure lasted longest "
                  "(the leaves and the output are the same, only a run stopped early differs)")
      ->check(CLI::IsMember({"breadth", "best"}))
      ->capture_default_str();
  sub->add_option("--h-max", o->h_max, "largest step, a power of two [s]")->capture_default_str();
  sub->add_option("--max-width", o->max_width, "give up on a box whose enclosure gets wider")->capture_default_str();
  sub->add_option("--after-touch", o->after_touch, "integrate this long after touching a set, for a proof of failure [s]")
      ->capture_default_str();
  sub->add_flag("--ideal-sensing", o->ideal_sensing, "the arms know eps exactly: f = 0 is no singular set");
  sub->add_option("--trace", o->trace, "also write the root box's enclosure at every step to this CSV");
  sub->add_option("--timing", o->timing,
                  "also write a wall-clock and CPU time stamp for every node of the bisection as it finishes to this CSV");
  sub->add_option("--out", o->out, "output CSV of the leaf boxes")->capture_default_str();
  sub->add_flag("--resume", o->resume, "continue OUT.partial from an interrupted run with the same settings");
  sub->add_option("--certificate", o->certificate,
                  "also write a certificate of the proven boxes' enclosure chains, for comanip check");
  return [o] { return run_prove(*o); };
}

}  // namespace comanip::cli
