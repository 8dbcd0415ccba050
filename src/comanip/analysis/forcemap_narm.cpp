#include "comanip/analysis/forcemap_narm.hpp"

#include <fmt/format.h>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "comanip/model/narm.hpp"

namespace comanip {
namespace {

template <int N>
void fill(const NArmParams& p, const GridAxis& eps1, const GridAxis& eps2, double t, Table& out) {
  const NArmModel<N> m(p);
  for (std::size_t i = 0; i < eps1.n; ++i)
    for (std::size_t j = 0; j < eps2.n; ++j) {
      auto x = m.initial_state();
      x[NArmModel<N>::phi_hat(0)] = p.phi_o0 + eps1.at(i) - p.arms[0].theta;  // as initial_state() with eps_1(0) = eps1
      x[NArmModel<N>::phi_hat(1)] = p.phi_o0 + eps2.at(j) - p.arms[1].theta;
      const auto s = m.snapshot(t, x);
      out.data.push_back(eps1.at(i));
      out.data.push_back(eps2.at(j));
      for (int a = 0; a < N; ++a)
        for (double v : {s.f[a].x(), s.f[a].y(), s.df_axial[a], s.df_trans[a]}) out.data.push_back(v);
      out.data.push_back(s.internal_norm);
      out.data.push_back(s.min_pivot);
      out.data.push_back(s.omega - p.motion.phi_dot(t));
    }
}

}  // namespace

Table narm_forcemap(const NArmParams& p, const GridAxis& eps1, const GridAxis& eps2, double t) {
  eps1.validate("forcemap.eps1");
  eps2.validate("forcemap.eps2");
  for (const auto& [name, g] : {std::pair<const char*, const GridAxis*>{"forcemap.eps1", &eps1}, {"forcemap.eps2", &eps2}})
    if (!(std::abs(g->min) < std::numbers::pi / 2 && std::abs(g->max) < std::numbers::pi / 2))
      throw std::invalid_argument(
          fmt::format("{} must lie in (-90, 90) deg, got {}:{}", name, g->min * 180 / std::numbers::pi, g->max * 180 / std::numbers::pi));
  p.validate();
  Table out;
  out.columns = {"eps1", "eps2"};
  out.units = {"rad", "rad"};
  for (std::size_t a = 1; a <= p.arms.size(); ++a)
    for (const char* c : {"f{}_x", "f{}_y", "df{}", "dft{}"}) {
      out.columns.push_back(fmt::format(fmt::runtime(c), a));
      out.units.push_back("N");
    }
  for (const char* c : {"f_int", "min_pivot", "omega_err"}) out.columns.push_back(c);
  for (const char* u : {"N", "m/(N s)", "rad/s"}) out.units.push_back(u);
  out.data.reserve(eps1.n * eps2.n * out.columns.size());
  switch (p.arms.size()) {
    case 2: fill<2>(p, eps1, eps2, t, out); break;
    case 3: fill<3>(p, eps1, eps2, t, out); break;
    case 4: fill<4>(p, eps1, eps2, t, out); break;
    case 5: fill<5>(p, eps1, eps2, t, out); break;
    case 6: fill<6>(p, eps1, eps2, t, out); break;
  }
  static_assert(max_arms == 6, "instantiate every N up to max_arms");
  return out;
}

}  // namespace comanip
