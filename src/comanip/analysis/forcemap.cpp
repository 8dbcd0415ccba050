#include "comanip/analysis/forcemap.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <unordered_map>

#include "comanip/model/coordination.hpp"
#include "comanip/model/end_effector.hpp"
#include "comanip/model/geometry.hpp"

namespace comanip {
namespace {

constexpr double half_pi = std::numbers::pi / 2;
constexpr double machine_eps = std::numeric_limits<double>::epsilon();

double parse_double(const std::string& name, const std::string& text, const std::string& part) {
  double v = 0;
  const char* b = part.data();
  const char* e = b + part.size();
  auto [p, ec] = std::from_chars(b, e, v);
  if (part.empty() || ec != std::errc() || p != e)
    throw std::invalid_argument(fmt::format("{} must be MIN:MAX:N, got '{}'", name, text));
  return v;
}

void check_gains(const std::string& name, const std::vector<double>& k) {
  if (k.empty()) throw std::invalid_argument(fmt::format("{} must list at least one gain", name));
  for (double v : k)
    if (!(std::isfinite(v) && v > 0))
      throw std::invalid_argument(fmt::format("{} values must be finite and > 0, got {}", name, v));
}

}  // namespace

std::vector<double> GridAxis::values() const {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = at(i);
  return v;
}

void GridAxis::validate(const std::string& name) const {
  if (n == 0) throw std::invalid_argument(fmt::format("{} is empty (n = 0)", name));
  if (!std::isfinite(min) || !std::isfinite(max))
    throw std::invalid_argument(fmt::format("{} bounds must be finite, got {}:{}", name, min, max));
  if (min > max) throw std::invalid_argument(fmt::format("{} bounds are reversed, got {}:{}", name, min, max));
  if (n == 1 && min != max)
    throw std::invalid_argument(fmt::format("{} with n = 1 needs min == max, got {}:{}", name, min, max));
  if (n > 1 && min == max)
    throw std::invalid_argument(fmt::format("{} with n = {} needs min < max, got {}:{}", name, n, min, max));
}

GridAxis parse_axis(const std::string& name, const std::string& text, double scale) {
  const auto a = text.find(':');
  const auto b = a == std::string::npos ? a : text.find(':', a + 1);
  if (a == std::string::npos || b == std::string::npos || text.find(':', b + 1) != std::string::npos)
    throw std::invalid_argument(fmt::format("{} must be MIN:MAX:N, got '{}'", name, text));
  GridAxis g;
  g.min = parse_double(name, text, text.substr(0, a)) * scale;
  g.max = parse_double(name, text, text.substr(a + 1, b - a - 1)) * scale;
  const std::string ns = text.substr(b + 1);
  long long n = 0;
  auto [p, ec] = std::from_chars(ns.data(), ns.data() + ns.size(), n);
  if (ns.empty() || ec != std::errc() || p != ns.data() + ns.size() || n < 0)
    throw std::invalid_argument(fmt::format("{}: N must be a non-negative integer, got '{}'", name, ns));
  g.n = static_cast<std::size_t>(n);
  return g;
}

std::size_t ForceMapSpec::points() const {
  std::size_t p = 1;
  for (std::size_t n : {eps1.n, eps2.n, k_p1.size(), k_p2.size()}) {
    if (n != 0 && p > std::numeric_limits<std::size_t>::max() / n) return std::numeric_limits<std::size_t>::max();
    p *= n;
  }
  return p;
}

void ForceMapSpec::validate() const {
  eps1.validate("eps1");
  eps2.validate("eps2");
  for (const auto& [name, ax] : {std::pair{"eps1", &eps1}, std::pair{"eps2", &eps2}})
    if (!(ax->min > -half_pi && ax->max < half_pi))
      throw std::invalid_argument(fmt::format("{} must lie inside (-90, 90) deg (domain of (44)), got {}:{} deg", name,
                                              deg(ax->min), deg(ax->max)));
  check_gains("k_p1", k_p1);
  check_gains("k_p2", k_p2);
  if (!std::isfinite(v_o)) throw std::invalid_argument(fmt::format("v_o must be finite, got {}", v_o));
  if (!std::isfinite(v_omega_hat))
    throw std::invalid_argument(fmt::format("v_omega_hat must be finite, got {}", v_omega_hat));
  if (!std::isfinite(f_d)) throw std::invalid_argument(fmt::format("f_d must be finite, got {}", f_d));
  const std::size_t p = points();
  if (p > max_points)
    throw std::invalid_argument(fmt::format(
        "grid has {} points ({} eps1 x {} eps2 x {} k_p1 x {} k_p2), more than max_points = {} ({:.3g} GB)",
        p == std::numeric_limits<std::size_t>::max() ? std::string("too many") : std::to_string(p), eps1.n, eps2.n,
        k_p1.size(), k_p2.size(), max_points, 24.0 * double(max_points) / 1e9));
}

void compute_forcemap_into(const ForceMapSpec& s, double* f, double* df1, double* df2) {
  const std::size_t n1 = s.eps1.n, n2 = s.eps2.n;
  const double v = s.v_o, w = s.v_omega_hat, fd = s.f_d;
  std::vector<double> c1(n1), s1(n1), c2(n2), s2(n2), num2(n2), den2(n2);
  for (std::size_t i = 0; i < n1; ++i) {
    c1[i] = std::cos(s.eps1.at(i));
    s1[i] = std::sin(s.eps1.at(i));
  }
  for (std::size_t j = 0; j < n2; ++j) {
    c2[j] = std::cos(s.eps2.at(j));
    s2[j] = std::sin(s.eps2.at(j));
  }
  std::size_t k = 0;
  for (double k1 : s.k_p1)
    for (double k2 : s.k_p2) {
      for (std::size_t j = 0; j < n2; ++j) {  // the eps2-dependent parts of N and D (24)
        num2[j] = s2[j] * (v + w) - fd * k2 * c2[j];
        den2[j] = k2 * c2[j] * c2[j];
      }
      const double* __restrict n2p = num2.data();
      const double* __restrict d2p = den2.data();
      const double* __restrict c2p = c2.data();
      for (std::size_t i = 0; i < n1; ++i, k += n2) {
        const double num1 = s1[i] * (w - v) - fd * k1 * c1[i];
        const double den1 = k1 * c1[i] * c1[i];
        const double ci = c1[i];
        double* __restrict fp = f + k;
        double* __restrict e1p = df1 + k;
        double* __restrict e2p = df2 + k;
        for (std::size_t j = 0; j < n2; ++j) {
          const double fv = (num1 + n2p[j]) / (den1 + d2p[j]);
          fp[j] = fv;
          e1p[j] = -fv * ci - fd;       // (20)
          e2p[j] = fv * c2p[j] + fd;    // (21)
        }
      }
    }
}

ForceMap compute_forcemap(const ForceMapSpec& spec) {
  spec.validate();
  ForceMap m;
  m.spec = spec;
  const std::size_t p = spec.points();
  m.f.resize(p);
  m.df1.resize(p);
  m.df2.resize(p);
  compute_forcemap_into(spec, m.f.data(), m.df1.data(), m.df2.data());
  return m;
}

ForceGradient force_gradient(double eps1, double eps2, double v, double w, const ForceControl& fc) {
  const double c1 = std::cos(eps1), s1 = std::sin(eps1), c2 = std::cos(eps2), s2 = std::sin(eps2);
  const double k1 = fc.k_p1, k2 = fc.k_p2, fd = fc.f_d;
  const double N = (s2 - s1) * v + (s1 + s2) * w - fd * (k1 * c1 + k2 * c2);
  const double D = k1 * c1 * c1 + k2 * c2 * c2;
  ForceGradient g;
  g.f = N / D;
  g.df1 = -g.f * c1 - fd;
  g.df2 = g.f * c2 + fd;
  // f = N / D:  f' = (N' - f D') / D
  g.f_eps1 = (c1 * (w - v) + fd * k1 * s1 + g.f * 2 * k1 * c1 * s1) / D;
  g.f_eps2 = (c2 * (v + w) + fd * k2 * s2 + g.f * 2 * k2 * c2 * s2) / D;
  g.f_kp1 = c1 * g.df1 / D;   // (-f^d c1 - f c1^2) / D
  g.f_kp2 = -c2 * g.df2 / D;  // (-f^d c2 - f c2^2) / D
  g.df1_eps1 = -c1 * g.f_eps1 + g.f * s1;
  g.df1_eps2 = -c1 * g.f_eps2;
  g.df1_kp1 = -c1 * g.f_kp1;
  g.df1_kp2 = -c1 * g.f_kp2;
  g.df2_eps1 = c2 * g.f_eps1;
  g.df2_eps2 = c2 * g.f_eps2 - g.f * s2;
  g.df2_kp1 = c2 * g.f_kp1;
  g.df2_kp2 = c2 * g.f_kp2;
  return g;
}

const char* to_string(ZeroCurve c) {
  switch (c) {
    case ZeroCurve::force_deviation: return "force_deviation";
    case ZeroCurve::df1: return "df1";
    case ZeroCurve::df2: return "df2";
  }
  return "?";
}

double zero_function(ZeroCurve c, double eps1, double eps2, double v, double w, const ForceControl& fc) {
  const auto t = force_terms(Errors<double>{eps1, eps2, w, v}, fc);
  switch (c) {
    case ZeroCurve::force_deviation: return t.f + fc.f_d;
    case ZeroCurve::df1: return t.df1;
    case ZeroCurve::df2: return t.df2;
  }
  return t.f;
}

std::vector<Polyline> zero_set(const ForceMapSpec& spec_in, ZeroCurve curve, double k_p1, double k_p2) {
  ForceMapSpec spec = spec_in;
  spec.k_p1 = {k_p1};
  spec.k_p2 = {k_p2};
  spec.validate();
  const std::size_t n1 = spec.eps1.n, n2 = spec.eps2.n;
  std::vector<Polyline> out;
  if (n1 < 2 || n2 < 2) return out;
  const ForceMap m = compute_forcemap(spec);
  const ForceControl fc{k_p1, k_p2, spec.f_d};
  std::vector<double> g(n1 * n2);
  for (std::size_t k = 0; k < g.size(); ++k)
    g[k] = curve == ZeroCurve::force_deviation ? m.f[k] + spec.f_d : curve == ZeroCurve::df1 ? m.df1[k] : m.df2[k];
  auto G = [&](std::size_t i, std::size_t j) { return g[i * n2 + j]; };
  auto pos = [](double x) { return x >= 0; };
  auto eval = [&](double e1, double e2) { return zero_function(curve, e1, e2, spec.v_o, spec.v_omega_hat, fc); };

  // Edge crossings: id 2 (i n2 + j) along eps1 from node (i, j), +1 along eps2.
  std::unordered_map<std::size_t, int> point_of;  // edge id -> point index (-1: dropped)
  std::vector<std::array<double, 2>> pts;
  auto crossing = [&](std::size_t i, std::size_t j, bool along_eps1) -> int {
    const std::size_t id = 2 * (i * n2 + j) + (along_eps1 ? 0 : 1);
    if (auto it = point_of.find(id); it != point_of.end()) return it->second;
    double a = along_eps1 ? spec.eps1.at(i) : spec.eps2.at(j);
    double b = along_eps1 ? spec.eps1.at(i + 1) : spec.eps2.at(j + 1);
    const double fixed = along_eps1 ? spec.eps2.at(j) : spec.eps1.at(i);
    auto h = [&](double x) { return along_eps1 ? eval(x, fixed) : eval(fixed, x); };
    double ga = along_eps1 ? G(i, j) : G(i, j), gb = along_eps1 ? G(i + 1, j) : G(i, j + 1);
    const double scale = std::max(std::abs(ga), std::abs(gb));
    const bool pa = pos(ga);
    for (int it = 0; it < 200 && b - a > 2 * machine_eps * std::max(std::abs(a), std::abs(b)) + 1e-300; ++it) {
      const double mid = 0.5 * (a + b);
      const double gm = h(mid);
      if (gm == 0) {
        a = b = mid;
        break;
      }
      if (pos(gm) == pa) a = mid;
      else b = mid;
    }
    const double x = 0.5 * (a + b);
    const double gx = h(x);
    int idx = -1;
    if (std::abs(gx) <= 1e-6 * scale + 1e3 * machine_eps * (std::abs(spec.f_d) + 1.0)) {  // not a pole
      idx = static_cast<int>(pts.size());
      pts.push_back(along_eps1 ? std::array<double, 2>{x, fixed} : std::array<double, 2>{fixed, x});
    }
    point_of.emplace(id, idx);
    return idx;
  };

  std::vector<std::array<int, 2>> segs;
  for (std::size_t i = 0; i + 1 < n1; ++i)
    for (std::size_t j = 0; j + 1 < n2; ++j) {
      const bool q0 = pos(G(i, j)), q1 = pos(G(i + 1, j)), q2 = pos(G(i + 1, j + 1)), q3 = pos(G(i, j + 1));
      if (q0 == q1 && q1 == q2 && q2 == q3) continue;
      // edges: e0 (i,j)-(i+1,j), e1 (i+1,j)-(i+1,j+1), e2 (i,j+1)-(i+1,j+1), e3 (i,j)-(i,j+1)
      auto e = [&](int k) {
        switch (k) {
          case 0: return crossing(i, j, true);
          case 1: return crossing(i + 1, j, false);
          case 2: return crossing(i, j + 1, true);
          default: return crossing(i, j, false);
        }
      };
      auto add = [&](int a, int b) {
        const int pa = e(a), pb = e(b);
        if (pa >= 0 && pb >= 0 && pa != pb) segs.push_back({pa, pb});
      };
      const bool x0 = q0 != q1, x1 = q1 != q2, x2 = q3 != q2, x3 = q0 != q3;
      if (x0 && x1 && x2 && x3) {  // saddle: decide by the cell centre
        const bool centre = pos(eval(0.5 * (spec.eps1.at(i) + spec.eps1.at(i + 1)),
                                     0.5 * (spec.eps2.at(j) + spec.eps2.at(j + 1))));
        if (centre == q0) {
          add(0, 1);
          add(2, 3);
        } else {
          add(3, 0);
          add(1, 2);
        }
      } else {
        int first = -1;
        for (int k = 0; k < 4; ++k) {
          const bool x = k == 0 ? x0 : k == 1 ? x1 : k == 2 ? x2 : x3;
          if (!x) continue;
          if (first < 0) first = k;
          else add(first, k);
        }
      }
    }

  // Link segments into polylines (each point is shared by at most two cells).
  std::vector<std::array<int, 2>> adj(pts.size(), {-1, -1});
  for (const auto& s : segs)
    for (int side = 0; side < 2; ++side) {
      auto& a = adj[s[side]];
      const int other = s[1 - side];
      if (a[0] < 0) a[0] = other;
      else if (a[1] < 0 && a[0] != other) a[1] = other;
    }
  std::vector<char> used(pts.size(), 0);
  auto walk = [&](int start) {
    Polyline pl;
    pl.curve = curve;
    pl.k_p1 = k_p1;
    pl.k_p2 = k_p2;
    int prev = -1, cur = start;
    while (cur >= 0 && !used[cur]) {
      used[cur] = 1;
      pl.points.push_back(pts[cur]);
      const int next = adj[cur][0] != prev ? adj[cur][0] : adj[cur][1];
      prev = cur;
      cur = next;
    }
    if (cur == start && pl.points.size() > 2) {
      pl.closed = true;
      pl.points.push_back(pts[start]);
    }
    return pl;
  };
  for (std::size_t p = 0; p < pts.size(); ++p)  // open chains first, from an end
    if (!used[p] && adj[p][0] >= 0 && adj[p][1] < 0) out.push_back(walk(static_cast<int>(p)));
  for (std::size_t p = 0; p < pts.size(); ++p)
    if (!used[p] && adj[p][0] >= 0) out.push_back(walk(static_cast<int>(p)));
  return out;
}

double zero_force_eps2(double eps1, double v, double w) {
  if (v + w == 0) return std::numeric_limits<double>::quiet_NaN();
  const double s = (v - w) / (v + w) * std::sin(eps1);
  return std::abs(s) <= 1 ? std::asin(s) : std::numeric_limits<double>::quiet_NaN();
}

ExcitationComparison compare_excitation(const std::vector<Polyline>& lines, double v, double w,
                                        const ForceControl& fc0) {
  ExcitationComparison r;
  for (const auto& pl : lines) {
    const ForceControl fc{pl.k_p1, pl.k_p2, fc0.f_d};
    for (const auto& p : pl.points) {
      ++r.points;
      r.max_g = std::max(r.max_g, std::abs(zero_function(pl.curve, p[0], p[1], v, w, fc)));
      r.max_excitation = std::max(r.max_excitation, std::abs(excitation_residual(p[0], p[1], v, w)));
      const double e2 = zero_force_eps2(p[0], v, w);
      if (std::isfinite(e2)) r.max_eps2_offset = std::max(r.max_eps2_offset, std::abs(p[1] - e2));
    }
  }
  return r;
}

GainSplit optimal_split(double eps1, double eps2, double v, double w, double fd, double K, double k_min) {
  if (!(std::isfinite(K) && K > 0)) throw std::invalid_argument(fmt::format("k_p total must be finite and > 0, got {}", K));
  if (!(std::isfinite(k_min) && k_min >= 0 && k_min <= 0.5 * K))
    throw std::invalid_argument(fmt::format("k_p minimum must lie in [0, K/2] = [0, {}], got {}", 0.5 * K, k_min));
  const double c1 = std::cos(eps1), s1 = std::sin(eps1), c2 = std::cos(eps2), s2 = std::sin(eps2);
  const double A = s2 * (v + w) - s1 * (v - w);
  // e_f(k1) = (n0 + n1 k1) / (d0 + d1 k1) with k2 = K - k1
  const double n0 = A - fd * K * c2 * (1 - c2), n1 = -fd * (c1 * (1 - c1) - c2 * (1 - c2));
  const double d0 = K * c2 * c2, d1 = c1 * c1 - c2 * c2;
  auto dev = [&](double k1) { return (n0 + n1 * k1) / (d0 + d1 * k1); };
  const double lo = k_min, hi = K - k_min;
  GainSplit g;
  g.deviation_equal = dev(0.5 * K);
  double best = lo, best_dev = dev(lo);
  if (std::abs(dev(hi)) < std::abs(best_dev)) {
    best = hi;
    best_dev = dev(hi);
  }
  if (n0 == 0 && n1 == 0) {  // e_f = 0 for every split
    best = 0.5 * K;
    best_dev = 0;
    g.interior = true;
  } else if (n1 != 0) {
    const double root = -n0 / n1;
    if (root > lo && root < hi) {
      best = root;
      best_dev = dev(root);
      g.interior = true;
    }
  }
  g.k_p1 = best;
  g.k_p2 = K - best;
  g.deviation = best_dev;
  return g;
}

std::vector<SpecialCase> special_cases(double v_o, double v_w, double f_d, double k_p1, double k_p2, double d_hat) {
  const double v = v_o != 0 ? v_o : 0.05, w = v_w != 0 ? v_w : 0.021, e = rad(10.0);
  std::vector<double> fds{0.0};
  if (f_d != 0) fds.push_back(f_d);
  std::vector<SpecialCase> out;
  for (double fd : fds) {
    const ForceControl fc{k_p1, k_p2, fd};
    const double scale = std::abs(fd) + (std::abs(v) + std::abs(w)) / std::min(k_p1, k_p2);
    auto make = [&](std::string name, double e1, double e2, double vv, double ww, std::string claim) {
      SpecialCase s;
      s.name = std::move(name);
      s.claim = std::move(claim);
      s.eps1 = e1;
      s.eps2 = e2;
      s.v_o = vv;
      s.v_omega_hat = ww;
      s.f_d = fd;
      const auto t = force_terms(Errors<double>{e1, e2, ww, vv}, fc);
      s.f = t.f;
      s.df1 = t.df1;
      s.df2 = t.df2;
      s.deviation = t.f + fd;
      s.excitation = excitation_residual(e1, e2, vv, ww);
      ModelParams p;
      p.force = fc;
      p.plant.d = d_hat;
      p.motion.v_o = Signal::constant(vv);
      p.motion.phi_dot = Signal::constant(2 * ww / d_hat);
      const FullModel full(p);
      s.f_full = full.snapshot(0.0, full.initial_state(Initial{e1, e2, d_hat, 0.0})).f;
      return s;
    };
    auto finish = [&](SpecialCase s, double residual) {
      s.residual = residual;
      s.holds = residual <= 64 * machine_eps * scale;
      out.push_back(std::move(s));
    };
    for (const auto& [name, e1, e2, vv, ww] :
         {std::tuple{"(25) translation, c_hat1 = c_hat2", e, e, v, 0.0},
          std::tuple{"(26) rotation, eps1 = -eps2", e, -e, 0.0, w}}) {
      auto s = make(name, e1, e2, vv, ww, "df1 = df2 = 0 and f = -f^d / cos eps");
      const double r = std::max({std::abs(s.df1), std::abs(s.df2), std::abs(s.f + fd / std::cos(e1)),
                                 std::abs(s.f_full - s.f)});
      finish(std::move(s), r);
    }
    {
      auto s = make("(28) eps1 = eps2 = 0", 0.0, 0.0, v, w, "f = -f^d, df1 = df2 = 0");
      const double r = std::max({std::abs(s.deviation), std::abs(s.df1), std::abs(s.df2), std::abs(s.f_full - s.f)});
      finish(std::move(s), r);
    }
    for (double e1deg : {-20.0, 10.0, 30.0}) {
      const double e1 = rad(e1deg), e2 = zero_force_eps2(e1, v, w);
      if (!std::isfinite(e2)) continue;
      auto s = make(fmt::format("(27) combined, eps1 = {:g} deg (not (28))", e1deg), e1, e2, v, w,
                    fd == 0 ? "f = 0 = f^d and (45) holds with equality" : "f = -f^d (fails for f^d != 0)");
      const double r = std::max(std::abs(s.deviation), std::abs(s.f_full - s.f));
      finish(std::move(s), r);
    }
  }
  return out;
}

}  // namespace comanip
