// comanip certify: proves the certified level c* of {V_w < c*} (docs/roa.md §3)
// by interval branch and bound and writes the certificate for comanip check.
#include <fmt/format.h>

#include <memory>
#include <sstream>

#include "comanip/analysis/roa.hpp"
#include "comanip/io/csv.hpp"
#include "comanip/verify/prover.hpp"
#include "common.hpp"

namespace comanip::cli {
namespace {

struct CertifyOptions {
  ConfigOptions config;
  std::string out = "certified.cert";
  bool ideal_sensing = false;
  double rel_gap = 1e-6;
};

int run_certify(const CertifyOptions& o) {
  const Config c = o.config.build();
  if (!(o.rel_gap > 0) || !(o.rel_gap < 1))
    throw std::invalid_argument(fmt::format("--rel-gap must be in (0, 1), got {}", o.rel_gap));
  // Bad input before any work: the problem (motion enclosure, window), then the output's directory.
  const auto& a = c.params.adapt;
  if (!a.enabled || std::isfinite(a.t_off))
    throw std::invalid_argument(fmt::format(
        "adapt.t_off = {}: V_w decreases only while adapting, so there is no certified set to prove", a.t_off));
  verify::level_problem(c.params, c.integrator.horizon, o.ideal_sensing);
  AtomicFile file(o.out);
  fmt::print(stderr, "comanip certify: proving c* for d = {} m, k_delta = {}, sensing {} ...\n", c.params.plant.d,
             c.params.adapt.k_delta, o.ideal_sensing ? "ideal" : "(44)");
  const CertifiedSet cert = certified_set(c.params, c.integrator.horizon, o.ideal_sensing, o.rel_gap);
  if (!cert.proof) throw std::invalid_argument(fmt::format("no certified set to prove: {}", cert.method));
  const verify::LevelProof& pr = *cert.proof;
  std::ostringstream text;
  verify::write_certificate(pr, text);
  file.write(text.str());
  file.commit();
  std::string sets;
  for (const auto& s : pr.sets)
    sets += fmt::format("  {:<14} lower {:.10g}  upper {:.10g}  leaves {}{}\n", to_string(s.kind), s.lower, s.upper,
                        s.leaves(), s.converged ? "" : "  (box limit reached)");
  fmt::print("c_lo {:.10g} (proven)\nc_hi {:.10g} (attained)\ngap {:.3g}\nboxes {}\ntime {:.3g} s\nbinding {}\n{}"
             "certificate {}\n",
             pr.c_lo, pr.c_hi, pr.gap, pr.boxes, pr.seconds, pr.binding, sets, o.out);
  return 0;
}

}  // namespace

std::function<int()> add_certify(CLI::App& app) {
  auto* sub = app.add_subcommand("certify", "prove the certified level c* by interval branch and bound; write a certificate");
  auto o = std::make_shared<CertifyOptions>();
  o->config.add_to(*sub, "fig8");
  sub->add_flag("--ideal-sensing", o->ideal_sensing, "the arms know eps exactly: f = 0 is no singular set");
  sub->add_option("--rel-gap", o->rel_gap, "target relative gap between proven and attained level")->capture_default_str();
  sub->add_option("--out", o->out, "certificate file")->capture_default_str();
  return [o] { return run_certify(*o); };
}

}  // namespace comanip::cli
