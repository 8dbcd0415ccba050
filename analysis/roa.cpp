// `comanip roa`: region-of-attraction sweep over (eps1(0), eps2(0), d_hat(0)).
// Rows stream to OUT.partial in sample order (one fsync per chunk); the file is
// renamed to OUT when the sweep is complete. --resume continues a partial file
// written with the same settings, so a killed sweep loses and repeats nothing.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <fmt/compile.h>
#include <fmt/format.h>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <string_view>
#include <unistd.h>

#include "comanip/analysis/progress.hpp"
#include "comanip/analysis/roa.hpp"
#include "comanip/analysis/roa_narm.hpp"
#include "comanip/integrate/batch.hpp"
#include "comanip/model/narm_lanes.hpp"
#include "comanip/io/csv.hpp"
#include "comanip/model/geometry.hpp"
#include "comanip/simulate.hpp"
#include "comanip/verify/prover.hpp"
#include "comanip/version.hpp"
#include "common.hpp"
#include "ranks.hpp"


namespace comanip::cli {
namespace {

struct RoaOptions {
  ConfigOptions config;
  std::string model;  ///< "" (the scenario's) | reduced | narm
  StartBoxOptions box;
  std::string sampler = "sobol", grid = "21,21,21", out = "roa.csv";
  long samples = 4096;
  std::uint64_t seed = 1;
  double tol_eps_deg = 0.5, tol_d = 0.02;
  bool resume = false, no_stop = false, ideal_sensing = false, no_lanes = false;
  std::string certificate;  ///< where to write the proof of c_lo (empty: not written)
};

std::array<long, 3> parse_grid(const std::string& s) {
  std::array<long, 3> g{};
  std::stringstream ss(s);
  std::string part;
  int i = 0;
  while (std::getline(ss, part, ',')) {
    if (i >= 3) break;
    try {
      std::size_t used = 0;
      g[i] = std::stol(part, &used);
      if (used != part.size()) throw std::invalid_argument("");
    } catch (const std::exception&) {
      throw std::invalid_argument(fmt::format("--grid must be N1,N2,N3, got '{}'", s));
    }
    ++i;
  }
  if (i != 3) throw std::invalid_argument(fmt::format("--grid must be N1,N2,N3, got '{}'", s));
  return g;
}

std::string header(const Config& c, const RoaSpec& spec, const CertifiedSet& cert, const std::string& lanes,
                   const std::string& certificate) {
  Metadata m{{"comanip_version", version}, {"git_revision", git_revision}, {"command", "roa"},
             {"scenario", c.scenario}, {"roa.sampler", to_string(spec.sampler)},
             {"roa.samples", std::to_string(spec.size())}, {"roa.seed", std::to_string(spec.seed)},
             {"roa.grid", fmt::format("{},{},{}", spec.grid[0], spec.grid[1], spec.grid[2])},
             {"roa.eps1_deg", fmt::format("{}:{}", deg(spec.eps1.lo), deg(spec.eps1.hi))},
             {"roa.eps2_deg", fmt::format("{}:{}", deg(spec.eps2.lo), deg(spec.eps2.hi))},
             {"roa.d_hat", fmt::format("{}:{}", spec.d_hat.lo, spec.d_hat.hi)},
             {"roa.tol_eps_deg", fmt::format("{}", deg(spec.tol_eps))}, {"roa.tol_d", fmt::format("{}", spec.tol_d)},
             {"roa.stop_certified", spec.stop_certified ? "true" : "false"},
             {"roa.ideal_sensing", spec.ideal_sensing ? "true" : "false"},
             {"roa.integrator", to_string(spec.backend)}, {"roa.lanes", lanes},
             {"certified.level", fmt::format("{}", cert.level)}, {"certified.upper", fmt::format("{}", cert.upper)},
             {"certified.gap", fmt::format("{:.3g}", cert.gap)}, {"certified.boxes", std::to_string(cert.boxes)},
             {"certified.binding", cert.binding.empty() ? "none" : cert.binding}, {"certified.method", cert.method},
             {"certified.certificate", certificate.empty() ? "none (--certificate FILE writes it)" : certificate},
             {"certified.level_eps", fmt::format("{}", cert.level_eps)},
             {"certified.level_delta", fmt::format("{}", cert.level_delta)},
             {"certified.level_force_sampled", fmt::format("{}", cert.level_force)}, {"certified.refine", cert.refine}};
  if (c.model == ModelKind::narm) {
    const NArmParams np = narm_params(c);
    m.emplace_back("roa.model", "narm");
    m.emplace_back("roa.arms", std::to_string(np.arms.size()));
    m.emplace_back("narm.d", fmt::format("{}", np.d()));
    m.emplace_back("roa.axes", "eps1_deg = arm 1's eps_1(0), eps2_deg = arm 2's eps_2(0), d_hat = every arm's d_hat_i(0); "
                               "arms 3..N keep their configured eps_i(0) (docs/narm.md section 6)");
    m.emplace_back("roa.fates", "converged: every |eps_i| <= tol_eps and |d_hat_i - d| <= tol_d d from t_converge to the "
                                "horizon; peak_df = max_i |(df_i, dft_i)|, peak_speed = max_i |v_i^r| along every accepted step "
                                "(odeint, dop853; cvode: over the output samples); "
                                "in_43 and in_certified are 0 (no such set for N arms)");
  }
  for (const auto& [k, v, u] : describe(c)) m.emplace_back(k, v);
  std::string s;
  for (const auto& [k, v] : m) s += fmt::format("# {}: {}\n", k, v);
  s += "index,eps1_deg,eps2_deg,d_hat,fate,t_end,t_converge,peak_df,peak_speed,in_43,in_certified,reason\n";
  return s;
}

/// One CSV data line appended to out. The format string is compiled (fmt/compile.h):
/// the same characters as fmt::format's run-time parse of it, without that parse
/// per row (every row of a sweep goes through here).
void format_row(const RoaRow& r, std::string& out) {
  std::string reason = r.reason;
  for (char& ch : reason)
    if (ch == ',' || ch == '\n') ch = ';';
  fmt::format_to(std::back_inserter(out), FMT_COMPILE("{},{:.12g},{:.12g},{:.12g},{},{:.9g},{:.9g},{:.9g},{:.9g},{},{},{}\n"),
                 r.index, deg(r.eps1), deg(r.eps2), r.d_hat, to_string(r.fate), r.t_end, r.t_converge, r.peak_df,
                 r.peak_speed, int(r.in_43), int(r.in_certified), reason);
}

/// The summary's view of one CSV data line (the inverse of format_row for what it needs).
/// Cells split in place and numbers read by std::from_chars (correctly rounded, as
/// strtod in the C locale, without its locale and allocations: the whole run parses
/// every row it writes once).
bool parse_row(std::string_view line, RoaRow& r) {
  std::string_view cells[12];
  std::size_t n = 0;
  for (std::size_t at = 0; n < 12;) {
    const std::size_t comma = n < 11 ? line.find(',', at) : std::string_view::npos;
    cells[n++] = line.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at);
    if (comma == std::string_view::npos) break;
    at = comma + 1;
  }
  if (n < 11) return false;
  auto number = [&](std::string_view c, auto& v) {
    const auto [end, err] = std::from_chars(c.data(), c.data() + c.size(), v);
    if (err != std::errc{} || end != c.data() + c.size())  // the whole cell
      throw std::invalid_argument(fmt::format("roa: not a number '{}' in the CSV row '{}'", c, line));
  };
  double e1 = 0, e2 = 0;
  number(cells[0], r.index);
  number(cells[1], e1);
  number(cells[2], e2);
  r.eps1 = rad(e1);
  r.eps2 = rad(e2);
  number(cells[3], r.d_hat);
  for (int k = 0; k < 6; ++k)
    if (cells[4] == to_string(static_cast<Fate>(k))) r.fate = static_cast<Fate>(k);
  number(cells[5], r.t_end);
  r.in_43 = cells[9] == "1";
  r.in_certified = cells[10] == "1";
  r.reason = n > 11 ? std::string(cells[11]) : std::string();
  return true;
}

/// Rows already complete in a partial file with the same header; truncates a torn last line.
long resume_point(const std::string& partial, const std::string& head) {
  std::ifstream in(partial, std::ios::binary);
  if (!in) throw std::invalid_argument(fmt::format("--resume: no partial file '{}'", partial));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.compare(0, head.size(), head) != 0)
    throw std::invalid_argument(fmt::format("--resume: '{}' was written with other settings", partial));
  const std::size_t last_nl = text.rfind('\n');
  const std::size_t keep = last_nl == std::string::npos ? 0 : last_nl + 1;
  long rows = 0;
  for (std::size_t i = head.size(); i < keep; ++i) rows += text[i] == '\n';
  if (keep < text.size() && ::truncate(partial.c_str(), static_cast<off_t>(keep)) != 0)
    throw std::runtime_error(fmt::format("cannot truncate '{}'", partial));
  return rows;
}

