// The Python module `comanip` (docs/python.md): the CLI's subcommands as
// functions on the same library calls, results as NumPy arrays.
//   scenarios()                      built-in scenarios and their parameters
//   simulate(...)  -> Simulation     one run; a C-contiguous array per column
//   roa(...)       -> dict           region-of-attraction sweep: structured rows, summary, c*
//   forcemap(...)  -> dict           f, df1, df2 on the grid, zero sets, gain split, special cases
//   tune(...)      -> dict           NLopt gain search or grid sweep: evaluations, best, Pareto front
//   reproduce(...) -> dict           the studies of `comanip reproduce`: files under out=, the sections
// Configuration keys are exactly `--set`'s and the TOML files'; values go
// through the same parser (numbers as Python's shortest repr). Bad input raises
// ValueError with the CLI's one-line message; numerical failures are statuses.
// Every run releases the GIL; roa, tune and reproduce re-acquire it between
// pieces of work to check for signals (KeyboardInterrupt on Ctrl-C: tune stops
// NLopt through the library's Cancel). Only reproduce writes files (under out=,
// each renamed into place when complete, report.md last).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <dlfcn.h>

#include <algorithm>
#include <filesystem>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <map>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <omp.h>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "comanip/analysis/forcemap.hpp"
#include "comanip/analysis/forcemap_config.hpp"
#include "comanip/analysis/progress.hpp"
#include "comanip/analysis/roa.hpp"
#include "comanip/analysis/tune.hpp"
#include "comanip/integrate/batch.hpp"
#include "comanip/io/config.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/geometry.hpp"
#include "comanip/simulate.hpp"
#include "comanip/studies/reproduce.hpp"
#include "comanip/studies/study.hpp"
#include "comanip/version.hpp"

// Set by python/CMakeLists.txt: the studies of an installed module, relative to its directory,
// and the source tree's.
#ifndef COMANIP_PYTHON_STUDIES_REL
#define COMANIP_PYTHON_STUDIES_REL ""
#endif
#ifndef COMANIP_STUDIES_SOURCE_DIR
#define COMANIP_STUDIES_SOURCE_DIR "studies"
#endif

namespace py = pybind11;
using namespace comanip;

namespace {

// ---------------------------------------------------------------- helpers

/// A 1-D array over a vector moved to the heap and freed with the array (no copy).
template <class T>
py::array_t<T> take(std::vector<T>&& v, std::vector<py::ssize_t> shape = {}) {
  auto* owned = new std::vector<T>(std::move(v));
  py::capsule free_it(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  if (shape.empty()) shape = {static_cast<py::ssize_t>(owned->size())};
  return py::array_t<T>(shape, owned->data(), free_it);
}

/// `set={"force.k_p1": 0.002, "run.model": "full", "x.flag": True}` as `--set key=value` texts.
std::vector<std::string> assignments(const py::object& set) {
  std::vector<std::string> out;
  if (set.is_none()) return out;
  if (!py::isinstance<py::dict>(set)) throw py::type_error("set must be a dict of key: value");
  for (const auto& [k, v] : set.cast<py::dict>()) {
    const std::string key = py::str(k);
    std::string text;
    if (py::isinstance<py::bool_>(v)) text = v.cast<bool>() ? "true" : "false";
    else if (py::isinstance<py::int_>(v)) text = py::str(v);  // as typed: 5, not 5.0
    else if (py::isinstance<py::float_>(v)) text = py::repr(v);  // shortest round-trip: the same double
    else if (py::isinstance<py::str>(v)) text = v.cast<std::string>();
    else throw py::type_error(fmt::format("set['{}'] must be a number, bool or str", key));
    out.push_back(key + "=" + text);
  }
  return out;
}

std::string path_of(const py::object& p) {
  if (p.is_none()) return {};
  return py::str(py::module_::import("os").attr("fspath")(p));
}

/// The CLI's ConfigOptions::build() plus --model / --integrator.
Config build_config(const std::string& scenario, const py::object& config, const py::object& set,
                    const std::string& model = {}, const std::string& integrator = {}) {
  Config c = configure(scenario, path_of(config), assignments(set));
  if (!model.empty()) c.model = model_from_string(model);
  if (!integrator.empty()) c.backend = backend_from_string(integrator);
  return c;
}

py::object number_or_text(const std::string& value, ConfigValue::Type type) {
  if (type == ConfigValue::Type::number) return py::float_(std::stod(value));
  if (type == ConfigValue::Type::boolean) return py::bool_(value == "true");
  return py::str(value);
}

py::dict parameters(const Config& c) {
  py::dict types;
  for (const auto& k : config_keys()) types[py::str(k.name)] = static_cast<int>(k.type);
  py::dict d;
  for (const auto& [k, v, u] : describe(c)) {
    const auto type = static_cast<ConfigValue::Type>(types[py::str(k)].cast<int>());
    py::dict e;
    e["value"] = number_or_text(v, type);
    e["unit"] = u;
    d[py::str(k)] = e;
  }
  return d;
}

py::dict metadata_dict(const Metadata& m) {
  py::dict d;
  for (const auto& [k, v] : m) d[py::str(k)] = v;
  return d;
}

/// Raises the pending Python exception (KeyboardInterrupt from Ctrl-C) if a signal handler set one.
/// Call with the GIL held, from the thread that called into the module.
void check_signals() {
  if (PyErr_CheckSignals() != 0) throw py::error_already_set();
}

/// Ctrl-C as the library's Cancel (analysis/progress.hpp): the thread that called into the module
/// takes the GIL and lets Python run its signal handlers (which raise KeyboardInterrupt); the
/// library's other threads only read the flag. Python runs signal handlers on its main thread
/// only, so a run started from another Python thread is not interrupted.
class Interruption {
 public:
  Cancel cancel() {
    return [this] { return poll(); };
  }
  /// In the handler of the library's Cancelled, with the GIL: the pending KeyboardInterrupt.
  [[noreturn]] static void raise() {
    if (!PyErr_Occurred()) PyErr_SetNone(PyExc_KeyboardInterrupt);  // a plot script ended by SIGINT
    throw py::error_already_set();
  }

 private:
  bool poll() {
    if (stop_.load()) return true;
    if (std::this_thread::get_id() != caller_) return false;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) stop_.store(true);  // the exception stays set for raise()
    return stop_.load();
  }
  std::thread::id caller_ = std::this_thread::get_id();
  std::atomic<bool> stop_{false};
};

/// This Python thread's OpenMP team size for one run (threads=), restored afterwards.
class TeamSize {
 public:
  explicit TeamSize(const std::optional<int>& threads) {
    if (!threads) return;
    if (*threads < 1) throw std::invalid_argument(fmt::format("threads must be >= 1, got {}", *threads));
    omp_set_num_threads(*threads);  // before the run sizes its workers
  }
  ~TeamSize() { omp_set_num_threads(saved_); }
  TeamSize(const TeamSize&) = delete;
  TeamSize& operator=(const TeamSize&) = delete;

