#include "comanip/io/scenarios.hpp"

#include <fmt/format.h>
#include <numbers>
#include <stdexcept>

#include "comanip/model/geometry.hpp"

namespace comanip {
namespace {

/// Section IV: f^d = -5 N, k_p = 0.001 m/(N s), k_eps = 0.5 1/s, k_delta = 33, d = 0.485 m,
/// phi_dot^d = 0.06 sin(2 pi t / 20) 1/s, v_o^d = 0, eps(0) = 0.
Config experiment(double d_hat0) {
  Config c;
  c.params.plant.d = 0.485;
  c.params.force = {0.001, 0.001, -5.0};
  c.params.adapt.k_eps1 = c.params.adapt.k_eps2 = 0.5;
  c.params.adapt.k_delta = 33.0;
  c.params.motion.v_o = Signal::constant(0.0);
  c.params.motion.phi_dot = Signal::sinusoid(0.06, 2 * std::numbers::pi / 20.0);
  c.initial = {0.0, 0.0, d_hat0, 0.0};
  c.integrator.horizon = 120.0;
  c.integrator.dt_out = 0.05;
  return c;
}

/// N arms on a regular polygon of side 0.485 m (the paper's d), the experiment's gains and
/// motion, arm i's orientation error eps_deg[i], d_hat(0) = 0.7 m. Arms that know eps_i:
/// with force sensing (44) the goal is unstable for N >= 3 (docs/narm.md, section 4).
Config polygon(int n, std::vector<double> eps_deg, double k_t) {
  Config c = experiment(0.7);
  c.model = ModelKind::narm;
  c.narm.sensing = NArmSensing::exact;
  const double radius = 0.485 / (2 * std::sin(std::numbers::pi / n));
  for (int i = 0; i < n; ++i) {
    NArm a;
    const double ang = std::numbers::pi + 2 * std::numbers::pi * i / n;
    a.r = {radius * std::cos(ang), radius * std::sin(ang)};
    a.k_t = k_t;
    a.eps0 = rad(eps_deg[i]);
    a.d_hat0 = 0.7;
    c.narm.arms.push_back(a);
  }
  return c;
}

Config narm_paper(double d_hat0) {
  Config c = experiment(d_hat0);
  c.model = ModelKind::narm;
  c.narm.arms = from_paper(c.params, c.initial).arms;
  return c;
}

}  // namespace

std::vector<std::string> scenario_names() { return {"fig5", "fig7", "fig8", "fig9"}; }

std::vector<std::string> narm_scenario_names() {
  return {"narm-fig8", "narm-fig9", "narm-triangle", "narm-square", "narm-bar", "narm-load"};
}

Config scenario(const std::string& name) {
  Config c;
  if (name == "fig5") {
    // Section II-D: pure rotation 0.1 1/s, d = 0.5 m, eps(0) = 0, f^d = 0, k_p = 0.005,
    // no adaptation; the figure varies d_hat over {0.40, ..., 0.60} m, this run uses 0.45 m.
    c.description = "Fig. 5: interaction force under pure rotation with a biased d_hat (adaptive law off)";
    c.params.plant.d = 0.5;
    c.params.force = {0.005, 0.005, 0.0};
    c.params.adapt.enabled = false;
    c.params.motion.v_o = Signal::constant(0.0);
    c.params.motion.phi_dot = Signal::constant(0.1);
    c.initial = {0.0, 0.0, 0.45, 0.0};
    c.integrator.horizon = 30.0;
    c.integrator.dt_out = 0.05;
  } else if (name == "fig7") {
    // Section IV: eps(0) = (30, -15) deg, arms at rest, adaptive law on at t = 1 s.
    c = experiment(0.485);
    c.description = "Fig. 7: angular errors converge after the adaptive law switches on at t = 1 s";
    c.params.motion.phi_dot = Signal::constant(0.0);
    c.params.adapt.t_on = 1.0;
    c.initial = {rad(30.0), rad(-15.0), 0.485, 0.0};
    c.integrator.horizon = 15.0;
    c.integrator.dt_out = 0.01;
  } else if (name == "fig8") {
    c = experiment(0.7);
    c.description = "Fig. 8: d_hat converges from d_hat(0) = 0.7 m to d = 0.485 m";
  } else if (name == "fig9") {
    c = experiment(0.2);
    c.description = "Fig. 9: d_hat converges from d_hat(0) = 0.2 m to d = 0.485 m";
  } else if (name == "narm-fig8") {
    c = narm_paper(0.7);
    c.description = "Fig. 8 as the N-arm model with N = 2 (force sensing (44))";
  } else if (name == "narm-fig9") {
    c = narm_paper(0.2);
    c.description = "Fig. 9 as the N-arm model with N = 2 (force sensing (44))";
  } else if (name == "narm-triangle") {
    c = polygon(3, {10.0, -5.0, 7.0}, 0.0);
    c.description = "three arms on an equilateral triangle of side 0.485 m, axial force feedback only";
  } else if (name == "narm-square") {
    c = polygon(4, {10.0, -5.0, 7.0, -8.0}, 0.001);
    c.description = "four arms on a square of side 0.485 m (redundant pairwise constraints), k_t = 0.001 m/(N s)";
  } else if (name == "narm-bar") {
    c = polygon(2, {10.0, -5.0}, 0.001);
    NArm mid = c.narm.arms[0];
    mid.r = {0.1, 0.0};
    mid.axis = 0.0;
    mid.f_d = 0.0;
    mid.eps0 = rad(3.0);
    c.narm.arms.push_back(mid);  // arm 3, so that d = |r_2 - r_1| stays 0.485 m
    c.description = "three collinear grasps on a bar (-0.2425, 0.2425, 0.1 m), k_t = 0.001 m/(N s)";
  } else if (name == "narm-load") {
    c = polygon(3, {10.0, -5.0, 7.0}, 0.0);
    c.narm.load.force = {0.0, -9.81};
    c.narm.load.point = {0.05, 0.0};
    c.narm.load.compensate = true;
    c.description = "the triangle carrying a 1 kg payload 5 cm off centre in a vertical plane, load compensated";
  } else {
    std::string known;
    for (const auto& n : scenario_names()) {
      if (!known.empty()) known += ", ";
      known += n;
    }
    for (const auto& n : narm_scenario_names()) known += ", " + n;
    throw std::invalid_argument(fmt::format("unknown scenario '{}' (known: {})", name, known));
  }
  c.scenario = name;
  return c;
}

Config configure(const std::string& scenario_name, const std::string& config_file,
                 const std::vector<std::string>& assignments) {
  Config c = scenario(scenario_name);
  if (!config_file.empty()) apply_toml_file(c, config_file);
  for (const auto& a : assignments) apply_assignment(c, a);
  c.validate();
  return c;
}

}  // namespace comanip