std::string summary_markdown(const RoaSummary& s, const CertifiedSet& cert, const Config& c) {
  auto pct = [](long a, long b) { return b ? 100.0 * static_cast<double>(a) / static_cast<double>(b) : 0.0; };
  if (c.model == ModelKind::narm) {
    const NArmParams np = narm_params(c);
    std::string md = fmt::format("# Region of attraction (sampled): {}, N = {} arms (d = {} m, k_delta = {}, sensing {})\n\n",
                                 c.scenario, np.arms.size(), np.d(), np.adapt.k_delta, to_string(np.sensing));
    md += "| fate | count | share |\n|---|---|---|\n";
    for (int f = 0; f < 6; ++f)
      md += fmt::format("| {} | {} | {:.2f} % |\n", to_string(static_cast<Fate>(f)), s.by_fate[f], pct(s.by_fate[f], s.total));
    md += fmt::format("\n- samples: {}; converged: {} ({:.2f} %)\n", s.total, s.converged, pct(s.converged, s.total));
    md += fmt::format("- certified set: {}\n", narm_no_certified_set);
    return md;
  }
  std::string md = fmt::format("# Region of attraction: {} (d = {} m, k_delta = {})\n\n", c.scenario, c.params.plant.d,
                               c.params.adapt.k_delta);
  md += "| fate | count | share |\n|---|---|---|\n";
  for (int f = 0; f < 6; ++f)
    md += fmt::format("| {} | {} | {:.2f} % |\n", to_string(static_cast<Fate>(f)), s.by_fate[f], pct(s.by_fate[f], s.total));
  md += fmt::format("\n- samples: {}; converged (incl. certified): {} ({:.2f} %)\n", s.total, s.converged, pct(s.converged, s.total));
  md += fmt::format("- inside (43): {} ({:.2f} % of samples); (43) covers {:.2f} % of the converged samples\n", s.in_43,
                    pct(s.in_43, s.total), pct(s.in_43_converged, s.converged));
  md += fmt::format("- inside the certified set V_w < c_lo = {:.10g} (proved): {} ({:.2f} % of samples, {:.2f} % of converged)\n",
                    cert.level, s.in_certified, pct(s.in_certified, s.total), pct(s.in_certified_converged, s.converged));
  md += fmt::format("- c* proved >= {:.10g} by {} ({} boxes, binding set: {}); attained <= {:.10g} (gap {:.3g}); "
                    "pi^2/8 = {:.6g}, delta^2/(2 k_delta) = {:.6g}, sampled min V_w on f = 0: {:.6g}\n",
                    cert.level, cert.method, cert.boxes, cert.binding.empty() ? "none" : cert.binding, cert.upper,
                    cert.gap, cert.level_eps, cert.level_delta, cert.level_force);
  md += fmt::format("- counterexamples to (43) (inside (43), then singular, domain exit or solver failure): {}; "
                    "inside (43) and undecided at the horizon: {}\n",
                    s.in_43_failed, s.in_43 - s.in_43_converged - s.in_43_failed);
  for (const auto& r : s.counterexamples)
    md += fmt::format("  - #{}: eps = ({:.3f}, {:.3f}) deg, d_hat = {:.4f} m: {} at t = {:.4g} s ({})\n", r.index,
                      deg(r.eps1), deg(r.eps2), r.d_hat, to_string(r.fate), r.t_end, r.reason);
  return md;
}

