#include "comanip/analysis/tune.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <nlopt.hpp>
#include <omp.h>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>

#include "comanip/analysis/roa.hpp"
#include "comanip/integrate/integrate.hpp"
#include "comanip/simulate.hpp"
#include "comanip/model/experiment.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/model/reduced.hpp"
#include "comanip/narm_runs.hpp"

namespace comanip {
namespace {

constexpr double inf = std::numeric_limits<double>::infinity();
constexpr double g_cap = 1e6;  // constraint values are clamped here: finite for NLopt

struct AlgorithmInfo {
  const char* name;
  nlopt::algorithm id;
  bool global, native;
};

const std::vector<AlgorithmInfo>& algorithms() {
  static const std::vector<AlgorithmInfo> a{
      {"direct-l", nlopt::GN_DIRECT_L, true, false}, {"crs2", nlopt::GN_CRS2_LM, true, false},
      {"isres", nlopt::GN_ISRES, true, true},        {"mlsl", nlopt::G_MLSL_LDS, true, false},
      {"bobyqa", nlopt::LN_BOBYQA, false, false},    {"cobyla", nlopt::LN_COBYLA, false, true},
      {"sbplx", nlopt::LN_SBPLX, false, false}};
  return a;
}

const AlgorithmInfo* find_algorithm(const std::string& name) {
  for (const auto& a : algorithms())
    if (name == a.name) return &a;
  return nullptr;
}

double clamp_g(double g) { return std::isfinite(g) ? std::clamp(g, -g_cap, g_cap) : g_cap; }

double logistic(double x) { return x >= 0 ? 1.0 / (1.0 + std::exp(-x)) : std::exp(x) / (1.0 + std::exp(x)); }

struct Scenario {
  double d, d_hat0;
};

/// The Cartesian product of the axes, the first axis slowest: the margin grid (one axis per
/// gain) and the robust grid (true d x d_hat(0)).
std::vector<std::vector<double>> cartesian(const std::vector<std::vector<double>>& axes) {
  std::vector<std::vector<double>> out{{}};
  for (const auto& axis : axes) {
    std::vector<std::vector<double>> next;
    for (const auto& head : out)
      for (double v : axis) {
        next.push_back(head);
        next.back().push_back(v);
      }
    out = std::move(next);
  }
  return out;
}

/// w's peaks, constraints and excursions raised to m's: how every worst case (over realisations,
/// scenarios, margin points) combines them.
void raise_peaks(TuneMeasures& w, const TuneMeasures& m) {
  w.peak_df = std::max(w.peak_df, m.peak_df);
  w.peak_speed = std::max(w.peak_speed, m.peak_speed);
  w.excursions = std::max(w.excursions, m.excursions);
  w.g_force = std::max(w.g_force, m.g_force);
  w.g_speed = std::max(w.g_speed, m.g_speed);
  w.g_certified = std::max(w.g_certified, m.g_certified);
}

}  // namespace

const char* to_string(Gain g) {
  switch (g) {
    case Gain::k_eps1: return "k_eps1";
    case Gain::k_eps2: return "k_eps2";
    case Gain::k_delta: return "k_delta";
    case Gain::k_p: return "k_p";
    case Gain::excitation: return "excitation";
  }
  return "?";
}

Gain gain_from_string(const std::string& s) {
  for (int i = 0; i < n_gains; ++i)
    if (s == to_string(static_cast<Gain>(i))) return static_cast<Gain>(i);
  throw std::invalid_argument(
      fmt::format("unknown gain '{}' (known: k_eps1, k_eps2, k_delta, k_p, excitation)", s));
}

GainValues gains_of(const ModelParams& p) {
  return {p.adapt.k_eps1, p.adapt.k_eps2, p.adapt.k_delta, p.force.k_p1, p.motion.phi_dot.amplitude};
}

ModelParams with_gains(ModelParams p, const GainValues& g) {
  p.adapt.k_eps1 = g[0];
  p.adapt.k_eps2 = g[1];
  p.adapt.k_delta = g[2];
  // k_p scales both arms' force gains and keeps their ratio (k_p2 = k_p1 when they are equal).
  p.force.k_p2 = p.force.k_p1 > 0 ? p.force.k_p2 * (g[3] / p.force.k_p1) : g[3];
  p.force.k_p1 = g[3];
  p.motion.phi_dot.amplitude = g[4];
  return p;
}

GainValues gains_of(const NArmParams& p) {
  if (p.arms.empty()) throw std::invalid_argument("arm: the N-arm model has no [[arm]] tables");
  return {p.arms[0].k_eps, p.arms[0].k_eps, p.adapt.k_delta, p.arms[0].k_p, p.motion.phi_dot.amplitude};
}

NArmParams with_gains(NArmParams p, const GainValues& g) {
  const double scale = p.arms.empty() || !(p.arms[0].k_p > 0) ? 1.0 : g[3] / p.arms[0].k_p;
  for (auto& a : p.arms) {
    a.k_eps = g[0];  // k_eps2 is tied to k_eps1 (TuneSpec::validate)
    a.k_p *= scale;
    a.k_t *= scale;
  }
  p.adapt.k_delta = g[2];
  p.motion.phi_dot.amplitude = g[4];
  return p;
}

NArmTuneSeries tune_series_narm(const NArmParams& p, const IntegratorOptions& opt) {
  p.validate();
  switch (p.arms.size()) {
    case 2: return tune_series_narm_n<2>(p, opt);
    case 3: return tune_series_narm_n<3>(p, opt);
    case 4: return tune_series_narm_n<4>(p, opt);
    case 5: return tune_series_narm_n<5>(p, opt);
    case 6: return tune_series_narm_n<6>(p, opt);
  }
  static_assert(max_arms == 6, "instantiate every N up to max_arms");
  return {};
}

std::vector<std::string> tune_algorithms() {
  std::vector<std::string> v;
  for (const auto& a : algorithms()) v.push_back(a.name);
  return v;
}

bool native_constraints(const std::string& algorithm) {
  const auto* a = find_algorithm(algorithm);
  return a && a->native;
}

int TuneSpec::n_free() const {
  int n = 0;
  for (int i = 0; i < n_gains; ++i) n += free[i] && !(tie_k_eps && i == 1);
  return n;
}

void TuneSpec::validate() const {
  auto known = [] {
    std::string s;
    for (const auto& a : algorithms()) {
      if (!s.empty()) s += ", ";
      s += a.name;
    }
    return s;
  };
  const auto* a = find_algorithm(algorithm);
  if (!a) throw std::invalid_argument(fmt::format("unknown algorithm '{}' (known: {})", algorithm, known()));
  const auto* l = find_algorithm(local);
  if (!l || l->global)
    throw std::invalid_argument(fmt::format("unknown local algorithm '{}' (known: bobyqa, cobyla, sbplx)", local));
  if (max_evals <= 0 || max_evals > 10'000'000)
    throw std::invalid_argument(fmt::format("tune.max_evals must be in 1..10000000, got {}", max_evals));
  if (starts <= 0 || starts > 10000) throw std::invalid_argument(fmt::format("tune.starts must be in 1..10000, got {}", starts));
  if (starts > max_evals)
    throw std::invalid_argument(fmt::format("tune.starts ({}) must not exceed tune.max_evals ({})", starts, max_evals));
  if (starts > 1 && a->global)
    throw std::invalid_argument(fmt::format("tune.starts > 1 needs a local algorithm, got {} with {}", starts, algorithm));
  for (int i = 0; i < n_gains; ++i) {
    const auto& b = bounds[i];
    const char* n = to_string(static_cast<Gain>(i));
    if (!std::isfinite(b.lo) || !std::isfinite(b.hi) || !(b.lo > 0))
      throw std::invalid_argument(fmt::format("bounds of {} must be finite and > 0, got [{}, {}]", n, b.lo, b.hi));
    if (b.lo > b.hi) throw std::invalid_argument(fmt::format("lower bound of {} is above its upper bound: [{}, {}]", n, b.lo, b.hi));
  }
  if (tie_k_eps && !free[0])
    throw std::invalid_argument("tie_k_eps needs k_eps1 free");
  if (n_free() == 0) throw std::invalid_argument("no gain is free to tune");
  auto positive = [](const char* n, double v) {
    if (!std::isfinite(v) || !(v > 0)) throw std::invalid_argument(fmt::format("{} must be finite and > 0, got {}", n, v));
  };
  positive("tune.tol", tol);
  positive("tune.softness", softness);
  positive("tune.max_df", max_df);
  positive("tune.max_speed", max_speed);
  positive("tune.penalty_weight", penalty_weight);
  positive("tune.failure_penalty", failure_penalty);
  positive("tune.xtol_rel", xtol_rel);
  if (objective != "continuous" && objective != "emulation")
    throw std::invalid_argument(fmt::format("unknown objective '{}' (known: continuous, emulation)", objective));
  if (realisations < 1 || realisations > 1000)
    throw std::invalid_argument(fmt::format("tune.realisations must be in 1..1000, got {}", realisations));
  if (!(quantile > 0 && quantile <= 1)) throw std::invalid_argument(fmt::format("tune.quantile must be in (0, 1], got {}", quantile));
  if (!(margin >= 0 && margin < 1)) throw std::invalid_argument(fmt::format("tune.margin must be in [0, 1), got {}", margin));
  if (!(margin_eval >= 0 && margin_eval < 1))
    throw std::invalid_argument(fmt::format("tune.margin_eval must be in [0, 1), got {}", margin_eval));
  if (margin_points < 2 || margin_points > 9)
    throw std::invalid_argument(fmt::format("tune.margin_points must be in 2..9, got {}", margin_points));
  if (!(sensitivity_step > 0 && sensitivity_step < 1))
    throw std::invalid_argument(fmt::format("tune.sensitivity_step must be in (0, 1), got {}", sensitivity_step));
  if (!(std::isfinite(noise_sigma) && noise_sigma >= 0))
    throw std::invalid_argument(fmt::format("tune.noise_sigma must be finite and >= 0, got {}", noise_sigma));
  for (double d : robust_d) positive("tune.robust_d", d);
  for (double r : robust_ratio) positive("tune.robust_ratio", r);
  if (narm) {  // docs/tune.md "N arms": what has no meaning for the N-arm model is refused
    narm->validate();
    auto refuse = [](const std::string& what, const char* why) {
      throw std::invalid_argument(fmt::format("{} has no N-arm meaning ({}; docs/tune.md \"N arms\")", what, why));
    };
    if (objective != "continuous") refuse("tune.objective = " + objective, "the 1 kHz emulation is the two-arm experiment's");
    if (!robust_d.empty() || !robust_ratio.empty())
      refuse("tune.robust_d / tune.robust_ratio", "the grasps r_i and the d_hat_i(0) are the [[arm]] tables'");
    if (margin > 0) refuse(fmt::format("tune.margin = {}", margin), "its grid perturbs k_eps1 and k_eps2 apart");
    if (margin_eval > 0) refuse(fmt::format("tune.margin_eval = {}", margin_eval), "its grid perturbs k_eps1 and k_eps2 apart");
    if (free[static_cast<int>(Gain::k_eps2)] && !tie_k_eps)
      refuse("tune.free: k_eps2 untied", "k_eps1 is every arm's k_eps, k_eps2 follows it");
    for (std::size_t i = 1; i < narm->arms.size(); ++i)
      if (narm->arms[i].k_eps != narm->arms[0].k_eps)
        throw std::invalid_argument(fmt::format("arm[{}].k_eps = {} must equal arm[1].k_eps = {}: tune sets one k_eps for every arm", i + 1,
                                                narm->arms[i].k_eps, narm->arms[0].k_eps));
    if (free[static_cast<int>(Gain::k_p)] && !(narm->arms[0].k_p > 0))
      throw std::invalid_argument("tune.free: k_p scales every arm's gains by k_p / arm[1].k_p, which needs arm[1].k_p > 0");
    if (free[static_cast<int>(Gain::excitation)] && narm->motion.phi_dot.kind != Signal::Kind::sinusoid)
      throw std::invalid_argument("tune.free: excitation needs a sinusoidal motion.phi_dot");
  }
}

void TuneSpec::validate(const ModelParams& base) const {
  validate();
  if (!narm && free[static_cast<int>(Gain::excitation)] && base.motion.phi_dot.kind != Signal::Kind::sinusoid)
    throw std::invalid_argument("tune.free: excitation needs a sinusoidal motion.phi_dot");
}

std::array<bool, n_gains> free_gains(const std::vector<std::string>& names) {
  std::array<bool, n_gains> f{};
  for (const auto& name : names) f[static_cast<int>(gain_from_string(name))] = true;
  return f;
}

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  for (std::string part; std::getline(ss, part, sep);) v.push_back(part);
  return v;
}

