#include "comanip/studies/study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <toml++/toml.h>

#include "comanip/io/scenarios.hpp"
#include "comanip/model/coordination.hpp"
#include "comanip/model/end_effector.hpp"
#include "comanip/model/geometry.hpp"
#include "comanip/simulate.hpp"
#include "comanip/version.hpp"

namespace comanip::studies {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

struct Where {
  std::string file;
  std::string at(const toml::node& n) const { return fmt::format("{}:{}", file, n.source().begin.line); }
};

[[noreturn]] void fail(const Where& w, const toml::node& n, const std::string& what) {
  throw std::invalid_argument(fmt::format("{}: {}", w.at(n), what));
}

std::string get_string(const Where& w, const toml::table& t, const std::string& key, std::string def = {},
                       bool required = false) {
  const toml::node* n = t.get(key);
  if (!n) {
    if (required) throw std::invalid_argument(fmt::format("{}:{}: missing key '{}'", w.file, t.source().begin.line, key));
    return def;
  }
  if (auto s = n->value<std::string>()) return *s;
  fail(w, *n, fmt::format("{} must be a string", key));
}

double get_number(const Where& w, const toml::table& t, const std::string& key, double def) {
  const toml::node* n = t.get(key);
  if (!n) return def;
  if (auto v = n->value<double>()) return *v;
  fail(w, *n, fmt::format("{} must be a number", key));
}

bool get_bool(const Where& w, const toml::table& t, const std::string& key, bool def) {
  const toml::node* n = t.get(key);
  if (!n) return def;
  if (auto v = n->value<bool>()) return *v;
  fail(w, *n, fmt::format("{} must be true or false", key));
}

/// Applies a [run.config] table through the same key registry as --set and --config.
void apply_config(const Where& w, Config& c, const toml::table& t, const std::string& prefix) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (key == "arm") {  // [[run.config.arm]]: the N-arm tables, through the config file parser
      toml::table arms;
      arms.insert("arm", node);
      std::ostringstream text;
      text << toml::toml_formatter(arms);
      try {
        apply_toml_string(c, text.str(), w.at(node));
      } catch (const std::invalid_argument& e) {
        fail(w, node, e.what());
      }
      continue;
    }
    if (const auto* sub = node.as_table()) {
      apply_config(w, c, *sub, key);
      continue;
    }
    const auto& keys = config_keys();
    const auto it = std::find_if(keys.begin(), keys.end(), [&](const ConfigKey& ck) { return ck.name == key; });
    if (it == keys.end()) fail(w, node, fmt::format("unknown config key '{}'", key));
    ConfigValue v;
    v.type = it->type;
    if (v.type == ConfigValue::Type::number) {
      if (auto d = node.value<double>()) v.number = *d;
      else fail(w, node, fmt::format("{} must be a number", key));
    } else if (v.type == ConfigValue::Type::boolean) {
      if (auto b = node.value<bool>()) v.boolean = *b;
      else fail(w, node, fmt::format("{} must be true or false", key));
    } else {
      if (auto s = node.value<std::string>()) v.text = *s;
      else fail(w, node, fmt::format("{} must be a string", key));
    }
    try {
      set_key(c, key, v);
    } catch (const std::invalid_argument& e) {
      fail(w, node, e.what());
    }
  }
}

ExperimentOptions read_experiment(const Where& w, const toml::table& t) {
  static const std::vector<std::string> known{"T_s", "stiffness", "lowpass", "f_c", "noise", "noise_sigma", "seed",
                                              "delay", "delay_samples", "backlash", "play", "calibration",
                                              "tcp_offset1", "tcp_offset2"};
  for (const auto& [k, node] : t)
    if (std::find(known.begin(), known.end(), std::string(k.str())) == known.end())
      fail(w, node, fmt::format("unknown experiment key '{}'", k.str()));
  ExperimentOptions o;
  o.T_s = get_number(w, t, "T_s", o.T_s);
  o.stiffness = get_number(w, t, "stiffness", o.stiffness);
  o.lowpass = get_bool(w, t, "lowpass", o.lowpass);
  o.f_c = get_number(w, t, "f_c", o.f_c);
  o.noise = get_bool(w, t, "noise", o.noise);
  o.noise_sigma = get_number(w, t, "noise_sigma", o.noise_sigma);
  o.seed = static_cast<std::uint64_t>(get_number(w, t, "seed", static_cast<double>(o.seed)));
  o.delay = get_bool(w, t, "delay", o.delay);
  o.delay_samples = static_cast<int>(get_number(w, t, "delay_samples", o.delay_samples));
  o.backlash = get_bool(w, t, "backlash", o.backlash);
  o.play = get_number(w, t, "play", o.play);
  o.calibration = get_bool(w, t, "calibration", o.calibration);
  o.tcp_offset1 = get_number(w, t, "tcp_offset1", o.tcp_offset1);
  o.tcp_offset2 = get_number(w, t, "tcp_offset2", o.tcp_offset2);
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    fail(w, t, e.what());
  }
  return o;
}

