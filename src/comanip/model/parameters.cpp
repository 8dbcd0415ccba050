#include "comanip/model/parameters.hpp"

#include <cmath>
#include <fmt/format.h>
#include <stdexcept>

namespace comanip {
namespace {

void finite(const char* name, double v) {
  if (!std::isfinite(v)) throw std::invalid_argument(fmt::format("{} must be finite, got {}", name, v));
}
void positive(const char* name, double v) {
  if (!std::isfinite(v) || v <= 0)
    throw std::invalid_argument(fmt::format("{} must be finite and > 0, got {}", name, v));
}

}  // namespace

void Signal::validate(const std::string& name) const {
  for (auto [field, v] : {std::pair{"value", value}, {"amplitude", amplitude}, {"omega", omega},
                          {"phase_deg", phase}, {"t_step", t_step}}) {
    if (!std::isfinite(v))
      throw std::invalid_argument(fmt::format("{}.{} must be finite, got {}", name, field, v));
  }
  if (kind == Kind::custom && !fn) throw std::invalid_argument(name + ": custom signal without a function");
}

const char* to_string(Signal::Kind k) {
  switch (k) {
    case Signal::Kind::constant: return "constant";
    case Signal::Kind::sinusoid: return "sinusoid";
    case Signal::Kind::step: return "step";
    case Signal::Kind::custom: return "custom";
  }
  return "?";
}

void Plant::validate() const {
  positive("plant.d", d);
  positive("plant.stiffness", stiffness);
  finite("plant.theta1_deg", theta1);
  finite("plant.theta2_deg", theta2);
}

void Initial::validate() const {
  finite("initial.eps1_deg", eps1);
  finite("initial.eps2_deg", eps2);
  positive("initial.d_hat", d_hat);
  finite("initial.phi_o_deg", phi_o);
}

void ForceControl::validate() const {
  positive("force.k_p1", k_p1);
  positive("force.k_p2", k_p2);
  finite("force.f_d", f_d);
}

void Adaptation::validate() const {
  positive("adapt.k_eps1", k_eps1);
  positive("adapt.k_eps2", k_eps2);
  positive("adapt.k_delta", k_delta);
  finite("adapt.t_on", t_on);
  if (std::isnan(t_off) || t_off <= t_on)
    throw std::invalid_argument(fmt::format("adapt.t_off must be > adapt.t_on = {}, got {}", t_on, t_off));
}

void Motion::validate() const {
  v_o.validate("motion.v_o");
  phi_dot.validate("motion.phi_dot");
}

void ModelParams::validate() const {
  plant.validate();
  force.validate();
  adapt.validate();
  motion.validate();
}

const char* to_string(Variants::Psi v) { return v == Variants::Psi::derived ? "derived" : "printed"; }
const char* to_string(Variants::Force v) { return v == Variants::Force::derived ? "derived" : "printed"; }
const char* to_string(Variants::Sensing v) { return v == Variants::Sensing::wrapped ? "wrapped" : "printed"; }

}  // namespace comanip
