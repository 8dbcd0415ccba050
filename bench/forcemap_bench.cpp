// Force map throughput: compute_forcemap_into (sin/cos per axis value, one division
// per point) against the naive per-point loop calling force_terms (four sin/cos per
// point), on the same 1000 x 1000 x 3 grid in the same run.
//   build-fmap/bench/forcemap_bench --benchmark_min_time=1   (ratio = naive / fast)
#include <benchmark/benchmark.h>

#include <vector>

#include "comanip/analysis/forcemap.hpp"
#include "comanip/model/coordination.hpp"
#include "comanip/model/geometry.hpp"

namespace {

comanip::ForceMapSpec spec(std::size_t n) {
  comanip::ForceMapSpec s;
  s.eps1 = {comanip::rad(-45.0), comanip::rad(45.0), n};
  s.eps2 = {comanip::rad(-45.0), comanip::rad(45.0), n};
  s.k_p1 = {0.005, 0.0075, 0.01};
  s.k_p2 = {0.005};
  s.v_o = 0.05;
  s.v_omega_hat = 0.0225;
  s.f_d = -5.0;
  return s;
}

void BM_ForceMapFast(benchmark::State& state) {
  const auto s = spec(static_cast<std::size_t>(state.range(0)));
  std::vector<double> f(s.points()), df1(s.points()), df2(s.points());
  for (auto _ : state) {
    comanip::compute_forcemap_into(s, f.data(), df1.data(), df2.data());
    benchmark::DoNotOptimize(f.data());
    benchmark::DoNotOptimize(df1.data());
    benchmark::DoNotOptimize(df2.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(s.points()));
}

void BM_ForceMapNaive(benchmark::State& state) {
  const auto s = spec(static_cast<std::size_t>(state.range(0)));
  std::vector<double> f(s.points()), df1(s.points()), df2(s.points());
  for (auto _ : state) {
    std::size_t k = 0;
    for (double k1 : s.k_p1)
      for (double k2 : s.k_p2) {
        const comanip::ForceControl fc{k1, k2, s.f_d};
        for (std::size_t i = 0; i < s.eps1.n; ++i)
          for (std::size_t j = 0; j < s.eps2.n; ++j, ++k) {
            const auto t = comanip::force_terms(
                comanip::Errors<double>{s.eps1.at(i), s.eps2.at(j), s.v_omega_hat, s.v_o}, fc);
            f[k] = t.f;
            df1[k] = t.df1;
            df2[k] = t.df2;
          }
      }
    benchmark::DoNotOptimize(f.data());
    benchmark::DoNotOptimize(df1.data());
    benchmark::DoNotOptimize(df2.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(s.points()));
}

BENCHMARK(BM_ForceMapFast)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ForceMapNaive)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