std::vector<double> number_array(const Where& w, const toml::node& n, const std::string& key) {
  const auto* a = n.as_array();
  if (!a) fail(w, n, fmt::format("{} must be an array of numbers", key));
  std::vector<double> v;
  for (const auto& e : *a) {
    if (auto d = e.value<double>()) v.push_back(*d);
    else fail(w, e, fmt::format("{} must be an array of numbers", key));
  }
  return v;
}

Metadata sweep_metadata(const ForceSweep& s) {
  return {{"comanip_version", version},
          {"git_revision", git_revision},
          {"sweep", s.name},
          {"description", s.label},
          {"sign_convention", "f > 0 compresses the object, f < 0 pulls it (docs/paper-notes.md)"},
          {"eps1_deg", fmt::format("{}", deg(s.eps1))},
          {"eps2_deg", fmt::format("{}", deg(s.eps2))},
          {"f_d", fmt::format("{}", s.f_d)},
          {"unit.f_d", "N"},
          {"plant.d", fmt::format("{}", s.plant_d)},
          {"unit.plant.d", "m"},
          {"phi_dot", "0"},
          {"f_closed", "closed form (23) solved for f, coordination.hpp"},
          {"f_full", "FullModel rigid-constraint solve at t = 0 (end_effector.hpp)"},
          {"status", "completed"}};
}

Output run_sweep(const ForceSweep& s) {
  const auto start = std::chrono::steady_clock::now();
  Output o;
  o.name = s.name;
  o.label = s.label;
  o.meta = sweep_metadata(s);
  o.table.columns = {"k_p", "v_o", "f_closed", "f_full", "f_diff"};
  o.table.units = {"m/(N s)", "m/s", "N", "N", "N"};
  for (double kp : s.k_p) {
    for (int i = 0; i < s.points; ++i) {
      const double v = s.points == 1 ? s.v_o_min : s.v_o_min + (s.v_o_max - s.v_o_min) * i / (s.points - 1);
      ModelParams p;
      p.plant.d = s.plant_d;
      p.force = {kp, kp, s.f_d};
      p.adapt.enabled = false;
      p.motion.v_o = Signal::constant(v);
      p.motion.phi_dot = Signal::constant(0.0);
      p.validate();
      const double closed = force_terms(Errors<double>{s.eps1, s.eps2, 0.0, v}, p.force).f;
      const FullModel m(p);
      const double full = m.snapshot(0.0, m.initial_state(Initial{s.eps1, s.eps2, s.plant_d, 0.0})).f;
      for (double x : {kp, v, closed, full, full - closed}) o.table.data.push_back(x);
    }
  }
  o.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return o;
}

Output run_experiment_spec(const RunSpec& r) {
  const auto start = std::chrono::steady_clock::now();
  const Config& c = r.config;
  const ExperimentRun e = run_experiment(c.params, c.initial, r.experiment, c.integrator.horizon, c.integrator.dt_out);
  Output o;
  o.name = r.name;
  o.label = r.label;
  o.status = e.status;
  o.message = e.message;
  o.table.columns = e.columns;
  o.table.units = e.units;
  o.table.data = e.data;
  o.meta = {{"comanip_version", version},
            {"git_revision", git_revision},
            {"scenario", c.scenario},
            {"model", "experiment emulation (model/experiment.hpp)"},
            {"sign_convention", "f > 0 compresses the object, f < 0 pulls it (docs/paper-notes.md)"}};
  for (const auto& [k, v, u] : describe(c)) {
    if (k == "run.model" || k == "run.integrator" || k.rfind("integrator.", 0) == 0) continue;
    o.meta.emplace_back(k, v);
    if (!u.empty()) o.meta.emplace_back("unit." + k, u);
  }
  o.meta.emplace_back("integrator.horizon", fmt::format("{}", c.integrator.horizon));
  o.meta.emplace_back("integrator.dt_out", fmt::format("{}", c.integrator.dt_out));
  const auto& x = r.experiment;
  auto flag = [](bool b) { return std::string(b ? "true" : "false"); };
  for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
           {"experiment.T_s", fmt::format("{}", x.T_s)},
           {"experiment.stiffness", fmt::format("{}", x.stiffness)},
           {"experiment.lowpass", flag(x.lowpass)},
           {"experiment.f_c", fmt::format("{}", x.f_c)},
           {"experiment.noise", flag(x.noise)},
           {"experiment.noise_sigma", fmt::format("{}", x.noise_sigma)},
           {"experiment.seed", std::to_string(x.seed)},
           {"experiment.delay", flag(x.delay)},
           {"experiment.delay_samples", std::to_string(x.delay_samples)},
           {"experiment.backlash", flag(x.backlash)},
           {"experiment.play", fmt::format("{}", x.play)},
           {"experiment.calibration", flag(x.calibration)},
           {"experiment.tcp_offset1", fmt::format("{}", x.tcp_offset1)},
           {"experiment.tcp_offset2", fmt::format("{}", x.tcp_offset2)}})
    o.meta.emplace_back(k, v);
  o.meta.emplace_back("status", to_string(e.status));
  if (!e.message.empty()) o.meta.emplace_back("status_message", e.message);
  o.meta.emplace_back("t_end", fmt::format("{:.12g}", e.t_end));
  o.meta.emplace_back("samples", std::to_string(e.samples));
  o.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return o;
}