double number(const std::string& field, const std::string& text, const std::string& whole) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size())
    throw std::invalid_argument(fmt::format("{}: '{}' is not a number (in '{}')", field, text, whole));
  return v;
}

}  // namespace

std::vector<double> number_list(const std::string& field, const std::string& s) {
  std::vector<double> v;
  for (const auto& part : split(s, ',')) v.push_back(number(field, part, s));
  if (v.empty()) throw std::invalid_argument(fmt::format("{} must be a comma-separated list of numbers, got '{}'", field, s));
  return v;
}

std::pair<Gain, std::vector<double>> gain_assignment(const std::string& field, const std::string& s, std::size_t pieces) {
  const auto eq = s.find('=');
  const std::string form = pieces == 2 ? "GAIN=LO:HI" : "GAIN=LO:HI:N";
  if (eq == std::string::npos) throw std::invalid_argument(fmt::format("{} must be {}, got '{}'", field, form, s));
  const Gain g = gain_from_string(s.substr(0, eq));
  const auto parts = split(s.substr(eq + 1), ':');
  if (parts.size() != pieces) throw std::invalid_argument(fmt::format("{} must be {}, got '{}'", field, form, s));
  std::vector<double> v;
  for (const auto& p : parts) v.push_back(number(field, p, s));
  return {g, v};
}

