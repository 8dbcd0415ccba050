#include "comanip/analysis/roa.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <mutex>
#include <nlopt.hpp>
#include <numbers>
#include <omp.h>
#include <optional>
#include <stdexcept>

#include "comanip/model/reduced_lanes.hpp"
#include "comanip/integrate/integrate.hpp"
#include "comanip/integrate/lane_outcome.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/model/reduced.hpp"
#include "comanip/model/roa_terms.hpp"
#include "comanip/verify/prover.hpp"

namespace comanip {
namespace {

constexpr double half_pi = std::numbers::pi / 2;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

/// The reduced model with one more, terminal event: entering {V_w < c*}.
struct RoaModel : ReducedModel {
  static constexpr int n_events = 5;
  static constexpr std::array<const char*, n_events> event_names{"cos_eps1_zero", "cos_eps2_zero", "delta_hat_zero",
                                                                  "force_zero", "certified_set"};
  double level = -1;  ///< c*; negative: no certified event
  bool ideal_sensing = false;

  RoaModel(const ModelParams& p, double c, bool ideal) : ReducedModel(p), level(c), ideal_sensing(ideal) {}

  void events(double t, const State& x, std::array<double, n_events>& g) const {
    std::array<double, ReducedModel::n_events> base{};
    ReducedModel::events(t, x, base);
    std::copy(base.begin(), base.end(), g.begin());
    if (ideal_sensing) g[3] = 1.0;
    g[4] = level_event(x[eps1], x[eps2], x[delta_hat], 1.0 / p.plant.d, p.adapt.k_delta, level,
                       level > 0 && p.adapt.active(t));
  }
  static Status event_status(const std::array<bool, n_events>& fired) {
    if (fired[4]) return Status::target_reached;
    const std::array<bool, 4> base{fired[0], fired[1], fired[2], fired[3]};
    return ClosedLoopEvents::singular(base) ? Status::singular_set : Status::domain_exit;
  }
};

/// Range of a signal over [t0, t1], by dense sampling (exact for constant and step).
Range signal_range(const Signal& s, double t0, double t1) {
  Range r{s(t0), s(t0)};
  const int n = 20000;
  for (int i = 1; i <= n; ++i) {
    const double v = s(t0 + (t1 - t0) * i / n);
    r.lo = std::min(r.lo, v);
    r.hi = std::max(r.hi, v);
  }
  if (s.kind == Signal::Kind::sinusoid && s.omega * (t1 - t0) >= 2 * std::numbers::pi) {
    r.lo = s.value - std::abs(s.amplitude);
    r.hi = s.value + std::abs(s.amplitude);
  }
  return r;
}

/// delta_hat on the f = 0 set for given (eps1, eps2, v_o, phi_dot): solves
/// (s2 - s1) v_o + (s1 + s2) phi_dot / (2 delta_hat) = f^d (k_p1 c1 + k_p2 c2); NaN if none > 0.
double delta_hat_on_zero_force(double s1, double c1, double s2, double c2, double v_o, double w, const ForceControl& fc) {
  const auto [num, rhs] = zero_force(Trig<double>{c1, s1, c2, s2}, v_o, w, fc);
  if (rhs == 0 || num == 0) return nan;
  const double dh = num / rhs;
  return dh > 0 ? dh : nan;
}

double delta_hat_on_zero_force(double e1, double e2, double v_o, double w, const ForceControl& fc) {
  return delta_hat_on_zero_force(std::sin(e1), std::cos(e1), std::sin(e2), std::cos(e2), v_o, w, fc);
}

}  // namespace

const char* to_string(Fate f) {
  switch (f) {
    case Fate::converged: return "converged";
    case Fate::certified: return "certified";
    case Fate::singular: return "singular";
    case Fate::domain_exit: return "domain_exit";
    case Fate::failure: return "failure";
    case Fate::undecided: return "undecided";
  }
  return "?";
}

long RoaSpec::size() const { return sampler == Sampler::grid ? grid[0] * grid[1] * grid[2] : n; }

void RoaSpec::validate() const {
  auto range = [](const char* name, const Range& r) {
    if (!std::isfinite(r.lo) || !std::isfinite(r.hi))
      throw std::invalid_argument(fmt::format("{} range must be finite, got [{}, {}]", name, r.lo, r.hi));
    if (r.lo > r.hi) throw std::invalid_argument(fmt::format("{} range is reversed: [{}, {}]", name, r.lo, r.hi));
  };
  range("roa.eps1", eps1);
  range("roa.eps2", eps2);
  range("roa.d_hat", d_hat);
  if (d_hat.lo <= 0) throw std::invalid_argument(fmt::format("roa.d_hat range must be > 0, got [{}, {}]", d_hat.lo, d_hat.hi));
  if (sampler == Sampler::grid) {
    for (long g : grid)
      if (g <= 0 || g > 100000) throw std::invalid_argument(fmt::format("roa.grid sizes must be in 1..100000, got {}", g));
  } else if (n <= 0 || n > (1L << 40)) {
    throw std::invalid_argument(fmt::format("roa.samples must be in 1..2^40, got {}", n));
  }
  if (!(tol_eps > 0) || !std::isfinite(tol_eps))
    throw std::invalid_argument(fmt::format("roa.tol_eps must be finite and > 0, got {}", tol_eps));
  if (!(tol_d > 0) || !std::isfinite(tol_d))
    throw std::invalid_argument(fmt::format("roa.tol_d must be finite and > 0, got {}", tol_d));
}

bool condition_43(double eps1, double eps2, double delta_hat, double delta) {
  const double e = delta_hat - delta;
  return eps1 * eps1 + eps2 * eps2 + e * e < half_pi * half_pi;
}

bool CertifiedSet::contains(double eps1, double eps2, double delta_hat, const ModelParams& p) const {
  return lyapunov(eps1, eps2, delta_hat, 1.0 / p.plant.d, p.adapt.k_delta) < level;
}

namespace {

CertifiedSet compute_certified_set(const ModelParams& p, double horizon, bool ideal_sensing, double rel_gap) {
  CertifiedSet c;
  c.ideal_sensing = ideal_sensing;
  const double delta = 1.0 / p.plant.d, kd = p.adapt.k_delta;
  c.level_eps = half_pi * half_pi / 2;
  c.level_delta = delta * delta / (2 * kd);
  c.level_force = std::numeric_limits<double>::infinity();
  const double t0 = std::max(0.0, p.adapt.t_on), t1 = std::min(horizon, p.adapt.t_off);
  const Range vo = signal_range(p.motion.v_o, t0, t1), w = signal_range(p.motion.phi_dot, t0, t1);
  auto vw = [&](double e1, double e2, double dh) { return lyapunov(e1, e2, dh, delta, kd); };
  // Coarse grid over (eps1, eps2) x (v_o, phi_dot) values; delta_hat from the closed form.
  // A signal's range that is one value (a constant signal) is one grid value: its other
  // nm - 1 would repeat the same values, which never beat the minimum (strictly less).
  const int ne = 401, nm = 9, na = vo.lo == vo.hi ? 1 : nm, nb = w.lo == w.hi ? 1 : nm;
  std::vector<double> es(ne), sn(ne), cs(ne);
  for (int i = 0; i < ne; ++i) {
    es[i] = -half_pi + std::numbers::pi * (i + 0.5) / ne;
    sn[i] = std::sin(es[i]);
    cs[i] = std::cos(es[i]);
  }
  struct Best { double v, e1, e2, vo, w; } best{std::numeric_limits<double>::infinity(), 0, 0, 0, 0};
  for (int a = 0; a < na; ++a) {
    const double v_o = vo.lo + (vo.hi - vo.lo) * a / (nm - 1);
    for (int b = 0; b < nb; ++b) {
      const double wv = w.lo + (w.hi - w.lo) * b / (nm - 1);
      for (int i = 0; i < ne; ++i) {
        for (int j = 0; j < ne; ++j) {
          const double dh = delta_hat_on_zero_force(sn[i], cs[i], sn[j], cs[j], v_o, wv, p.force);
          if (std::isnan(dh)) continue;
          const double v = vw(es[i], es[j], dh);
          if (v < best.v) best = {v, es[i], es[j], v_o, wv};
        }
      }
    }
  }
  c.refine = ideal_sensing ? "none: ideal sensing" : "none: the f = 0 set is empty";
  if (std::isfinite(best.v) && !ideal_sensing) {
    // Local refinement over (eps1, eps2, v_o, phi_dot) within their bounds.
    nlopt::opt opt(nlopt::LN_BOBYQA, 4);
    opt.set_lower_bounds({-half_pi, -half_pi, vo.lo, w.lo});
    opt.set_upper_bounds({half_pi, half_pi, vo.hi, w.hi});
    auto f = [](const std::vector<double>& x, std::vector<double>&, void* data) {
      const auto* ctx = static_cast<std::pair<const ModelParams*, double>*>(data);
      const ModelParams& pp = *ctx->first;
      const double dh = delta_hat_on_zero_force(x[0], x[1], x[2], x[3], pp.force);
      if (std::isnan(dh)) return 1e6;
      return lyapunov(x[0], x[1], dh, 1.0 / pp.plant.d, pp.adapt.k_delta);
    };
    std::pair<const ModelParams*, double> ctx{&p, 0.0};
    opt.set_min_objective(f, &ctx);
    opt.set_xtol_rel(1e-10);
    opt.set_maxeval(2000);
    std::vector<double> x{best.e1, best.e2, best.vo, best.w};
    double v = best.v;
    try {
      std::string name = nlopt_result_to_string(static_cast<nlopt_result>(opt.optimize(x, v)));
      for (char& ch : name) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      c.refine = "nlopt ";
      c.refine += name;
    } catch (const std::exception& e) {
      v = best.v;  // keep the grid minimum: refinement only ever lowers it
      x = {best.e1, best.e2, best.vo, best.w};
      c.refine = "grid only: ";
      c.refine += e.what();
    }
    if (v > best.v) {
      v = best.v;
      x = {best.e1, best.e2, best.vo, best.w};
    }
    c.level_force = v;
    c.witness = {x[0], x[1], delta_hat_on_zero_force(x[0], x[1], x[2], x[3], p.force)};
    best = {v, x[0], x[1], x[2], x[3]};
  }
  if (!p.adapt.enabled || std::isfinite(p.adapt.t_off)) {  // V_w decreases only while adapting
    c.method = "none: no adaptation without end";
    return c;
  }
  verify::LevelProblem problem;
  try {
    problem = verify::level_problem(p, horizon, ideal_sensing);
  } catch (const std::invalid_argument& e) {
    c.method = std::string("none: ") + e.what();
    return c;
  }
  verify::ProverOptions po;
  po.rel_gap = rel_gap;
  if (std::isfinite(best.v)) {
    po.hint = {best.e1, best.e2, best.vo, best.w};
    po.has_hint = true;
  }
  auto proof = std::make_shared<verify::LevelProof>(verify::prove_level(problem, po));
  c.level = std::max(0.0, proof->c_lo);
  c.upper = proof->c_hi;
  c.gap = proof->gap;
  c.boxes = proof->boxes;
  c.binding = proof->binding;
  c.method = "interval branch and bound (" + proof->arithmetic + ")";
  c.proof = std::move(proof);
  return c;
}

/// Everything compute_certified_set() reads, as numbers; empty for a custom signal.
std::vector<double> certified_key(const ModelParams& p, double horizon, bool ideal_sensing, double rel_gap) {
  std::vector<double> k{p.plant.d, p.adapt.k_delta, p.force.k_p1, p.force.k_p2, p.force.f_d, p.adapt.t_on,
                        p.adapt.t_off, double(p.adapt.enabled), horizon, double(ideal_sensing), rel_gap};
  for (const Signal* s : {&p.motion.v_o, &p.motion.phi_dot}) {
    if (s->kind == Signal::Kind::custom) return {};
    k.insert(k.end(), {double(static_cast<int>(s->kind)), s->value, s->amplitude, s->omega, s->phase, s->t_step});
  }
  return k;
}

}  // namespace

CertifiedSet certified_set(const ModelParams& p, double horizon, bool ideal_sensing, double rel_gap) {
  // The same parameters give the same set: tune asks again for every gain vector
  // that keeps d, k_delta, k_p, f^d and the motion (c* does not depend on k_eps).
  static std::mutex mutex;
  static std::vector<std::pair<std::vector<double>, CertifiedSet>> memo;  // the last 64, oldest first
  const std::vector<double> key = certified_key(p, horizon, ideal_sensing, rel_gap);
  if (!key.empty()) {
    const std::lock_guard<std::mutex> lock(mutex);
    for (const auto& [k, c] : memo)
      if (k == key) return c;
  }
  CertifiedSet c = compute_certified_set(p, horizon, ideal_sensing, rel_gap);
  if (!key.empty()) {
    const std::lock_guard<std::mutex> lock(mutex);
    if (memo.size() >= 64) memo.erase(memo.begin());
    memo.emplace_back(key, c);
  }
  return c;
}

IntegratorOptions sweep_options(IntegratorOptions opt, Backend b) {
  if (b != Backend::cvode) opt.dt_out = opt.horizon;
  return opt;
}

struct RoaClassifier::Impl {
  ModelParams p;
  IntegratorOptions opt;
  RoaSpec spec;
  CertifiedSet cert;
  RoaModel model;
  std::optional<CvodeStepper<RoaModel>> cvode;
  std::optional<Dopri5Stepper<RoaModel>> odeint;
  std::optional<Dop853Stepper<RoaModel>> dop853;
  Impl(const ModelParams& pp, const IntegratorOptions& o, const RoaSpec& s, const CertifiedSet& c)
      : p(pp), opt(sweep_options(o, s.backend)), spec(s), cert(c),
        model(pp, s.stop_certified ? c.level : -1.0, s.ideal_sensing) {
    if (s.backend == Backend::cvode) cvode.emplace(opt);
    else if (s.backend == Backend::dop853) dop853.emplace(opt);
    else odeint.emplace(opt);
  }
};

RoaClassifier::RoaClassifier(const ModelParams& p, const IntegratorOptions& opt, const RoaSpec& spec,
                             const CertifiedSet& cert)
    : impl_(new Impl(p, opt, spec, cert)) {}
RoaClassifier::~RoaClassifier() { delete impl_; }

namespace {

/// One row along its trajectory: the start's sets, the peaks and the last time
/// outside the tolerances (model/roa_terms.hpp's roa_peaks, roa_band) at the
/// points observed (the start, the output grid, the end) and, with the explicit
/// Runge-Kutta backends, along every accepted step (step(): monitor_step,
/// explicit_rk.hpp; the lanes do the same per lane, LaneOutcome::peak), then the
/// fate from how the run ended. Shared by the scalar backends and the lanes.
struct RowRecorder {
  const ModelParams* p;
  const RoaSpec* spec;
  const RoaModel* model;
  RoaRow row;
  RowRecorder(const ModelParams& pp, const RoaSpec& s, const RoaModel& m) : p(&pp), spec(&s), model(&m) {}