Output run_simulation(const RunSpec& r) {
  const Simulation s = simulate(r.config);
  Output o;
  o.name = r.name;
  o.label = r.label;
  o.meta = metadata(r.config, s);
  o.table = s.table;
  o.status = s.status;
  o.message = s.message;
  o.wall_seconds = s.wall_seconds;
  return o;
}

std::map<std::string, double> sweep_metrics(const Table& t, const ForceSweep& s) {
  std::map<std::string, double> m;
  const std::size_t kp = t.column("k_p"), v = t.column("v_o"), fc = t.column("f_closed"), dif = t.column("f_diff");
  double max_diff = 0;
  for (std::size_t i = 0; i < t.rows(); ++i) {
    max_diff = std::max(max_diff, std::abs(t.at(i, dif)));
    for (std::size_t j = 0; j < s.k_p.size(); ++j) {
      if (t.at(i, kp) != s.k_p[j]) continue;
      const std::string n = std::to_string(j + 1);
      m["k_p_" + n] = s.k_p[j];
      if (t.at(i, v) == s.v_o_max) m["f_vmax_" + n] = t.at(i, fc);
      if (t.at(i, v) == s.v_o_min) m["f_vmin_" + n] = t.at(i, fc);
    }
  }
  m["max_abs_diff_full"] = max_diff;
  m["v_o_max"] = s.v_o_max;
  m["v_o_min"] = s.v_o_min;
  return m;
}

TuneRun read_tune(const Where& w, const toml::table& t) {
  TuneRun r;
  r.name = get_string(w, t, "name", "", true);
  r.label = get_string(w, t, "label", r.name);
  try {
    r.config = scenario(get_string(w, t, "scenario", "", true));
  } catch (const std::invalid_argument& e) {
    fail(w, t, e.what());
  }
  TuneSpec& s = r.spec;
  s.algorithm = get_string(w, t, "algorithm", s.algorithm);
  s.max_evals = static_cast<long>(get_number(w, t, "max_evals", static_cast<double>(s.max_evals)));
  s.seed = static_cast<std::uint64_t>(get_number(w, t, "seed", static_cast<double>(s.seed)));
  s.starts = static_cast<long>(get_number(w, t, "starts", static_cast<double>(s.starts)));
  s.max_df = get_number(w, t, "max_df", s.max_df);
  s.max_speed = get_number(w, t, "max_speed", s.max_speed);
  s.certified = get_bool(w, t, "certified", s.certified);
  for (const auto& [k, n] : t) {
    const std::string key(k.str());
    if (key == "config") {
      if (const auto* ct = n.as_table()) apply_config(w, r.config, *ct, "");
      else fail(w, n, "config must be a table");
    } else if (key == "free") {
      const auto* a = n.as_array();
      if (!a) fail(w, n, "free must be an array of gain names");
      s.free.fill(false);
      for (const auto& e : *a) {
        const auto str = e.value<std::string>();
        if (!str) fail(w, e, "free must be an array of gain names");
        try {
          s.free[static_cast<int>(gain_from_string(*str))] = true;
        } catch (const std::invalid_argument& ex) {
          fail(w, e, ex.what());
        }
      }
    } else if (key == "sweep_k_eps") {
      r.sweep_k_eps = number_array(w, n, key);
    } else if (key != "name" && key != "label" && key != "scenario" && key != "algorithm" && key != "max_evals" &&
               key != "seed" && key != "starts" && key != "max_df" && key != "max_speed" && key != "certified") {
      fail(w, n, fmt::format("unknown tune key '{}'", key));
    }
  }
  try {
    r.config.validate();
    s.validate();
    for (double k : r.sweep_k_eps)
      if (!(k > 0) || !std::isfinite(k)) throw std::invalid_argument(fmt::format("sweep_k_eps values must be > 0, got {}", k));
  } catch (const std::invalid_argument& e) {
    fail(w, t, fmt::format("tune '{}': {}", r.name, e.what()));
  }
  return r;
}

