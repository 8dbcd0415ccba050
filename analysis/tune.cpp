// `comanip tune`: NLopt search of the adaptive law's gains for the fastest
// convergence of d_hat within force and speed limits (docs/tune.md), or, with
// --grid, the same measures on a log-spaced grid of gains (a sweep).
// Writes OUT (every evaluation), OUT-best.csv (best gains and their
// re-validation next to the config's own gains) and OUT-pareto.csv; all three
// are probed before any work and renamed into place at the end.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <memory>
#include <sstream>

#include "comanip/analysis/progress.hpp"
#include "comanip/analysis/tune.hpp"
#include "comanip/io/csv.hpp"
#include "comanip/version.hpp"
#include "common.hpp"

namespace comanip::cli {
namespace {

struct TuneOptions {
  ConfigOptions config;
  TuneSpec spec;
  std::string free = "k_eps1,k_eps2,k_delta";
  std::vector<std::string> bounds, grid;
  std::string robust_d, robust_ratio;
  bool no_certified = false, no_play = false, no_validate = false, quiet = false;
  std::string model;               ///< "" (the scenario's) | reduced | narm
  bool margin_eval_given = false;  ///< --margin-eval on the command line (narm refuses it)
  std::string out = "tune.csv";
};

std::string join(const std::vector<double>& v) {
  std::string s;
  for (double x : v) {  // (not "" + format(): GCC 12's -Wstringop-overflow misfires on it in the unity build)
    if (!s.empty()) s += ',';
    s += fmt::format("{}", x);
  }
  return s;
}

Metadata header(const Config& c, const TuneSpec& s, const TuneOptions& o, const std::string& mode) {
  std::string free;
  for (int i = 0; i < n_gains; ++i)
    if (s.free[i]) free += (free.empty() ? "" : ",") + std::string(to_string(static_cast<Gain>(i)));
  std::string bounds;
  for (int i = 0; i < n_gains; ++i) {
    if (!bounds.empty()) bounds += ' ';
    bounds += fmt::format("{}={}:{}", to_string(static_cast<Gain>(i)), s.bounds[i].lo, s.bounds[i].hi);
  }
  std::string grid;
  for (const auto& g : o.grid) grid += (grid.empty() ? "" : " ") + g;
  Metadata m{{"comanip_version", version}, {"git_revision", git_revision}, {"command", "tune"},
             {"scenario", c.scenario}, {"tune.mode", mode}, {"tune.algorithm", s.algorithm}, {"tune.local", s.local},
             {"tune.max_evals", std::to_string(s.max_evals)}, {"tune.seed", std::to_string(s.seed)},
             {"tune.starts", std::to_string(s.starts)}, {"tune.free", free},
             {"tune.tie_k_eps", s.tie_k_eps ? "true" : "false"}, {"tune.bounds", bounds}, {"tune.grid", grid},
             {"tune.tol", fmt::format("{}", s.tol)}, {"tune.softness", fmt::format("{}", s.softness)},
             {"tune.max_df", fmt::format("{}", s.max_df)}, {"tune.max_speed", fmt::format("{}", s.max_speed)},
             {"tune.certified", s.certified ? "true" : "false"},
             {"tune.penalty_weight", fmt::format("{}", s.penalty_weight)},
             {"tune.failure_penalty", fmt::format("{}", s.failure_penalty)},
             {"tune.robust_d", join(s.robust_d)}, {"tune.robust_ratio", join(s.robust_ratio)},
             {"tune.xtol_rel", fmt::format("{}", s.xtol_rel)}, {"tune.objective", s.objective},
             {"tune.realisations", std::to_string(s.realisations)}, {"tune.noise_seed", std::to_string(s.noise_seed)},
             {"tune.quantile", fmt::format("{}", s.quantile)}, {"tune.play", s.play ? "true" : "false"},
             {"tune.noise_sigma", fmt::format("{}", s.noise_sigma)},
             {"tune.margin", fmt::format("{}", s.margin)}, {"tune.margin_eval", fmt::format("{}", s.margin_eval)},
             {"tune.margin_points", std::to_string(s.margin_points)},
             {"tune.sensitivity_step", fmt::format("{}", s.sensitivity_step)}};
  if (s.narm) {
    m.emplace_back("tune.model", "narm");
    m.emplace_back("narm.arms", std::to_string(s.narm->arms.size()));
    m.emplace_back("narm.d", fmt::format("{}", s.narm->d()));
    m.emplace_back("tune.narm", "k_eps1 is every arm's k_eps (k_eps2 tied to it); k_p scales every arm's k_p and k_t; "
                                "band on max_i |d_hat_i - d| / d; no certified set (docs/tune.md N arms)");
  } else {
    m.emplace_back("tune.model", "reduced");
  }
  for (const auto& [k, v, u] : describe(c)) m.emplace_back(k, v);
  return m;
}

std::string csv_text(std::string s) {
  for (char& ch : s)
    if (ch == ',' || ch == '\n' || ch == '\r') ch = ';';
  return s.empty() ? "-" : s;
}

Table evals_table(const std::vector<TuneEval>& evals) {
  Table t;
  t.columns = {"index", "start", "k_eps1", "k_eps2", "k_delta", "k_p", "excitation", "objective", "merit", "t2",
               "soft", "iae", "rms_eps", "peak_df", "peak_speed", "g_force", "g_speed", "g_certified", "feasible",
               "failed", "excursions"};
  t.units = {"", "", "1/s", "1/s", "", "m/(N s)", "rad/s", "s", "s", "s", "s", "", "rad", "N", "m/s", "", "", "", "",
             "", ""};
  for (const auto& e : evals) {
    const auto& m = e.m;
    for (double v : {static_cast<double>(e.index), static_cast<double>(e.start), e.gains[0], e.gains[1], e.gains[2],
                     e.gains[3], e.gains[4], m.objective, e.merit, m.t2, m.soft, m.iae, m.rms_eps, m.peak_df,
                     m.peak_speed, m.g_force, m.g_speed, m.g_certified, e.feasible ? 1.0 : 0.0, m.failed ? 1.0 : 0.0,
                     static_cast<double>(m.excursions)})
      t.data.push_back(v);
  }
  return t;
}

/// to_csv() plus two text columns (status, reason) appended to every row.
std::string evals_csv(const Metadata& meta, const std::vector<TuneEval>& evals) {
  const Table t = evals_table(evals);
  Table head;
  head.columns = t.columns;
  head.columns.insert(head.columns.end(), {"status", "reason"});
  head.units = t.units;
  head.units.insert(head.units.end(), {"", ""});
  std::string s = to_csv(meta, head);
  for (std::size_t r = 0; r < evals.size(); ++r) {
    for (std::size_t c = 0; c < t.columns.size(); ++c) s += fmt::format("{:.10g},", t.at(r, c));
    s += csv_text(evals[r].m.status) + "," + csv_text(evals[r].m.reason) + "\n";
  }
  return s;
}

std::string fmt_s(double v) { return std::isfinite(v) ? fmt::format("{:.2f} s", v) : std::string("never"); }

int run_tune_cmd(TuneOptions o) {
  Config c = o.config.build();
  TuneSpec& s = o.spec;
  if (!o.model.empty()) c.model = model_from_string(o.model);
  if (c.model != ModelKind::reduced && c.model != ModelKind::narm)
    throw std::invalid_argument(fmt::format("--model: tune tunes reduced or narm, got '{}'", to_string(c.model)));
  const bool narm = c.model == ModelKind::narm;
  if (narm) {  // docs/tune.md "N arms"
    s.narm = narm_params(c);
    if (!o.margin_eval_given) s.margin_eval = 0;  // its grid perturbs k_eps1 and k_eps2 apart; given: refused
  }
  std::vector<std::string> free;
  std::stringstream names(o.free);
  for (std::string name; std::getline(names, name, ',');) free.push_back(name);
  s.free = free_gains(free);
  if (narm && s.free[0]) s.tie_k_eps = true;  // one k_eps for every arm: k_eps2 follows k_eps1
  if (narm)
    for (const auto& g : o.grid)
      if (gain_assignment("--grid", g, 3).first == Gain::k_eps2)
        throw std::invalid_argument(
            "--grid k_eps2 has no N-arm meaning of its own: k_eps1 is every arm's k_eps (docs/tune.md \"N arms\")");
  for (const auto& b : o.bounds) {
    const auto [g, v] = gain_assignment("--bound", b, 2);
    s.bounds[static_cast<int>(g)] = {v[0], v[1]};
  }
  if (!o.robust_d.empty()) s.robust_d = number_list("--robust-d", o.robust_d);
  if (!o.robust_ratio.empty()) s.robust_ratio = number_list("--robust-ratio", o.robust_ratio);
  s.certified = !o.no_certified && !narm;  // no certified set for N arms (docs/narm.md section 5)
  s.play = !o.no_play;
  s.validate(c.params);
  const bool sweep = !o.grid.empty();
  const GainValues base = narm ? gains_of(*s.narm) : gains_of(c.params);
  const std::vector<GainValues> points = sweep ? tune_grid(o.grid, base, s.tie_k_eps) : std::vector<GainValues>{};
  const std::string best_path = sibling(o.out, "-best.csv"), pareto_path = sibling(o.out, "-pareto.csv");
  AtomicFile eval_file(o.out), best_file(best_path), pareto_file(pareto_path);  // fail before any work

  // SIGINT, SIGTERM, SIGHUP: AtomicFile's handler removes the three temporaries and the process
  // dies of the signal (roa's rule), so the search needs no cancellation callback here.
  const auto t0 = std::chrono::steady_clock::now();
  ProgressClock clock;
  const TuneProgress progress = [&](long done, long budget, double best) {
    if (!o.quiet && clock.due(done >= budget))
      fmt::print(stderr, "{}", tune_progress_line(done, budget, best, clock.elapsed()));
  };
  if (!o.quiet) fmt::print(stderr, "{}", tune_start_line(s, points.size()));
  const TuneResult res = sweep ? tune_sweep(c.params, c.initial, c.integrator, s, points)
                               : tune(c.params, c.initial, c.integrator, s, progress);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  Metadata meta = header(c, s, o, sweep ? "sweep" : "search");
  std::string reasons;
  for (const auto& r : res.stop_reasons) reasons += (reasons.empty() ? "" : ";") + r;
  long failed = 0;
  for (const auto& e : res.evals) failed += e.m.failed;
  meta.insert(meta.end(), {{"tune.evaluations", std::to_string(res.evals.size())},
                           {"tune.failed_evaluations", std::to_string(failed)},
                           {"tune.found_feasible", res.found_feasible ? "true" : "false"},
                           {"tune.best_index", std::to_string(res.best.index)},
                           {"tune.stop_reasons", reasons}});
  eval_file.write(evals_csv(meta, res.evals));

  // Pareto front of (T_2, peak |df|).
  std::vector<TuneEval> front;
  for (std::size_t i : pareto_front(res.evals)) front.push_back(res.evals[i]);
  pareto_file.write(evals_csv(meta, front));

  // Best gains, re-validated next to the config's own gains.
  Table best;
  best.columns = {"k_eps1", "k_eps2", "k_delta", "k_p", "excitation", "t2", "peak_df", "d_hat_end", "margin",
                  "t2_margin_worst", "objective_margin_worst", "worst_k_eps1", "worst_k_eps2", "worst_k_delta",
                  "sens_t2_k_eps1", "sens_t2_k_eps2", "sens_t2_k_delta"};
  best.units = {"1/s", "1/s", "", "m/(N s)", "rad/s", "s", "N", "m", "", "s", "s", "1/s", "1/s", "", "s", "s", "s"};
  struct Row {
    std::string label, model, status;
    GainValues g;
    double t2, df, dh;
    GainMargin margin;
  };
  GainMargin none;
  none.margin = none.t2 = none.t2_worst = none.objective_worst = std::nan("");
  none.worst.fill(std::nan(""));
  none.sensitivity.fill(std::nan(""));
  std::vector<Row> rows;
  auto add_rows = [&](const std::string& label, const GainValues& g, const TuneMeasures* m) {
    if (m) {
      if (!o.quiet) fmt::print(stderr, "comanip tune: margin of the best gains (+-{} %)\n", 100 * s.margin_eval);
      GainMargin gm = s.margin_eval > 0 ? gain_margin(c.params, c.initial, c.integrator, s, g) : none;
      rows.push_back({label, "search", m->status, g, m->t2, m->peak_df, std::nan(""), gm});
    }
    if (narm) {  // no other N-arm model to re-validate on: the config's gains get the search's measure
      if (!m) {
        TuneEvaluator ev(c.params, c.initial, c.integrator, s);
        const TuneMeasures cm = ev.evaluate(g);
        rows.push_back({label, "search", cm.status, g, cm.t2, cm.peak_df, std::nan(""), none});
      }
      return;
    }
    if (o.no_validate) return;
    for (const auto& k : validate_gains(c, g, s.tol))
      rows.push_back({label, k.model, k.status, g, k.t2, k.peak_df, k.d_hat_end, none});
    // The emulation objective at these gains (its realisations and quantile; the search's scenarios).
    TuneSpec es = s;
    es.objective = "emulation";
    es.margin = 0;
    TuneEvaluator ev(c.params, c.initial, c.integrator, es);
    const TuneMeasures em = ev.evaluate(g);
    rows.push_back({label, "emulation", em.status, g, em.t2, em.peak_df, std::nan(""), none});
  };
  if (!res.evals.empty()) add_rows("best", res.best.gains, &res.best.m);  // else there is no best
  add_rows("config", base, nullptr);
  Table head = best;
  head.columns.insert(head.columns.begin(), {"label", "model"});
  head.units.insert(head.units.begin(), {"", ""});
  head.columns.push_back("status");
  head.units.push_back("");
  Metadata bmeta = meta;
  bmeta.emplace_back("tune.validation", narm ? "model search: the tuning measure of the N-arm model (no re-validation on "
                                               "other models, no margin: docs/tune.md N arms)" : "model search: the tuning measure (worst case over the scenarios); reduced, "
                                        "full: the config's d and d_hat(0); experiment: 1 kHz emulation with 125 Hz "
                                        "low-pass, 0.05 N noise, 8 ms delay, seed 1 (peak_df: max |f + f^d|); emulation: the "
                                        "emulation objective (tune.realisations, tune.quantile, tune.play, "
                                        "tune.noise_sigma) on the search's scenarios; margin columns: search rows only");
  std::string text = to_csv(bmeta, head);
  for (const auto& r : rows) {
    const GainMargin& gm = r.margin;
    text += fmt::format("{},{},", r.label, r.model);
    for (double v : {r.g[0], r.g[1], r.g[2], r.g[3], r.g[4], r.t2, r.df, r.dh, gm.margin, gm.t2_worst, gm.objective_worst,
                     gm.worst[0], gm.worst[1], gm.worst[2], gm.sensitivity[0], gm.sensitivity[1], gm.sensitivity[2]})
      text += fmt::format("{:.10g},", v);
    text += r.status + "\n";
  }
  best_file.write(text);

  eval_file.commit();
  pareto_file.commit();
  best_file.commit();

  const auto& b = res.best;
  fmt::print("{} evaluations ({} failed) in {:.1f} s; {}\n", res.evals.size(), failed, wall,
             res.evals.empty()    ? "NO evaluation."
             : res.found_feasible ? "best feasible:"
                                  : "NO feasible evaluation; least infeasible:");
  fmt::print("  stop: {}\n", reasons);  // NLopt's result per start (tune.stop_reasons)
  if (res.evals.empty()) {  // every start failed before its first evaluation: a failed run, files written
    fmt::print(stderr, "comanip tune: failed: no evaluation (NLopt: {}); -> {}\n", reasons, o.out);
    return 1;
  }
  fmt::print("  k_eps1 = {:.5g} 1/s, k_eps2 = {:.5g} 1/s, k_delta = {:.5g}, k_p = {:.5g} m/(N s), excitation = {:.5g} rad/s\n",
             b.gains[0], b.gains[1], b.gains[2], b.gains[3], b.gains[4]);
  fmt::print("  J = {:.4g} s, T_2 = {}, peak |df| = {:.4g} N, peak speed = {:.4g} m/s, g_certified = {:.3g}\n",
             b.m.objective, fmt_s(b.m.t2), b.m.peak_df, b.m.peak_speed, b.m.g_certified);
  if (!rows.empty() && rows.front().model == "search" && std::isfinite(rows.front().margin.margin)) {
    const GainMargin& gm = rows.front().margin;
    fmt::print("  gain margin +-{:g} % ({} points{}): worst T_2 = {} at k_eps1 = {:.5g}, k_eps2 = {:.5g}, k_delta = {:.5g}; "
               "dT_2/(dg/g) = {:.3g}, {:.3g}, {:.3g} s (central difference, h = {:g})\n",
               100 * gm.margin, gm.points, gm.failed ? fmt::format(", {} failed", gm.failed) : std::string(),
               fmt_s(gm.t2_worst), gm.worst[0], gm.worst[1], gm.worst[2], gm.sensitivity[0], gm.sensitivity[1],
               gm.sensitivity[2], s.sensitivity_step);
  }
  if (!o.no_validate && !narm) {
    fmt::print("  re-validation (T_2, peak |df|, d_hat at the horizon):\n");
    for (const auto& r : rows)
      if (r.model != "search")
        fmt::print("    {:<6} {:<10} T_2 = {:<9} peak |df| = {:<8.4g} d_hat_end = {:.4f} m ({})\n", r.label, r.model,
                   fmt_s(r.t2), r.df, r.dh, r.status);
  }
  if (!o.quiet)
    fmt::print(stderr, "comanip tune: -> {}, {}, {} ({} Pareto points)\n", o.out, best_path, pareto_path, front.size());
  return 0;
}

}  // namespace

std::function<int()> add_tune(CLI::App& app) {
  auto* sub = app.add_subcommand("tune", "search the adaptive law's gains for the fastest d_hat convergence (NLopt)");
  auto o = std::make_shared<TuneOptions>();
  o->config.add_to(*sub, "fig8");
  sub->add_option("--model", o->model,
                  "reduced | narm (default: the scenario's). narm: the N-arm model's k_eps (every arm), k_delta, k_p, "
                  "excitation, on max_i |d_hat_i - d| / d (docs/tune.md N arms)");
  auto& s = o->spec;
  sub->add_option("--algorithm", s.algorithm, "direct-l | crs2 | isres | mlsl | bobyqa | cobyla | sbplx")->capture_default_str();
  sub->add_option("--local", s.local, "MLSL's local optimiser: bobyqa | cobyla | sbplx")->capture_default_str();
  sub->add_option("--max-evals", s.max_evals, "evaluation budget (model runs), over all starts")->capture_default_str();
  sub->add_option("--seed", s.seed, "seed of the stochastic algorithms and of the multi-start points")->capture_default_str();
  sub->add_option("--starts", s.starts, "local algorithms: starts (the first at the config's gains), run in parallel")
      ->capture_default_str();
  sub->add_option("--free", o->free, "gains to search: k_eps1,k_eps2,k_delta,k_p,excitation")->capture_default_str();
  sub->add_flag("--tie-k-eps", s.tie_k_eps, "k_eps2 follows k_eps1 (one search variable; --grid k_eps1 sets both)");
  sub->add_option("--bound", o->bounds, "search bounds GAIN=LO:HI, e.g. k_delta=1:1000 (repeatable)")
      ->allow_extra_args(false);
  sub->add_option("--grid", o->grid,
                  "evaluate a log-spaced grid GAIN=LO:HI:N instead of searching (repeatable: Cartesian product)")
      ->allow_extra_args(false);
  sub->add_option("--max-df", s.max_df, "limit on the peak force error max |df_i| [N]")->capture_default_str();
  sub->add_option("--max-speed", s.max_speed, "limit on the peak commanded end-effector speed [m/s]")->capture_default_str();
  sub->add_option("--tol", s.tol, "convergence band: |d_hat - d| <= tol d")->capture_default_str();
  sub->add_option("--robust-d", o->robust_d, "robust mode: true distances [m], comma-separated (worst case)");
  sub->add_option("--robust-ratio", o->robust_ratio, "robust mode: d_hat(0)/d ratios, comma-separated (worst case)");
  sub->add_option("--objective", s.objective,
                  "continuous (reduced model (39)) | emulation (1 kHz experiment emulation: low-pass, noise, delay, play)")
      ->capture_default_str();
  sub->add_option("--realisations", s.realisations, "emulation: noise realisations (seeds noise-seed, noise-seed + 1, ...)")
      ->capture_default_str();
  sub->add_option("--noise-seed", s.noise_seed, "emulation: seed of the first noise realisation")->capture_default_str();
  sub->add_option("--quantile", s.quantile, "emulation: T_2 and J over the realisations at this quantile (1: the worst)")
      ->capture_default_str();
  sub->add_flag("--no-play", o->no_play, "emulation: no play at the grasps");
  sub->add_option("--noise-sigma", s.noise_sigma, "emulation: force noise per axis and sample [N]")->capture_default_str();
  sub->add_option("--margin", s.margin,
                  "optimise the worst case over k_eps1, k_eps2, k_delta each times (1 +- margin) (0: nominal)")
      ->capture_default_str();
  sub->add_option("--margin-eval", s.margin_eval, "report T_2's worst case for the best gains each times (1 +- this) (0: off)")
      ->capture_default_str();
  sub->add_option("--margin-points", s.margin_points, "points per gain of the margin grid (2: the 2^3 corners only)")
      ->capture_default_str();
  sub->add_option("--sensitivity-step", s.sensitivity_step, "relative step of the central-difference sensitivity of T_2")
      ->capture_default_str();
  sub->add_flag("--no-certified", o->no_certified, "do not require the start inside the certified set V_w < c*");
  sub->add_flag("--no-validate", o->no_validate, "skip the re-validation on the reduced, full and experiment models");
  sub->add_flag("--quiet", o->quiet, "no progress on stderr");
  sub->add_option("--out", o->out, "CSV of every evaluation (also OUT-best.csv, OUT-pareto.csv)")->capture_default_str();
  return [o, sub] {
    o->margin_eval_given = sub->get_option("--margin-eval")->count() > 0;
    return run_tune_cmd(*o);
  };
}

}  // namespace comanip::cli
