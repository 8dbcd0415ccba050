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

}  // namespace

std::vector<std::string> scenario_names() { return {"fig5", "fig7", "fig8", "fig9"}; }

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
  } else {
    std::string known;
    for (const auto& n : scenario_names()) {
      if (!known.empty()) known += ", ";
      known += n;
    }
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