/// A search (or a k_eps sweep): every evaluation as a table; the best gains, their
/// re-validation and the config's gains' re-validation as metrics.
Output run_tune(const TuneRun& tr, std::map<std::string, double>& m, const Cancel& cancel) {
  const auto t0 = std::chrono::steady_clock::now();
  const Config& c = tr.config;
  TuneResult res;
  if (tr.sweep_k_eps.empty()) {
    res = tune(c.params, c.initial, c.integrator, tr.spec, {}, cancel);
  } else {
    std::vector<GainValues> pts;
    for (double k : tr.sweep_k_eps) {
      GainValues g = gains_of(c.params);
      g[0] = g[1] = k;
      pts.push_back(g);
    }
    res.evals = evaluate_all(c.params, c.initial, c.integrator, tr.spec, pts, cancel);
    for (const auto& e : res.evals)
      if (e.feasible && (!res.found_feasible || e.m.objective < res.best.m.objective)) {
        res.best = e;
        res.found_feasible = true;
      }
  }
  Output o;
  o.name = tr.name;
  o.label = tr.label;
  o.meta = {{"comanip_version", version}, {"git_revision", git_revision}, {"tune", tr.name}, {"label", tr.label},
            {"scenario", c.scenario}, {"tune.mode", tr.sweep_k_eps.empty() ? "search" : "sweep"},
            {"tune.algorithm", tr.spec.algorithm}, {"tune.max_evals", std::to_string(tr.spec.max_evals)},
            {"tune.seed", std::to_string(tr.spec.seed)}, {"tune.starts", std::to_string(tr.spec.starts)},
            {"tune.max_df", fmt::format("{}", tr.spec.max_df)}, {"tune.max_speed", fmt::format("{}", tr.spec.max_speed)},
            {"tune.certified", tr.spec.certified ? "true" : "false"}};
  for (const auto& [k, v, u] : describe(c)) o.meta.emplace_back(k, v);
  o.table.columns = {"index", "start", "k_eps1", "k_eps2", "k_delta", "objective", "t2", "peak_df", "peak_speed",
                     "rms_eps", "feasible", "failed"};
  o.table.units = {"", "", "1/s", "1/s", "", "s", "s", "N", "m/s", "rad", "", ""};
  for (const auto& e : res.evals)
    for (double v : {static_cast<double>(e.index), static_cast<double>(e.start), e.gains[0], e.gains[1], e.gains[2],
                     e.m.objective, e.m.t2, e.m.peak_df, e.m.peak_speed, e.m.rms_eps, e.feasible ? 1.0 : 0.0,
                     e.m.failed ? 1.0 : 0.0})
      o.table.data.push_back(v);
  const auto finite_or_nan = [](double v) { return std::isfinite(v) ? v : nan; };
  m["evaluations"] = static_cast<double>(res.evals.size());
  m["found_feasible"] = res.found_feasible ? 1 : 0;
  m["best_index"] = static_cast<double>(res.best.index);
  m["best_J"] = res.best.m.objective;
  m["best_t2"] = finite_or_nan(res.best.m.t2);
  m["best_k_eps1"] = res.best.gains[0];
  m["best_k_eps2"] = res.best.gains[1];
  m["best_k_delta"] = res.best.gains[2];
  m["best_peak_df"] = res.best.m.peak_df;
  for (std::size_t i = 0; i < res.evals.size() && !tr.sweep_k_eps.empty(); ++i) {
    m[fmt::format("t2_{}", i)] = finite_or_nan(res.evals[i].m.t2);
    m[fmt::format("rms_eps_mrad_{}", i)] = 1e3 * res.evals[i].m.rms_eps;
  }
  if (!res.evals.empty()) {
    m["start_J"] = res.evals.front().m.objective;
    m["start_t2"] = finite_or_nan(res.evals.front().m.t2);
  }
  if (tr.sweep_k_eps.empty()) {
    for (const auto& [who, g] : {std::pair<std::string, GainValues>{"best", res.best.gains}, {"config", gains_of(c.params)}})
      for (const auto& k : validate_gains(c, g, tr.spec.tol)) {
        m[fmt::format("{}_t2_{}", who, k.model)] = finite_or_nan(k.t2);
        m[fmt::format("{}_peak_df_{}", who, k.model)] = k.peak_df;
        if (k.status != "completed") o.message += fmt::format("{} gains on {}: {}. ", who, k.model, k.status);
      }
  }
  o.meta.emplace_back("tune.evaluations", std::to_string(res.evals.size()));
  o.meta.emplace_back("status", to_string(o.status));  // the search itself; failed runs are rows with failed = 1
  o.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return o;
}

}  // namespace

