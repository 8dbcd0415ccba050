#include "comanip/verify/reach.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <iterator>
#include <limits>
#include <stdexcept>

#include "comanip/model/lyapunov.hpp"

namespace comanip::verify {

Interval ReducedSeriesProblem::inverse_of(double d) { return Interval(1.0) / Interval(d); }

ReducedSeriesProblem::ReducedSeriesProblem(ModelParams params) : p(std::move(params)) {
  p.validate();
  delta = inverse_of(p.plant.d);
  if (!p.adapt.enabled || p.adapt.t_on > 0 || std::isfinite(p.adapt.t_off))
    throw std::invalid_argument(fmt::format(
        "validated integration needs the adaptive law on from t = 0 and never off, got adapt.t_on = {}, adapt.t_off = {}",
        p.adapt.t_on, p.adapt.t_off));
  if (p.motion.v_o.kind != Signal::Kind::constant)
    throw std::invalid_argument(fmt::format("validated integration needs a constant motion.v_o, got a {} signal",
                                            to_string(p.motion.v_o.kind)));
  const auto k = p.motion.phi_dot.kind;
  if (k != Signal::Kind::constant && k != Signal::Kind::sinusoid)
    throw std::invalid_argument(fmt::format(
        "validated integration needs motion.phi_dot constant or a sinusoid, got a {} signal", to_string(k)));
}

Interval ReducedSeriesProblem::phi_dot(const Interval& t) const { return signal(p.motion.phi_dot, Series<Interval>(1, t))[0]; }

Interval ReducedSeriesProblem::force(const IVec<3>& x, const Interval& t) const {
  const Errors<Interval> e{x[0], x[1], 0.5 * phi_dot(t) / x[2], p.motion.v_o.value};
  return force_terms(trig(e), e, p.force).f;  // (23), as ReducedModel::events
}

void ReachOptions::validate() const {
  if (!(horizon > 0) || !std::isfinite(horizon))
    throw std::invalid_argument(fmt::format("prove.horizon must be finite and > 0, got {}", horizon));
  if (!(max_width > 0)) throw std::invalid_argument(fmt::format("prove.max_width must be > 0, got {}", max_width));
  if (!(after_touch >= 0) || !std::isfinite(after_touch))
    throw std::invalid_argument(fmt::format("prove.after_touch must be finite and >= 0, got {}", after_touch));
  if (max_depth < 0 || max_depth > 60)
    throw std::invalid_argument(fmt::format("prove.max_depth must be in 0..60, got {}", max_depth));
  if (threads < 1 || threads > 1024)
    throw std::invalid_argument(fmt::format("prove.threads must be in 1..1024, got {}", threads));
  integrator.validate();
}

const char* to_string(BoxFate f) {
  switch (f) {
    case BoxFate::converges: return "converges";
    case BoxFate::fails: return "fails";
    case BoxFate::unresolved: return "unresolved";
  }
  return "?";
}

double InitialBox::volume() const { return (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]); }

IVec<3> state_box(const InitialBox& b) {
  return {Interval(b.lo[0], b.hi[0]), Interval(b.lo[1], b.hi[1]), Interval(1.0) / Interval(b.lo[2], b.hi[2])};
}

namespace {

/// -1, 0 (possibly zero) or +1.
int sign(const Interval& a) { return certainly_positive(a) ? 1 : certainly_negative(a) ? -1 : 0; }

double max_width(const IVec<3>& x) {
  double w = 0;
  for (const auto& v : x) w = std::max(w, width(v));
  return w;
}

}  // namespace

