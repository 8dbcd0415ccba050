#pragma once
// Definitions of the N-arm runs declared in narm_runs.hpp, instantiated for one N per
// translation unit by the generated narm_runs_N.cpp (src/comanip/narm_runs.cpp.in);
// include this header nowhere else, or the integrators are compiled again there.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <vector>

#include "comanip/integrate/batch_numerics.hpp"
#include "comanip/integrate/integrate.hpp"
#include "comanip/integrate/lane_outcome.hpp"
#include "comanip/model/narm.hpp"
#include "comanip/model/narm_lanes.hpp"
#include "comanip/narm_runs.hpp"
#include "comanip/run_model.hpp"

namespace comanip {

/// N-arm columns (docs/narm.md): per arm i the sensor force, its axial and transverse
/// errors, the estimate errors and the load share; for the object its pose, twist,
/// internal force norm, the internal-force system's smallest pivot and V_w.
template <int N>
Simulation simulate_narm_n(const Config& c, const NArmParams& np) {
  const NArmModel<N> m(np);
  const Vec2<double> F(np.load.force[0], np.load.force[1]);
  auto row = [&](Table& tb, double t, const typename NArmModel<N>::State& x) {
    typename NArmModel<N>::State dx;
    m.rhs(t, x, dx);
    const auto s = m.snapshot(t, x);
    const double w = np.motion.phi_dot(t);
    for (double v : {t, x[0], x[1], x[2], s.V.x(), s.V.y(), s.omega, s.omega - w, s.psi, s.internal_norm,
                     s.min_pivot, m.lyapunov(x), m.lyapunov_rate(x, dx)})
      tb.data.push_back(v);
    for (int i = 0; i < N; ++i) {
      const double share = F.squaredNorm() > 0 ? F.dot(s.f[i]) / F.squaredNorm() : 0.0;
      for (double v : {s.f[i].x(), s.f[i].y(), s.df_axial[i], s.df_trans[i], s.eps_geometric[i], s.eps[i],
                       1.0 / x[NArmModel<N>::delta_hat(i)] - m.d, share})
        tb.data.push_back(v);
    }
  };
  Simulation s = run_model(c, m, m.initial_state(), row);
  s.table.columns = {"t", "p_ox", "p_oy", "phi_o", "v_ox", "v_oy", "omega", "omega_err", "psi", "f_int",
                     "min_pivot", "V_w", "V_w_dot"};
  s.table.units = {"s", "m", "m", "rad", "m/s", "m/s", "rad/s", "rad/s", "m/s", "N", "m/(N s)", "1", "1/s"};
  for (int i = 1; i <= N; ++i) {
    for (const char* col : {"f{}_x", "f{}_y", "df{}", "dft{}", "eps{}", "eps{}_used", "d_hat{}_err", "share{}"})
      s.table.columns.push_back(fmt::format(fmt::runtime(col), i));
    for (const char* u : {"N", "N", "N", "N", "rad", "rad", "m", "1"}) s.table.units.push_back(u);
  }
  return s;
}

/// A roa sample's parameters: arm 1's eps_1(0) = eps1, arm 2's eps_2(0) = eps2, every arm's d_hat_i(0) = d_hat.
inline NArmParams narm_sample_params(const NArmParams& p, double eps1, double eps2, double d_hat) {
  NArmParams q = p;
  q.arms[0].eps0 = eps1;
  q.arms[1].eps0 = eps2;
  for (auto& a : q.arms) a.d_hat0 = d_hat;
  return q;
}

/// One roa sample's row (analysis/roa_narm.hpp says what the fates mean) from the points
/// its run observed (the start, the output grid, the end) and, with the explicit
/// Runge-Kutta backends, every accepted step (step(): monitor_step, explicit_rk.hpp; the
/// lanes do the same per lane, finish(NArmOutcome)): the peaks of NArmModel::roa_quantities
/// and the last time outside NArmModel::roa_band, for the scalar run and the lanes alike.
template <int N>
struct NArmRowRecorder {
  using Model = NArmModel<N>;
  using State = typename Model::State;
  const Model* m;
  const RoaSpec* spec;
  RoaRow row{};
  double last_out = 0, peak[2] = {0, 0};  // the last time outside the band; the largest squares (roa_quantities)
  bool inside = false;

  NArmRowRecorder(const Model* model, const RoaSpec* sp) : m(model), spec(sp) {}

  void begin(long index, double eps1, double eps2, double d_hat) {
    row = RoaRow{};
    row.index = index;
    row.eps1 = eps1;
    row.eps2 = eps2;
    row.d_hat = d_hat;
    row.t_converge = std::numeric_limits<double>::quiet_NaN();
    last_out = peak[0] = peak[1] = 0;
    inside = false;
  }

