#pragma once
// A force map's inputs from a run configuration, as `comanip forcemap` and the
// Python module's forcemap() take them: the (eps1, eps2) axes in degrees as
// "MIN:MAX:N", the gain lists (empty: the config's force.k_p1 / k_p2), v_o^d and
// phi_dot^d's constant parts, d_hat(0) for (17), f^d.
#include <string>
#include <vector>

#include "comanip/analysis/forcemap.hpp"
#include "comanip/io/config.hpp"

namespace comanip {

/// Validated; throws std::invalid_argument naming the option ("--eps1-deg", "--max-points", ...).
ForceMapSpec forcemap_spec(const Config& c, const std::string& eps1_deg, const std::string& eps2_deg,
                           const std::vector<double>& k_p1, const std::vector<double>& k_p2, double max_points);

/// The gain split's total K (kp_total, or 0 for the first k_p1 + k_p2) and its
/// smallest share k_min = kp_min_fraction K; throws std::invalid_argument naming the option.
struct GainSplitRange {
  double k_total = 0, k_min = 0;
};
GainSplitRange gain_split_range(const ForceMapSpec& s, double kp_total, double kp_min_fraction);

}  // namespace comanip