std::vector<GainValues> tune_grid(const std::vector<std::string>& grid, const GainValues& base, bool tie) {
  std::vector<GainValues> points{base};
  for (const auto& s : grid) {
    const auto [g, v] = gain_assignment("--grid", s, 3);
    const double lo = v[0], hi = v[1], nd = v[2];
    const char* name = to_string(g);
    if (!(lo > 0) || !(hi > 0) || !std::isfinite(lo) || !std::isfinite(hi))
      throw std::invalid_argument(fmt::format("--grid {}: bounds must be finite and > 0, got {}:{}", name, lo, hi));
    if (lo > hi) throw std::invalid_argument(fmt::format("--grid {}: lower bound {} is above upper bound {}", name, lo, hi));
    if (!(nd >= 1) || nd > 100000 || nd != std::floor(nd))
      throw std::invalid_argument(fmt::format("--grid {}: N must be an integer in 1..100000, got {}", name, nd));
    const long n = static_cast<long>(nd);
    if (n == 1 && lo != hi) throw std::invalid_argument(fmt::format("--grid {}: N = 1 needs LO = HI", name));
    std::vector<GainValues> next;
    for (const auto& p : points)
      for (long k = 0; k < n; ++k) {
        GainValues q = p;
        const double e = n == 1 ? 0.0 : static_cast<double>(k) / static_cast<double>(n - 1);
        q[static_cast<int>(g)] = k == n - 1 ? hi : std::pow(10.0, std::log10(lo) + e * (std::log10(hi) - std::log10(lo)));
        if (tie && g == Gain::k_eps1) q[1] = q[0];
        next.push_back(q);
      }
    points = std::move(next);
    if (points.size() > 1000000) throw std::invalid_argument("--grid: more than 1000000 points");
  }
  return points;
}

std::string tune_start_line(const TuneSpec& s, std::size_t sweep_points) {
  if (sweep_points > 0) return fmt::format("comanip tune: sweep of {} gain points\n", sweep_points);
  return fmt::format("comanip tune: {} ({} start(s)), budget {} evaluations, {} free gain(s)\n", s.algorithm, s.starts,
                     s.max_evals, s.n_free());
}

double time_within_for_good(const std::vector<double>& t, const std::vector<double>& rel_err, double tol) {
  if (t.empty()) return inf;
  long last_out = -1;
  for (std::size_t i = 0; i < rel_err.size(); ++i)
    if (!(rel_err[i] <= tol)) last_out = static_cast<long>(i);
  if (last_out < 0) return t.front();
  if (last_out == static_cast<long>(t.size()) - 1) return inf;
  return t[static_cast<std::size_t>(last_out)];
}

long band_excursions(const std::vector<double>& rel_err, double tol) {
  long n = 0;
  bool out = false;
  for (double r : rel_err) {
    const bool o = !(r <= tol);
    n += o && !out;
    out = o;
  }
  return n;
}

double nearest_rank(std::vector<double> v, double q) {
  if (v.empty() || !(q > 0 && q <= 1)) throw std::invalid_argument(fmt::format("nearest_rank: q must be in (0, 1] for a non-empty list, got {}", q));
  std::sort(v.begin(), v.end(), [](double a, double b) { return a < b || (std::isnan(b) && !std::isnan(a)); });
  const auto n = static_cast<double>(v.size());
  const auto k = static_cast<std::size_t>(std::max(1.0, std::ceil(q * n - 1e-9 * n)));  // the rank; q n may round up
  return v[std::min(k, v.size()) - 1];
}

std::vector<std::array<double, 3>> margin_factors(double margin, int points) {
  if (!(margin >= 0 && margin < 1) || points < 2)
    throw std::invalid_argument(fmt::format("margin_factors: margin must be in [0, 1) and points >= 2, got {}, {}", margin, points));
  if (margin == 0) return {{1.0, 1.0, 1.0}};
  std::vector<double> axis;
  for (int k = 0; k < points; ++k) axis.push_back(1.0 - margin + 2.0 * margin * k / (points - 1));
  axis.back() = 1.0 + margin;  // exactly the corner
  std::vector<std::array<double, 3>> f;
  for (const auto& p : cartesian({axis, axis, axis})) f.push_back({p[0], p[1], p[2]});
  return f;
}

GainValues perturbed(const GainValues& g, const std::array<double, 3>& f) {
  GainValues p = g;
  for (int i = 0; i < 3; ++i) p[i] *= f[i];
  return p;
}

double merit_of(const TuneMeasures& m, const TuneSpec& spec, double horizon) {
  double v = m.objective;
  if (!native_constraints(spec.algorithm))
    v += spec.penalty_weight * horizon *
         (std::max(0.0, m.g_force) + std::max(0.0, m.g_speed) + std::max(0.0, m.g_certified));
  return std::isfinite(v) ? v : spec.failure_penalty * horizon * 2 + spec.penalty_weight * horizon * 3 * g_cap;
}

