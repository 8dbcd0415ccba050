#pragma once
// Force maps over (eps1, eps2, k_p1, k_p2), the zero-force-error sets and the
// excitation condition (45), and the gain split at fixed total gain (Sections II-D, III).
//
// With c_i = cos eps_i, s_i = sin eps_i, v = v_o^d, w = v_omega_hat (17):
//   N = (s2 - s1) v + (s1 + s2) w - f^d (k_p1 c1 + k_p2 c2),  D = k_p1 c1^2 + k_p2 c2^2
//   f = N / D,  df1 = -f c1 - f^d,  df2 = f c2 + f^d                        (20)-(24)
// Sign convention as in coordination.hpp: f > 0 compresses; the loop settles at
// f = -f^d, so "f = f^d" of the paper's convention is f + f^d = 0 here; the
// force deviation e_f = f + f^d is what "the interaction force misses its set
// point" means in either convention.
//
// Zero sets (derived in docs/forcemap.md):
//   f^d = 0:  f = df1 = df2 = 0  <=>  (v - w) sin eps1 = (v + w) sin eps2
//             <=>  tan((eps1 - eps2)/2) v = tan((eps1 + eps2)/2) w,  i.e. (27) = equality in (45).
//   df1 = 0:  c1 [(v + w) s2 - (v - w) s1] = f^d k_p2 c2 (c1 - c2)
//   df2 = 0:  c2 [(v + w) s2 - (v - w) s1] = -f^d k_p1 c1 (c1 - c2)
//   e_f = 0:  (v + w) s2 - (v - w) s1 = f^d [k_p1 c1 (1 - c1) + k_p2 c2 (1 - c2)]
// For f^d != 0, df1 = df2 = 0 together only at c1 = c2 with (eps1 = eps2, w = 0) (25)
// or (eps1 = -eps2, v = 0) (26), or at eps = 0.
//
// Gain split: with k_p2 = K - k_p1, e_f(k_p1) is a ratio of two affine functions
// of k_p1 (a Moebius map), hence monotone on [k_min, K - k_min]: its minimum of
// |e_f| is the root of the numerator if that lies inside, else an end point.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "comanip/model/parameters.hpp"

