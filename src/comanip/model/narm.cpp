#include <Eigen/SVD>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <stdexcept>

#include "comanip/model/geometry.hpp"
#include "comanip/model/narm.hpp"
#include "comanip/model/narm_params.hpp"

namespace comanip {
namespace {

std::string arm_field(std::size_t i, const char* field) { return fmt::format("arm[{}].{}", i + 1, field); }

void finite(const std::string& name, double v) {
  if (!std::isfinite(v)) throw std::invalid_argument(fmt::format("{} must be finite, got {}", name, v));
}
void non_negative(const std::string& name, double v) {
  if (!std::isfinite(v) || v < 0)
    throw std::invalid_argument(fmt::format("{} must be finite and >= 0, got {}", name, v));
}
void positive(const std::string& name, double v) {
  if (!std::isfinite(v) || v <= 0)
    throw std::invalid_argument(fmt::format("{} must be finite and > 0, got {}", name, v));
}

}  // namespace

Eigen::MatrixXd null_space_basis(const Eigen::MatrixXd& G) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(G, Eigen::ComputeFullV);
  return svd.matrixV().rightCols(G.cols() - G.rows());
}

double NArmParams::d() const {
  if (arms.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  return std::hypot(arms[1].r[0] - arms[0].r[0], arms[1].r[1] - arms[0].r[1]);
}

double NArmParams::axis(std::size_t i) const {
  const NArm& a = arms[i];
  return std::isnan(a.axis) ? std::atan2(a.r[1], a.r[0]) : a.axis;
}

void NArmParams::validate() const {
  if (arms.size() < 2 || arms.size() > static_cast<std::size_t>(max_arms))
    throw std::invalid_argument(
        fmt::format("arm: the N-arm model needs 2 to {} [[arm]] tables, got {}", max_arms, arms.size()));
  const std::size_t n = arms.size();
  for (std::size_t i = 0; i < n; ++i) {
    const NArm& a = arms[i];
    if (!std::isfinite(a.r[0]) || !std::isfinite(a.r[1]))
      throw std::invalid_argument(fmt::format("{} must be finite, got [{}, {}]", arm_field(i, "r"), a.r[0], a.r[1]));
    finite(arm_field(i, "theta_deg"), deg(a.theta));
    if (!std::isnan(a.axis)) finite(arm_field(i, "axis_deg"), deg(a.axis));
    if (std::isnan(a.axis) && a.r[0] == 0 && a.r[1] == 0)
      throw std::invalid_argument(
          fmt::format("{} must be given for a grasp at the origin of the object frame", arm_field(i, "axis_deg")));
    non_negative(arm_field(i, "k_p"), a.k_p);
    non_negative(arm_field(i, "k_t"), a.k_t);
    finite(arm_field(i, "f_d"), a.f_d);
    non_negative(arm_field(i, "k_eps"), a.k_eps);
    if (!(std::abs(a.eps0) < std::numbers::pi / 2))
      throw std::invalid_argument(
          fmt::format("{} must be finite and in (-90, 90), got {}", arm_field(i, "eps0_deg"), deg(a.eps0)));
    positive(arm_field(i, "d_hat"), a.d_hat0);
    for (std::size_t j = 0; j < i; ++j) {
      const NArm& b = arms[j];
      if (a.r == b.r)
        throw std::invalid_argument(fmt::format("{} = [{}, {}] coincides with arm[{}].r", arm_field(i, "r"), a.r[0],
                                                a.r[1], j + 1));
    }
  }
  const double scale = d();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < i; ++j) {
      // estimated grasps r_hat = r d_hat / d (docs/narm.md, section 2)
      const double si = arms[i].d_hat0 / scale, sj = arms[j].d_hat0 / scale;
      if (arms[i].r[0] * si == arms[j].r[0] * sj && arms[i].r[1] * si == arms[j].r[1] * sj)
        throw std::invalid_argument(fmt::format("{} = {} puts the estimated grasp on arm[{}]'s",
                                                arm_field(i, "d_hat"), arms[i].d_hat0, j + 1));
    }
  if (adapt.law == NArmAdaptation::Law::shared)
    for (std::size_t i = 1; i < n; ++i)
      if (arms[i].d_hat0 != arms[0].d_hat0)
        throw std::invalid_argument(fmt::format("{} must equal arm[1].d_hat = {} with adapt.law = shared, got {}",
                                                arm_field(i, "d_hat"), arms[0].d_hat0, arms[i].d_hat0));
  // Z^T B Z (dimension 2N - 3) cannot be definite if the gains span fewer directions.
  std::size_t rank = 0;
  for (const NArm& a : arms) rank += (a.k_p > 0) + (a.k_t > 0);
  if (rank < 2 * n - 3)
    throw std::invalid_argument(fmt::format(
        "arm: the force gains span {} directions, the internal forces of {} grasps {}: give k_t > 0 to more arms",
        rank, n, 2 * n - 3));
  for (double v : {load.force[0], load.force[1]}) finite("load.force", v);
  for (double v : {load.point[0], load.point[1]}) finite("load.point", v);
  finite("load.torque", load.torque);
  positive("adapt.k_delta", adapt.k_delta);
  finite("adapt.t_on", adapt.t_on);
  if (std::isnan(adapt.t_off) || adapt.t_off <= adapt.t_on)
    throw std::invalid_argument(
        fmt::format("adapt.t_off must be > adapt.t_on = {}, got {}", adapt.t_on, adapt.t_off));
  motion.validate();
  finite("initial.phi_o_deg", deg(phi_o0));
}

NArmParams from_paper(const ModelParams& p, const Initial& ini) {
  NArmParams n;
  const double h = 0.5 * p.plant.d;
  // (15), (16): arm 1 at -d/2 c_o, arm 2 at +d/2 c_o; (20), (21): arm 1 wants
  // c_hat_1^T f_1 = f^d, arm 2 c_hat_2^T f_2 = -f^d, i.e. -f^d along its outward axis.
  n.arms = {NArm{{-h, 0.0}, p.plant.theta1, std::numeric_limits<double>::quiet_NaN(), p.force.k_p1, 0.0,
                 p.force.f_d, p.adapt.k_eps1, ini.eps1, ini.d_hat},
            NArm{{h, 0.0}, p.plant.theta2, std::numeric_limits<double>::quiet_NaN(), p.force.k_p2, 0.0,
                 p.force.f_d, p.adapt.k_eps2, ini.eps2, ini.d_hat}};
  n.adapt.enabled = p.adapt.enabled;
  n.adapt.k_delta = p.adapt.k_delta;
  n.adapt.t_on = p.adapt.t_on;
  n.adapt.t_off = p.adapt.t_off;
  n.motion = p.motion;
  n.phi_o0 = ini.phi_o;
  return n;
}

const char* to_string(NArmSensing s) { return s == NArmSensing::exact ? "exact" : "force"; }
const char* to_string(NArmAdaptation::Law l) { return l == NArmAdaptation::Law::shared ? "shared" : "per_arm"; }

}  // namespace comanip