 private:
  int saved_ = omp_get_max_threads();
};

// ---------------------------------------------------------------- simulate

struct PySimulation {
  py::dict columns;  ///< name -> float64 array (C-contiguous, owns its buffer)
  py::dict units;
  py::list names;
  py::dict metadata;
  std::string scenario, model, integrator, status, message;
  double t_end = 0, wall_seconds = 0;
  py::dict stats;
};

PySimulation run_simulate(const std::string& scenario, const std::string& model, const std::string& integrator,
                          const py::object& config, const py::object& set) {
  const Config c = build_config(scenario, config, set, model, integrator);
  Simulation s;
  {
    py::gil_scoped_release nogil;
    s = simulate(c);
  }
  PySimulation r;
  r.metadata = metadata_dict(metadata(c, s));
  const std::size_t n = s.table.rows(), m = s.table.columns.size();
  for (std::size_t j = 0; j < m; ++j) {
    std::vector<double> col(n);
    for (std::size_t i = 0; i < n; ++i) col[i] = s.table.data[i * m + j];
    r.columns[py::str(s.table.columns[j])] = take(std::move(col));
    r.units[py::str(s.table.columns[j])] = j < s.table.units.size() ? s.table.units[j] : std::string();
    r.names.append(s.table.columns[j]);
  }
  r.scenario = c.scenario;
  r.model = to_string(c.model);
  r.integrator = to_string(c.backend);
  r.status = to_string(s.status);
  r.message = s.message;
  r.t_end = s.t_end;
  r.wall_seconds = s.wall_seconds;
  r.stats["steps"] = s.stats.steps;
  r.stats["rhs_evals"] = s.stats.rhs_evals;
  r.stats["error_test_failures"] = s.stats.error_test_failures;
  r.stats["jacobian_evals"] = s.stats.jacobian_evals;
  return r;
}

// ---------------------------------------------------------------- roa

/// One row of the sweep as a NumPy record (the CLI CSV's columns but `reason`, which is a list beside it).
struct RoaRecord {
  std::int64_t index;
  double eps1_deg, eps2_deg, d_hat;
  char32_t fate[12];
  double t_end, t_converge, peak_df, peak_speed;
  bool in_43, in_certified;
};

py::dtype roa_dtype() {
  py::list names, formats, offsets;
  auto field = [&](const char* name, const char* format, std::size_t offset) {
    names.append(name);
    formats.append(format);
    offsets.append(offset);
  };
  field("index", "<i8", offsetof(RoaRecord, index));
  field("eps1_deg", "<f8", offsetof(RoaRecord, eps1_deg));
  field("eps2_deg", "<f8", offsetof(RoaRecord, eps2_deg));
  field("d_hat", "<f8", offsetof(RoaRecord, d_hat));
  field("fate", "<U12", offsetof(RoaRecord, fate));
  field("t_end", "<f8", offsetof(RoaRecord, t_end));
  field("t_converge", "<f8", offsetof(RoaRecord, t_converge));
  field("peak_df", "<f8", offsetof(RoaRecord, peak_df));
  field("peak_speed", "<f8", offsetof(RoaRecord, peak_speed));
  field("in_43", "?", offsetof(RoaRecord, in_43));
  field("in_certified", "?", offsetof(RoaRecord, in_certified));
  return py::dtype(names, formats, offsets, sizeof(RoaRecord));
}

RoaRecord record(const RoaRow& r) {
  RoaRecord x{};
  x.index = r.index;
  x.eps1_deg = deg(r.eps1);
  x.eps2_deg = deg(r.eps2);
  x.d_hat = r.d_hat;
  const std::string fate = to_string(r.fate);
  for (std::size_t i = 0; i < fate.size() && i < 12; ++i) x.fate[i] = static_cast<char32_t>(fate[i]);
  x.t_end = r.t_end;
  x.t_converge = r.t_converge;
  x.peak_df = r.peak_df;
  x.peak_speed = r.peak_speed;
  x.in_43 = r.in_43;
  x.in_certified = r.in_certified;
  return x;
}

Range degree_range(const std::pair<double, double>& r) {
  constexpr double scale = std::numbers::pi / 180;  // as the CLI's --eps1-deg MIN:MAX
  return {r.first * scale, r.second * scale};
}

py::dict run_roa(const std::string& scenario, const py::object& config, const py::object& set,
                 const std::string& integrator, const std::string& sampler, long samples, std::array<long, 3> grid,
                 std::uint64_t seed, std::pair<double, double> eps1_deg, std::pair<double, double> eps2_deg,
                 std::pair<double, double> d_hat, double tol_eps_deg, double tol_d, bool stop_certified,
                 bool ideal_sensing, bool lanes, std::optional<int> threads, bool progress) {
  Config c = build_config(scenario, config, set, {}, integrator);
  RoaSpec spec;  // as run_roa_cmd in analysis/roa.cpp
  spec.sampler = sampler_from_string(sampler.c_str());
  spec.n = samples;
  spec.grid = grid;
  spec.seed = seed;
  spec.eps1 = degree_range(eps1_deg);
  spec.eps2 = degree_range(eps2_deg);
  spec.d_hat = {d_hat.first, d_hat.second};
  spec.tol_eps = rad(tol_eps_deg);
  spec.tol_d = tol_d;
  spec.stop_certified = stop_certified;
  spec.ideal_sensing = ideal_sensing;
  spec.lanes = lanes;
  spec.backend = c.backend;
  const TeamSize team(threads);
  std::optional<RoaSweep> sweep;
  {
    py::gil_scoped_release nogil;
    sweep.emplace(c.params, c.integrator, spec);  // validates; computes c*
  }
  const CertifiedSet cert = sweep->certified();
  const long total = sweep->size();
  if (progress)
    fmt::print(stderr, "comanip roa: {} samples ({}) on {} process(es), certified level c* = {:.6g}, starting at {}\n",
               total, to_string(spec.sampler), 1, cert.level, 0);
  // Rows do not depend on how the samples are chunked (tests/python); chunks
  // sized to ~0.2 s of work keep Ctrl-C responsive.
  std::vector<RoaRecord> records;
  records.reserve(static_cast<std::size_t>(total));
  py::list reasons;
  RoaSummary summary;
  ProgressClock clock;
  const long max_chunk = sweep->lanes() ? 4096 : 1024;  // the CLI's chunk
  long chunk = 16;
  for (long start = 0; start < total;) {
    const long n = std::min(chunk, total - start);
    std::vector<RoaRow> rows;
    const auto t0 = std::chrono::steady_clock::now();
    {
      py::gil_scoped_release nogil;
      rows = sweep->run_chunk(start, n);
    }
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const RoaRow& r : rows) {
      records.push_back(record(r));
      reasons.append(r.reason);
      summary.add(r);
    }
    start += n;
    if (progress && clock.due(start >= total))
      fmt::print(stderr, "{}", roa_progress_line(start, 0, total, clock.elapsed()));
    check_signals();
    chunk = dt < 0.1 ? std::min(chunk * 2, max_chunk) : dt > 0.4 ? std::max(chunk / 2, 16L) : chunk;
  }
  py::dict out;
  const auto size = static_cast<py::ssize_t>(records.size());
  auto* owned = new std::vector<RoaRecord>(std::move(records));
  py::capsule free_it(owned, [](void* p) { delete static_cast<std::vector<RoaRecord>*>(p); });
  out["rows"] = py::array(roa_dtype(), {size}, {static_cast<py::ssize_t>(sizeof(RoaRecord))}, owned->data(), free_it);
  out["reason"] = reasons;
  py::dict s, by_fate;
  for (int f = 0; f < 6; ++f) by_fate[to_string(static_cast<Fate>(f))] = summary.by_fate[f];
  s["total"] = summary.total;
  s["by_fate"] = by_fate;
  s["converged"] = summary.converged;
  s["in_43"] = summary.in_43;
  s["in_43_converged"] = summary.in_43_converged;
  s["in_43_failed"] = summary.in_43_failed;
  s["in_certified"] = summary.in_certified;
  s["in_certified_converged"] = summary.in_certified_converged;
  py::list cx;
  for (const auto& r : summary.counterexamples) cx.append(r.index);
  s["counterexamples"] = cx;
  out["summary"] = s;
  py::dict cd;
  cd["level"] = cert.level;
  cd["level_eps"] = cert.level_eps;
  cd["level_delta"] = cert.level_delta;
  cd["level_force"] = cert.level_force;
  cd["witness"] = cert.witness;
  cd["refine"] = cert.refine;
  cd["ideal_sensing"] = cert.ideal_sensing;
  out["certified"] = cd;
  out["certified_level"] = cert.level;
  out["lanes"] = sweep->lanes() ? std::string(batch::kernel_name(batch::Kernel::best)) : std::string("off");
  out["parameters"] = parameters(c);
  return out;
}