struct TuneEvaluator::Impl {
  ModelParams base;
  Initial initial;
  IntegratorOptions opt;
  TuneSpec spec;
  std::vector<Scenario> scenarios;
  std::vector<double> distances;            // the distinct true d, in first-seen order
  std::vector<std::size_t> distance_of;     // scenario -> index into distances
  std::vector<std::array<double, 3>> factors;  // the margin grid ({1, 1, 1} without a margin)
  bool emulated() const { return spec.objective == "emulation"; }
  int realisations() const { return emulated() ? spec.realisations : 1; }
  bool needs_certified(const ModelParams& p) const {
    return !spec.narm && spec.certified && p.adapt.active(0.0) && !std::isfinite(p.adapt.t_off);
  }
  /// c* for gains g at distance d (0 when none is known or the gains are invalid).
  /// The prover runs for every new k_delta, so it stops at a 1e-3 relative gap:
  /// still a proven lower bound (about 1100 boxes instead of 2900 at 1e-6).
  static constexpr double certified_rel_gap = 1e-3;
  double certified_level(const GainValues& g, double d) const {
    if (spec.narm) return 0.0;  // no certified set for N arms (docs/narm.md section 5)
    try {
      ModelParams p = with_gains(base, g);
      p.plant.d = d;
      p.validate();
      return needs_certified(p) ? certified_set(p, opt.horizon, false, certified_rel_gap).level : 0.0;
    } catch (const std::exception&) {
      return 0.0;  // the scenario run reports the invalid gains
    }
  }
  ExperimentOptions emulation(int r) const {
    ExperimentOptions e;
    e.lowpass = e.noise = e.delay = true;
    e.backlash = spec.play;
    e.noise_sigma = spec.noise_sigma;
    e.seed = spec.noise_seed + static_cast<std::uint64_t>(r);
    return e;
  }
  /// T_2, T_soft, J, IAE, rms eps from a run's output series (m's peaks already set).
  void finish(TuneMeasures& m, const std::vector<double>& ts, const std::vector<double>& rel, double sum_eps2) const {
    const double T = opt.horizon;
    m.t2 = time_within_for_good(ts, rel, spec.tol);
    m.excursions = band_excursions(rel, spec.tol);
    // T_soft: suffix maximum of the smoothed indicator, trapezoid rule.
    const std::size_t n = ts.size();
    std::vector<double> ind(n);
    double run_max = 0;
    for (std::size_t i = n; i-- > 0;) {
      run_max = std::max(run_max, logistic((rel[i] / spec.tol - 1) / spec.softness));
      ind[i] = run_max;
    }
    double soft = 0, iae = 0;
    for (std::size_t i = 1; i < n; ++i) {
      const double h = ts[i] - ts[i - 1];
      soft += 0.5 * h * (ind[i] + ind[i - 1]);
      iae += 0.5 * h * (rel[i] + rel[i - 1]);
    }
    m.soft = soft;
    m.iae = iae / T;
    m.rms_eps = n ? std::sqrt(sum_eps2 / static_cast<double>(n)) : 0;
    const double r_end = n ? rel.back() / spec.tol : 0;
    // Capped below the failure penalty, so a run that fails always ranks below one that does not.
    m.objective = std::min(soft + T * std::log1p(std::max(0.0, r_end - 1)), 0.999 * spec.failure_penalty * T);
    if (!std::isfinite(m.objective)) {
      m.failed = true;
      m.status = "non_finite";
      m.reason = "objective not finite";
      m.objective = spec.failure_penalty * T * 2;
    }
  }
  void fail(TuneMeasures& m, const std::string& status, const std::string& reason, double t_end) const {
    const double T = opt.horizon;
    m.failed = true;
    m.status = status;
    m.reason = reason;
    m.t2 = inf;
    m.soft = T;
    m.objective = spec.failure_penalty * T * (1 + std::clamp((T - t_end) / T, 0.0, 1.0));
  }
  void constraints(TuneMeasures& m, const ModelParams& p, const Initial& ini, double d, double level) const {
    if (!std::isfinite(m.peak_df)) m.peak_df = g_cap * spec.max_df;
    if (!std::isfinite(m.peak_speed)) m.peak_speed = g_cap * spec.max_speed;
    m.g_force = clamp_g(m.peak_df / spec.max_df - 1);
    m.g_speed = clamp_g(m.peak_speed / spec.max_speed - 1);
    if (needs_certified(p) && level > 0)
      m.g_certified = clamp_g(lyapunov(ini.eps1, ini.eps2, 1.0 / ini.d_hat, 1.0 / d, p.adapt.k_delta) / level - 1);
  }
  /// One run of scenario sc at gains g: (39) on stepper `slot`, or emulation realisation r.
  TuneMeasures run_one(const GainValues& g, const Scenario& sc, int slot, double level, int r) const {
    const double T = opt.horizon;
    TuneMeasures m;
    try {
      for (int i = 0; i < n_gains; ++i)
        if (!std::isfinite(g[i]) || !(g[i] > 0))
          throw std::invalid_argument(fmt::format("{} = {} is not a finite positive gain", to_string(static_cast<Gain>(i)), g[i]));
      if (spec.narm) {
        const NArmTuneSeries r = tune_series_narm(with_gains(*spec.narm, g), opt);
        m.peak_df = r.peak_df;
        m.peak_speed = r.peak_speed;
        constraints(m, base, initial, sc.d, 0.0);  // needs_certified is false: g_certified stays -1
        if (r.status != Status::completed) {
          fail(m, to_string(r.status), r.message, r.t_end);
          return m;
        }
        finish(m, r.t, r.rel, r.sum_eps2);
        return m;
      }
      ModelParams p = with_gains(base, g);
      p.plant.d = sc.d;
      p.validate();
      Initial ini = initial;
      ini.d_hat = sc.d_hat0;
      ini.validate();
      std::vector<double> ts, rel;
      ts.reserve(static_cast<std::size_t>(T / opt.dt_out) + 4);
      rel.reserve(ts.capacity());
      double sum_eps2 = 0;
      if (!emulated()) {
        const ReducedModel model(p);
        auto observe = [&](double t, const ReducedModel::State& x) {
          const auto e = model.errors(t, x);
          const auto ft = force_terms(e, p.force, p.variants.force);
          m.peak_df = std::max({m.peak_df, std::abs(ft.df1), std::abs(ft.df2)});
          const double s1 = std::hypot(e.v_o - e.v_omega_hat, p.force.k_p1 * ft.df1);  // ||v_1^r||, (15), (19)
          const double s2 = std::hypot(e.v_o + e.v_omega_hat, p.force.k_p2 * ft.df2);
          m.peak_speed = std::max({m.peak_speed, s1, s2});
          ts.push_back(t);
          rel.push_back(std::abs(1.0 / x[ReducedModel::delta_hat] - sc.d) / sc.d);
          sum_eps2 += 0.5 * (x[0] * x[0] + x[1] * x[1]);
        };
        auto& stepper = *steppers.at(static_cast<std::size_t>(slot));
        const auto res = run(model, stepper, ReducedModel::initial_state(ini), opt, observe);
        constraints(m, p, ini, sc.d, level);
        if (!res.ok()) {
          fail(m, to_string(res.status), res.message, res.t_end);
          return m;
        }
      } else {
        const ExperimentRun e = run_experiment(p, ini, emulation(r), T, opt.dt_out);
        const std::size_t nc = e.columns.size();  // t, eps1, eps2, d_hat, delta_hat, f, ...
        for (std::size_t row = 0; (row + 1) * nc <= e.data.size(); ++row) {
          const double* x = &e.data[row * nc];
          const double t = x[0], df = std::abs(x[5] + p.force.f_d);  // validate_gains' df proxy
          const double v_w = v_omega_hat<double>(x[3], p.motion.phi_dot(t)), v_o = p.motion.v_o(t);  // (17)
          m.peak_df = std::max(m.peak_df, df);
          m.peak_speed = std::max({m.peak_speed, std::hypot(v_o - v_w, p.force.k_p1 * df), std::hypot(v_o + v_w, p.force.k_p2 * df)});
          ts.push_back(t);
          rel.push_back(std::abs(x[3] - sc.d) / sc.d);
          sum_eps2 += 0.5 * (x[1] * x[1] + x[2] * x[2]);
        }
        constraints(m, p, ini, sc.d, level);
        if (e.status != Status::completed) {
          fail(m, to_string(e.status), e.message, e.t_end);
          return m;
        }
      }
      finish(m, ts, rel, sum_eps2);
    } catch (const std::exception& e) {
      fail(m, "invalid", e.what(), 0.0);
      m.g_force = clamp_g(m.peak_df / spec.max_df - 1);
      m.g_speed = clamp_g(m.peak_speed / spec.max_speed - 1);
    }
    return m;
  }
  /// The realisations of one scenario combined: T_2, T_soft, J, IAE, rms eps at the quantile,
  /// peaks, constraints and excursions at their maxima; a failed realisation fails the scenario.
  TuneMeasures combine_realisations(const std::vector<TuneMeasures>& each) const {
    if (each.size() == 1) return each.front();
    TuneMeasures w = each.front();
    std::vector<double> t2, soft, obj, iae, rms;
    for (std::size_t r = 0; r < each.size(); ++r) {
      const auto& m = each[r];
      t2.push_back(m.t2);
      soft.push_back(m.soft);
      obj.push_back(m.objective);
      iae.push_back(m.iae);
      rms.push_back(m.rms_eps);
      raise_peaks(w, m);
      if (m.failed && (!w.failed || r == 0)) {
        w.failed = true;
        w.status = m.status;
        w.reason = fmt::format("realisation {} (seed {}): {}", r, spec.noise_seed + r, m.reason);
      }
    }
    if (w.failed) {
      w.t2 = inf;
      w.soft = *std::max_element(soft.begin(), soft.end());
      w.objective = *std::max_element(obj.begin(), obj.end());
    } else {
      w.t2 = nearest_rank(t2, spec.quantile);
      w.soft = nearest_rank(soft, spec.quantile);
      w.objective = nearest_rank(obj, spec.quantile);
    }
    w.iae = nearest_rank(iae, spec.quantile);
    w.rms_eps = nearest_rank(rms, spec.quantile);
    return w;
  }
  std::vector<std::unique_ptr<CvodeStepper<ReducedModel>>> steppers;  // one per thread
};

