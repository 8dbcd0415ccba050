#pragma once
// One run of a model through integrate() into a Simulation (simulate.cpp, and the
// N-arm runs of narm_runs_impl.hpp): the table rows come from `row(table, t, x)`.
#include <chrono>

#include "comanip/integrate/integrate.hpp"
#include "comanip/simulate.hpp"

namespace comanip {

template <class Model, class Row>
Simulation run_model(const Config& c, const Model& m, const typename Model::State& x0, Row row) {
  Simulation s;
  const auto start = std::chrono::steady_clock::now();
  const auto r = integrate(m, x0, c.integrator, c.backend, [&](double t, const typename Model::State& x) { row(s.table, t, x); });
  s.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  s.status = r.status;
  s.message = r.message;
  s.stats = r.stats;
  s.t_end = r.t_end;
  return s;
}

}  // namespace comanip