// ---------------------------------------------------------------- forcemap

std::string axis_text(const py::object& a) {
  if (py::isinstance<py::str>(a)) return a.cast<std::string>();
  const auto t = a.cast<std::tuple<double, double, long>>();
  return fmt::format("{}:{}:{}", std::get<0>(t), std::get<1>(t), std::get<2>(t));
}

py::dict run_forcemap(const std::string& scenario, const py::object& config, const py::object& set,
                      const py::object& eps1_deg, const py::object& eps2_deg, const std::vector<double>& k_p1,
                      const std::vector<double>& k_p2, double kp_total, double kp_min_fraction, double max_points,
                      bool zeroset) {
  const Config c = build_config(scenario, config, set);
  const ForceMapSpec s = forcemap_spec(c, axis_text(eps1_deg), axis_text(eps2_deg), k_p1, k_p2, max_points);
  const GainSplitRange split = gain_split_range(s, kp_total, kp_min_fraction);
  py::dict out;
  std::vector<double> f(s.points()), df1(s.points()), df2(s.points());
  std::vector<Polyline> lines;
  std::vector<std::pair<Polyline, ExcitationComparison>> compared;
  std::vector<GainSplit> splits;
  std::vector<SpecialCase> cases;
  {
    py::gil_scoped_release nogil;
    compute_forcemap_into(s, f.data(), df1.data(), df2.data());
    cases = special_cases(s.v_o, s.v_omega_hat, s.f_d, s.k_p1.front(), s.k_p2.front(), c.initial.d_hat);
    if (zeroset && s.eps1.n > 1 && s.eps2.n > 1)
      for (double k1 : s.k_p1)
        for (double k2 : s.k_p2)
          for (ZeroCurve zc : {ZeroCurve::force_deviation, ZeroCurve::df1, ZeroCurve::df2})
            for (auto& pl : zero_set(s, zc, k1, k2)) lines.push_back(std::move(pl));
    for (std::size_t i = 0; i < s.eps1.n; ++i)
      for (std::size_t j = 0; j < s.eps2.n; ++j)
        splits.push_back(optimal_split(s.eps1.at(i), s.eps2.at(j), s.v_o, s.v_omega_hat, s.f_d, split.k_total,
                                       split.k_min));
  }
  const std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(s.k_p1.size()),
                                       static_cast<py::ssize_t>(s.k_p2.size()),
                                       static_cast<py::ssize_t>(s.eps1.n), static_cast<py::ssize_t>(s.eps2.n)};
  out["f"] = take(std::move(f), shape);
  out["df1"] = take(std::move(df1), shape);
  out["df2"] = take(std::move(df2), shape);
  out["eps1"] = take(s.eps1.values());
  out["eps2"] = take(s.eps2.values());
  out["k_p1"] = take(std::vector<double>(s.k_p1));
  out["k_p2"] = take(std::vector<double>(s.k_p2));
  out["v_o"] = s.v_o;
  out["v_omega_hat"] = s.v_omega_hat;
  out["f_d"] = s.f_d;
  py::list zs;
  for (const auto& pl : lines) {
    py::dict d;
    d["curve"] = to_string(pl.curve);
    d["k_p1"] = pl.k_p1;
    d["k_p2"] = pl.k_p2;
    d["closed"] = pl.closed;
    std::vector<double> pts;
    for (const auto& q : pl.points) pts.insert(pts.end(), {q[0], q[1]});
    d["points"] = take(std::move(pts), {static_cast<py::ssize_t>(pl.points.size()), 2});
    const ExcitationComparison cmp =
        compare_excitation({pl}, s.v_o, s.v_omega_hat, ForceControl{pl.k_p1, pl.k_p2, s.f_d});
    d["max_g"] = cmp.max_g;
    d["max_excitation"] = cmp.max_excitation;
    d["max_eps2_offset"] = cmp.max_eps2_offset;
    zs.append(d);
  }
  out["zeroset"] = zs;
  std::vector<double> g1, g2, dev, dev_eq;
  std::vector<std::uint8_t> interior;
  for (const auto& g : splits) {
    g1.push_back(g.k_p1);
    g2.push_back(g.k_p2);
    dev.push_back(g.deviation);
    dev_eq.push_back(g.deviation_equal);
    interior.push_back(g.interior);
  }
  const std::vector<py::ssize_t> grid{static_cast<py::ssize_t>(s.eps1.n), static_cast<py::ssize_t>(s.eps2.n)};
  py::dict gs;
  gs["k_total"] = split.k_total;
  gs["k_min"] = split.k_min;
  gs["k_p1"] = take(std::move(g1), grid);
  gs["k_p2"] = take(std::move(g2), grid);
  gs["deviation"] = take(std::move(dev), grid);
  gs["deviation_equal"] = take(std::move(dev_eq), grid);
  gs["interior"] = take(std::move(interior), grid).attr("astype")("bool");
  out["gainsplit"] = gs;
  py::list sc;
  for (const auto& k : cases) {
    py::dict d;
    d["name"] = k.name;
    d["eps1"] = k.eps1;
    d["eps2"] = k.eps2;
    d["v_o"] = k.v_o;
    d["v_omega_hat"] = k.v_omega_hat;
    d["f_d"] = k.f_d;
    d["f"] = k.f;
    d["f_full"] = k.f_full;
    d["df1"] = k.df1;
    d["df2"] = k.df2;
    d["claim"] = k.claim;
    d["residual"] = k.residual;
    d["deviation"] = k.deviation;
    d["excitation"] = k.excitation;
    d["holds"] = k.holds;
    sc.append(d);
  }
  out["special_cases"] = sc;
  return out;
}

