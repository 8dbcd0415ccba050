// Speed of the closed loop: right-hand sides, one trajectory per backend, and
// ensemble throughput (the region-of-attraction sweep engine), on the fig8
// parameters with the settings: reduced model, horizon 60 s, rtol 1e-8.
// Ratios, not absolute times, are the result: every case runs in one process.
//   build-bench/bin/ensemble_bench --benchmark_min_time=1
#include <benchmark/benchmark.h>

#include <cmath>
#include <fmt/format.h>
#include <vector>
#include <omp.h>

#include "comanip/analysis/roa.hpp"
#include "comanip/analysis/sampling.hpp"
#include "comanip/model/reduced_lanes.hpp"
#include "comanip/integrate/integrate.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/end_effector.hpp"
#include "comanip/model/reduced.hpp"

namespace comanip {
namespace {

// dt_out = 60: no output grid, the final state only; the ensemble and bare
// cases also run with the sweeps' default grid (dense = 1: dt_out 0.05 s, 1200
// samples per trajectory). The sweep engine (RoaSweep) takes its peaks from
// every step with the explicit methods and observes no grid, so for them
// dense = 1 changes only the bare runs; CVODE's sweep still samples the grid.
Config settings(bool dense = false) {
  Config c = scenario("fig8");
  c.integrator.horizon = 60.0;
  c.integrator.rtol = 1e-8;
  c.integrator.atol = 1e-10;  // rtol / 100, as in bench/peers.py
  c.integrator.dt_out = dense ? 0.05 : 60.0;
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

// The lanes' right-hand side on 1024 points (batch::rhs; the gathering into
// registers included): the per-lane cost of one evaluation, counter ns_per_point.
void rhs_lanes(benchmark::State& st) {
  const Config c = settings();
  const auto prob = batch_problem(c.params, c.integrator, Backend::odeint, -1.0, false);
  if (!prob) return st.SkipWithError("no SIMD lanes on this CPU");
  const long n = 1024;
  std::vector<double> t(n), x, dx(4 * n);
  for (long i = 0; i < n; ++i) {
    t[static_cast<std::size_t>(i)] = 1e-3 * static_cast<double>(i);
    x.insert(x.end(), {0.1 + 1e-4 * static_cast<double>(i), -0.05, 1 / 0.7, 0.0});
  }
  for (auto _ : st) {
    batch::rhs(*prob, t.data(), x.data(), dx.data(), n);
    benchmark::DoNotOptimize(dx.data());
  }
  st.SetLabel(batch::kernel_name(batch::Kernel::best));
  st.counters["points"] = static_cast<double>(n);
  st.counters["ns_per_point"] = benchmark::Counter(static_cast<double>(st.iterations() * n),
                                                   benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(rhs_lanes)->Name("rhs/lanes");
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
}  // namespace
namespace batch::width1 {  // bench/lanes_width1.cpp
void integrate(const Problem& p, void* ctx, Next next, Observe observe, Done done);
}  // namespace batch::width1
namespace {

// The same trajectory in the SIMD lanes: a batch of 1024 copies of the fig8 start
// (integrate/batch.hpp), time per trajectory = time per batch / 1024, with
// Dormand-Prince 5(4) (B = odeint) or DOP853 (B = dop853). The final state must
// match the scalar backend's (the algorithm is the same; only the lanes'
// trigonometry and FMA contraction differ): gap_to_scalar, an error if > 1e-9.
constexpr long lanes_batch = 1024;
template <Backend B, bool width1 = false>
void trajectory_lanes(benchmark::State& st) {
  Config c = settings();
  c.integrator.rtol = std::pow(10.0, -static_cast<double>(st.range(0)));
  c.integrator.atol = c.integrator.rtol / 100;
  const auto prob = batch_problem(c.params, c.integrator, B, -1.0, false);
  if (!prob) return st.SkipWithError("no SIMD lanes on this CPU");
  const auto x0 = ReducedModel::initial_state(c.initial);
  std::vector<double> starts;
  for (long i = 0; i < lanes_batch; ++i) starts.insert(starts.end(), x0.data(), x0.data() + 4);
  struct Out {
    std::vector<batch::Outcome> o = std::vector<batch::Outcome>(lanes_batch);
  } out;
  auto observe = [](void*, long, double, const double*, const double*) {};
  auto done = [](void* ctx, long i, const batch::Outcome& o) { static_cast<Out*>(ctx)->o[static_cast<std::size_t>(i)] = o; };
  for (auto _ : st) {
    if constexpr (width1) batch::integrate(batch::width1::integrate, *prob, starts.data(), lanes_batch, &out, observe, done);
    else batch::integrate(*prob, starts.data(), lanes_batch, &out, observe, done);
    benchmark::DoNotOptimize(out.o.data());
  }
  const auto r = integrate(ReducedModel(c.params), x0, c.integrator, B);
  double gap = 0;
  for (const auto& o : out.o) {
    if (o.end != batch::End::completed) return st.SkipWithError("a lane did not complete");
    for (int k = 0; k < 4; ++k) gap = std::max(gap, std::abs(o.x_end[k] - r.x_end[k]));
  }
  if (gap > 1e-9) return st.SkipWithError("lanes and the scalar backend disagree");
  st.SetLabel(width1 ? "width 1 (AVX2 + FMA)" : batch::kernel_name(batch::Kernel::best));
  st.counters["batch"] = static_cast<double>(lanes_batch);
  for (int k = 0; k < 4; ++k) st.counters[fmt::format("x_end_{}", k)] = out.o[0].x_end[k];
  st.counters["steps"] = static_cast<double>(out.o[0].steps);
  st.counters["rhs_evals"] = static_cast<double>(out.o[0].rhs_evals);
  st.counters["scans_skipped"] = static_cast<double>(out.o[0].scans_skipped);
  st.counters["dense_skipped"] = static_cast<double>(out.o[0].dense_skipped);
  st.counters["gap_to_scalar"] = gap;
  st.counters["trajectories_per_s"] =
      benchmark::Counter(static_cast<double>(st.iterations() * lanes_batch), benchmark::Counter::kIsRate);
}
BENCHMARK(trajectory_lanes<Backend::odeint>)->Name("trajectory/lanes")->ArgName("rtol_exp")->DenseRange(4, 10, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(trajectory_lanes<Backend::dop853>)->Name("trajectory/lanes_dop853")->ArgName("rtol_exp")->DenseRange(4, 10, 2)->Unit(benchmark::kMillisecond);
// The same batch through the lanes' runner at width 1 (bench/lanes_width1.cpp), against
// trajectory/odeint and trajectory/dop853 (RkStepper, the one-trajectory driver of the same
// methods): issue 13, item 2's "which is faster".
BENCHMARK(trajectory_lanes<Backend::odeint, true>)->Name("trajectory/lanes_w1")->ArgName("rtol_exp")->DenseRange(4, 10, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(trajectory_lanes<Backend::dop853, true>)->Name("trajectory/lanes_dop853_w1")->ArgName("rtol_exp")->DenseRange(4, 10, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(trajectory<CvodeStepper<ReducedModel>>)->Name("trajectory/cvode")->ArgName("rtol_exp")->DenseRange(4, 10, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK(trajectory<Dopri5Stepper<ReducedModel>>)->Name("trajectory/odeint")->ArgName("rtol_exp")->DenseRange(4, 10, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK(trajectory<Dop853Stepper<ReducedModel>>)->Name("trajectory/dop853")->ArgName("rtol_exp")->DenseRange(4, 10, 2)->Unit(benchmark::kMicrosecond);

// The sweep's samples: 1024 Sobol' starts around the fig8 start, integrated to
// the horizon (no certified-set stop), so every trajectory costs what a bare one does.
enum Path { cvode_path = 0, odeint_path = 1, lanes_path = 2, lanes_dop853_path = 3 };
RoaSpec ensemble_spec(long path) {
  RoaSpec spec;
  spec.n = 1024;
  spec.eps1 = {-0.2, 0.2};
  spec.eps2 = {-0.2, 0.2};
  spec.d_hat = {0.4, 0.8};
  spec.stop_certified = false;
  spec.backend = path == cvode_path ? Backend::cvode : path == lanes_dop853_path ? Backend::dop853 : Backend::odeint;
  spec.lanes = path == lanes_path || path == lanes_dop853_path;
  return spec;
}

// The sweep engine (RoaSweep: classification, peaks, convergence time, events).
void ensemble(benchmark::State& st) {
  const Config c = settings(st.range(2) != 0);
  const RoaSpec spec = ensemble_spec(st.range(1));
  omp_set_num_threads(static_cast<int>(st.range(0)));
  RoaSweep sweep(c.params, c.integrator, spec);
  if (spec.lanes && !sweep.lanes()) return st.SkipWithError("no SIMD lanes on this CPU");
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
    ->ArgNames({"threads", "path", "dense"})  // path: 0 cvode, 1 odeint, 2 odeint in SIMD lanes, 3 dop853 in them
    ->Args({1, cvode_path, 0})
    ->Args({1, odeint_path, 0})
    ->Args({2, odeint_path, 0})
    ->Args({1, lanes_path, 0})
    ->Args({2, lanes_path, 0})
    ->Args({1, odeint_path, 1})
    ->Args({1, lanes_path, 1})
    ->Args({1, lanes_dop853_path, 0})
    ->Args({1, lanes_dop853_path, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same 1024 starts as bare trajectories in a plain loop on one thread: the
// baseline of the sweep engine's cost per trajectory.
template <class Stepper>
void bare(benchmark::State& st) {
  const Config c = settings(st.range(0) != 0);
  const RoaSpec spec = ensemble_spec(odeint_path);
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
// The same starts through the lanes directly (no rows, no certified-set test).
template <Backend B>
void bare_lanes(benchmark::State& st) {
  const Config c = settings(st.range(0) != 0);
  const RoaSpec spec = ensemble_spec(lanes_path);
  const SamplePoints pts(spec.sampler, spec.grid, spec.n, spec.seed);
  const auto prob = batch_problem(c.params, c.integrator, B, -1.0, false);
  if (!prob) return st.SkipWithError("no SIMD lanes on this CPU");
  std::vector<double> starts;
  for (long i = 0; i < spec.n; ++i) {
    const auto x = roa_point(spec, pts, i);
    const auto s = ReducedModel::initial_state({x[0], x[1], x[2], 0.0});
    starts.insert(starts.end(), s.data(), s.data() + 4);
  }
  double sink = 0;
  auto observe = [](void*, long, double, const double*, const double*) {};
  auto done = [](void* ctx, long, const batch::Outcome& o) { *static_cast<double*>(ctx) += o.x_end[0]; };
  long n = 0;
  for (auto _ : st) {
    batch::integrate(*prob, starts.data(), spec.n, &sink, observe, done);
    benchmark::DoNotOptimize(sink);
    n += spec.n;
  }
  st.counters["trajectories_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
}
BENCHMARK(bare_lanes<Backend::odeint>)->Name("bare/lanes")->ArgName("dense")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(bare_lanes<Backend::dop853>)->Name("bare/lanes_dop853")->ArgName("dense")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(bare<CvodeStepper<ReducedModel>>)->Name("bare/cvode")->ArgName("dense")->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(bare<Dopri5Stepper<ReducedModel>>)->Name("bare/odeint")->ArgName("dense")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(bare<Dop853Stepper<ReducedModel>>)->Name("bare/dop853")->ArgName("dense")->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace comanip

BENCHMARK_MAIN();