Study load_study(const std::string& path) {
  const Where w{path};
  toml::table t;
  try {
    t = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw std::invalid_argument(fmt::format("{}:{}: malformed TOML: {}", path, e.source().begin.line, e.description()));
  }
  Study s;
  s.name = std::filesystem::path(path).stem().string();
  s.title = get_string(w, t, "title", s.name);
  s.order = static_cast<int>(get_number(w, t, "order", s.order));
  s.plot = get_string(w, t, "plot");
  s.report = get_string(w, t, "report");
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    if (key != "title" && key != "order" && key != "plot" && key != "report" && key != "run" && key != "sweep" && key != "tune" &&
        key != "reference")
      fail(w, node, fmt::format("unknown study key '{}'", key));
  }
  if (const auto* runs = t["run"].as_array()) {
    for (const auto& node : *runs) {
      const auto* rt = node.as_table();
      if (!rt) fail(w, node, "[[run]] entries must be tables");
      RunSpec r;
      r.name = get_string(w, *rt, "name", "", true);
      r.label = get_string(w, *rt, "label", r.name);
      try {
        r.config = scenario(get_string(w, *rt, "scenario", "", true));
      } catch (const std::invalid_argument& e) {
        fail(w, node, e.what());
      }
      const std::string kind = get_string(w, *rt, "kind", "simulate");
      if (kind == "experiment") r.kind = RunSpec::Kind::experiment;
      else if (kind != "simulate") fail(w, node, fmt::format("kind must be simulate or experiment, got '{}'", kind));
      for (const auto& [rk, rn] : *rt) {
        const std::string key(rk.str());
        if (key == "config") {
          if (const auto* ct = rn.as_table()) apply_config(w, r.config, *ct, "");
          else fail(w, rn, "config must be a table");
        } else if (key == "experiment") {
          if (const auto* et = rn.as_table()) r.experiment = read_experiment(w, *et);
          else fail(w, rn, "experiment must be a table");
        } else if (key != "name" && key != "label" && key != "scenario" && key != "kind") {
          fail(w, rn, fmt::format("unknown run key '{}'", key));
        }
      }
      try {
        r.config.validate();
      } catch (const std::invalid_argument& e) {
        fail(w, node, fmt::format("run '{}': {}", r.name, e.what()));
      }
      s.runs.push_back(std::move(r));
    }
  }
  if (const auto* sweeps = t["sweep"].as_array()) {
    for (const auto& node : *sweeps) {
      const auto* st = node.as_table();
      if (!st) fail(w, node, "[[sweep]] entries must be tables");
      ForceSweep f;
      f.name = get_string(w, *st, "name", "", true);
      f.label = get_string(w, *st, "label", f.name);
      f.eps1 = rad(get_number(w, *st, "eps1_deg", 0));
      f.eps2 = rad(get_number(w, *st, "eps2_deg", 0));
      f.f_d = get_number(w, *st, "f_d", 0);
      f.v_o_min = get_number(w, *st, "v_o_min", f.v_o_min);
      f.v_o_max = get_number(w, *st, "v_o_max", f.v_o_max);
      f.points = static_cast<int>(get_number(w, *st, "points", f.points));
      f.plant_d = get_number(w, *st, "plant_d", f.plant_d);
      if (const toml::node* kp = st->get("k_p")) f.k_p = number_array(w, *kp, "k_p");
      if (f.k_p.empty() || f.points < 1 || !(f.v_o_max >= f.v_o_min))
        fail(w, node, "a sweep needs k_p = [..], points >= 1 and v_o_max >= v_o_min");
      s.sweeps.push_back(std::move(f));
    }
  }
  if (const auto* tunes = t["tune"].as_array()) {
    for (const auto& node : *tunes) {
      const auto* tt = node.as_table();
      if (!tt) fail(w, node, "[[tune]] entries must be tables");
      s.tunes.push_back(read_tune(w, *tt));
    }
  }
  if (const auto* ref = t["reference"].as_table()) {
    s.reference.every = static_cast<int>(get_number(w, *ref, "every", s.reference.every));
    s.reference.rtol = get_number(w, *ref, "rtol", s.reference.rtol);
    s.reference.skip_above = get_number(w, *ref, "skip_above", s.reference.skip_above);
    if (const toml::node* cols = ref->get("columns")) {
      const auto* a = cols->as_array();
      if (!a) fail(w, *cols, "columns must be an array of strings");
      for (const auto& e : *a) {
        if (auto str = e.value<std::string>()) s.reference.columns.push_back(*str);
        else fail(w, e, "columns must be an array of strings");
      }
    }
    if (const auto* tol = (*ref)["tolerance"].as_table())
      for (const auto& [k, n] : *tol) {
        if (auto v = n.value<double>()) s.reference.atol[std::string(k.str())] = *v;
        else fail(w, n, "tolerance values must be numbers");
      }
    if (s.reference.every < 1) fail(w, *ref, "reference.every must be >= 1");
  }
  return s;
}