BoxOutcome prove_box(const ReducedSeriesProblem& problem, const InitialBox& box, double c_lo,
                     const ReachOptions& o, const std::function<void(const StepEnclosure<3>&)>& trace) {
  BoxOutcome out;
  const ModelParams& p = problem.p;
  const Interval half_pi = Interval::pi() / 2.0;
  const Interval& delta = problem.delta;  // V_w's delta: the dynamics' interval, holding the exact 1/d
  const Interval level(c_lo);
  const bool sensing = !o.ideal_sensing;

  const IVec<3> x0 = state_box(box);
  auto inside_domain = [&](const IVec<3>& x) {
    return certainly_lt(-half_pi, x[0]) && certainly_lt(x[0], half_pi) && certainly_lt(-half_pi, x[1]) &&
           certainly_lt(x[1], half_pi) && certainly_positive(x[2]);
  };
  auto in_certified = [&](const IVec<3>& x) {
    return inside_domain(x) && certainly_lt(lyapunov(x[0], x[1], x[2], delta, p.adapt.k_delta), level);
  };
  // The set x_c + B R at a step's end is a parallelepiped, often much thinner than
  // its hull (the step-end box): V_w is convex and the domain a convex box, so the
  // parallelepiped lies in {V_w < c_lo} and the domain when every corner does.
  auto set_in_certified = [&](const LohnerSet<3>& s) {
    for (const IVec<3>& c : s.corners())
      if (!in_certified(c)) return false;
    return true;
  };
  auto beyond_boundary = [&](const IVec<3>& x) {
    for (int i = 0; i < 2; ++i)
      if (certainly_lt(half_pi, x[i]) || certainly_lt(x[i], -half_pi)) return true;
    return false;
  };
  const int f_sign0 = sensing ? sign(problem.force(x0, Interval(0.0))) : 0;

  out.width_end = max_width(x0);
  if (!inside_domain(x0)) {
    out.reason = "box meets the validity boundary or delta_hat <= 0 at t = 0";
    return out;
  }
  if (sensing && f_sign0 == 0) {
    out.reason = "box meets f = 0 at t = 0";
    return out;
  }
  if (in_certified(x0)) {
    out.fate = BoxFate::converges;
    out.reason = "certified set";
    return out;
  }

  LohnerSet<3> set = LohnerSet<3>::box(x0);
  if (o.record_chain) out.start = set;
  auto proven = [&](BoxFate fate, const char* reason) {
    out.fate = fate;
    out.reason = reason;
    return out;
  };
  double t = 0, h = o.integrator.h_max;
  double touched_at = -1;
  std::string touched;
  StepEnclosure<3> step;
  while (t < o.horizon) {
    while (t + h > o.horizon && h > o.integrator.h_min) h /= 2;
    if (!validated_step(problem, set, t, h, o.integrator, step)) {
      ++out.rejected;
      h /= 2;
      if (h < o.integrator.h_min) {
        out.reason = fmt::format("no a-priori enclosure with h >= {} s", o.integrator.h_min);
        break;
      }
      continue;
    }
    ++out.steps;
    t = step.t1;
    out.t = t;
    out.width_end = max_width(step.end);
    if (trace) trace(step);
    if (o.record_chain) out.chain.push_back(step);
    // the enclosure over the step against the singular sets
    if (touched_at < 0) {
      const Interval T(step.t0, step.t1);
      if (!inside_domain(step.over))
        touched = "the enclosure meets |eps_i| = pi/2 or delta_hat = 0";
      else if (sensing && sign(problem.force(step.over, T)) != f_sign0)
        touched = "the enclosure meets f = 0";
      if (!touched.empty()) touched_at = t;
    }
    if (touched_at < 0 && in_certified(step.end)) return proven(BoxFate::converges, "certified set");
    if (touched_at < 0 && set_in_certified(step.set))
      return proven(BoxFate::converges, "certified set (the corners of its parallelepiped)");
    if (beyond_boundary(step.end)) return proven(BoxFate::fails, "crossed |eps_i| = pi/2");
    if (sensing && sign(problem.force(step.end, Interval(t))) == -f_sign0) return proven(BoxFate::fails, "crossed f = 0");
    if (touched_at >= 0 && t - touched_at >= o.after_touch) {
      out.reason = touched + fmt::format(" at t <= {} s", touched_at);
      break;
    }
    if (out.width_end > o.max_width || !std::isfinite(out.width_end)) {
      out.reason = fmt::format("enclosure wider than {}", o.max_width);
      break;
    }
    h = std::min(2 * h, o.integrator.h_max);
  }
  if (out.reason.empty()) out.reason = touched_at >= 0 ? touched + fmt::format(" at t <= {} s", touched_at) : "horizon";
  out.chain.clear();  // unresolved: no chain to certify
  return out;
}

