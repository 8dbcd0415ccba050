#pragma once
// Proven fates of boxes of initial states (eps1(0), eps2(0), d_hat(0)) of the
// reduced closed loop (39), by validated integration (verify/validated.hpp).
//
// A box is proven to converge when, at some time t*, the enclosure of all its
// solutions lies in the proven certified set {V_w < c_lo} (verify/prover.hpp) and the
// enclosures of every step before t* (the a-priori enclosures over [t, t + h]) stay
// off every singular set and the validity boundary: |eps_i| < pi/2 (cos eps_i != 0),
// delta_hat > 0, and f != 0 (with sensing (44)). From t* on the Lyapunov argument of
// docs/roa.md §3 applies to every solution: eps -> 0 with delta_hat bounded.
// A box is proven to fail when every solution provably crossed a boundary: the
// end-of-step enclosure lies entirely beyond |eps_i| = pi/2, or (sensing (44)) f has
// a certain sign on the box at t = 0 and the opposite certain sign on the enclosure
// later (the right-hand side (39) is smooth across both, so the enclosure is valid
// there). Anything else is unresolved.
//
// Scope: the adaptive law must be on from t = 0 and never off, v_o^d constant and
// phi_dot^d constant or a sinusoid (the series of other signals are not written);
// otherwise std::invalid_argument. The dynamics use delta = 1/d as an interval
// (outward rounded, it holds the exact 1/d), so every enclosure holds the solutions of
// the exact loop (39), as c_lo is proved for it; the floating-point integrators use
// 1/d rounded to double (docs/prove.md §1).
#include <array>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "comanip/model/coordination.hpp"
#include "comanip/model/parameters.hpp"
#include "comanip/model/reduced.hpp"
#include "comanip/verify/taylor.hpp"
#include "comanip/verify/validated.hpp"

namespace comanip::verify {

/// The reduced closed loop (39) on Taylor series: state (eps1, eps2, delta_hat), the
/// model's psi() (coordination.hpp) and adaptive_law() (reduced_terms.hpp) instantiated as written.
struct ReducedSeriesProblem {
  static constexpr int dim = 3;
  ModelParams p;
  Interval delta;  ///< 1/d, outward rounded: holds the exact 1/d

  /// 1/d as an interval: MPFI's division of the point d, outward rounded.
  static Interval inverse_of(double d);

  explicit ReducedSeriesProblem(ModelParams params);  ///< throws std::invalid_argument outside the scope

  /// A motion signal on the series type S (Series<C> or Jet<C>, verify/taylor.hpp).
  template <class S>
  S signal(const Signal& s, const S& t) const {
    using C = typename S::coefficient;
    if (s.kind == Signal::Kind::constant) return S(t.size(), C(s.value));
    return s.value + s.amplitude * sin(s.omega * t + s.phase);
  }

  template <class S>
  void rhs(const S& t, const std::array<S, dim>& x, std::array<S, dim>& dx) const {
    using C = typename S::coefficient;
    const S w = signal(p.motion.phi_dot, t);
    const Errors<S> e{x[0], x[1], 0.5 * w / x[2], p.motion.v_o.value};  // (17), (32)
    const S ps = psi(e, p.force, p.variants.psi);
    const S dl(x[2].size(), C(delta));  // the constant interval 1/d
    adaptive_law(x[0], x[1], x[2], ps, dl, p.adapt, dx[0], dx[1], dx[2]);
  }