std::vector<std::string> study_files(const std::string& dir) {
  std::vector<std::string> files;
  if (!std::filesystem::is_directory(dir)) throw std::invalid_argument(fmt::format("no study directory '{}'", dir));
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".toml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

bool StudyResult::failed() const {
  return std::any_of(outputs.begin(), outputs.end(), [](const Output& o) { return o.failed(); });
}

std::map<std::string, double> trajectory_metrics(const Table& t, double d) {
  std::map<std::string, double> m;
  const std::size_t n = t.rows();
  if (n == 0) return m;
  const std::size_t ct = t.column("t"), e1 = t.column("eps1"), e2 = t.column("eps2"), dh = t.column("d_hat"),
                    cf = t.column("f");
  const double t_end = t.at(n - 1, ct);
  m["t_end"] = t_end;
  m["d_hat_end"] = t.at(n - 1, dh);
  m["d_hat_err_pct_end"] = 100.0 * (t.at(n - 1, dh) - d) / d;
  m["eps1_end_deg"] = deg(t.at(n - 1, e1));
  m["eps2_end_deg"] = deg(t.at(n - 1, e2));
  m["f_end"] = t.at(n - 1, cf);
  double sum = 0, eps_max = 0, f_max = -INFINITY, f_min = INFINITY;
  long count = 0;
  double t_2pct = nan, t_eps = nan;
  bool in_d = true, in_eps = true;
  for (std::size_t i = n; i-- > 0;) {  // backwards: the last entry into the band
    const double ti = t.at(i, ct);
    if (ti >= t_end - 20.0) {
      sum += t.at(i, dh);
      ++count;
    }
    const double a1 = std::abs(t.at(i, e1)), a2 = std::abs(t.at(i, e2));
    eps_max = std::max({eps_max, a1, a2});
    f_max = std::max(f_max, t.at(i, cf));
    f_min = std::min(f_min, t.at(i, cf));
    in_d = in_d && std::abs(t.at(i, dh) - d) <= 0.02 * d;
    if (in_d) t_2pct = ti;
    in_eps = in_eps && a1 <= rad(1.0) && a2 <= rad(1.0);
    if (in_eps) t_eps = ti;
  }
  m["d_hat_mean_last20"] = sum / static_cast<double>(count);
  m["eps_max_deg"] = deg(eps_max);
  m["f_max"] = f_max;
  m["f_min"] = f_min;
  m["t_2pct"] = t_2pct;
  m["t_eps_1deg"] = t_eps;
  return m;
}

std::map<std::string, double> narm_trajectory_metrics(const Table& t, double d) {
  std::map<std::string, double> m;
  const std::size_t n = t.rows();
  if (n == 0) return m;
  int arms = 0;
  while (std::find(t.columns.begin(), t.columns.end(), fmt::format("eps{}", arms + 1)) != t.columns.end()) ++arms;
  const std::size_t ct = t.column("t"), cint = t.column("f_int"), cv = t.column("V_w");
  std::vector<std::size_t> eps, dhe, df, dft;
  for (int i = 1; i <= arms; ++i) {
    eps.push_back(t.column(fmt::format("eps{}", i)));
    dhe.push_back(t.column(fmt::format("d_hat{}_err", i)));
    df.push_back(t.column(fmt::format("df{}", i)));
    dft.push_back(t.column(fmt::format("dft{}", i)));
  }
  const double t_end = t.at(n - 1, ct);
  double t_2pct = nan, t_eps = nan, eps_max = 0, peak_df = 0, peak_int = 0, dh_end = 0, df_end = 0, v_rise = 0;
  bool in_d = true, in_eps = true;
  for (std::size_t r = n; r-- > 0;) {  // backwards: the last entry into the band
    double e_row = 0, d_row = 0, f_row = 0;
    for (int i = 0; i < arms; ++i) {
      e_row = std::max(e_row, std::abs(t.at(r, eps[i])));
      d_row = std::max(d_row, std::abs(t.at(r, dhe[i])));
      f_row = std::max(f_row, std::hypot(t.at(r, df[i]), t.at(r, dft[i])));
    }
    if (r + 1 == n) {
      dh_end = d_row;
      df_end = f_row;
    }
    eps_max = std::max(eps_max, e_row);
    peak_df = std::max(peak_df, f_row);
    peak_int = std::max(peak_int, t.at(r, cint));
    if (r > 0) v_rise = std::max(v_rise, t.at(r, cv) - t.at(r - 1, cv));
    in_d = in_d && d_row <= 0.02 * d;
    if (in_d) t_2pct = t.at(r, ct);
    in_eps = in_eps && e_row <= rad(1.0);
    if (in_eps) t_eps = t.at(r, ct);
  }
  m["arms"] = arms;
  m["d"] = d;
  m["t_end"] = t_end;
  m["t_2pct"] = t_2pct;
  m["t_eps_1deg"] = t_eps;
  m["eps_max_deg"] = deg(eps_max);
  m["d_hat_err_end"] = dh_end;
  m["d_hat_err_pct_end"] = 100.0 * dh_end / d;
  m["peak_df"] = peak_df;
  m["df_end"] = df_end;
  m["f_int_max"] = peak_int;
  m["V_w_end"] = t.at(n - 1, cv);
  m["V_w_max_rise"] = v_rise;
  return m;
}

StudyResult evaluate(const Study& s, const Cancel& cancel) {
  auto poll = [&] {
    if (cancel && cancel()) throw Cancelled();
  };
  StudyResult r;
  for (const auto& sw : s.sweeps) {
    poll();
    r.outputs.push_back(run_sweep(sw));
    r.metrics[sw.name] = sweep_metrics(r.outputs.back().table, sw);
  }
  for (const auto& tr : s.tunes) {
    poll();
    r.outputs.push_back(run_tune(tr, r.metrics[tr.name], cancel));
  }
  for (const auto& run : s.runs) {
    poll();
    r.outputs.push_back(run.kind == RunSpec::Kind::experiment ? run_experiment_spec(run) : run_simulation(run));
    Output& o = r.outputs.back();
    o.meta.insert(o.meta.begin() + 2, {"run", run.name});
    o.meta.insert(o.meta.begin() + 3, {"label", run.label});
    r.metrics[run.name] = run.config.model == ModelKind::narm
                              ? narm_trajectory_metrics(o.table, narm_params(run.config).d())
                              : trajectory_metrics(o.table, run.config.params.plant.d);
    r.metrics[run.name]["wall_seconds"] = o.wall_seconds;
  }
  return r;
}

std::string fill(const std::string& text, const StudyResult& r) {
  std::string out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t open = text.find('{', pos);
    if (open == std::string::npos) {
      out += text.substr(pos);
      break;
    }
    const std::size_t close = text.find('}', open);
    if (close == std::string::npos) throw std::invalid_argument("report: unmatched '{'");
    out += text.substr(pos, open - pos);
    const std::string field = text.substr(open + 1, close - open - 1);
    pos = close + 1;
    const std::size_t c1 = field.find(':');
    if (c1 == std::string::npos) throw std::invalid_argument(fmt::format("report: placeholder '{{{}}}' needs output:metric", field));
    const std::string name = field.substr(0, c1);
    std::string metric = field.substr(c1 + 1), spec = "{:.4g}";
    if (const std::size_t c2 = metric.find(':'); c2 != std::string::npos) {
      spec = "{:" + metric.substr(c2 + 1) + "}";
      metric = metric.substr(0, c2);
    }
    if (metric == "status") {
      const auto it = std::find_if(r.outputs.begin(), r.outputs.end(), [&](const Output& o) { return o.name == name; });
      if (it == r.outputs.end()) throw std::invalid_argument(fmt::format("report: unknown output '{}'", name));
      out += to_string(it->status);
      continue;
    }
    const auto mo = r.metrics.find(name);
    if (mo == r.metrics.end()) throw std::invalid_argument(fmt::format("report: unknown output '{}'", name));
    const auto mv = mo->second.find(metric);
    if (mv == mo->second.end())
      throw std::invalid_argument(fmt::format("report: output '{}' has no metric '{}'", name, metric));
    out += std::isnan(mv->second) ? std::string("never") : fmt::format(fmt::runtime(spec), mv->second);
  }
  return out;
}