namespace comanip {

/// n equally spaced values from min to max (n = 1 needs min == max).
struct GridAxis {
  double min = 0.0;   ///< first value
  double max = 0.0;   ///< last value
  std::size_t n = 0;  ///< number of values
  double at(std::size_t i) const { return n == 1 ? min : min + (max - min) * (double(i) / double(n - 1)); }
  std::vector<double> values() const;
  /// Throws std::invalid_argument naming `name`: empty, non-finite, reversed, or n = 1 with min != max.
  void validate(const std::string& name) const;
};

/// Parses "MIN:MAX:N" (scale multiplies MIN and MAX, e.g. deg -> rad); throws std::invalid_argument naming `name`.
GridAxis parse_axis(const std::string& name, const std::string& text, double scale = 1.0);

/// What a force map is computed over.
struct ForceMapSpec {
  GridAxis eps1;                 ///< [rad], |eps1| < pi/2 (domain of (44))
  GridAxis eps2;                 ///< [rad], |eps2| < pi/2
  std::vector<double> k_p1;      ///< force gains of arm 1 [m/(N s)], each > 0
  std::vector<double> k_p2;      ///< force gains of arm 2 [m/(N s)], each > 0
  double v_o = 0.0;              ///< v_o^d [m/s]
  double v_omega_hat = 0.0;      ///< (17) d_hat phi_dot_o^d / 2 [m/s]
  double f_d = 0.0;              ///< f^d [N]
  std::size_t max_points = 100'000'000;  ///< memory guard: 3 doubles are stored per point
  std::size_t points() const;    ///< product of the four axis lengths (saturates at SIZE_MAX)
  void validate() const;         ///< throws std::invalid_argument naming the field
};

/// f, df1, df2 on the grid, index ((a * n_kp2 + b) * n_eps1 + i) * n_eps2 + j for
/// k_p1[a], k_p2[b], eps1[i], eps2[j].
struct ForceMap {
  ForceMapSpec spec;
  std::vector<double> f, df1, df2;  ///< [N]
  std::size_t index(std::size_t a, std::size_t b, std::size_t i, std::size_t j) const {
    return ((a * spec.k_p2.size() + b) * spec.eps1.n + i) * spec.eps2.n + j;
  }
};

/// Validates and computes the map (sin/cos once per axis value; the inner loop over
/// eps2 is one division and a few multiply-adds per point).
ForceMap compute_forcemap(const ForceMapSpec& spec);
/// The same into caller-owned arrays of spec.points() doubles each (no validation).
void compute_forcemap_into(const ForceMapSpec& spec, double* f, double* df1, double* df2);

/// Closed form and its analytic first derivatives at one point.
struct ForceGradient {
  double f = 0, df1 = 0, df2 = 0;                    ///< [N]
  double f_eps1 = 0, f_eps2 = 0;                     ///< df/d eps_i [N/rad]
  double f_kp1 = 0, f_kp2 = 0;                       ///< df/d k_p,i [N^2 s/m]
  double df1_eps1 = 0, df1_eps2 = 0, df1_kp1 = 0, df1_kp2 = 0;
  double df2_eps1 = 0, df2_eps2 = 0, df2_kp1 = 0, df2_kp2 = 0;
};
ForceGradient force_gradient(double eps1, double eps2, double v_o, double v_omega_hat, const ForceControl& fc);

/// Which zero set: the force deviation e_f = f + f^d, or one arm's force error.
enum class ZeroCurve { force_deviation, df1, df2 };
const char* to_string(ZeroCurve c);
/// e_f, df1 or df2 at one point (closed form).
double zero_function(ZeroCurve c, double eps1, double eps2, double v_o, double v_omega_hat, const ForceControl& fc);

struct Polyline {
  ZeroCurve curve = ZeroCurve::force_deviation;
  double k_p1 = 0, k_p2 = 0;
  bool closed = false;
  std::vector<std::array<double, 2>> points;  ///< (eps1, eps2) [rad]
};

/// Zero set of `curve` on the (eps1, eps2) grid of `spec` for one gain pair: marching
/// squares on the grid values, each crossing refined by bisection along its cell edge
/// to |g| <= 4 eps_machine * scale, segments linked into polylines. Crossings that are
/// sign changes through a pole (|g| does not shrink) are dropped.
std::vector<Polyline> zero_set(const ForceMapSpec& spec, ZeroCurve curve, double k_p1, double k_p2);

/// f^d = 0: the zero-force curve eps2(eps1) = asin(rho sin eps1), rho = (v - w)/(v + w);
/// NaN where |rho sin eps1| > 1 or v + w = 0 (then the set is eps1 = 0).
double zero_force_eps2(double eps1, double v_o, double v_omega_hat);

/// How a set of zero-set polylines relates to the equality set of (45).
struct ExcitationComparison {
  std::size_t points = 0;
  double max_g = 0;            ///< max |e_f|, |df1| or |df2| on the points [N]
  double max_excitation = 0;   ///< max |excitation_residual (45)| on the points [m/s]
  double max_eps2_offset = 0;  ///< max |eps2 - zero_force_eps2(eps1)| where defined [rad]
};
ExcitationComparison compare_excitation(const std::vector<Polyline>& lines, double v_o, double v_omega_hat,
                                        const ForceControl& fc);

/// Optimal split of a fixed total gain K = k_p1 + k_p2, k_p,i in [k_min, K - k_min].
struct GainSplit {
  double k_p1 = 0, k_p2 = 0;   ///< [m/(N s)]
  double deviation = 0;        ///< e_f = f + f^d at the optimum [N]
  double deviation_equal = 0;  ///< e_f at k_p1 = k_p2 = K/2 [N]
  bool interior = false;       ///< the optimum makes e_f = 0 inside the interval
};
/// @throws std::invalid_argument if K or k_min is not finite, K <= 0, or k_min outside [0, K/2].
GainSplit optimal_split(double eps1, double eps2, double v_o, double v_omega_hat, double f_d, double K,
                        double k_min);

/// One numerical check of a special case of Section II-D.
struct SpecialCase {
  std::string name;         ///< e.g. "(25) translation, c_hat1 = c_hat2"
  double eps1 = 0, eps2 = 0, v_o = 0, v_omega_hat = 0, f_d = 0;  ///< where it was evaluated
  double f = 0, df1 = 0, df2 = 0;   ///< closed form [N]
  double f_full = 0;                ///< FullModel's numerical constraint solve [N]
  std::string claim;                ///< what is checked, e.g. "df1 = df2 = 0, f = -f^d / cos eps"
  double residual = 0;              ///< max |.| of the claim's defect [N]
  double deviation = 0;             ///< e_f = f + f^d [N]
  double excitation = 0;            ///< excitation_residual (45) [m/s]
  bool holds = false;               ///< residual <= 64 eps_machine * force scale
};
/// (25), (26), (27) with three solutions other than (28), each for f^d = 0 and f^d = f_d;
/// v, w default to 0.05 m/s and 0.021 m/s where zero.
std::vector<SpecialCase> special_cases(double v_o, double v_omega_hat, double f_d, double k_p1, double k_p2,
                                       double d_hat);

}  // namespace comanip