int run_roa_cmd(const RoaOptions& o) {
  const Ranks ranks;
  Config c = o.config.build();
  if (!o.model.empty()) {
    c.model = model_from_string(o.model);
    if (c.model != ModelKind::reduced && c.model != ModelKind::narm)
      throw std::invalid_argument(fmt::format("--model: roa sweeps reduced or narm, got '{}'", o.model));
  }
  const bool narm = c.model == ModelKind::narm;
  if (narm && o.ideal_sensing) c.narm.sensing = NArmSensing::exact;
  c.validate();
  RoaSpec spec;
  spec.sampler = sampler_from_string(o.sampler.c_str());
  spec.n = o.samples;
  spec.grid = parse_grid(o.grid);
  spec.seed = o.seed;
  const auto box = o.box.parse();
  spec.eps1 = {box[0][0], box[0][1]};
  spec.eps2 = {box[1][0], box[1][1]};
  spec.d_hat = {box[2][0], box[2][1]};
  spec.tol_eps = rad(o.tol_eps_deg);
  spec.tol_d = o.tol_d;
  spec.stop_certified = !o.no_stop;
  spec.ideal_sensing = o.ideal_sensing;
  spec.lanes = !o.no_lanes;
  spec.backend = c.backend;  // --set run.integrator=odeint (or dop853) for the fast path
  std::optional<RoaSweep> reduced_sweep;
  std::optional<NArmRoaSweep> narm_sweep;
  CertifiedSet none;
  none.method = narm_no_certified_set;
  none.refine = "none: N-arm model";
  if (narm) narm_sweep.emplace(narm_params(c), c.integrator, spec);
  else reduced_sweep.emplace(c.params, c.integrator, spec);
  const CertifiedSet& cert = narm ? none : reduced_sweep->certified();
  auto run_chunk = [&](long start, long n) {
    return narm ? narm_sweep->run_chunk(start, n) : reduced_sweep->run_chunk(start, n);
  };
  const bool lanes = narm ? narm_sweep->lanes() : reduced_sweep->lanes();
  const bool narm_beyond_lanes = narm && narm_sweep->arms() > batch::narm_lanes_max_arms;
  const std::string head = header(c, spec, cert,
                                  lanes               ? batch::kernel_name(batch::Kernel::best)
                                  : narm_beyond_lanes ? "off (the N-arm lanes hold N <= 4)"
                                                      : "off",
                                  o.certificate);
  if (!o.certificate.empty() && ranks.rank == 0) {
    if (!cert.proof) throw std::invalid_argument(fmt::format("--certificate: no certified set to prove: {}", cert.method));
    std::ostringstream text;
    verify::write_certificate(*cert.proof, text);
    AtomicFile cf(o.certificate);
    cf.write(text.str());
    cf.commit();
  }
  const std::string partial = o.out + ".partial";
  const long chunk = lanes ? 4096 : 1024;  // the lanes drain at a chunk's end: fewer, longer chunks
  const long total = narm ? narm_sweep->size() : reduced_sweep->size();
  if (ranks.rank != 0) {  // compute this rank's chunks and hand them to rank 0
    const long first = ranks.broadcast(0);
    if (first < 0) return 2;
    for (long start = first, k = 0; start < total; start += chunk, ++k) {
      if (k % ranks.size != ranks.rank) continue;
      std::string text;
      for (const RoaRow& r : run_chunk(start, chunk)) format_row(r, text);
      ranks.send(text, static_cast<int>(k % 1000000));
    }
    return 0;
  }
  long first = 0;
  std::FILE* f = nullptr;
  try {
    if (o.resume) {
      first = resume_point(partial, head);
    } else {
      AtomicFile probe(partial);  // checks the directory is writable before any work
    }
    f = std::fopen(partial.c_str(), o.resume ? "ab" : "wb");
    if (!f) throw std::invalid_argument(fmt::format("cannot write output file '{}'", partial));
  } catch (...) {
    ranks.broadcast(-1);
    throw;
  }
  ranks.broadcast(first);
  if (!o.resume) std::fputs(head.c_str(), f);
  // The summary covers all rows: re-read those a resumed run already has.
  RoaSummary summary;
  if (first > 0) {
    std::ifstream in(partial);
    std::string line;
    RoaRow r;
    while (std::getline(in, line))
      if (!line.empty() && line[0] != '#' && line[0] != 'i' && parse_row(line, r)) summary.add(r);
  }
  ProgressClock clock;
  auto report = [&](long done) {
    std::fflush(f);
    ::fsync(::fileno(f));
    if (clock.due(done >= total)) fmt::print(stderr, "{}", roa_progress_line(done, first, total, clock.elapsed()));
  };
  if (narm)
    fmt::print(stderr, "comanip roa: {} samples ({}) of N = {} arms on {} process(es), no certified set, starting at {}\n",
               total, to_string(spec.sampler), narm_sweep->arms(), ranks.size, first);
  else
    fmt::print(stderr, "comanip roa: {} samples ({}) on {} process(es), certified level (proved) c_lo = {:.10g}, starting at {}\n",
               total, to_string(spec.sampler), ranks.size, cert.level, first);
  for (long start = first, k = 0; start < total; start += chunk, ++k) {
    std::string text;
    if (k % ranks.size == 0) {
      for (const RoaRow& r : run_chunk(start, chunk)) format_row(r, text);
    } else {
      text = ranks.receive(static_cast<int>(k % ranks.size), static_cast<int>(k % 1000000));
    }
    std::fputs(text.c_str(), f);
    RoaRow r;
    for (std::size_t at = 0; at < text.size();) {
      const std::size_t nl = std::min(text.find('\n', at), text.size());
      if (parse_row(std::string_view(text).substr(at, nl - at), r)) summary.add(r);
      at = nl + 1;
    }
    report(std::min(start + chunk, total));
  }
  const bool ok = std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(fmt::format("writing '{}' failed", partial));
  AtomicFile md(o.out + ".summary.md");
  md.write(summary_markdown(summary, cert, c));
  md.commit();
  if (std::rename(partial.c_str(), o.out.c_str()) != 0)
    throw std::runtime_error(fmt::format("cannot rename '{}' to '{}'", partial, o.out));
  fmt::print(stderr, "comanip roa: done: {} converged of {} -> {} and {}.summary.md\n", summary.converged,
             summary.total, o.out, o.out);
  return 0;
}

}  // namespace

