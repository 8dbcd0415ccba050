#include "comanip/simulate.hpp"

#include <chrono>
#include <fmt/format.h>

#include "comanip/integrate/integrate.hpp"
#include "comanip/model/end_effector.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/model/narm_params.hpp"
#include "comanip/model/reduced.hpp"
#include "comanip/narm_runs.hpp"
#include "comanip/run_model.hpp"
#include "comanip/version.hpp"

namespace comanip {
namespace {

const std::vector<std::string> common_columns{"t", "eps1", "eps2", "d_hat", "delta_hat", "f", "df1", "df2",
                                              "phi_o", "phi_o_dot", "phi_o_dot_err", "v_o", "psi",
                                              "V", "V_w", "V_dot"};
const std::vector<std::string> common_units{"s", "rad", "rad", "m", "1/m", "N", "N", "N", "rad", "rad/s",
                                            "rad/s", "m/s", "m/s", "1", "1", "1/s"};

struct Common {
  double t, eps1, eps2, delta_hat, f, df1, df2, phi_o, phi_o_dot, v_o, psi, eps1_dot, eps2_dot, delta_hat_dot;
};

void push_common(Table& tb, const Config& c, const Common& r) {
  const double delta = 1.0 / c.params.plant.d, kd = c.params.adapt.k_delta;
  const double w = c.params.motion.phi_dot(r.t);
  for (double v : {r.t, r.eps1, r.eps2, 1.0 / r.delta_hat, r.delta_hat, r.f, r.df1, r.df2, r.phi_o, r.phi_o_dot,
                   r.phi_o_dot - w, r.v_o, r.psi, lyapunov(r.eps1, r.eps2, r.delta_hat, delta),
                   lyapunov(r.eps1, r.eps2, r.delta_hat, delta, kd),
                   lyapunov_rate(r.eps1, r.eps2, r.delta_hat, delta, r.eps1_dot, r.eps2_dot, r.delta_hat_dot)})
    tb.data.push_back(v);
}

Simulation simulate_reduced(const Config& c) {
  const ReducedModel m(c.params);
  auto row = [&](Table& tb, double t, const ReducedModel::State& x) {
    ReducedModel::State dx;
    m.rhs(t, x, dx);
    const auto e = m.errors(t, x);
    const auto ft = force_terms(e, c.params.force, c.params.variants.force);
    push_common(tb, c,
                {t, x[0], x[1], x[2], ft.f, ft.df1, ft.df2, x[3], dx[3], object_velocity(e, c.params.force),
                 psi(e, c.params.force, c.params.variants.psi), dx[0], dx[1], dx[2]});
  };
  Simulation s = run_model(c, m, ReducedModel::initial_state(c.initial), row);
  s.table.columns = common_columns;
  s.table.units = common_units;
  return s;
}

template <class Model>
Simulation simulate_end_effector(const Config& c) {
  const Model m(c.params);
  auto row = [&](Table& tb, double t, const typename Model::State& x) {
    typename Model::State dx;
    m.rhs(t, x, dx);
    const auto s = m.snapshot(t, x);
    const auto g = Model::geometric(x, c.params.plant);
    const Vec2<double> n = normal(s.c_o);
    const double phi_o_dot = n.dot(s.arm2.v_r - s.arm1.v_r) / s.length;  // (30)
    const double v_o = 0.5 * n.dot(s.arm1.v_r + s.arm2.v_r);             // (29)
    push_common(tb, c,
                {t, g[0], g[1], x[6], s.f, s.arm1.df, s.arm2.df, g[2], phi_o_dot, v_o, s.psi,
                 dx[4] - phi_o_dot, dx[5] - phi_o_dot, dx[6]});
    for (double v : {s.eps1, s.eps2, x[0], x[1], x[2], x[3], std::abs(s.length - c.params.plant.d)})
      tb.data.push_back(v);
  };
  Simulation s = run_model(c, m, m.initial_state(c.initial), row);
  s.table.columns = common_columns;
  s.table.units = common_units;
  for (const char* col : {"eps1_sensed", "eps2_sensed", "p1x", "p1y", "p2x", "p2y", "drift"})
    s.table.columns.push_back(col);
  for (const char* u : {"rad", "rad", "m", "m", "m", "m", "m"}) s.table.units.push_back(u);
  return s;
}


Simulation simulate_narm(const Config& c) {
  const NArmParams np = narm_params(c);
  np.validate();
  switch (np.arms.size()) {
    case 2: return simulate_narm_n<2>(c, np);
    case 3: return simulate_narm_n<3>(c, np);
    case 4: return simulate_narm_n<4>(c, np);
    case 5: return simulate_narm_n<5>(c, np);
    case 6: return simulate_narm_n<6>(c, np);
  }
  static_assert(max_arms == 6, "instantiate every N up to max_arms");
  return {};
}

}  // namespace

Simulation simulate(const Config& c) {
  c.validate();
  switch (c.model) {
    case ModelKind::reduced: return simulate_reduced(c);
    case ModelKind::full: return simulate_end_effector<FullModel>(c);
    case ModelKind::compliant: return simulate_end_effector<CompliantModel>(c);
    case ModelKind::narm: return simulate_narm(c);
  }
  return {};
}

Metadata metadata(const Config& c, const Simulation& s) {
  Metadata m{{"comanip_version", version},
             {"git_revision", git_revision},
             {"scenario", c.scenario},
             {"description", c.description},
             {"sign_convention", "f > 0 compresses the object, f < 0 pulls it (docs/paper-notes.md)"}};
  for (const auto& [k, v, u] : describe(c)) {
    m.emplace_back(k, v);
    if (!u.empty()) m.emplace_back("unit." + k, u);
  }
  if (c.model == ModelKind::narm) {
    m.emplace_back("narm.columns", "per arm i: f{i}_x, f{i}_y sensor force in {R}; df{i}, dft{i} force error along and "
                                   "across the arm's axis in its estimated object frame; eps{i} = phi_hat_i + theta_i - "
                                   "phi_o, eps{i}_used as the arm senses it; d_hat{i}_err = d_hat_i - d; share{i} = "
                                   "F_ext . f_i / |F_ext|^2 (0 without a load) (docs/narm.md)");
    m.emplace_back("narm.d", fmt::format("{}", narm_params(c).d()));
    m.emplace_back("unit.narm.d", "m");
  }
  m.emplace_back("status", to_string(s.status));
  if (!s.message.empty()) m.emplace_back("status_message", s.message);
  m.emplace_back("t_end", fmt::format("{:.12g}", s.t_end));
  m.emplace_back("stats.steps", std::to_string(s.stats.steps));
  m.emplace_back("stats.rhs_evals", std::to_string(s.stats.rhs_evals));
  m.emplace_back("stats.error_test_failures", std::to_string(s.stats.error_test_failures));
  m.emplace_back("stats.jacobian_evals", std::to_string(s.stats.jacobian_evals));
  return m;
}

}  // namespace comanip