TuneEvaluator::TuneEvaluator(const ModelParams& base, const Initial& initial, const IntegratorOptions& opt,
                             const TuneSpec& spec)
    : impl_(std::make_unique<Impl>()) {
  base.validate();
  initial.validate();
  opt.validate();
  spec.validate();
  impl_->base = base;
  impl_->initial = initial;
  impl_->opt = opt;
  impl_->spec = spec;
  impl_->factors = margin_factors(spec.margin, spec.margin_points);
  const std::vector<double> ds = spec.robust_d.empty() ? std::vector<double>{base.plant.d} : spec.robust_d;
  const bool ratios = !spec.robust_ratio.empty();  // else the config's d_hat(0) itself
  if (spec.narm)  // one scenario: the [[arm]] tables' (d = |r_2 - r_1|, d_hat_i(0) per arm)
    impl_->scenarios.push_back({spec.narm->d(), spec.narm->arms[0].d_hat0});
  else
    for (const auto& p : cartesian({ds, ratios ? spec.robust_ratio : std::vector<double>{initial.d_hat}}))
      impl_->scenarios.push_back({p[0], ratios ? p[1] * p[0] : p[1]});
  for (const auto& sc : impl_->scenarios) {
    const auto it = std::find(impl_->distances.begin(), impl_->distances.end(), sc.d);
    impl_->distance_of.push_back(static_cast<std::size_t>(it - impl_->distances.begin()));
    if (it == impl_->distances.end()) impl_->distances.push_back(sc.d);
  }
  const int threads = std::max(1, omp_get_max_threads());
  for (int i = 0; i < threads; ++i) impl_->steppers.push_back(std::make_unique<CvodeStepper<ReducedModel>>(opt));
}

TuneEvaluator::~TuneEvaluator() = default;

std::size_t TuneEvaluator::n_scenarios() const { return impl_->scenarios.size(); }

ExperimentOptions TuneEvaluator::emulation(int r) const { return impl_->emulation(r); }