// ---------------------------------------------------------------- tune

py::dict measures(const TuneMeasures& m) {
  py::dict d;
  d["t2"] = m.t2;
  d["soft"] = m.soft;
  d["objective"] = m.objective;
  d["iae"] = m.iae;
  d["rms_eps"] = m.rms_eps;
  d["peak_df"] = m.peak_df;
  d["peak_speed"] = m.peak_speed;
  d["g_force"] = m.g_force;
  d["g_speed"] = m.g_speed;
  d["g_certified"] = m.g_certified;
  d["failed"] = m.failed;
  d["status"] = m.status;
  d["reason"] = m.reason;
  return d;
}

py::dict gains_dict(const GainValues& g) {
  py::dict d;
  for (int i = 0; i < n_gains; ++i) d[to_string(static_cast<Gain>(i))] = g[i];
  return d;
}

py::dict evaluations(const std::vector<TuneEval>& evals) {
  std::vector<std::vector<double>> cols(n_gains + 13);
  py::list status, reason;
  for (const auto& e : evals) {
    std::size_t k = 0;
    cols[k++].push_back(static_cast<double>(e.index));
    cols[k++].push_back(static_cast<double>(e.start));
    for (int i = 0; i < n_gains; ++i) cols[k++].push_back(e.gains[i]);
    for (double v : {e.m.objective, e.merit, e.m.t2, e.m.soft, e.m.iae, e.m.rms_eps, e.m.peak_df, e.m.peak_speed,
                     e.m.g_force, e.m.g_speed, e.m.g_certified})
      cols[k++].push_back(v);
    status.append(e.m.status);
    reason.append(e.m.reason);
  }
  const char* names[] = {"index",     "start",   "k_eps1",  "k_eps2",   "k_delta", "k_p",        "excitation",
                         "objective", "merit",   "t2",      "soft",     "iae",     "rms_eps",    "peak_df",
                         "peak_speed", "g_force", "g_speed", "g_certified"};
  py::dict d;
  for (std::size_t k = 0; k < cols.size(); ++k) d[names[k]] = take(std::move(cols[k]));
  std::vector<std::uint8_t> feasible, failed;
  for (const auto& e : evals) {
    feasible.push_back(e.feasible);
    failed.push_back(e.m.failed);
  }
  d["feasible"] = take(std::move(feasible)).attr("astype")("bool");
  d["failed"] = take(std::move(failed)).attr("astype")("bool");
  d["status"] = status;
  d["reason"] = reason;
  return d;
}

