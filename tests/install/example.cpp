// A user's program on the installed library: one simulation of a built-in
// scenario with --set-style overrides, written as the CLI writes it, and the
// closed-form force at one point. Exit 1 if the run did not complete.
#include <cstdio>
#include <fmt/format.h>

#include "comanip/analysis/forcemap.hpp"
#include "comanip/io/config.hpp"
#include "comanip/io/csv.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/simulate.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: example OUT.csv\n");
    return 2;
  }
  comanip::Config c = comanip::scenario("fig8");
  comanip::apply_assignment(c, "run.integrator=odeint");
  c.validate();
  const comanip::Simulation s = comanip::simulate(c);
  comanip::write_csv(argv[1], comanip::metadata(c, s), s.table);
  comanip::ForceMapSpec spec;
  spec.eps1 = comanip::parse_axis("eps1", "-10:10:3", 3.141592653589793 / 180);
  spec.eps2 = spec.eps1;
  spec.k_p1 = {c.params.force.k_p1};
  spec.k_p2 = {c.params.force.k_p2};
  spec.v_o = 0.05;
  const comanip::ForceMap m = comanip::compute_forcemap(spec);
  fmt::print("example: {} at t = {} s, {} rows; f(-10 deg, +10 deg) = {:.6g} N\n", comanip::to_string(s.status),
             s.t_end, s.table.rows(), m.f[m.index(0, 0, 0, 2)]);
  return s.status == comanip::Status::completed ? 0 : 1;
}