TuneMeasures TuneEvaluator::evaluate_scenario(const GainValues& g, std::size_t k, int slot) {
  return evaluate_scenario(g, k, slot, impl_->certified_level(g, impl_->scenarios.at(k).d));
}

TuneMeasures TuneEvaluator::evaluate_scenario(const GainValues& g, std::size_t k, int slot, double level) {
  const Impl& s = *impl_;
  std::vector<TuneMeasures> each;
  for (int r = 0; r < s.realisations(); ++r) each.push_back(s.run_one(g, s.scenarios.at(k), slot, level, r));
  return s.combine_realisations(each);
}

TuneMeasures TuneEvaluator::evaluate(const GainValues& g, bool parallel, int slot) {
  const Impl& s = *impl_;
  const std::size_t n = s.scenarios.size(), nd = s.distances.size(), nf = s.factors.size();
  const auto R = static_cast<std::size_t>(s.realisations());
  // Jobs: (margin point j, scenario k, realisation r), r fastest; combined in this order below.
  const std::size_t jobs = nf * n * R;
  std::vector<TuneMeasures> each(jobs);
  std::vector<double> levels(nf * nd);  // c* depends on d and the gains, not on d_hat(0): once per distance
  auto level_job = [&](std::size_t i) { levels[i] = s.certified_level(perturbed(g, s.factors[i / nd]), s.distances[i % nd]); };
  auto run_job = [&](std::size_t i, int sl) {
    const std::size_t j = i / (n * R), k = (i / R) % n;
    each[i] = s.run_one(perturbed(g, s.factors[j]), s.scenarios[k], sl, levels[j * nd + s.distance_of[k]], static_cast<int>(i % R));
  };
  if (parallel && jobs > 1) {
    const int threads = static_cast<int>(s.steppers.size());
#pragma omp parallel num_threads(threads)
    {
#pragma omp for schedule(dynamic, 1)
      for (long i = 0; i < static_cast<long>(levels.size()); ++i) level_job(static_cast<std::size_t>(i));
#pragma omp for schedule(dynamic, 1)
      for (long i = 0; i < static_cast<long>(jobs); ++i) run_job(static_cast<std::size_t>(i), omp_get_thread_num());
    }
  } else {
    for (std::size_t i = 0; i < levels.size(); ++i) level_job(i);
    for (std::size_t i = 0; i < jobs; ++i) run_job(i, slot);
  }
  TuneMeasures w;
  for (std::size_t u = 0; u < nf * n; ++u) {
    const std::size_t j = u / n, k = u % n;
    const TuneMeasures m = s.combine_realisations(
        std::vector<TuneMeasures>(each.begin() + static_cast<long>(u * R), each.begin() + static_cast<long>((u + 1) * R)));
    auto where = [&] {
      std::string p = fmt::format("scenario {} (d = {} m, d_hat(0) = {} m)", k, s.scenarios[k].d, s.scenarios[k].d_hat0);
      if (nf > 1) p += fmt::format(" at gains x ({}, {}, {})", s.factors[j][0], s.factors[j][1], s.factors[j][2]);
      return p;
    };
    if (u == 0) {
      w = m;
      w.reason = w.failed ? fmt::format("{}: {}", where(), w.reason) : "";
      continue;
    }
    w.t2 = std::max(w.t2, m.t2);
    w.soft = std::max(w.soft, m.soft);
    w.objective = std::max(w.objective, m.objective);
    w.iae = std::max(w.iae, m.iae);
    w.rms_eps = std::max(w.rms_eps, m.rms_eps);
    raise_peaks(w, m);
    if (m.failed && !w.failed) {
      w.failed = true;
      w.status = m.status;
      w.reason = fmt::format("{}: {}", where(), m.reason);
    }
  }
  return w;
}

int TuneEvaluator::slots() const { return static_cast<int>(impl_->steppers.size()); }

namespace {

bool is_feasible(const TuneMeasures& m) {
  return !m.failed && m.g_force <= 0 && m.g_speed <= 0 && m.g_certified <= 0;
}

/// Maps the search vector (log10 of the free gains) to all five gains.
struct Layout {
  std::vector<int> free_index;
  GainValues base{};
  bool tie = false;
  GainValues gains(const std::vector<double>& x) const {
    GainValues g = base;
    for (std::size_t j = 0; j < free_index.size(); ++j) g[free_index[j]] = std::pow(10.0, x[j]);
    if (tie) g[1] = g[0];
    return g;
  }
};

/// A uniform double in [0, 1) from a 64-bit engine, the same on every platform.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1p-53; }

/// Shared by the starts of a multi-start: counts and the best feasible J, for progress only.
struct ProgressState {
  std::mutex mutex;
  long done = 0, budget = 0;
  double best = inf;
  const TuneProgress* report = nullptr;
  void add(const TuneEval& e) {
    if (!report || !*report) return;
    std::lock_guard<std::mutex> lock(mutex);
    ++done;
    if (e.feasible) best = std::min(best, e.m.objective);
    (*report)(done, budget, best);
  }
};

struct StartContext {
  TuneEvaluator* evaluator;
  const TuneSpec* spec;
  const Layout* layout;
  double horizon;
  bool parallel_scenarios;
  int slot;
  long budget;  // this start's share of spec.max_evals
  ProgressState* progress;
  const Cancel* cancel;
  std::atomic<bool>* stop;  // shared by the starts: a cancellation stops them all
  std::vector<TuneEval> log;
  std::vector<double> last_x;
  TuneMeasures last;