std::string metrics_csv(const StudyResult& r) {
  std::string s = "output,metric,value\n";
  for (const auto& o : r.outputs) {
    s += fmt::format("{},status,{}\n", o.name, to_string(o.status));
    const auto it = r.metrics.find(o.name);
    if (it == r.metrics.end()) continue;
    for (const auto& [k, v] : it->second) s += fmt::format("{},{},{:.10g}\n", o.name, k, v);
  }
  return s;
}

Table downsample(const Table& t, const Reference& ref) {
  Table d;
  d.columns = {"row"};
  d.units = {"1"};
  std::vector<std::size_t> idx;
  for (const auto& c : ref.columns) {
    const auto it = std::find(t.columns.begin(), t.columns.end(), c);
    if (it == t.columns.end()) continue;
    idx.push_back(static_cast<std::size_t>(it - t.columns.begin()));
    d.columns.push_back(c);
    d.units.push_back(t.units.empty() ? "" : t.units[idx.back()]);
  }
  const std::size_t n = t.rows();
  for (std::size_t i = 0; i < n; ++i) {
    if (i % static_cast<std::size_t>(ref.every) != 0 && i + 1 != n) continue;
    d.data.push_back(static_cast<double>(i));
    for (std::size_t j : idx) d.data.push_back(t.at(i, j));
  }
  return d;
}