std::function<int()> add_roa(CLI::App& app) {
  auto* sub = app.add_subcommand("roa", "region-of-attraction sweep over initial states");
  auto o = std::make_shared<RoaOptions>();
  o->config.add_to(*sub, "fig8");
  sub->add_option("--model", o->model,
                  "reduced | narm (default: the scenario's). narm: the N-arm model (in the SIMD lanes for N <= 4 with odeint or dop853); the axes "
                  "are the estimate errors eps_1(0), eps_2(0) of arms 1, 2 and every arm's d_hat(0), arms 3..N keep "
                  "their eps_i(0); no certified set (docs/narm.md)");
  sub->add_option("--sampler", o->sampler, "grid | sobol | lhs")->capture_default_str();
  sub->add_option("--samples", o->samples, "sample count for sobol and lhs")->capture_default_str();
  sub->add_option("--grid", o->grid, "grid sizes N1,N2,N3 (eps1, eps2, d_hat)")->capture_default_str();
  sub->add_option("--seed", o->seed, "seed of the sobol shift and the lhs permutations")->capture_default_str();
  o->box.add_to(*sub);
  sub->add_option("--tol-eps-deg", o->tol_eps_deg, "convergence tolerance on |eps_i| [deg]")->capture_default_str();
  sub->add_option("--tol-d", o->tol_d, "convergence tolerance on |d_hat - d| / d")->capture_default_str();
  sub->add_flag("--no-stop-certified", o->no_stop, "integrate to the horizon even inside the certified set");
  sub->add_flag("--ideal-sensing", o->ideal_sensing,
                "the arms know eps exactly, so f = 0 is no singular set (the setting of the paper's proof)");
  sub->add_flag("--no-lanes", o->no_lanes,
                "with run.integrator = odeint or dop853: one trajectory at a time instead of SIMD lanes (AVX2 / AVX-512)");
  sub->add_flag("--resume", o->resume, "continue OUT.partial from an interrupted run with the same settings");
  sub->add_option("--out", o->out, "output CSV")->capture_default_str();
  sub->add_option("--certificate", o->certificate, "also write the proof of the certified level (comanip check reads it)");
  return [o] { return run_roa_cmd(*o); };
}

}  // namespace comanip::cli