py::dict margin_dict(const GainMargin& gm) {
  py::dict d;
  d["margin"] = gm.margin;
  d["t2"] = gm.t2;
  d["t2_worst"] = gm.t2_worst;
  d["objective_worst"] = gm.objective_worst;
  d["worst"] = gains_dict(gm.worst);
  d["sensitivity"] = py::make_tuple(gm.sensitivity[0], gm.sensitivity[1], gm.sensitivity[2]);
  d["points"] = gm.points;
  d["failed"] = gm.failed;
  return d;
}

/// grid=["k_eps1=1.4:1.7:13", ...] as --grid, or {"k_eps1": (1.4, 1.7, 13), ...} (first key slowest).
std::vector<std::string> grid_texts(const py::object& grid) {
  std::vector<std::string> out;
  if (grid.is_none()) return out;
  if (py::isinstance<py::dict>(grid)) {
    for (const auto& [k, v] : grid.cast<py::dict>()) {
      const auto t = v.cast<py::tuple>();
      if (t.size() != 3) throw py::type_error(fmt::format("grid['{}'] must be (lo, hi, n)", std::string(py::str(k))));
      out.push_back(fmt::format("{}={}:{}:{}", std::string(py::str(k)), std::string(py::repr(py::float_(t[0]))),
                                std::string(py::repr(py::float_(t[1]))), std::string(py::str(t[2]))));
    }
    return out;
  }
  if (py::isinstance<py::str>(grid)) return {grid.cast<std::string>()};
  return grid.cast<std::vector<std::string>>();
}