  /// The peaks' quantities at (t, x) (t: the time the right-hand side takes there).
  void quantities(double t, const State& x, double* q) const {
    const auto r = Model::roa_quantities(m->snapshot(t, x));
    q[0] = r[0];
    q[1] = r[1];
  }
  double band(const State& x) const { return m->roa_band(x, spec->tol_eps, spec->tol_d); }

  void observe(double t, const State& x) {
    double q[2];
    quantities(t, x, q);
    for (int j = 0; j < 2; ++j) peak[j] = std::max(peak[j], q[j]);
    inside = band(x) <= 0;
    if (!inside) last_out = t;
  }

  /// One accepted step [t_old, t_new] of stepper s (RkStepper::on_step).
  template <class Stepper>
  void step(Stepper& s, double t_old, double t_new) {
    monitor_step<2>(
        s, t_old, t_new, [&](double t, const State& x, double* q) { quantities(t, x, q); },
        [&](const State& x) { return band(x); }, peak, last_out);
  }

  void finish(Status status, double t_end, const std::string& message) {
    row.peak_df = std::sqrt(peak[0]);
    row.peak_speed = std::sqrt(peak[1]);
    finish_row(row, status, t_end, inside, last_out, message);  // (no target_reached: the N-arm runs have no level event)
  }