  /// phi_dot^d over the time interval t.
  Interval phi_dot(const Interval& t) const;
  /// The interaction force f (23) over a box of states and times.
  Interval force(const IVec<3>& x, const Interval& t) const;
};

struct ReachOptions {
  double horizon = 300.0;     ///< longest validated integration [s]
  double max_width = 4.0;     ///< stop (unresolved) when an enclosure component is wider [rad, 1/m]
  double after_touch = 5.0;   ///< after touching a set, integrate this much longer for a proof of failure [s]
  bool ideal_sensing = false; ///< the arms know eps: f = 0 is no singular set
  int max_depth = 6;          ///< bisection depth limit (prove_region)
  bool record_chain = false;  ///< keep each proven box's enclosure chain (BoxOutcome::chain) for a certificate
  int threads = 1;            ///< boxes proved in parallel (prove_region; the leaves do not depend on it)
  /// The order prove_region proves the boxes in (the leaves do not depend on it, only how
  /// much is proven when a run is stopped early): breadth = one depth after another;
  /// best = among the pending boxes at most two levels deeper than the shallowest, those
  /// whose parent's enclosure lasted longest first (then the larger), in rounds of
  /// 8 x threads x ranks boxes (docs/prove.md §3 measures both).
  enum class Order { breadth, best } order = Order::breadth;
  ValidatedOptions integrator;
  void validate() const;      ///< throws std::invalid_argument naming the field
};

enum class BoxFate { converges, fails, unresolved };
const char* to_string(BoxFate f);

struct BoxOutcome {
  BoxFate fate = BoxFate::unresolved;
  std::string reason;   ///< "certified set" (its box, or the corners of its parallelepiped) / which set was crossed / why unresolved
  double t = 0;         ///< time of the proof, or where the integration stopped [s]
  long steps = 0;       ///< accepted validated steps
  long rejected = 0;    ///< steps retried with h / 2
  double width_end = 0; ///< max component width of the last enclosure
  /// With ReachOptions::record_chain and a proven fate: the initial set and every accepted step.
  LohnerSet<3> start;
  std::vector<StepEnclosure<3>> chain;
};

/// A box of initial states (eps1, eps2, d_hat) [rad, rad, m]: lo <= hi componentwise.
struct InitialBox {
  std::array<double, 3> lo{}, hi{};
  double volume() const;
};

/// The state box (eps1, eps2, delta_hat = 1 / d_hat), outward rounded.
IVec<3> state_box(const InitialBox& b);

/// Proves the fate of one box against the proven level c_lo. trace (optional) receives
/// every accepted step's enclosures.
BoxOutcome prove_box(const ReducedSeriesProblem& problem, const InitialBox& box, double c_lo,
                     const ReachOptions& options,
                     const std::function<void(const StepEnclosure<3>&)>& trace = {});

struct ProvenBox {
  InitialBox box;
  int depth = 0;
  BoxOutcome outcome;
};

/// The finished nodes of an interrupted bisection (comanip prove --resume), keyed by their
/// path in the tree ('0' the lower half, '1' the upper; the root is ""): nullopt for a
/// split node, else the leaf's outcome (without its chain). record, if set, is called
/// under the lock for every node finished in this run (leaf null for a split node).
struct RegionJournal {
  std::map<std::string, std::optional<BoxOutcome>> known;
  std::function<void(const std::string& path, const ProvenBox* leaf)> record;
};

/// The processes of a distributed bisection (comanip prove under mpirun): box i of each
/// round (one depth) is proved by rank i % size; share(mine) is called by every rank once
/// per round with the outcomes it proved (box index, outcome; chains are not shared) and
/// returns every rank's, so that all ranks go on with the same tree. A rank whose round
/// failed passes its error's message in share's second argument; share returns the first
/// such message of any rank in its second result (prove_region then throws it everywhere).
struct RegionRanks {
  int rank = 0, size = 1;
  std::function<std::pair<std::vector<std::pair<long, BoxOutcome>>, std::string>(
      const std::vector<std::pair<long, BoxOutcome>>& mine, const std::string& error)>
      share;
};

/// Bisection: a box neither converging nor failing is split in half along its widest
/// coordinate (relative to the root box) until options.max_depth; leaves in depth-first
/// order (the same for every run, thread and rank count). progress(the leaves so far, in
/// the order they finished) is called under a lock; journal->record for every node
/// finished in this run (with ranks: for the other ranks' nodes after each round).
/// @pre with ranks->size > 1, no ReachOptions::record_chain (chains stay on their rank).
std::vector<ProvenBox> prove_region(const ReducedSeriesProblem& problem, const InitialBox& root, double c_lo,
                                    const ReachOptions& options,
                                    const std::function<void(const std::vector<ProvenBox>&)>& progress = {},
                                    const RegionJournal* journal = nullptr, const RegionRanks* ranks = nullptr);

/// What a certificate of proven boxes records about the problem (reach_certificate.cpp).
struct ReachCertificateInput {
  const ReducedSeriesProblem* problem = nullptr;
  ReachOptions options;
  InitialBox root;
  double c_lo = 0;
  std::string level_certificate;  ///< the text of the c_lo certificate (verify/prover.hpp write_certificate)
};

/// Writes the certificate of proven boxes (docs/prove.md §5): every leaf with its fate,
/// and for each proven leaf its enclosure chain in hex floats; comanip check re-verifies it
/// (verify/reach_checker.hpp). The leaves need ReachOptions::record_chain.
void write_reach_certificate(const ReachCertificateInput& in, const std::vector<ProvenBox>& leaves, std::ostream& out);

}  // namespace comanip::verify
