// Speed of the closed loop: right-hand sides, one trajectory per backend, and
// ensemble throughput (the region-of-attraction sweep engine), on the fig8
// parameters with the settings: reduced model, horizon 60 s, rtol 1e-8.
// Ratios, not absolute times, are the result: every case runs in one process.
//   build-bench/bin/ensemble_bench --benchmark_min_time=1
#include <benchmark/benchmark.h>

#include <cmath>
#include <omp.h>

#include "comanip/analysis/roa.hpp"
#include "comanip/analysis/sampling.hpp"
#include "comanip/integrate/integrate.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/end_effector.hpp"
#include "comanip/model/reduced.hpp"

namespace comanip {
namespace {

Config settings() {
  Config c = scenario("fig8");
  c.integrator.horizon = 60.0;
  c.integrator.rtol = 1e-8;
  c.integrator.atol = 1e-10;  // rtol / 100, as in bench/peers.py
  c.integrator.dt_out = 60.0;  // no output grid: the final state only
  return c;
}

template <class Model>
void rhs(benchmark::State& st) {
  const Config c = settings();
  const Model m(c.params);
  typename Model::State x, dx;
  if constexpr (std::is_same_v<Model, ReducedModel>) {
    x = ReducedModel::initial_state({0.1, -0.05, 0.7, 0.0});
  } else {
    x = m.initial_state({0.1, -0.05, 0.7, 0.0});
  }
  double t = 0;
  for (auto _ : st) {
    m.rhs(t, x, dx);
    benchmark::DoNotOptimize(dx);
    t += 1e-6;
  }
}
BENCHMARK(rhs<ReducedModel>)->Name("rhs/reduced");
BENCHMARK(rhs<FullModel>)->Name("rhs/full");
BENCHMARK(rhs<CompliantModel>)->Name("rhs/compliant");

// One trajectory from the fig8 start at rtol = 10^-range(0), atol = rtol / 100
// (the work-precision table of bench/peers.py reads these).
template <class Stepper>
void trajectory(benchmark::State& st) {
  Config c = settings();
  c.integrator.rtol = std::pow(10.0, -static_cast<double>(st.range(0)));
  c.integrator.atol = c.integrator.rtol / 100;
  const ReducedModel m(c.params);
  Stepper stepper(c.integrator);
  const auto x0 = ReducedModel::initial_state(c.initial);
  long steps = 0, rhs_evals = 0;
  for (auto _ : st) {
    const auto r = run(m, stepper, x0, c.integrator, [](double, const ReducedModel::State&) {});
    benchmark::DoNotOptimize(r.x_end);
    steps = r.stats.steps;
    rhs_evals = r.stats.rhs_evals;
  }
  st.counters["steps"] = static_cast<double>(steps);
  st.counters["rhs_evals"] = static_cast<double>(rhs_evals);
  st.counters["trajectories_per_s"] = benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(trajectory<CvodeStepper<ReducedModel>>)->Name("trajectory/cvode")->ArgName("rtol_exp")->DenseRange(4, 10, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK(trajectory<OdeintStepper<ReducedModel>>)->Name("trajectory/odeint")->ArgName("rtol_exp")->DenseRange(4, 10, 2)->Unit(benchmark::kMicrosecond);

// The sweep's samples: 1024 Sobol' starts around the fig8 start, integrated to
// the horizon (no certified-set stop), so every trajectory costs what a bare one does.
RoaSpec ensemble_spec(bool odeint) {
  RoaSpec spec;
  spec.n = 1024;
  spec.eps1 = {-0.2, 0.2};
  spec.eps2 = {-0.2, 0.2};
  spec.d_hat = {0.4, 0.8};
  spec.stop_certified = false;
  spec.backend = odeint ? Backend::odeint : Backend::cvode;
  return spec;
}

// The sweep engine (RoaSweep: classification, peaks, convergence time, events).
void ensemble(benchmark::State& st) {
  const Config c = settings();
  const RoaSpec spec = ensemble_spec(st.range(1) != 0);
  omp_set_num_threads(static_cast<int>(st.range(0)));
  RoaSweep sweep(c.params, c.integrator, spec);
  long n = 0;
  for (auto _ : st) {
    const auto rows = sweep.run_chunk(0, spec.n);
    benchmark::DoNotOptimize(rows.data());
    n += spec.n;
  }
  st.counters["trajectories_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
}
BENCHMARK(ensemble)
    ->Name("ensemble")
    ->ArgNames({"threads", "odeint"})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same 1024 starts as bare trajectories in a plain loop on one thread: the
// baseline of the sweep engine's cost per trajectory.
template <class Stepper>
void bare(benchmark::State& st) {
  const Config c = settings();
  const RoaSpec spec = ensemble_spec(true);
  const SamplePoints pts(spec.sampler, spec.grid, spec.n, spec.seed);
  const ReducedModel m(c.params);
  Stepper stepper(c.integrator);
  long n = 0;
  for (auto _ : st) {
    for (long i = 0; i < spec.n; ++i) {
      const auto x = roa_point(spec, pts, i);
      const auto r = run(m, stepper, ReducedModel::initial_state({x[0], x[1], x[2], 0.0}), c.integrator,
                         [](double, const ReducedModel::State&) {});
      benchmark::DoNotOptimize(r.x_end);
    }
    n += spec.n;
  }
  st.counters["trajectories_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
}
BENCHMARK(bare<CvodeStepper<ReducedModel>>)->Name("bare/cvode")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(bare<OdeintStepper<ReducedModel>>)->Name("bare/odeint")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace comanip

BENCHMARK_MAIN();
