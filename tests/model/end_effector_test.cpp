// The end-effector models (rigid FullModel, CompliantModel) as whole closed loops:
// frame invariance, the rigid limit of the compliant object, the autodiff
// Jacobians, and the constraint drift of the rigid model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "comanip/integrate/integrate.hpp"
#include "comanip/integrate/stepper.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/end_effector.hpp"
#include "comanip/model/reduced.hpp"
#include "problems/model_states.hpp"

namespace comanip {
namespace {

using testing::machine_eps;

struct Sample {
  double t, d_hat, eps1, eps2, length;
};

template <class Model>
std::vector<Sample> run_samples(const Model& m, const Initial& ini, const IntegratorOptions& opt, Backend b,
                                RunResult<Model::dim>* result = nullptr) {
  std::vector<Sample> out;
  const auto res = integrate(m, m.initial_state(ini), opt, b, [&](double t, const typename Model::State& x) {
    const auto g = Model::geometric(x, m.p.plant);
    const double length = std::hypot(x[Model::p2x] - x[Model::p1x], x[Model::p2y] - x[Model::p1y]);
    out.push_back({t, 1.0 / x[Model::delta_hat], g[0], g[1], length});
  });
  EXPECT_TRUE(res.ok()) << res.message;
  if (result) *result = res;
  return out;
}

double max_diff(const std::vector<Sample>& a, const std::vector<Sample>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k)
    m = std::max({m, std::abs(a[k].d_hat - b[k].d_hat), std::abs(a[k].eps1 - b[k].eps1),
                  std::abs(a[k].eps2 - b[k].eps2)});
  return m;
}

Config fig8_short(double horizon) {
  Config c = scenario("fig8");
  c.initial.eps1 = rad(10.0);  // start away from eps = 0 so that the sensing (44) matters
  c.initial.eps2 = rad(-5.0);
  c.integrator.horizon = horizon;
  return c;
}

// (a) No common frame: rotating the arms' base frames changes nothing physical.
TEST(EndEffector, TrajectoryInvariantUnderArmFrameRotations) {
  const Config cfg = fig8_short(40.0);
  ModelParams rotated = cfg.params;
  rotated.plant.theta1 = rad(37.0);
  rotated.plant.theta2 = rad(-110.0);
  const auto a = run_samples(FullModel(cfg.params), cfg.initial, cfg.integrator, Backend::cvode);
  const auto b = run_samples(FullModel(rotated), cfg.initial, cfg.integrator, Backend::cvode);
  // the tolerance is the run's own global error, estimated against a run at rtol/100, atol/100
  IntegratorOptions tight = cfg.integrator;
  tight.rtol /= 100;
  tight.atol /= 100;
  const auto ref = run_samples(FullModel(cfg.params), cfg.initial, tight, Backend::cvode);
  const double global_error = max_diff(a, ref);
  const double diff = max_diff(a, b);
  // both runs carry up to ~global_error each (x2), x2 margin for the sampling of the maximum,
  // floor at one local tolerance (rtol * d_hat + atol) in case the reference agrees too well
  const double tol = 4 * global_error + cfg.integrator.rtol * 1.0 + cfg.integrator.atol;
  EXPECT_LE(diff, tol);
  // and the run is not trivial: d_hat moves from 0.7 m towards d = 0.485 m
  EXPECT_LT(a.back().d_hat, 0.6);
  std::printf("[ end_effector ] frames (37, -110) deg vs (0, 0): max diff %.3g, global error estimate %.3g\n", diff,
              global_error);
}

// (b) The compliant object tends to the rigid one as K grows, at rate 1/K:
// f - f_rigid ~ -(d f_rigid / dt) / (K D), the lag of the stiff mode of rate K D.
TEST(EndEffector, CompliantForceApproachesRigidAtRateOneOverK) {
  Config cfg = fig8_short(5.0);
  // the force error of the integrator is K times the position error: keep it below the lag
  // at K = 1e6 (~1e-4 N) by rtol * |p| * K = 1e-12 * 0.25 * 1e6 = 2.5e-7 N
  cfg.integrator.rtol = 1e-12;
  cfg.integrator.atol = 1e-14;
  cfg.integrator.dt_out = 0.05;
  std::vector<double> max_err;
  for (double K : {1e4, 1e5, 1e6}) {
    ModelParams p = cfg.params;
    p.plant.stiffness = K;
    const CompliantModel m(p);
    double worst = 0;
    RunResult<CompliantModel::dim> res = integrate(
        m, m.initial_state(cfg.initial), cfg.integrator, Backend::cvode,
        [&](double t, const CompliantModel::State& x) {
          if (t < 1.0) return;  // after the transient: 1 s = 20 time constants 1/(K D) at K = 1e4
          const auto s = m.snapshot(t, x);
          const auto g = CompliantModel::geometric(x, p.plant);
          const Errors<double> e{g[0], g[1], v_omega_hat(1.0 / x[CompliantModel::delta_hat], p.motion.phi_dot(t)),
                                 p.motion.v_o(t)};
          worst = std::max(worst, std::abs(s.f - force_terms(e, p.force).f));
        });
    ASSERT_TRUE(res.ok()) << res.message;
    max_err.push_back(worst);
    std::printf("[ end_effector ] K = %.0e N/m: max |f_compliant - f_rigid| = %.4g N (t in [1, 5] s, %ld steps)\n",
                K, worst, res.stats.steps);
  }
  for (std::size_t i = 1; i < max_err.size(); ++i) {
    const double ratio = max_err[i - 1] / max_err[i];
    std::printf("[ end_effector ] ratio per decade of K: %.4g\n", ratio);
    EXPECT_GE(ratio, 5.0);  // first order in 1/K: 10 per decade, [5, 20] allows the O(1/K^2) term
    EXPECT_LE(ratio, 20.0);
  }
}

/// Reduced-model samples in the same layout (eps are the true errors by construction).
std::vector<Sample> run_reduced(const ReducedModel& m, const Initial& ini, const IntegratorOptions& opt) {
  std::vector<Sample> out;
  const auto res = integrate(m, m.initial_state(ini), opt, Backend::cvode, [&](double t, const ReducedModel::State& x) {
    out.push_back({t, 1.0 / x[ReducedModel::delta_hat], x[ReducedModel::eps1], x[ReducedModel::eps2], m.p.plant.d});
  });
  EXPECT_TRUE(res.ok()) << res.message;
  return out;
}

// The reduced model (39) is the full model seen through the closed forms: the same
// eps(t), d_hat(t), with and without the adaptive law, with v_o^d != 0, unequal gains
// and rotated arm frames.
TEST(EndEffector, ReducedModelReproducesFullModel) {
  std::vector<std::pair<const char*, Config>> cases;
  cases.emplace_back("fig8, eps(0) = (10, -5) deg", fig8_short(40.0));
  {
    Config c = fig8_short(40.0);
    c.params.force = {0.0015, 0.0007, -3.0};
    c.params.plant.theta1 = rad(-60.0);
    c.params.plant.theta2 = rad(150.0);
    c.params.motion.v_o = Signal::sinusoid(0.02, 2 * std::numbers::pi / 13.0);
    c.params.adapt.k_eps2 = 0.8;
    cases.emplace_back("fig8 + v_o^d, k_p1 != k_p2, rotated frames", c);
  }
  {
    Config c = scenario("fig5");  // adaptive law off: eps grows at (1 - d_hat/d) phi_dot^d
    c.integrator.horizon = 10.0;
    cases.emplace_back("fig5 (adaptive law off)", c);
  }
  for (const auto& [name, cfg] : cases) {
    IntegratorOptions tight = cfg.integrator;
    tight.rtol /= 100;
    tight.atol /= 100;
    const auto full = run_samples(FullModel(cfg.params), cfg.initial, cfg.integrator, Backend::cvode);
    const auto full_ref = run_samples(FullModel(cfg.params), cfg.initial, tight, Backend::cvode);
    const auto red = run_reduced(ReducedModel(cfg.params), cfg.initial, cfg.integrator);
    const auto red_ref = run_reduced(ReducedModel(cfg.params), cfg.initial, tight);
    const double err_full = max_diff(full, full_ref), err_red = max_diff(red, red_ref);
    const double diff = max_diff(full, red);
    // each run carries its own global error (estimated against rtol/100), x2 for the
    // sampling of the maximum, floor at one local tolerance
    const double tol = 2 * (err_full + err_red) + cfg.integrator.rtol + cfg.integrator.atol;
    EXPECT_LE(diff, tol) << name;
    EXPECT_LE(max_diff(full_ref, red_ref), tol) << name;
    std::printf("[ end_effector ] reduced vs full, %s: max diff %.3g (global errors %.3g, %.3g)\n", name, diff,
                err_full, err_red);
  }
}

// The force variant only selects which closed form is reported; the physical force is
// the derived one (the full model, which uses no closed form, never sees the variant).
// Regression: the reduced model's force_zero event once used p.variants.force, so with
// variants.force = printed and f^d = -5 N it stopped at t = 10 s, where the printed f
// crosses 0 with phi_dot^d, although the real force is ~5 N and the full model runs on.
TEST(EndEffector, ForceVariantDoesNotChangeWhereTheReducedModelStops) {
  Config cfg = scenario("fig8");
  cfg.params.variants.force = Variants::Force::printed;
  const ReducedModel rm(cfg.params);
  const auto red = integrate(rm, ReducedModel::initial_state(cfg.initial), cfg.integrator, Backend::cvode);
  const FullModel fm(cfg.params);
  const auto full = integrate(fm, fm.initial_state(cfg.initial), cfg.integrator, Backend::cvode);
  EXPECT_TRUE(full.ok()) << full.message;
  EXPECT_TRUE(red.ok()) << red.message;  // fails: singular_set, "event force_zero at t = 10 s"
}

// Section II-D / Fig. 5 (adaptive law off, pure rotation, eps(0) = 0, d_hat < d): eps_1 = eps_2 = eps
// with eps_dot = phi_dot^d (1 - (d_hat/d) / cos eps), so the full model settles at cos eps = d_hat / d
// with the force sin eps v_w / (k_p cos^2 eps): d_hat = 0.40 m gives 36.87 deg and 3.750 N.
TEST(EndEffector, Fig5SettlesWhereCosEpsIsDhatOverD) {
  for (double d_hat : {0.40, 0.45}) {
    Config cfg = scenario("fig5");
    cfg.initial.d_hat = d_hat;
    const double eps_star = std::acos(d_hat / cfg.params.plant.d);
    // linearised eps_dot = -phi_dot^d tan(eps*) (eps - eps*): run 25 time constants
    const double rate = 0.1 * std::tan(eps_star);
    cfg.integrator.horizon = 25.0 / rate;
    cfg.integrator.dt_out = 1.0;
    const FullModel m(cfg.params);
    FullModel::State x_end;
    const auto res = integrate(m, m.initial_state(cfg.initial), cfg.integrator, Backend::cvode,
                               [&](double, const FullModel::State& x) { x_end = x; });
    ASSERT_TRUE(res.ok()) << res.message;
    const auto g = FullModel::geometric(x_end, cfg.params.plant);
    const double v_w = v_omega_hat(d_hat, 0.1);
    const double f_star = std::sin(eps_star) * v_w / (0.005 * std::pow(std::cos(eps_star), 2));
    // remaining transient: 10 x eps* exp(-25) (x10 for the nonlinear start), plus 100 rtol of global error
    const double tol_eps = 10 * eps_star * std::exp(-25.0) + 100 * cfg.integrator.rtol;
    EXPECT_NEAR(g[0], eps_star, tol_eps) << d_hat;
    EXPECT_NEAR(g[1], eps_star, tol_eps) << d_hat;
    // df/deps = v_w (1 + sin^2) / (k_p cos^3) converts the eps tolerance
    const double dfde = v_w * (1 + std::pow(std::sin(eps_star), 2)) / (0.005 * std::pow(std::cos(eps_star), 3));
    EXPECT_NEAR(m.snapshot(res.t_end, x_end).f, f_star, dfde * tol_eps) << d_hat;
    std::printf("[ end_effector ] fig5 d_hat = %.2f m: eps -> %.4f deg (closed form %.4f), f -> %.4f N (%.4f)\n",
                d_hat, deg(g[0]), deg(eps_star), m.snapshot(res.t_end, x_end).f, f_star);
  }
}

/// Central differences of model.rhs with step h_j = sqrt(eps) max(1, |x_j|), compared
/// with the autodiff Jacobian. Tolerance per entry: the truncation error, estimated
/// by Richardson from the step 2h (D(h) - J = (D(2h) - D(h)) / 3 to leading order),
/// plus the rounding error of the difference quotient, eps |rhs scale| / h_j with the
/// rhs scale sum_j |J_ij| |x_j| + |rhs_i| (the condition of rhs_i to relative input errors).
template <class Model>
void check_jacobian(const Model& m, double t, const typename Model::State& x, const char* name) {
  constexpr int N = Model::dim;
  using State = typename Model::State;
  const auto J = autodiff_jacobian(m, t, x);
  ASSERT_TRUE(J.allFinite());
  State f0;
  m.rhs(t, x, f0);
  auto central = [&](int j, double h) {
    State xp = x, xm = x, fp, fm;
    xp[j] += h;
    xm[j] -= h;
    m.rhs(t, xp, fp);
    m.rhs(t, xm, fm);
    return State((fp - fm) / ((xp[j] - xm[j])));  // the representable step
  };
  double worst = 0;
  for (int j = 0; j < N; ++j) {
    const double h = std::sqrt(machine_eps) * std::max(1.0, std::abs(x[j]));
    const State d1 = central(j, h), d2 = central(j, 2 * h);
    for (int i = 0; i < N; ++i) {
      const double scale = J.row(i).cwiseAbs().dot(x.cwiseAbs()) + std::abs(f0[i]);
      // 10: a few tens of flops per rhs entry, two evaluations, in units of eps * scale
      const double tol = std::abs(d2[i] - d1[i]) / 3 + 10 * machine_eps * scale / h;
      ASSERT_NEAR(J(i, j), d1[i], tol) << name << " J(" << i << ", " << j << ")";
      worst = std::max(worst, std::abs(J(i, j) - d1[i]) / std::max(tol, 1e-300));
    }
  }
  std::printf("[ end_effector ] %s Jacobian vs central differences: max |error| / tol = %.3g\n", name, worst);
}

// (c) autodiff Jacobians of the compliant and the reduced model.
TEST(EndEffector, AutodiffJacobiansMatchCentralDifferences) {
  std::mt19937_64 rng(0x5eed0401);
  for (int n = 0; n < 6; ++n) {
    auto c = testing::random_case(rng, n % 2 == 0, rad(60.0));
    c.params.plant.stiffness = n < 3 ? 1e4 : 1e6;
    c.params.adapt.t_on = n % 3 == 0 ? 1.0 : 0.0;  // adaptive law off at t = 0.5 for some
    const CompliantModel cm(c.params);
    auto x = cm.initial_state(c.initial);
    x[CompliantModel::p1x] += 1e-4;  // off the preloaded equilibrium, along and across the grasp line
    x[CompliantModel::p2y] -= 2e-4;
    check_jacobian(cm, 0.5, x, "compliant");
    const ReducedModel rm(c.params);
    check_jacobian(rm, 0.5, rm.initial_state(c.initial), "reduced");
  }
}

// (d) The rigid model keeps |p2 - p1| = d only through the velocity constraint (23): the
// drift is the integrator's error along c_o, at most the sum over steps of the local error
// allowed in p2 - p1, 2 sqrt(dim) (rtol max|p| + atol) per step (CVODE's WRMS norm).
TEST(EndEffector, RigidConstraintDriftBoundedByIntegratorTolerance) {
  Config cfg = scenario("fig8");
  cfg.integrator.horizon = 120.0;
  for (Backend b : {Backend::cvode, Backend::odeint}) {
    RunResult<FullModel::dim> res;
    const FullModel m(cfg.params);
    const auto s = run_samples(m, cfg.initial, cfg.integrator, b, &res);
    double drift = 0;
    for (const auto& x : s) drift = std::max(drift, std::abs(x.length - cfg.params.plant.d));
    const double p_max = 0.5 * cfg.params.plant.d;
    const double per_step = 2 * std::sqrt(double(FullModel::dim)) * (cfg.integrator.rtol * p_max + cfg.integrator.atol);
    const double bound = static_cast<double>(res.stats.steps) * per_step;
    EXPECT_LE(drift, bound) << to_string(b);
    // convergence: the drift is integrator error, so it shrinks with the tolerances
    IntegratorOptions tight = cfg.integrator;
    tight.rtol /= 100;
    tight.atol /= 100;
    double drift_tight = 0;
    for (const auto& x : run_samples(m, cfg.initial, tight, b)) drift_tight = std::max(drift_tight, std::abs(x.length - cfg.params.plant.d));
    // a method whose global error is ~ C tol^q with q >= 1/2 shrinks >= 10x for tol / 100
    EXPECT_LE(drift_tight, drift / 10) << to_string(b);
    std::printf("[ end_effector ] %s: drift at rtol/100 = %.3g m\n", to_string(b), drift_tight);
    std::printf("[ end_effector ] %s: drift max | |p2 - p1| - d | = %.3g m over %ld steps (bound %.3g m)\n",
                to_string(b), drift, res.stats.steps, bound);
  }
}

}  // namespace
}  // namespace comanip