py::dict run_tune(const std::string& scenario, const py::object& config, const py::object& set,
                  const std::string& algorithm, const std::string& local, long max_evals, std::uint64_t seed,
                  long starts, const std::vector<std::string>& free, bool tie_k_eps,
                  const std::map<std::string, std::pair<double, double>>& bounds, const py::object& grid, double max_df,
                  double max_speed, double tol, const std::vector<double>& robust_d,
                  const std::vector<double>& robust_ratio, const std::string& objective, int realisations,
                  std::uint64_t noise_seed, double quantile, bool play, double noise_sigma, double margin,
                  double margin_eval, int margin_points, double sensitivity_step, bool certified, bool validate,
                  std::optional<int> threads, bool progress) {
  const Config c = build_config(scenario, config, set);
  TuneSpec s;  // the options of `comanip tune` (analysis/tune.cpp), same names
  s.algorithm = algorithm;
  s.local = local;
  s.max_evals = max_evals;
  s.seed = seed;
  s.starts = starts;
  s.tie_k_eps = tie_k_eps;
  s.max_df = max_df;
  s.max_speed = max_speed;
  s.tol = tol;
  s.free = free_gains(free);
  for (const auto& [name, b] : bounds) s.bounds[static_cast<int>(gain_from_string(name))] = {b.first, b.second};
  s.robust_d = robust_d;
  s.robust_ratio = robust_ratio;
  s.objective = objective;
  s.realisations = realisations;
  s.noise_seed = noise_seed;
  s.quantile = quantile;
  s.play = play;
  s.noise_sigma = noise_sigma;
  s.margin = margin;
  s.margin_eval = margin_eval;
  s.margin_points = margin_points;
  s.sensitivity_step = sensitivity_step;
  s.certified = certified;
  s.validate(c.params);
  const std::vector<std::string> grid_options = grid_texts(grid);
  const bool sweep = !grid_options.empty();
  const std::vector<GainValues> points = sweep ? tune_grid(grid_options, gains_of(c.params), s.tie_k_eps)
                                               : std::vector<GainValues>{};
  const TeamSize team(threads);
  if (progress) fmt::print(stderr, "{}", tune_start_line(s, sweep ? points.size() : 0));
  // The progress callback runs on the library's threads: it prints without the GIL.
  ProgressClock clock;
  const TuneProgress report = [&](long done, long budget, double best) {
    if (progress && clock.due(done >= budget))
      fmt::print(stderr, "{}", tune_progress_line(done, budget, best, clock.elapsed()));
  };
  Interruption ctrl_c;
  TuneResult res;
  std::vector<TuneCheck> checks;
  std::optional<GainMargin> gm;
  try {
    py::gil_scoped_release nogil;
    res = sweep ? tune_sweep(c.params, c.initial, c.integrator, s, points, ctrl_c.cancel())
                : tune(c.params, c.initial, c.integrator, s, report, ctrl_c.cancel());
    if (!res.evals.empty() && s.margin_eval > 0)
      gm = gain_margin(c.params, c.initial, c.integrator, s, res.best.gains, ctrl_c.cancel());
  } catch (const Cancelled&) {
    Interruption::raise();
  }
  check_signals();
  if (validate && !res.evals.empty()) {
    py::gil_scoped_release nogil;
    checks = validate_gains(c, res.best.gains, s.tol);
  }
  check_signals();
  py::dict out;
  out["evaluations"] = evaluations(res.evals);
  py::dict best;
  best["index"] = res.best.index;
  best["gains"] = gains_dict(res.best.gains);
  best["measures"] = measures(res.best.m);
  best["merit"] = res.best.merit;
  best["feasible"] = res.best.feasible;
  out["best"] = res.evals.empty() ? py::object(py::none()) : py::object(best);
  out["margin"] = gm ? py::object(margin_dict(*gm)) : py::object(py::none());
  out["found_feasible"] = res.found_feasible;
  out["stop_reasons"] = res.stop_reasons;
  out["mode"] = sweep ? "sweep" : "search";
  std::vector<std::int64_t> front;
  for (std::size_t i : pareto_front(res.evals)) front.push_back(static_cast<std::int64_t>(i));
  out["pareto"] = take(std::move(front));
  py::list v;
  for (const auto& k : checks) {
    py::dict d;
    d["model"] = k.model;
    d["t2"] = k.t2;
    d["peak_df"] = k.peak_df;
    d["d_hat_end"] = k.d_hat_end;
    d["status"] = k.status;
    v.append(d);
  }
  out["validation"] = v;
  out["config_gains"] = gains_dict(gains_of(c.params));
  return out;
}

// ---------------------------------------------------------------- reproduce