std::vector<ProvenBox> prove_region(const ReducedSeriesProblem& problem, const InitialBox& root, double c_lo,
                                    const ReachOptions& o,
                                    const std::function<void(const std::vector<ProvenBox>&)>& progress,
                                    const RegionJournal* journal, const RegionRanks* ranks) {
  o.validate();
  for (int i = 0; i < 3; ++i)
    if (!(root.lo[i] <= root.hi[i]) || !std::isfinite(root.lo[i]) || !std::isfinite(root.hi[i]))
      throw std::invalid_argument(fmt::format("box coordinate {} must be finite with lo <= hi, got [{}, {}]", i,
                                              root.lo[i], root.hi[i]));
  if (!(root.lo[2] > 0)) throw std::invalid_argument(fmt::format("box d_hat must be > 0, got {}", root.lo[2]));
  const int rank = ranks ? ranks->rank : 0, size = ranks ? ranks->size : 1;
  if (size < 1 || rank < 0 || rank >= size || (size > 1 && !ranks->share))
    throw std::invalid_argument(fmt::format("prove: rank {} of {} processes", rank, size));
  if (size > 1 && o.record_chain)
    throw std::invalid_argument("prove: enclosure chains for a certificate need a single process");
  // In rounds (breadth first: one depth per round; best first: the best boxes of the
  // pool), the boxes of a round in parallel (rank i % size proves box i); each box's
  // place in the tree is its path ('0' the lower half, '1' the upper), and the leaves
  // sorted by path are in depth-first order. Every unresolved box above max_depth is
  // split whatever the order, so the leaves, and the output, do not depend on the order,
  // the threads or the ranks.
  struct Node {
    InitialBox box;
    int depth = 0;
    std::string path;
    double priority = 0;  ///< Order::best: how long the parent's enclosure lasted [s]
  };
  // the widest coordinate relative to the root box, and its midpoint
  auto halving = [&](const InitialBox& b) {
    int k = 0;
    double best = -1;
    for (int c = 0; c < 3; ++c) {
      const double scale = root.hi[c] - root.lo[c];
      const double w = scale > 0 ? (b.hi[c] - b.lo[c]) / scale : 0;
      if (w > best) best = w, k = c;
    }
    return std::pair<int, double>{k, 0.5 * b.lo[k] + 0.5 * b.hi[k]};
  };
  std::vector<Node> pool{{root, 0, "", 0}};  // the boxes not proved yet
  std::vector<Node> frontier;                 // this round's
  std::vector<ProvenBox> done;
  std::vector<std::string> done_path;
  const std::size_t best_round = static_cast<std::size_t>(8 * o.threads * size);
  while (!pool.empty()) {
    if (o.order == ReachOptions::Order::breadth || pool.size() <= best_round) {
      frontier = std::move(pool);
      pool.clear();
    } else {  // the best_round best boxes, in an order every rank computes alike
      // within best_lead levels of the shallowest pending box (deeper ones wait): on its
      // own, the parent's survival time digs deep where enclosures last but do not prove
      int shallowest = pool.front().depth;
      for (const Node& nd : pool) shallowest = std::min(shallowest, nd.depth);
      constexpr int best_lead = 2;
      std::sort(pool.begin(), pool.end(), [&](const Node& a, const Node& b) {
        const bool wa = a.depth > shallowest + best_lead, wb = b.depth > shallowest + best_lead;
        if (wa != wb) return wb;
        if (a.priority != b.priority) return a.priority > b.priority;
        if (a.depth != b.depth) return a.depth < b.depth;
        return a.path < b.path;
      });
      frontier.assign(std::make_move_iterator(pool.begin()),
                      std::make_move_iterator(pool.begin() + static_cast<std::ptrdiff_t>(best_round)));
      pool.erase(pool.begin(), pool.begin() + static_cast<std::ptrdiff_t>(best_round));
    }
    const long n = static_cast<long>(frontier.size());
    std::vector<ProvenBox> results(frontier.size());
    std::vector<char> split(frontier.size(), 0), resumed(frontier.size(), 0), proved(frontier.size(), 0);
    std::exception_ptr error;
    std::string error_text;
    // whether node i, with its outcome in results[i], is split (and otherwise a leaf)
    auto splits = [&](long i) {
      const Node& node = frontier[static_cast<std::size_t>(i)];
      const ProvenBox& pb = results[static_cast<std::size_t>(i)];
      const bool more = !resumed[static_cast<std::size_t>(i)] && pb.outcome.fate == BoxFate::unresolved &&
                        node.depth < o.max_depth;
      const auto [k, at] = halving(node.box);
      return more && at > node.box.lo[k] && at < node.box.hi[k];
    };
    // a finished node: a leaf goes to done and progress; the journal records it (under the lock)
    auto finish = [&](long i) {
      const Node& node = frontier[static_cast<std::size_t>(i)];
      const ProvenBox& pb = results[static_cast<std::size_t>(i)];
      if (!split[static_cast<std::size_t>(i)]) {
        done.push_back(pb);
        done_path.push_back(node.path);
        if (progress) progress(done);
      }
      if (!resumed[static_cast<std::size_t>(i)] && journal && journal->record)
        journal->record(node.path, split[static_cast<std::size_t>(i)] ? nullptr : &pb);
    };
#pragma omp parallel for schedule(dynamic, 1) num_threads(o.threads)
    for (long i = 0; i < n; ++i) {
      const Node& node = frontier[static_cast<std::size_t>(i)];
      ProvenBox& pb = results[static_cast<std::size_t>(i)];
      const std::optional<BoxOutcome>* prior = nullptr;  // the node's fate in the interrupted run
      if (journal) {
        const auto it = journal->known.find(node.path);
        if (it != journal->known.end()) prior = &it->second;
      }
      resumed[static_cast<std::size_t>(i)] = prior != nullptr;
      if (prior && !*prior) {  // split
        split[static_cast<std::size_t>(i)] = 1;
        continue;
      }
      if (!prior && i % size != rank) continue;  // another rank's box
      try {
        pb = ProvenBox{node.box, node.depth, prior ? **prior : prove_box(problem, node.box, c_lo, o)};
      } catch (const std::exception& e) {
#pragma omp critical(comanip_prove_region)
        if (!error) error = std::current_exception(), error_text = e.what();
        continue;
      } catch (...) {
#pragma omp critical(comanip_prove_region)
        if (!error) error = std::current_exception(), error_text = "unknown error";
        continue;
      }
      proved[static_cast<std::size_t>(i)] = !prior;
      split[static_cast<std::size_t>(i)] = splits(i);
#pragma omp critical(comanip_prove_region)
      finish(i);
    }
    if (size > 1) {  // every rank's outcomes of this round, the same on all ranks
      std::vector<std::pair<long, BoxOutcome>> mine;
      for (long i = 0; i < n; ++i)
        if (proved[static_cast<std::size_t>(i)]) mine.emplace_back(i, results[static_cast<std::size_t>(i)].outcome);
      auto [all, any_error] = ranks->share(mine, error ? error_text : std::string());
      if (error) std::rethrow_exception(error);
      if (!any_error.empty()) throw std::runtime_error(any_error);
      for (auto& [i, outcome] : all) {
        if (i < 0 || i >= n || i % size == rank || resumed[static_cast<std::size_t>(i)])
          continue;  // this rank's own, or known to every rank from the journal
        const Node& node = frontier[static_cast<std::size_t>(i)];
        results[static_cast<std::size_t>(i)] = ProvenBox{node.box, node.depth, std::move(outcome)};
        split[static_cast<std::size_t>(i)] = splits(i);
        finish(i);
      }
    }
    if (error) std::rethrow_exception(error);
    for (long i = 0; i < n; ++i) {
      if (!split[static_cast<std::size_t>(i)]) continue;
      const Node& node = frontier[static_cast<std::size_t>(i)];
      const auto [k, at] = halving(node.box);
      Node left = node, right = node;
      left.box.hi[k] = at;
      right.box.lo[k] = at;
      left.depth = right.depth = node.depth + 1;
      left.path += '0';
      right.path += '1';
      // a resumed split node's outcome is not in the journal: its children keep its priority
      if (!resumed[static_cast<std::size_t>(i)]) left.priority = right.priority = results[static_cast<std::size_t>(i)].outcome.t;
      pool.push_back(std::move(left));
      pool.push_back(std::move(right));
    }
  }
  std::vector<std::size_t> order(done.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return done_path[a] < done_path[b]; });
  std::vector<ProvenBox> leaves;
  leaves.reserve(done.size());
  for (std::size_t i : order) leaves.push_back(std::move(done[i]));
  return leaves;
}

}  // namespace comanip::verify
