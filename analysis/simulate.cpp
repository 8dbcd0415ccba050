// `comanip simulate`: one run of a scenario, written as CSV.
#include <fmt/format.h>

#include "comanip/io/csv.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/simulate.hpp"
#include "common.hpp"

namespace comanip::cli {
namespace {

struct SimulateOptions {
  ConfigOptions config;
  std::string model, integrator, out;
  bool list = false;
};

void print_list() {
  std::vector<std::string> names = scenario_names();
  for (const auto& n : narm_scenario_names()) names.push_back(n);
  for (const auto& name : names) {
    const Config c = scenario(name);
    fmt::print("{}: {}\n", name, c.description);
    for (const auto& [k, v, u] : describe(c)) fmt::print("    {} = {}{}{}\n", k, v, u.empty() ? "" : " ", u);
  }
}

int run_simulate(const SimulateOptions& o) {
  if (o.list) {
    print_list();
    return 0;
  }
  Config c = o.config.build();
  if (!o.model.empty()) c.model = model_from_string(o.model);
  if (!o.integrator.empty()) c.backend = backend_from_string(o.integrator);
  const std::string out = o.out.empty() ? c.scenario + ".csv" : o.out;
  AtomicFile file(out);  // fails here, before any work, if out is not writable
  const Simulation s = simulate(c);
  file.write(to_csv(metadata(c, s), s.table));
  file.commit();
  fmt::print(stderr, "comanip simulate: {} {}/{}: {} at t = {:.6g} s ({} steps, {} rhs evaluations, {:.3f} s) -> {}\n",
             c.scenario, to_string(c.model), to_string(c.backend), to_string(s.status), s.t_end, s.stats.steps,
             s.stats.rhs_evals, s.wall_seconds, out);
  if (!s.message.empty()) fmt::print(stderr, "comanip simulate: {}\n", s.message);
  const bool numerical_failure =
      s.status == Status::solver_failure || s.status == Status::non_finite || s.status == Status::step_limit;
  return numerical_failure ? 1 : 0;
}

}  // namespace

std::function<int()> add_simulate(CLI::App& app) {
  auto* sub = app.add_subcommand("simulate", "integrate one scenario and write a CSV");
  auto o = std::make_shared<SimulateOptions>();
  o->config.add_to(*sub, "fig8");
  sub->add_option("--model", o->model, "reduced | full | compliant | narm (default: the scenario's, reduced)");
  sub->add_option("--integrator", o->integrator, "cvode | odeint | dop853 (default: cvode)");
  sub->add_option("--out", o->out, "output CSV (default: SCENARIO.csv)");
  sub->add_flag("--list", o->list, "list the built-in scenarios with their parameters");
  return [o] { return run_simulate(*o); };
}

}  // namespace comanip::cli