/// The directory of this module's shared object (an installed module finds the studies from it).
std::filesystem::path module_dir() {
  static const int anchor = 0;
  Dl_info info{};
  if (dladdr(&anchor, &info) == 0 || !info.dli_fname) return {};
  std::error_code ec;
  const auto p = std::filesystem::weakly_canonical(info.dli_fname, ec);
  return ec ? std::filesystem::path() : p.parent_path();
}

py::object run_reproduce(const py::object& out, const std::vector<std::string>& only, const py::object& studies_dir,
                         const std::string& python, const py::object& write_references, bool no_plots, bool list,
                         std::optional<int> threads, bool progress) {
  studies::ReproduceSpec spec;
  spec.out = path_of(out);
  spec.only = only;
  spec.studies = studies::locate_studies(path_of(studies_dir), module_dir(), COMANIP_PYTHON_STUDIES_REL,
                                         COMANIP_STUDIES_SOURCE_DIR)
                     .string();
  spec.python = python;
  spec.references = path_of(write_references);
  spec.no_plots = no_plots;
  if (list) {
    py::list l;
    for (const auto& f : studies::reproduce_files(spec.studies, spec.only)) {
      py::dict d;
      d["name"] = std::filesystem::path(f).stem().string();
      d["title"] = studies::load_study(f).title;
      l.append(d);
    }
    return l;
  }
  const TeamSize team(threads);
  Interruption ctrl_c;
  studies::ReproduceResult res;
  try {
    py::gil_scoped_release nogil;
    res = studies::reproduce(spec, [&](const std::string& line) { if (progress) fmt::print(stderr, "{}", line); },
                             ctrl_c.cancel());
  } catch (const Cancelled&) {
    Interruption::raise();
  }
  py::dict d;
  py::list sections;
  for (const auto& sec : res.sections) {
    py::dict e;
    e["name"] = sec.name;
    e["title"] = sec.title;
    e["failed"] = sec.failed;
    e["why"] = sec.why;
    e["png"] = sec.png.empty() ? py::object(py::none()) : py::object(py::str(sec.png));
    e["body"] = sec.body;
    sections.append(e);
  }
  d["sections"] = sections;
  d["failures"] = res.failures;
  d["seconds"] = res.seconds;
  d["report"] = res.report;
  d["studies"] = spec.studies;
  d["out"] = spec.out;
  return d;
}

}  // namespace

