// The test problems as lanes models (lane_problems.hpp): the right-hand side
// and the event are rates.hpp's templates on the register type V; no event
// screen (has_screen = false: every step scans its interior points, as run()).
#include "integrate/lane_problems.hpp"

#if defined(__x86_64__) && defined(__AVX2__) && defined(__FMA__)
#include "comanip/integrate/lane_simd.hpp"
#include "comanip/integrate/lane_runner.hpp"
#include "problems/rates.hpp"

namespace comanip::batch::COMANIP_LANE_NS {
namespace {

/// A problem of rates.hpp as a lanes model: n states, one event (g = 1 for "never").
template <int n, class Rates, class Event>
struct ProblemLanes {
  static constexpr int N = n, NE = 1, NA = 0, NB = n, n_aux = 0;
  static constexpr bool has_screen = false;
  using S = Vec<N>;
  using G = Ev<NE, NA>;
  using Box = Vec<N>;
  struct Ref {};
  Rates rates;
  Event event;
  void eval(V, const S& x, S& dx, G* g, const Ref* = nullptr) const {
    rates(x.v, dx.v);
    if (g) g->v[0] = event(x.v);
  }
  Ref reference(const S&, const G&) const { return {}; }
  void idle(double* x) const {
    for (int i = 0; i < N; ++i) x[i] = 1.0;
  }
  void aux(const G&, int, double*) const {}
  M screen(const G&, const S&, V, V, const Box&) const { return M{}; }
  Box fbound(const G&, const S&, V, V, const Box&, const S&) const {
    Box b;
    for (int i = 0; i < N; ++i) b.v[i] = splat(__builtin_inf());
    return b;
  }
};

struct Never {
  V operator()(const V*) const { return splat(1.0); }
};
struct Level {
  double level;
  V operator()(const V* x) const { return problems::level_crossing(level, x); }
};
struct DecayRates {
  double lambda;
  void operator()(const V* x, V* dx) const { problems::decay_rates(lambda, x, dx); }
};
struct BlowUpRates {
  void operator()(const V* x, V* dx) const { problems::blow_up_rates(x, dx); }
};
struct OscillatorRates {
  void operator()(const V* x, V* dx) const { problems::oscillator_rates(x, dx); }
};

template <class Model, class Done>
void run(const Numerics& n, const Model& m, void* ctx, Next next, Observe observe, Done done) {
  Runner<Model>(n, m, ctx, next, observe, done).run();
}

}  // namespace

void run_problem(const LaneProblemSpec& s, const Numerics& n, void* ctx, Next next, Observe observe, Done1 done1,
                 Done2 done2) {
  switch (s.problem) {
    case LaneProblem::decay:
      return run(n, ProblemLanes<1, DecayRates, Never>{{s.lambda}, {}}, ctx, next, observe, done1);
    case LaneProblem::decay_to_level:
      return run(n, ProblemLanes<1, DecayRates, Level>{{s.lambda}, {s.level}}, ctx, next, observe, done1);
    case LaneProblem::blow_up: return run(n, ProblemLanes<1, BlowUpRates, Never>{}, ctx, next, observe, done1);
    case LaneProblem::oscillator:
      return run(n, ProblemLanes<2, OscillatorRates, Never>{}, ctx, next, observe, done2);
  }
}

}  // namespace comanip::batch::COMANIP_LANE_NS

#else

namespace comanip::batch::COMANIP_LANE_NS {
void run_problem(const LaneProblemSpec&, const Numerics&, void*, Next, Observe, Done1, Done2) {}
}  // namespace comanip::batch::COMANIP_LANE_NS

#endif
