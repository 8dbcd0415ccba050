#pragma once
// Branch-and-bound proof of the certified level c* (docs/roa.md §3).
//
// V_w = (eps1^2 + eps2^2 + (delta_hat - delta)^2 / k_delta) / 2 decreases along (39)
// while adapting, so {V_w < c} is invariant once it holds no point of a singular
// set. The prover bounds V_w from below on each set, over
// (eps1, eps2) in (-pi/2, pi/2)^2, delta_hat > 0 and (v_o^d, phi_dot^d) in an
// enclosure of the desired motion's range over the adaptation window:
//   force          {f = 0 while adapting} (sensing (44) only), with delta_hat on
//                  it in closed form (zero_force(), coordination.hpp): boxes over
//                  (eps1, eps2, v_o^d, phi_dot^d);
//   delta_zero     {delta_hat = 0};
//   eps1_boundary, eps2_boundary   {|eps_i| = pi/2}, the validity boundary of
//                  (44) (it holds {cos eps1 = cos eps2 = 0}, where D = 0).
// A box is a leaf when the set provably misses it (the closed-form delta_hat is
// <= 0 on all of it), or when an interval lower bound of V_w on it (natural
// extension, or the mean-value form with an interval gradient and Baumann's
// centre) is within the relative gap of, or above, the incumbent, the smallest
// V_w found at a point of a set. Every bound is MPFI interval arithmetic
// (verify/interval.hpp) on the model's own closed forms.
#include <array>
#include <iosfwd>
#include <string>
#include <vector>

#include "comanip/model/parameters.hpp"

namespace comanip::verify {

/// The question the proof answers: parameters and the motion's range.
struct LevelProblem {
  double d = 0.485;        ///< true grasp distance [m]
  double k_delta = 33.0;   ///< weight of V_w [m^-2]
  ForceControl force;      ///< k_p1, k_p2, f^d
  bool ideal_sensing = false;  ///< no force set (the arms know eps)
  std::array<double, 2> v_o{0, 0};      ///< enclosure of v_o^d over the window [m/s]
  std::array<double, 2> phi_dot{0, 0};  ///< enclosure of phi_dot^d over the window [rad/s]
  std::array<double, 2> v_o_seen{0, 0};      ///< values the signal takes (sampled): witnesses of the upper bound lie here
  std::array<double, 2> phi_dot_seen{0, 0};
  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// The problem for these parameters: the motion's enclosure over
/// [max(0, t_on), min(horizon, t_off)] by interval evaluation of each signal
/// (constant, sinusoid, step; a custom signal has none: std::invalid_argument).
LevelProblem level_problem(const ModelParams& p, double horizon, bool ideal_sensing);

struct ProverOptions {
  double rel_gap = 1e-6;       ///< stop refining a box once its bound is within this of the incumbent
  long max_boxes = 4'000'000;  ///< per set; beyond it the open boxes become leaves with the bound they have
  std::array<double, 4> hint{};  ///< a point (eps1, eps2, v_o, phi_dot) of the force set (e.g. sampled)
  bool has_hint = false;
  void validate() const;
};

enum class SetKind { force, delta_zero, eps1_boundary, eps2_boundary };
const char* to_string(SetKind k);

enum class Reason { split, misses, natural, mean_value };
const char* to_string(Reason r);

/// A node of a set's bisection tree. Boxes are (eps1, eps2, v_o^d, phi_dot^d).
struct Node {
  std::array<double, 4> lo{}, hi{};
  Reason reason = Reason::natural;
  int split_dim = -1;    ///< reason == split: children are [lo, at] and [at, hi] in this dimension
  double split_at = 0;
  int child[2]{-1, -1};
  double bound = 0;      ///< leaf (natural, mean_value): V_w >= bound on the set's part in the box
  std::array<double, 4> centre{};  ///< mean_value: the form's centre
};

struct SetProof {
  SetKind kind = SetKind::force;
  double lower = 0;  ///< proven: V_w >= lower on the set
  double upper = 0;  ///< V_w at witness, rounded up (inf if no point found)
  std::array<double, 4> witness{};  ///< (eps1, eps2, v_o, phi_dot); for the force set delta_hat = num / den there
  bool converged = true;  ///< false if the box limit stopped the refinement
  std::vector<Node> nodes;  ///< nodes[0] is the root
  long leaves() const;
};

struct LevelProof {
  LevelProblem problem;
  std::vector<SetProof> sets;
  double c_lo = 0;   ///< min of the sets' lower bounds: proven
  double c_hi = 0;   ///< min of the sets' upper bounds: attained (up to rounding up)
  double gap = 0;    ///< (c_hi - c_lo) / c_hi
  long boxes = 0;    ///< leaves over all sets
  std::string binding;  ///< the set with the smallest lower bound
  double seconds = 0;
  std::string arithmetic;
};

/// Half-width of the eps root box: the double just above pi/2 (the box holds the closed domain).
double eps_root();

LevelProof prove_level(const LevelProblem& problem, const ProverOptions& options = {});

/// The certificate (format: docs/roa.md §3.1); comanip check re-verifies it.
void write_certificate(const LevelProof& proof, std::ostream& out);

}  // namespace comanip::verify