PYBIND11_MODULE(comanip, m) {
  m.doc() = "comanip: adaptive cooperative manipulation under uncertain kinematics (docs/python.md)";
  m.attr("__version__") = std::string(comanip::version);
  m.attr("git_revision") = std::string(comanip::git_revision);

  m.def(
      "scenarios",
      [] {
        py::dict d;
        for (const auto& name : scenario_names()) {
          const Config c = scenario(name);
          py::dict e;
          e["description"] = c.description;
          e["parameters"] = parameters(c);
          d[py::str(name)] = e;
        }
        return d;
      },
      "The built-in scenarios: {name: {'description': str, 'parameters': {key: {'value', 'unit'}}}}.");

  py::class_<PySimulation>(m, "Simulation", "One run: a float64 array per column, metadata, status, statistics.")
      .def("__getitem__",
           [](const PySimulation& r, const std::string& k) -> py::object {
             if (!r.columns.contains(k)) throw py::key_error(fmt::format("no column '{}'", k));
             return r.columns[py::str(k)];
           })
      .def("__contains__", [](const PySimulation& r, const std::string& k) { return r.columns.contains(k); })
      .def("__len__", [](const PySimulation& r) { return r.columns.empty() ? 0 : py::len(r.columns["t"]); })
      .def("keys", [](const PySimulation& r) { return r.names; })
      .def_property_readonly("t", [](const PySimulation& r) { return r.columns["t"]; })
      .def_readonly("columns", &PySimulation::columns)
      .def_readonly("units", &PySimulation::units)
      .def_readonly("metadata", &PySimulation::metadata)
      .def_readonly("scenario", &PySimulation::scenario)
      .def_readonly("model", &PySimulation::model)
      .def_readonly("integrator", &PySimulation::integrator)
      .def_readonly("status", &PySimulation::status)
      .def_readonly("message", &PySimulation::message)
      .def_readonly("t_end", &PySimulation::t_end)
      .def_readonly("wall_seconds", &PySimulation::wall_seconds)
      .def_readonly("stats", &PySimulation::stats)
      .def_property_readonly("ok", [](const PySimulation& r) { return r.status == "completed"; })
      .def(
          "to_pandas",
          [](const PySimulation& r) {
            py::module_ pd = py::module_::import("pandas");  // ImportError if pandas is not installed
            py::dict data;
            for (const auto& name : r.names) data[name] = r.columns[name];
            return pd.attr("DataFrame")(data);
          },
          "The columns as a pandas.DataFrame (needs pandas, which comanip does not depend on).")
      .def("__repr__", [](const PySimulation& r) {
        return fmt::format("<comanip.Simulation {} {}/{}: {} at t = {:.6g} s, {} rows>", r.scenario, r.model,
                           r.integrator, r.status, r.t_end, r.columns.empty() ? 0 : py::len(r.columns["t"]));
      });

  m.def("simulate", &run_simulate, py::arg("scenario") = "fig8", py::arg("model") = "", py::arg("integrator") = "",
        py::arg("config") = py::none(), py::arg("set") = py::none(),
        "`comanip simulate`: one run of a scenario. model: reduced | full | compliant (default: the scenario's); "
        "integrator: cvode | odeint | dop853; config: a TOML file; set: {key: value} as --set.");

  m.def("roa", &run_roa, py::arg("scenario") = "fig8", py::arg("config") = py::none(), py::arg("set") = py::none(),
        py::arg("integrator") = "", py::arg("sampler") = "sobol", py::arg("samples") = 4096,
        py::arg("grid") = std::array<long, 3>{21, 21, 21}, py::arg("seed") = 1,
        py::arg("eps1_deg") = std::pair<double, double>{-80, 80}, py::arg("eps2_deg") = std::pair<double, double>{-80, 80},
        py::arg("d_hat") = std::pair<double, double>{0.1, 2.0}, py::arg("tol_eps_deg") = 0.5, py::arg("tol_d") = 0.02,
        py::arg("stop_certified") = true, py::arg("ideal_sensing") = false, py::arg("lanes") = true,
        py::arg("threads") = py::none(), py::arg("progress") = false,
        "`comanip roa`: region-of-attraction sweep. Returns {'rows': structured array, 'reason': [str], "
        "'summary': dict, 'certified': dict, 'certified_level': c*, ...}. threads: OpenMP threads of this sweep.");

  m.def("forcemap", &run_forcemap, py::arg("scenario") = "fig5", py::arg("config") = py::none(),
        py::arg("set") = py::none(), py::arg("eps1_deg") = "-30:30:241", py::arg("eps2_deg") = "-30:30:241",
        py::arg("k_p1") = std::vector<double>{}, py::arg("k_p2") = std::vector<double>{}, py::arg("kp_total") = 0.0,
        py::arg("kp_min_fraction") = 0.01, py::arg("max_points") = 1e8, py::arg("zeroset") = true,
        "`comanip forcemap`: f, df1, df2 with shape (len(k_p1), len(k_p2), n_eps1, n_eps2) [N], the zero sets, "
        "the gain split and the special cases (25)-(28). Axes as 'MIN:MAX:N' in degrees or (min, max, n).");

  m.def("tune", &run_tune, py::arg("scenario") = "fig8", py::arg("config") = py::none(), py::arg("set") = py::none(),
        py::arg("algorithm") = "bobyqa", py::arg("local") = "bobyqa", py::arg("max_evals") = 200,
        py::arg("seed") = 1, py::arg("starts") = 1,
        py::arg("free") = std::vector<std::string>{"k_eps1", "k_eps2", "k_delta"}, py::arg("tie_k_eps") = false,
        py::arg("bounds") = std::map<std::string, std::pair<double, double>>{}, py::arg("grid") = py::none(),
        py::arg("max_df") = 5.0, py::arg("max_speed") = 0.05, py::arg("tol") = 0.02,
        py::arg("robust_d") = std::vector<double>{}, py::arg("robust_ratio") = std::vector<double>{},
        py::arg("objective") = "continuous", py::arg("realisations") = 4, py::arg("noise_seed") = 1,
        py::arg("quantile") = 1.0, py::arg("play") = true, py::arg("noise_sigma") = 0.05, py::arg("margin") = 0.0,
        py::arg("margin_eval") = 0.1, py::arg("margin_points") = 3, py::arg("sensitivity_step") = 0.01,
        py::arg("certified") = true, py::arg("validate") = true, py::arg("threads") = py::none(),
        py::arg("progress") = false,
        "`comanip tune`: NLopt search of the adaptive law's gains, or with grid= (--grid: ['k_eps1=LO:HI:N', ...] or "
        "{'k_eps1': (lo, hi, n)}) a log-spaced sweep. Returns {'evaluations': {column: array}, 'best': {...}, "
        "'margin': gain margin of the best gains (margin_eval > 0) or None, 'pareto': indices, 'validation': [...], "
        "'stop_reasons': [...], 'mode': 'search' | 'sweep'}. Ctrl-C stops NLopt and raises KeyboardInterrupt.");

  m.def("reproduce", &run_reproduce, py::arg("out") = py::none(), py::arg("only") = std::vector<std::string>{},
        py::arg("studies") = py::none(), py::arg("python") = "/usr/bin/python3",
        py::arg("write_references") = py::none(), py::arg("no_plots") = false, py::arg("list") = false,
        py::arg("threads") = py::none(), py::arg("progress") = false,
        "`comanip reproduce`: every study (or only=[names]) written under out= as <study>/<run>.csv, metrics.csv, "
        "the plot and report.md (last). Returns {'sections': [...], 'failures', 'seconds', 'report', ...}; "
        "list=True returns [{'name', 'title'}] instead. Ctrl-C raises KeyboardInterrupt: the finished studies' "
        "files stay complete, no temporary file and no report.md.");
}
