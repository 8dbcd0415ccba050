// The certificate of proven boxes (comanip prove --certificate): the problem, the
// c_lo certificate it relies on, and every leaf box with its fate; a proven leaf
// carries its enclosure chain, every number a hex float (exact). The format is in
// docs/prove.md §5; verify/reach_checker.cpp re-verifies it.
#include <fmt/format.h>

#include <ostream>
#include <stdexcept>

#include "comanip/verify/reach.hpp"

namespace comanip::verify {
namespace {

std::string hex(const Interval& a) { return fmt::format("{:a} {:a}", a.lo(), a.hi()); }

template <int N>
std::string hex(const IVec<N>& v) {
  std::string s;
  for (const auto& a : v) {
    s += ' ';
    s += hex(a);
  }
  return s;
}

std::string hex(const LohnerSet<3>& set) {
  std::string s = "centre";
  for (double c : set.centre) s += fmt::format(" {:a}", c);
  s += " B";
  for (const auto& row : set.B)
    for (double b : row) s += fmt::format(" {:a}", b);
  s += " R";
  s += hex<3>(set.R);
  return s;
}

const char* signal_kind(const Signal& s) {
  if (s.kind == Signal::Kind::constant) return "constant";
  if (s.kind == Signal::Kind::sinusoid) return "sinusoid";
  throw std::invalid_argument("reach certificate: phi_dot must be constant or a sinusoid");
}

}  // namespace

void write_reach_certificate(const ReachCertificateInput& in, const std::vector<ProvenBox>& leaves, std::ostream& out) {
  if (in.problem == nullptr) throw std::invalid_argument("reach certificate: no problem");
  const ModelParams& p = in.problem->p;
  out << "comanip-reach-certificate 2\n";
  out << "arithmetic " << arithmetic_description() << "\n";
  auto param = [&](const char* name, double v) { out << fmt::format("param {} {:a}\n", name, v); };
  param("d", p.plant.d);
  out << fmt::format("param delta {}\n", hex(in.problem->delta));  // the interval 1/d the dynamics use
  param("k_eps1", p.adapt.k_eps1);
  param("k_eps2", p.adapt.k_eps2);
  param("k_delta", p.adapt.k_delta);
  param("k_p1", p.force.k_p1);
  param("k_p2", p.force.k_p2);
  param("f_d", p.force.f_d);
  param("v_o", p.motion.v_o.value);
  const Signal& w = p.motion.phi_dot;
  out << fmt::format("param phi_dot {} {:a} {:a} {:a} {:a}\n", signal_kind(w), w.value, w.amplitude, w.omega, w.phase);
  out << "param psi " << (p.variants.psi == Variants::Psi::printed ? "printed" : "derived") << "\n";
  out << "param ideal_sensing " << (in.options.ideal_sensing ? 1 : 0) << "\n";
  out << "param order " << in.options.integrator.order << "\n";
  out << fmt::format("root {:a} {:a} {:a} {:a} {:a} {:a}\n", in.root.lo[0], in.root.hi[0], in.root.lo[1], in.root.hi[1],
                     in.root.lo[2], in.root.hi[2]);
  out << fmt::format("c_lo {:a}\n", in.c_lo);
  out << "level-certificate\n" << in.level_certificate;
  if (!in.level_certificate.empty() && in.level_certificate.back() != '\n') out << "\n";
  out << "end level-certificate\n";
  out << "boxes " << leaves.size() << "\n";
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const ProvenBox& b = leaves[i];
    const BoxOutcome& o = b.outcome;
    const bool proven = o.fate != BoxFate::unresolved;
    if (proven && !in.options.record_chain)
      throw std::invalid_argument("reach certificate: the leaves were proved without ReachOptions::record_chain");
    const long steps = proven ? static_cast<long>(o.chain.size()) : 0;
    out << fmt::format("box {} {} {:a} {:a} {:a} {:a} {:a} {:a} steps {}\n", i, to_string(o.fate), b.box.lo[0],
                       b.box.hi[0], b.box.lo[1], b.box.hi[1], b.box.lo[2], b.box.hi[2], steps);
    if (steps > 0) {
      out << "start " << hex(o.start) << "\n";
      for (const auto& s : o.chain) {
        out << fmt::format("step {:a} {:a} E", s.t0, s.t1) << hex<3>(s.over) << " EJ";
        for (const auto& row : s.over_jacobian) out << hex<3>(row);
        out << " " << hex(s.set) << "\n";
      }
    }
    out << "end box\n";
  }
  out << "end certificate\n";
}

}  // namespace comanip::verify