  double last_out = 0;       // last time outside the tolerances (a sample's, a step end's or a located entry)
  double peak_speed_sq = 0;  // the largest ||v_i^r||^2 (one square root in finish())
  bool inside = false;

  /// True when the start's fate is known without integrating (inside the certified set).
  bool begin(long index, double eps1, double eps2, double d_hat, const CertifiedSet& cert) {
    row = RoaRow{};
    row.index = index;
    row.eps1 = eps1;
    row.eps2 = eps2;
    row.d_hat = d_hat;
    row.in_43 = condition_43(eps1, eps2, 1.0 / d_hat, 1.0 / p->plant.d);
    row.in_certified = cert.contains(eps1, eps2, 1.0 / d_hat, *p);
    row.t_converge = nan;
    last_out = 0;
    peak_speed_sq = 0;
    inside = false;
    if (row.in_certified && spec->stop_certified && p->adapt.active(0.0)) {
      row.fate = Fate::certified;
      return true;
    }
    return false;
  }

  void observe(double t, const ReducedModel::State& x) {
    const auto e = model->errors(t, x);
    observe(t, x[0], x[1], x[2], trig(e), e);
  }

  /// The same with the trigonometry and the motion at t already known (the lanes give them).
  void observe(double t, double eps1, double eps2, double delta_hat, const Trig<double>& tr, const Errors<double>& e) {
    const RoaPeaks<double> q = roa_peaks(force_terms(tr, e, p->force), e, p->force);
    row.peak_df = std::max(row.peak_df, q.df);
    peak_speed_sq = std::max(peak_speed_sq, q.speed_sq);
    inside = band(eps1, eps2, delta_hat) <= 0;
    if (!inside) last_out = t;
  }