  const TuneMeasures& at(const std::vector<double>& x) {
    if (!log.empty() && x == last_x) return last;  // objective and constraints at the same point: one run
    if (static_cast<long>(log.size()) >= budget) throw nlopt::forced_stop();
    if (stop->load() || (*cancel && (*cancel)())) {
      stop->store(true);
      throw nlopt::forced_stop();  // NLopt's own stop: optimize() returns at once (tune() then throws Cancelled)
    }
    TuneEval e;
    e.gains = layout->gains(x);
    e.m = evaluator->evaluate(e.gains, parallel_scenarios, slot);
    e.merit = merit_of(e.m, *spec, horizon);
    e.feasible = is_feasible(e.m);
    log.push_back(e);
    progress->add(e);
    last_x = x;
    last = e.m;
    return last;
  }
};

double objective_cb(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* c = static_cast<StartContext*>(data);
  grad.clear();
  const TuneMeasures& m = c->at(x);
  return merit_of(m, *c->spec, c->horizon);
}

template <int Which>
double constraint_cb(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* c = static_cast<StartContext*>(data);
  grad.clear();
  const TuneMeasures& m = c->at(x);
  if constexpr (Which == 0) return m.g_force;
  if constexpr (Which == 1) return m.g_speed;
  return m.g_certified;
}

std::string result_name(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval_reached";
    case nlopt::FTOL_REACHED: return "ftol_reached";
    case nlopt::XTOL_REACHED: return "xtol_reached";
    case nlopt::MAXEVAL_REACHED: return "maxeval_reached";
    case nlopt::MAXTIME_REACHED: return "maxtime_reached";
    default: return fmt::format("nlopt_result_{}", static_cast<int>(r));
  }
}

