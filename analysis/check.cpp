// comanip check CERT: re-verifies a certificate of comanip certify with the
// independent checker (verify/checker.hpp), or one of comanip prove --certificate
// (verify/reach_checker.hpp). Exit 0 only if every claim holds;
// 1 with the failing leaf named; 2 for a malformed or truncated certificate, or
// one for other parameters than a given --scenario/--config/--set.
#include <fmt/format.h>

#include <fstream>
#include <memory>

#include "comanip/verify/checker.hpp"
#include "comanip/verify/reach_checker.hpp"
#include "common.hpp"

namespace comanip::cli {
namespace {

struct CheckOptions {
  ConfigOptions config;
  std::string cert;
  bool compare = false;  ///< a configuration was given: the certificate must be for its parameters
};

void compare_parameters(const verify::LevelProblem& a, const verify::LevelProblem& b) {
  auto same = [](const char* name, double x, double y) {
    if (x != y && !(std::isnan(x) && std::isnan(y)))
      throw std::invalid_argument(
          fmt::format("the certificate is for other parameters: {} = {} in it, {} in the configuration", name, x, y));
  };
  same("d", a.d, b.d);
  same("k_delta", a.k_delta, b.k_delta);
  same("k_p1", a.force.k_p1, b.force.k_p1);
  same("k_p2", a.force.k_p2, b.force.k_p2);
  same("f_d", a.force.f_d, b.force.f_d);
  same("v_o lower end", a.v_o[0], b.v_o[0]);
  same("v_o upper end", a.v_o[1], b.v_o[1]);
  same("phi_dot lower end", a.phi_dot[0], b.phi_dot[0]);
  same("phi_dot upper end", a.phi_dot[1], b.phi_dot[1]);
}

/// A certificate of proven boxes (comanip prove --certificate): every chain re-verified.
int run_check_reach(const CheckOptions& o, std::istream& in) {
  const verify::ReachCheckResult r = verify::check_reach_certificate(in);
  if (o.compare) {
    const Config c = o.config.build();
    const ModelParams& p = c.params;
    auto same = [](const char* name, double x, double y) {
      if (x != y)
        throw std::invalid_argument(
            fmt::format("the certificate is for other parameters: {} = {} in it, {} in the configuration", name, x, y));
    };
    same("d", r.d, p.plant.d);
    same("k_delta", r.k_delta, p.adapt.k_delta);
    same("k_eps1", r.k_eps1, p.adapt.k_eps1);
    same("k_eps2", r.k_eps2, p.adapt.k_eps2);
    same("k_p1", r.k_p1, p.force.k_p1);
    same("k_p2", r.k_p2, p.force.k_p2);
    same("f_d", r.f_d, p.force.f_d);
    same("v_o", r.v_o, p.motion.v_o.value);
    same("phi_dot value", r.phi_dot_value, p.motion.phi_dot.value);
    same("phi_dot amplitude", r.phi_dot_amplitude, p.motion.phi_dot.amplitude);
    same("phi_dot omega", r.phi_dot_omega, p.motion.phi_dot.omega);
    same("phi_dot phase", r.phi_dot_phase, p.motion.phi_dot.phase);
  }
  if (!r.ok) {
    fmt::print(stderr, "comanip check: REJECTED {}: {}\n", o.cert, r.message);
    return 1;
  }
  // of the root box's volume; a root box of zero volume (a point) counts boxes, as comanip prove
  auto fraction = [&](double volume, long count) {
    return r.root_volume > 0 ? volume / r.root_volume : (count > 0 ? 1.0 : 0.0);
  };
  fmt::print("comanip check: {} holds: {} boxes, {} validated steps re-verified; converges {} boxes (volume fraction "
             "{:.6g}), fails {} boxes ({:.6g}), unresolved {} boxes; c_lo = {:.10g} (its certificate re-verified)\n",
             o.cert, r.boxes, r.steps, r.converging, fraction(r.converging_volume, r.converging), r.failing,
             fraction(r.failing_volume, r.failing),
             r.unresolved, r.c_lo);
  return 0;
}

int run_check(const CheckOptions& o) {
  std::ifstream in(o.cert);
  if (!in) throw std::invalid_argument(fmt::format("cannot read certificate '{}'", o.cert));
  {
    std::string first;
    const auto start = in.tellg();
    std::getline(in, first);
    in.clear();
    in.seekg(start);
    if (first == verify::reach_certificate_header) return run_check_reach(o, in);
  }
  const verify::CheckResult r = verify::check_certificate(in);
  if (o.compare) {
    const Config c = o.config.build();
    compare_parameters(r.problem, verify::level_problem(c.params, c.integrator.horizon, r.problem.ideal_sensing));
  }
  if (!r.ok) {
    fmt::print(stderr, "comanip check: REJECTED {}: {}\n", o.cert, r.message);
    return 1;
  }
  fmt::print("comanip check: {} holds: V_w >= c_lo = {:.10g} on every singular set ({} leaves checked); c_hi = {:.10g}, "
             "gap {:.3g}, binding {}\n",
             o.cert, r.c_lo, r.leaves, r.c_hi, r.gap, r.binding);
  return 0;
}

}  // namespace

std::function<int()> add_check(CLI::App& app) {
  auto* sub = app.add_subcommand("check", "re-verify a certificate of comanip certify or comanip prove (exit 0 only if every claim holds)");
  auto o = std::make_shared<CheckOptions>();
  o->config.add_to(*sub, "fig8");
  sub->add_option("cert", o->cert, "certificate file")->required();
  return [o, sub] {
    auto opts = *o;
    opts.compare = sub->count("--scenario") + sub->count("--config") + sub->count("--set") > 0;
    return run_check(opts);
  };
}

}  // namespace comanip::cli