  /// The lanes' outcome (integrate/lane_outcome.hpp), with the peaks and band entry of its steps.
  void finish(const batch::NArmOutcome<N>& o, long max_steps) {
    for (int j = 0; j < 2; ++j) peak[j] = std::max(peak[j], o.peak[j]);
    last_out = std::max(last_out, o.last_out);
    const LaneEnd e = lane_end<Model>(o, max_steps);
    finish(e.status, o.t_end, e.message);
  }
};

/// One roa sample of the N-arm model on the scalar integrators (opt: sweep_options', roa.hpp).
template <int N>
RoaRow classify_narm_n(const NArmParams& p, const IntegratorOptions& opt, const RoaSpec& spec, long index, double eps1,
                  double eps2, double d_hat) {
  using Model = NArmModel<N>;
  const Model m(narm_sample_params(p, eps1, eps2, d_hat));
  NArmRowRecorder<N> rec(&m, &spec);
  rec.begin(index, eps1, eps2, d_hat);
  auto observe = [&](double t, const typename Model::State& x) { rec.observe(t, x); };
  auto by_steps = [&](auto&& stepper) {
    stepper.on_step([&](double t_old, double t_new) { rec.step(stepper, t_old, t_new); });
    return run(m, stepper, m.initial_state(), opt, observe);
  };
  const auto r = spec.backend == Backend::cvode    ? integrate(m, m.initial_state(), opt, Backend::cvode, observe)
                 : spec.backend == Backend::dop853 ? by_steps(Dop853Stepper<Model>(opt))
                                                   : by_steps(Dopri5Stepper<Model>(opt));
  rec.finish(r.status, r.t_end, r.message);
  return rec.row;
}

/// The lanes' method part for model m (batch_numerics.hpp), or empty where they cannot run it:
/// N beyond the kernels' (narm_lanes.hpp), kernels not built (sanitizer builds), a custom motion
/// signal, cvode, too many breakpoints, no AVX2 and FMA.
template <int N>
std::optional<batch::Numerics> narm_lanes_numerics(const NArmModel<N>& m, const IntegratorOptions& opt, Backend b) {
  if (N > batch::narm_lanes_max_arms || !batch::avx2::narm_lanes_built()) return std::nullopt;
  if (m.p.motion.v_o.kind == Signal::Kind::custom || m.p.motion.phi_dot.kind == Signal::Kind::custom)
    return std::nullopt;
  const auto bp = m.breakpoints();
  return batch::numerics(opt, b, std::span<const double>(bp.data(), bp.size()));
}

template <int N>
bool narm_lanes_runnable(const NArmParams& p, const IntegratorOptions& opt, Backend b) {
  return narm_lanes_numerics(NArmModel<N>(p), opt, b).has_value();
}

template <int N>
bool classify_narm_lanes_n(const NArmParams& p, const IntegratorOptions& opt, const RoaSpec& spec, long first,
                           const std::vector<std::array<double, 3>>& starts, std::vector<RoaRow>& rows, int threads) {
  if constexpr (N > batch::narm_lanes_max_arms) {
    return false;
  } else {
    using Model = NArmModel<N>;
    const Model m(p);  // the samples differ from p in their initial values only
    const auto num = narm_lanes_numerics(m, opt, spec.backend);
    if (!num) return false;
    const typename Model::State idle = m.initial_state();
    struct Queue {
      const Model* m;
      const NArmParams* p;
      long first, max_steps;
      const std::vector<std::array<double, 3>>* starts;
      std::vector<NArmRowRecorder<N>> recs;
      std::atomic<long> next{0};
    } q{&m, &p, first, opt.max_steps, &starts,
        std::vector<NArmRowRecorder<N>>(starts.size(), NArmRowRecorder<N>(&m, &spec)), {}};
    auto next = [](void* ctx, double* x0) -> long {
      auto* q = static_cast<Queue*>(ctx);
      const long k = q->next.fetch_add(1);
      if (k >= static_cast<long>(q->starts->size())) return -1;
      const auto& s = (*q->starts)[static_cast<std::size_t>(k)];
      q->recs[static_cast<std::size_t>(k)].begin(q->first + k, s[0], s[1], s[2]);
      const auto x = Model::initial_state(narm_sample_params(*q->p, s[0], s[1], s[2]));
      std::copy(x.data(), x.data() + Model::dim, x0);
      return k;
    };
    auto observe = [](void* ctx, long k, double t, const double* x, const double*) {
      auto* q = static_cast<Queue*>(ctx);
      q->recs[static_cast<std::size_t>(k)].observe(t, Eigen::Map<const typename Model::State>(x));
    };
    auto done = [](void* ctx, long k, const batch::NArmOutcome<N>& o) {
      auto* q = static_cast<Queue*>(ctx);
      q->recs[static_cast<std::size_t>(k)].finish(o, q->max_steps);
    };
    const batch::NArmBand band{spec.tol_eps, spec.tol_d};  // the lanes keep the peaks and band entry per step
    const bool wide = batch::best_kernel() == batch::Kernel::avx512;
    const unsigned long layout = COMANIP_NARM_LAYOUT(m);
    bool ran = true;
#pragma omp parallel num_threads(std::max(1, threads)) reduction(&& : ran)
    ran = wide ? batch::avx512::integrate_narm(m, layout, idle.data(), *num, &band, &q, next, observe, done)
               : batch::avx2::integrate_narm(m, layout, idle.data(), *num, &band, &q, next, observe, done);
    if (!ran)
      throw std::logic_error("the N-arm lanes lay out NArmModel unlike this build (Eigen's alignment; model/narm_lanes.hpp)");
    for (std::size_t k = 0; k < starts.size(); ++k) rows[k] = q.recs[k].row;
    return true;
  }
}

/// The tuning measures' series (docs/tune.md "N arms"). The felt force error of arm i is its
/// error along the directions it has a gain for: hypot(df_axial [k_p > 0], df_trans [k_t > 0]),
/// for N = 2 with the paper's k_t = 0 the reduced model's |df_i| (20)-(21).
template <int N>
NArmTuneSeries tune_series_narm_n(const NArmParams& p, const IntegratorOptions& opt) {
  using Model = NArmModel<N>;
  const Model m(p);
  NArmTuneSeries out;
  const auto n_out = static_cast<std::size_t>(opt.horizon / opt.dt_out) + 4;
  out.t.reserve(n_out);
  out.rel.reserve(n_out);
  double peak_speed_sq = 0;
  auto observe = [&](double t, const typename Model::State& x) {
    const auto s = m.snapshot(t, x);
    double rel = 0, eps2 = 0;
    for (int i = 0; i < N; ++i) {
      const double axial = p.arms[i].k_p > 0 ? s.df_axial[i] : 0.0, trans = p.arms[i].k_t > 0 ? s.df_trans[i] : 0.0;
      out.peak_df = std::max(out.peak_df, std::hypot(axial, trans));
      peak_speed_sq = std::max(peak_speed_sq, s.v_r[i].squaredNorm());
      rel = std::max(rel, std::abs(1.0 / x[Model::delta_hat(i)] - m.d) / m.d);
      eps2 += s.eps_geometric[i] * s.eps_geometric[i];
    }
    out.t.push_back(t);
    out.rel.push_back(rel);
    out.sum_eps2 += eps2 / N;
  };
  const auto r = integrate(m, m.initial_state(), opt, Backend::cvode, observe);
  out.peak_speed = std::sqrt(peak_speed_sq);
  out.status = r.status;
  out.message = r.message;
  out.t_end = r.t_end;
  return out;
}

}  // namespace comanip
