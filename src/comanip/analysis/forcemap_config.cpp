#include "comanip/analysis/forcemap_config.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <stdexcept>

#include "comanip/model/coordination.hpp"
#include "comanip/model/geometry.hpp"

namespace comanip {

ForceMapSpec forcemap_spec(const Config& c, const std::string& eps1_deg, const std::string& eps2_deg,
                           const std::vector<double>& k_p1, const std::vector<double>& k_p2, double max_points) {
  ForceMapSpec s;
  s.eps1 = parse_axis("--eps1-deg", eps1_deg, rad(1.0));
  s.eps2 = parse_axis("--eps2-deg", eps2_deg, rad(1.0));
  s.k_p1 = k_p1.empty() ? std::vector<double>{c.params.force.k_p1} : k_p1;
  s.k_p2 = k_p2.empty() ? std::vector<double>{c.params.force.k_p2} : k_p2;
  s.v_o = c.params.motion.v_o.value;
  s.v_omega_hat = v_omega_hat(c.initial.d_hat, c.params.motion.phi_dot.value);  // (17)
  s.f_d = c.params.force.f_d;
  if (!(std::isfinite(max_points) && max_points >= 1))
    throw std::invalid_argument(fmt::format("--max-points must be >= 1, got {}", max_points));
  s.max_points = static_cast<std::size_t>(std::min(max_points, 1e18));
  s.validate();
  return s;
}

GainSplitRange gain_split_range(const ForceMapSpec& s, double kp_total, double kp_min_fraction) {
  const double K = kp_total > 0 ? kp_total : s.k_p1.front() + s.k_p2.front();
  if (!(std::isfinite(kp_total) && kp_total >= 0))
    throw std::invalid_argument(fmt::format("--kp-total must be finite and > 0, got {}", kp_total));
  if (!(kp_min_fraction >= 0 && kp_min_fraction <= 0.5))
    throw std::invalid_argument(fmt::format("--kp-min-fraction must lie in [0, 0.5], got {}", kp_min_fraction));
  return {K, kp_min_fraction * K};
}

}  // namespace comanip