std::vector<std::string> compare(const Table& reference, const Table& fresh, const Reference& ref) {
  std::vector<std::string> out;
  const Table now = downsample(fresh, ref);
  if (now.columns != reference.columns)
    return {fmt::format("columns differ: reference [{}], now [{}]", fmt::join(reference.columns, ","),
                        fmt::join(now.columns, ","))};
  if (now.rows() != reference.rows())
    out.push_back(fmt::format("row count differs: reference {}, now {}", reference.rows(), now.rows()));
  const std::size_t n = std::min(now.rows(), reference.rows());
  for (std::size_t j = 1; j < reference.columns.size(); ++j) {
    const auto it = ref.atol.find(reference.columns[j]);
    const double atol = it == ref.atol.end() ? 0.0 : it->second;
    for (std::size_t i = 0; i < n; ++i) {
      const double a = now.at(i, j), b = reference.at(i, j);
      if (std::abs(b) > ref.skip_above && std::abs(a) > ref.skip_above) continue;
      if (now.at(i, 0) != reference.at(i, 0) || !(std::abs(a - b) <= atol + ref.rtol * std::abs(b))) {
        out.push_back(fmt::format("{} at row {}: reference {:.12g}, now {:.12g} (atol {}, rtol {})",
                                  reference.columns[j], reference.at(i, 0), b, a, atol, ref.rtol));
        break;  // one line per column
      }
    }
  }
  return out;
}

std::pair<Metadata, Table> read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(fmt::format("cannot read '{}'", path));
  Metadata meta;
  Table t;
  std::string line;
  std::map<std::string, std::string> units;
  auto split = [](const std::string& s) {
    std::vector<std::string> v;
    std::stringstream ss(s);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(cell);
    return v;
  };
  long lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    if (line[0] == '#') {
      const auto colon = line.find(": ");
      if (colon == std::string::npos) continue;
      const std::string k = line.substr(2, colon - 2), v = line.substr(colon + 2);
      meta.emplace_back(k, v);
      if (k.rfind("unit.", 0) == 0) units[k.substr(5)] = v;
      continue;
    }
    if (t.columns.empty()) {
      t.columns = split(line);
      for (const auto& c : t.columns) t.units.push_back(units.count(c) ? units[c] : "");
      continue;
    }
    const auto cells = split(line);
    if (cells.size() != t.columns.size())
      throw std::invalid_argument(fmt::format("{}:{}: {} cells, header has {}", path, lineno, cells.size(), t.columns.size()));
    for (const auto& c : cells) {
      try {
        t.data.push_back(std::stod(c));
      } catch (const std::exception&) {
        throw std::invalid_argument(fmt::format("{}:{}: not a number '{}'", path, lineno, c));
      }
    }
  }
  return {meta, t};
}

}  // namespace comanip::studies