  double band(double eps1, double eps2, double delta_hat) const {
    return roa_band(eps1, eps2, delta_hat, spec->tol_eps, spec->tol_d, p->plant.d);
  }

  /// The peaks' quantities at (t, x) (t: the time the right-hand side takes there).
  void quantities(double t, const ReducedModel::State& x, double* q) const {
    const auto e = model->errors(t, x);
    const RoaPeaks<double> r = roa_peaks(force_terms(trig(e), e, p->force), e, p->force);
    q[0] = r.df;
    q[1] = r.speed_sq;
  }

  /// One accepted step [t_old, t_new] of stepper s (RkStepper::on_step): the peaks
  /// and the band entry along it (monitor_step, explicit_rk.hpp), as the lanes' runner
  /// does per lane.
  template <class Stepper>
  void step(Stepper& s, double t_old, double t_new) {
    double pk[2] = {row.peak_df, peak_speed_sq};
    monitor_step<2>(
        s, t_old, t_new, [&](double t, const ReducedModel::State& x, double* q) { quantities(t, x, q); },
        [&](const ReducedModel::State& x) { return band(x[0], x[1], x[2]); }, pk, last_out);
    row.peak_df = pk[0];
    peak_speed_sq = pk[1];
  }

  void finish(Status status, double t_end, const std::string& message) {
    row.peak_speed = std::sqrt(peak_speed_sq);
    finish_row(row, status, t_end, inside, last_out, message);
  }