std::string run_start(StartContext& ctx, const TuneSpec& spec, const std::vector<double>& lo,
                      const std::vector<double>& hi, std::vector<double> x, bool seed_rng) {
  const auto* info = find_algorithm(spec.algorithm);
  const unsigned n = static_cast<unsigned>(x.size());
  try {
    nlopt::opt opt(info->id, n);
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(objective_cb, &ctx);
    opt.set_maxeval(static_cast<int>(std::min<long>(ctx.budget, 1'000'000'000)));
    if (!info->global) {
      opt.set_xtol_rel(spec.xtol_rel);
      std::vector<double> step(n);
      for (unsigned j = 0; j < n; ++j) step[j] = std::max(1e-3, 0.25 * (hi[j] - lo[j]));
      opt.set_initial_step(step);
    }
    if (info->native) {
      opt.add_inequality_constraint(constraint_cb<0>, &ctx, 1e-9);
      opt.add_inequality_constraint(constraint_cb<1>, &ctx, 1e-9);
      if (spec.certified) opt.add_inequality_constraint(constraint_cb<2>, &ctx, 1e-9);
    }
    if (info->id == nlopt::G_MLSL_LDS) {
      nlopt::opt local(find_algorithm(spec.local)->id, n);
      local.set_xtol_rel(1e-3);
      local.set_maxeval(static_cast<int>(std::max<long>(10, ctx.budget / 5)));
      opt.set_local_optimizer(local);
    }
    if (seed_rng) nlopt::srand(static_cast<unsigned long>(spec.seed));
    for (unsigned j = 0; j < n; ++j) x[j] = std::clamp(x[j], lo[j], hi[j]);
    double f = 0;
    return result_name(opt.optimize(x, f));
  } catch (const nlopt::forced_stop&) {
    return "maxeval_reached";
  } catch (const nlopt::roundoff_limited&) {
    return "roundoff_limited";
  } catch (const std::exception& e) {  // NLopt refused the problem or failed (its message, e.g. invalid bounds)
    std::string s = "failed: ";
    s += e.what();
    return s;
  }
}

}  // namespace

TuneResult tune(const ModelParams& base, const Initial& initial, const IntegratorOptions& opt, const TuneSpec& spec,
                const TuneProgress& progress, const Cancel& cancel) {
  spec.validate(base);
  TuneEvaluator evaluator(base, initial, opt, spec);
  Layout layout;
  layout.base = spec.narm ? gains_of(*spec.narm) : gains_of(base);
  layout.tie = spec.tie_k_eps;
  std::vector<double> lo, hi, x0;
  for (int i = 0; i < n_gains; ++i) {
    if (!spec.free[i] || (spec.tie_k_eps && i == 1)) continue;
    layout.free_index.push_back(i);
    lo.push_back(std::log10(spec.bounds[i].lo));
    hi.push_back(std::log10(spec.bounds[i].hi));
    x0.push_back(std::clamp(std::log10(layout.base[i]), lo.back(), hi.back()));
  }
  const long S = spec.starts;
  std::vector<std::vector<double>> starts(static_cast<std::size_t>(S), x0);
  std::mt19937_64 rng(spec.seed);
  for (long s = 1; s < S; ++s)
    for (std::size_t j = 0; j < x0.size(); ++j) starts[s][j] = lo[j] + (hi[j] - lo[j]) * uniform01(rng);
  ProgressState ps;
  ps.budget = spec.max_evals;
  ps.report = &progress;
  std::atomic<bool> stop{false};
  std::vector<StartContext> ctx(static_cast<std::size_t>(S), StartContext{&evaluator, &spec, &layout, opt.horizon, S == 1, 0,
                                                                          0, &ps, &cancel, &stop, {}, {}, {}});
  for (long s = 0; s < S; ++s) ctx[static_cast<std::size_t>(s)].budget = spec.max_evals / S + (s < spec.max_evals % S);
  std::vector<std::string> reasons(static_cast<std::size_t>(S));
  if (S == 1) {
    reasons[0] = run_start(ctx[0], spec, lo, hi, starts[0], true);
  } else {
    const int threads = evaluator.slots();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (long s = 0; s < S; ++s) {
      auto& c = ctx[static_cast<std::size_t>(s)];
      c.slot = omp_get_thread_num();
      reasons[static_cast<std::size_t>(s)] = run_start(c, spec, lo, hi, starts[static_cast<std::size_t>(s)], false);
    }
  }
  if (stop.load()) throw Cancelled();
  TuneResult res;
  res.stop_reasons = reasons;
  long index = 0;
  for (long s = 0; s < S; ++s)
    for (auto& e : ctx[static_cast<std::size_t>(s)].log) {
      e.index = index++;
      e.start = s;
      res.evals.push_back(e);
    }
  const TuneEval* best = nullptr;
  for (const auto& e : res.evals)
    if (e.feasible && (!best || e.m.objective < best->m.objective)) best = &e;
  res.found_feasible = best != nullptr;
  if (!best)
    for (const auto& e : res.evals)
      if (!best || e.merit < best->merit) best = &e;
  if (best) res.best = *best;
  return res;
}

std::vector<TuneEval> evaluate_all(const ModelParams& base, const Initial& initial, const IntegratorOptions& opt,
                                   const TuneSpec& spec, const std::vector<GainValues>& points, const Cancel& cancel) {
  TuneEvaluator evaluator(base, initial, opt, spec);
  std::vector<TuneEval> out(points.size());
  const int threads = evaluator.slots();
  std::atomic<bool> stop{false};
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long i = 0; i < static_cast<long>(points.size()); ++i) {
    if (stop.load() || (cancel && cancel())) {
      stop.store(true);
      continue;
    }
    TuneEval& e = out[static_cast<std::size_t>(i)];
    e.index = i;
    e.gains = points[static_cast<std::size_t>(i)];
    e.m = evaluator.evaluate(e.gains, false, omp_get_thread_num());
    e.merit = merit_of(e.m, spec, opt.horizon);
    e.feasible = is_feasible(e.m);
  }
  if (stop.load()) throw Cancelled();
  return out;
}

TuneResult tune_sweep(const ModelParams& base, const Initial& initial, const IntegratorOptions& opt,
                      const TuneSpec& spec, const std::vector<GainValues>& points, const Cancel& cancel) {
  spec.validate(base);
  TuneResult res;
  res.evals = evaluate_all(base, initial, opt, spec, points, cancel);
  for (const auto& e : res.evals)
    if (e.feasible && (!res.found_feasible || e.m.objective < res.best.m.objective)) {
      res.best = e;
      res.found_feasible = true;
    }
  if (!res.found_feasible)
    for (const auto& e : res.evals)
      if (&e == &res.evals.front() || e.merit < res.best.merit) res.best = e;
  res.stop_reasons = {"sweep"};
  return res;
}

GainMargin gain_margin(const ModelParams& base, const Initial& initial, const IntegratorOptions& opt,
                       const TuneSpec& spec0, const GainValues& g, const Cancel& cancel) {
  TuneSpec spec = spec0;
  spec.margin = 0;  // each point is one nominal tuning measure
  spec.validate();
  const auto factors = margin_factors(spec.margin_eval, spec.margin_points);
  std::vector<GainValues> pts{g};
  for (const auto& f : factors) pts.push_back(perturbed(g, f));
  const double h = spec.sensitivity_step;
  for (int i = 0; i < 3; ++i)
    for (double sgn : {1.0, -1.0}) {
      std::array<double, 3> f{1.0, 1.0, 1.0};
      f[i] = 1.0 + sgn * h;
      pts.push_back(perturbed(g, f));
    }
  const auto ev = evaluate_all(base, initial, opt, spec, pts, cancel);
  GainMargin r;
  r.margin = spec.margin_eval;
  r.t2 = ev[0].m.t2;
  r.points = static_cast<long>(factors.size());
  r.t2_worst = -inf;
  r.objective_worst = -inf;
  for (std::size_t j = 0; j < factors.size(); ++j) {
    const auto& m = ev[1 + j].m;
    r.failed += m.failed;
    r.objective_worst = std::max(r.objective_worst, m.objective);
    if (m.t2 > r.t2_worst) {
      r.t2_worst = m.t2;
      r.worst = ev[1 + j].gains;
    }
  }
  const std::size_t s0 = 1 + factors.size();
  for (std::size_t i = 0; i < 3; ++i) r.sensitivity[i] = (ev[s0 + 2 * i].m.t2 - ev[s0 + 2 * i + 1].m.t2) / (2 * h);
  return r;
}

std::vector<std::size_t> pareto_front(const std::vector<TuneEval>& evals) {
  std::vector<std::size_t> cand;
  for (std::size_t i = 0; i < evals.size(); ++i) {
    const auto& m = evals[i].m;
    if (!m.failed && std::isfinite(m.t2) && m.g_speed <= 0 && m.g_certified <= 0) cand.push_back(i);
  }
  std::stable_sort(cand.begin(), cand.end(), [&](std::size_t a, std::size_t b) {
    if (evals[a].m.t2 != evals[b].m.t2) return evals[a].m.t2 < evals[b].m.t2;
    return evals[a].m.peak_df < evals[b].m.peak_df;
  });
  std::vector<std::size_t> front;
  double best_df = inf;
  for (std::size_t i : cand)
    if (evals[i].m.peak_df < best_df) {
      front.push_back(i);
      best_df = evals[i].m.peak_df;
    }
  return front;
}

std::vector<TuneCheck> validate_gains(const Config& c0, const GainValues& g, double tol) {
  Config c = c0;
  c.params = with_gains(c0.params, g);
  c.validate();
  const double d = c.params.plant.d;
  std::vector<TuneCheck> out;
  for (ModelKind kind : {ModelKind::reduced, ModelKind::full}) {
    c.model = kind;
    const Simulation s = simulate(c);
    TuneCheck k;
    k.model = to_string(kind);
    k.status = to_string(s.status);
    const std::size_t it = s.table.column("t"), id = s.table.column("d_hat"), i1 = s.table.column("df1"),
                      i2 = s.table.column("df2");
    std::vector<double> ts, rel;
    for (std::size_t r = 0; r < s.table.rows(); ++r) {
      ts.push_back(s.table.at(r, it));
      rel.push_back(std::abs(s.table.at(r, id) - d) / d);
      k.peak_df = std::max({k.peak_df, std::abs(s.table.at(r, i1)), std::abs(s.table.at(r, i2))});
      k.d_hat_end = s.table.at(r, id);
    }
    k.t2 = s.status == Status::completed ? time_within_for_good(ts, rel, tol) : inf;
    out.push_back(k);
  }
  ExperimentOptions eo;
  eo.lowpass = eo.noise = eo.delay = true;
  const ExperimentRun e = run_experiment(c.params, c.initial, eo, c.integrator.horizon, c.integrator.dt_out);
  TuneCheck k;
  k.model = "experiment";
  k.status = to_string(e.status);
  const std::size_t nc = e.columns.size(), id = 3, iff = 5;
  std::vector<double> ts, rel;
  for (std::size_t r = 0; r * nc < e.data.size(); ++r) {
    ts.push_back(e.data[r * nc]);
    rel.push_back(std::abs(e.data[r * nc + id] - d) / d);
    k.peak_df = std::max(k.peak_df, std::abs(e.data[r * nc + iff] + c.params.force.f_d));
    k.d_hat_end = e.data[r * nc + id];
  }
  k.t2 = e.status == Status::completed ? time_within_for_good(ts, rel, tol) : inf;
  out.push_back(k);
  return out;
}

}  // namespace comanip