  /// The lanes' outcome as run() would have reported it (status, message;
  /// integrate/lane_outcome.hpp), with the peaks and band entry of its steps.
  void finish(const batch::Outcome& o, long max_steps) {
    row.peak_df = std::max(row.peak_df, o.peak[0]);
    peak_speed_sq = std::max(peak_speed_sq, o.peak[1]);
    last_out = std::max(last_out, o.last_out);
    const LaneEnd e = lane_end<RoaModel>(o, max_steps);
    finish(e.status, o.t_end, e.message);
  }
};

}  // namespace

void finish_row(RoaRow& row, Status status, double t_end, bool inside, double last_out, const std::string& message) {
  row.t_end = t_end;
  switch (status) {
    case Status::completed:
      row.fate = inside ? Fate::converged : Fate::undecided;
      if (inside) row.t_converge = last_out;
      break;
    case Status::target_reached: row.fate = Fate::certified; break;
    case Status::singular_set: row.fate = Fate::singular; break;
    case Status::domain_exit: row.fate = Fate::domain_exit; break;
    default: row.fate = Fate::failure; break;
  }
  if (row.fate != Fate::converged && row.fate != Fate::certified) row.reason = message;
}

RoaRow RoaClassifier::classify(long index, double eps1, double eps2, double d_hat) {
  Impl& m = *impl_;
  RowRecorder rec(m.p, m.spec, m.model);
  if (rec.begin(index, eps1, eps2, d_hat, m.cert)) return rec.row;
  auto observe = [&](double t, const ReducedModel::State& x) { rec.observe(t, x); };
  const auto x0 = ReducedModel::initial_state({eps1, eps2, d_hat, 0.0});
  auto by_steps = [&](auto& stepper) {
    stepper.on_step([&](double t_old, double t_new) { rec.step(stepper, t_old, t_new); });
    auto r = run(m.model, stepper, x0, m.opt, observe);
    stepper.on_step({});
    return r;
  };
  const auto r = m.cvode    ? run(m.model, *m.cvode, x0, m.opt, observe)
                 : m.dop853 ? by_steps(*m.dop853)
                            : by_steps(*m.odeint);
  rec.finish(r.status, r.t_end, r.message);
  return rec.row;
}

void RoaSummary::add(const RoaRow& r) {
  ++total;
  ++by_fate[static_cast<int>(r.fate)];
  const bool ok = r.fate == Fate::converged || r.fate == Fate::certified;
  converged += ok;
  in_43 += r.in_43;
  in_43_converged += r.in_43 && ok;
  in_certified += r.in_certified;
  in_certified_converged += r.in_certified && ok;
  const bool failed = r.fate == Fate::singular || r.fate == Fate::domain_exit || r.fate == Fate::failure;
  in_43_failed += r.in_43 && failed;
  if (r.in_43 && failed && counterexamples.size() < 100) counterexamples.push_back(r);
}

std::array<double, 3> roa_point(const RoaSpec& spec, const SamplePoints& pts, long i) {
  const auto u = pts(i);
  auto lerp = [](const Range& r, double v) { return r.lo + (r.hi - r.lo) * v; };
  return {lerp(spec.eps1, u[0]), lerp(spec.eps2, u[1]), lerp(spec.d_hat, u[2])};
}

namespace {
const RoaSpec& validated(const RoaSpec& spec, const ModelParams& p, const IntegratorOptions& opt) {
  spec.validate();
  p.validate();
  opt.validate();
  return spec;
}
}  // namespace

RoaSweep::RoaSweep(const ModelParams& p, const IntegratorOptions& opt, const RoaSpec& spec)
    : p_(p),
      opt_(opt),
      spec_(validated(spec, p, opt)),
      cert_(certified_set(p, opt.horizon, spec.ideal_sensing)),
      points_(spec.sampler, spec.grid, spec.n, spec.seed) {
  if (spec.lanes && spec.backend != Backend::cvode) {
    lanes_ = batch_problem(p, sweep_options(opt, spec.backend), spec.backend, spec.stop_certified ? cert_.level : -1.0,
                           spec.ideal_sensing);
    if (lanes_) {  // the peaks and band entry per step (model/roa_terms.hpp)
      lanes_->monitor = true;
      lanes_->tol_eps = spec.tol_eps;
      lanes_->tol_d = spec.tol_d;
      lanes_->d = p.plant.d;
    }
  }
  const int threads = std::max(1, omp_get_max_threads());
  for (int i = 0; i < threads; ++i) workers_.push_back(std::make_unique<RoaClassifier>(p, opt, spec_, cert_));
}

void RoaSweep::run_lanes(long start, long n, std::vector<RoaRow>& rows) const {
  // Every thread runs the lanes on one shared queue of the chunk's samples (no
  // blocks, so no thread waits for another's slow block); a sample's row depends
  // on its start only, whichever thread and lane run it.
  const RoaModel model(p_, spec_.stop_certified ? cert_.level : -1.0, spec_.ideal_sensing);
  struct Queue {
    const RoaSweep* sweep;
    long start, n;
    std::vector<RowRecorder> recs;
    std::atomic<long> next{0};
  } q{this, start, n, std::vector<RowRecorder>(static_cast<std::size_t>(n), RowRecorder(p_, spec_, model)), {}};
  auto next = [](void* ctx, double* x0) -> long {
    auto* q = static_cast<Queue*>(ctx);
    for (long k; (k = q->next.fetch_add(1)) < q->n;) {
      const auto x = roa_point(q->sweep->spec_, q->sweep->points_, q->start + k);
      if (q->recs[static_cast<std::size_t>(k)].begin(q->start + k, x[0], x[1], x[2], q->sweep->cert_)) continue;
      const auto s = ReducedModel::initial_state({x[0], x[1], x[2], 0.0});
      std::copy(s.data(), s.data() + 4, x0);
      return k;
    }
    return -1;
  };
  auto observe = [](void* ctx, long k, double t, const double* x, const double* aux) {
    // aux: the lanes' cos, sin of eps1, eps2 and v_o^d, phi_dot^d at t (batch.hpp)
    const Trig<double> tr{aux[0], aux[1], aux[2], aux[3]};
    const Errors<double> e{x[0], x[1], 0.5 * aux[5] / x[2], aux[4]};  // as ReducedModel::errors
    static_cast<Queue*>(ctx)->recs[static_cast<std::size_t>(k)].observe(t, x[0], x[1], x[2], tr, e);
  };
  auto done = [](void* ctx, long k, const batch::Outcome& o) {
    auto* q = static_cast<Queue*>(ctx);
    q->recs[static_cast<std::size_t>(k)].finish(o, q->sweep->opt_.max_steps);
  };
  const int threads = static_cast<int>(std::min<long>(static_cast<long>(workers_.size()), std::max(1L, n / 64)));
#pragma omp parallel num_threads(threads)
  batch::integrate(*lanes_, &q, next, observe, done);
  for (long k = 0; k < n; ++k) rows[static_cast<std::size_t>(k)] = q.recs[static_cast<std::size_t>(k)].row;
}

std::vector<RoaRow> RoaSweep::run_chunk(long start, long n) {
  n = std::max(0L, std::min(n, size() - start));
  std::vector<RoaRow> rows(static_cast<std::size_t>(n));
  if (lanes_) {
    run_lanes(start, n, rows);
    return rows;
  }
  const int threads = static_cast<int>(workers_.size());
#pragma omp parallel for schedule(dynamic, 4) num_threads(threads)
  for (long k = 0; k < n; ++k) {
    const auto x = roa_point(spec_, points_, start + k);
    rows[static_cast<std::size_t>(k)] =
        workers_[static_cast<std::size_t>(omp_get_thread_num())]->classify(start + k, x[0], x[1], x[2]);
  }
  return rows;
}

}  // namespace comanip
