// `comanip forcemap`: f, df1, df2 over (eps1, eps2, k_p1, k_p2), the zero-force-error
// polylines against (45), the optimal gain split, and the special cases (25)-(28).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <memory>
#include <numbers>
#include <optional>

#include "comanip/analysis/forcemap.hpp"
#include "comanip/analysis/forcemap_config.hpp"
#include "comanip/analysis/forcemap_narm.hpp"
#include "comanip/io/csv.hpp"
#include "comanip/model/coordination.hpp"
#include "comanip/model/geometry.hpp"
#include "comanip/version.hpp"
#include "common.hpp"

namespace comanip::cli {
namespace {

struct ForcemapOptions {
  ConfigOptions config;
  std::string model;  ///< "" (the scenario's) | reduced | narm
  std::string eps1 = "-30:30:241", eps2 = "-30:30:241";  // deg
  std::vector<double> k_p1, k_p2;
  double kp_total = 0, kp_min_fraction = 0.01;
  double max_points = 1e8;
  std::string out = "forcemap.csv";
  bool plot = false, no_zeroset = false;
};

/// Streams rows to the file in chunks: a 1000 x 1000 x 3 map does not fit one string comfortably.
class RowWriter {
 public:
  RowWriter(AtomicFile& f, const Metadata& meta, const std::vector<std::string>& cols, const std::vector<std::string>& units)
      : f_(f) {
    Table header;
    header.columns = cols;
    header.units = units;
    f_.write(to_csv(meta, header));
  }
  template <class... Args>
  void row(fmt::format_string<Args...> fmtstr, Args&&... args) {
    fmt::format_to(std::back_inserter(buf_), fmtstr, std::forward<Args>(args)...);
    buf_.push_back('\n');
    if (buf_.size() > (1u << 20)) flush();
  }
  void flush() {
    f_.write(fmt::to_string(buf_));
    buf_.clear();
  }

 private:
  AtomicFile& f_;
  fmt::memory_buffer buf_;
};

Metadata base_metadata(const Config& c, const ForceMapSpec& s, const ForcemapOptions& o) {
  Metadata m{{"comanip_version", version},
             {"git_revision", git_revision},
             {"command", "forcemap"},
             {"scenario", c.scenario},
             {"description", c.description},
             {"sign_convention", "f > 0 compresses the object, f < 0 pulls it (docs/paper-notes.md); "
                                 "the loop settles at f = -f^d, force deviation e_f = f + f^d"}};
  for (const auto& [k, v, u] : describe(c)) {
    m.emplace_back(k, v);
    if (!u.empty()) m.emplace_back("unit." + k, u);
  }
  auto list = [](const std::vector<double>& v) {
    std::string s;
    for (double x : v) {
      if (!s.empty()) s += ',';
      s += fmt::format("{}", x);
    }
    return s;
  };
  m.emplace_back("forcemap.eps1_deg", o.eps1);
  m.emplace_back("forcemap.eps2_deg", o.eps2);
  m.emplace_back("forcemap.k_p1", list(s.k_p1));
  m.emplace_back("forcemap.k_p2", list(s.k_p2));
  m.emplace_back("forcemap.v_o", fmt::format("{}", s.v_o));
  m.emplace_back("forcemap.v_omega_hat", fmt::format("{}", s.v_omega_hat));
  m.emplace_back("unit.forcemap.v_omega_hat", "m/s");
  m.emplace_back("forcemap.f_d", fmt::format("{}", s.f_d));
  return m;
}

/// --model narm: the N-arm model's forces over (eps_1, eps_2) at t = 0 (forcemap_narm.hpp).
int run_forcemap_narm(const Config& c, const ForcemapOptions& o) {
  const NArmParams np = narm_params(c);
  const GridAxis e1 = parse_axis("--eps1-deg", o.eps1, std::numbers::pi / 180);
  const GridAxis e2 = parse_axis("--eps2-deg", o.eps2, std::numbers::pi / 180);
  if (static_cast<double>(e1.n) * static_cast<double>(e2.n) > o.max_points)
    throw std::invalid_argument(fmt::format("--max-points: the grid has {} points, more than {}", e1.n * e2.n, o.max_points));
  if (!o.k_p1.empty() || !o.k_p2.empty() || o.kp_total != 0)
    throw std::invalid_argument("--kp1/--kp2/--kp-total: with --model narm the gains are the [[arm]] tables' k_p");
  AtomicFile map_file(o.out);  // fail before any work
  const Table t = narm_forcemap(np, e1, e2, 0.0);
  Metadata m{{"comanip_version", version},
             {"git_revision", git_revision},
             {"command", "forcemap"},
             {"scenario", c.scenario},
             {"description", c.description},
             {"forcemap.model", "narm"},
             {"forcemap.arms", std::to_string(np.arms.size())},
             {"narm.d", fmt::format("{}", np.d())},
             {"forcemap.eps1_deg", o.eps1},
             {"forcemap.eps2_deg", o.eps2},
             {"forcemap.axes", "eps1 = arm 1's orientation error eps_1, eps2 = arm 2's eps_2; arms 3..N keep their "
                               "configured eps_i(0), every arm its d_hat_i(0); desired motion at t = 0, object at phi_o0"},
             {"forcemap.method", "the N-arm model's internal-force solve (Z^T B Z) lambda = -Z^T (a0 + B f_p) at each "
                                 "point (docs/narm.md section 3); sampled on the grid, no closed form"},
             {"forcemap.zeroset", "not computed for narm (zero sets, (45) and the gain split are the N = 2 closed forms)"},
             {"sign_convention", "f{i} is the force the object exerts on sensor i; df{i}, dft{i} the force error along "
                                 "and across arm i's axis in its estimated frame (docs/narm.md)"}};
  for (const auto& [k, v, u] : describe(c)) {
    m.emplace_back(k, v);
    if (!u.empty()) m.emplace_back("unit." + k, u);
  }
  map_file.write(to_csv(m, t));
  map_file.commit();
  fmt::print(stderr, "comanip forcemap: N = {} arms, {} points -> {}\n", np.arms.size(), t.rows(), o.out);
  return 0;
}

int run_forcemap(const ForcemapOptions& o) {
  Config c = o.config.build();
  if (!o.model.empty()) {
    c.model = model_from_string(o.model);
    if (c.model != ModelKind::reduced && c.model != ModelKind::narm)
      throw std::invalid_argument(fmt::format("--model: forcemap maps reduced (closed form) or narm, got '{}'", o.model));
  }
  if (c.model == ModelKind::narm) {
    if (o.plot) throw std::invalid_argument("--plot: studies/forcemap.py draws the two-arm map only");
    c.validate();
    return run_forcemap_narm(c, o);
  }
  const ForceMapSpec s = forcemap_spec(c, o.eps1, o.eps2, o.k_p1, o.k_p2, o.max_points);
  const GainSplitRange split = gain_split_range(s, o.kp_total, o.kp_min_fraction);
  const double K = split.k_total;

  const std::string zs_path = sibling(o.out, "_zeroset.csv"), gs_path = sibling(o.out, "_gainsplit.csv");
  AtomicFile map_file(o.out), gs_file(gs_path);  // fail before any work
  std::optional<AtomicFile> zs_file;  // --no-zeroset: no zero sets, no OUT_zeroset.csv
  if (!o.no_zeroset) zs_file.emplace(zs_path);
  const ForceMap m = compute_forcemap(s);
  Metadata meta = base_metadata(c, s, o);

  // Special cases (25)-(28), printed and recorded.
  const auto cases = special_cases(s.v_o, s.v_omega_hat, s.f_d, s.k_p1.front(), s.k_p2.front(), c.initial.d_hat);
  fmt::print("special cases (k_p1 = {}, k_p2 = {}; closed form, FullModel constraint solve):\n", s.k_p1.front(),
             s.k_p2.front());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto& k = cases[i];
    fmt::print("  {:<44} f^d = {:>4g} N  eps = ({:7.3f}, {:7.3f}) deg  v = {:g}, w = {:g}  f = {:+.6g} N "
               "(full {:+.6g})  df1 = {:+.3g}  df2 = {:+.3g}  e_f = {:+.4g}  (45) = {:+.3g}  [{}]: residual {:.3g} {}\n",
               k.name, k.f_d, deg(k.eps1), deg(k.eps2), k.v_o, k.v_omega_hat, k.f, k.f_full, k.df1, k.df2, k.deviation,
               k.excitation, k.claim, k.residual, k.holds ? "holds" : "DOES NOT HOLD");
    const std::string key = fmt::format("check.{}", i);
    meta.emplace_back(key, fmt::format("{} | f_d={} eps1={} eps2={} v_o={} v_omega_hat={} | f={:.12g} f_full={:.12g} "
                                       "df1={:.6g} df2={:.6g} e_f={:.6g} excitation45={:.6g} | {} | residual={:.3g} {}",
                                       k.name, k.f_d, k.eps1, k.eps2, k.v_o, k.v_omega_hat, k.f, k.f_full, k.df1,
                                       k.df2, k.deviation, k.excitation, k.claim, k.residual,
                                       k.holds ? "holds" : "fails"));
  }

  // Zero sets and the comparison with (45).
  std::vector<Polyline> lines;
  if (!o.no_zeroset && s.eps1.n > 1 && s.eps2.n > 1) {
    fmt::print("zero sets vs (45) [tan((eps1-eps2)/2) v_o = tan((eps1+eps2)/2) v_omega_hat], v_o = {}, v_omega_hat = {}, f^d = {}:\n",
               s.v_o, s.v_omega_hat, s.f_d);
    for (double k1 : s.k_p1)
      for (double k2 : s.k_p2)
        for (ZeroCurve zc : {ZeroCurve::force_deviation, ZeroCurve::df1, ZeroCurve::df2}) {
          auto pl = zero_set(s, zc, k1, k2);
          const auto cmp = compare_excitation(pl, s.v_o, s.v_omega_hat, ForceControl{k1, k2, s.f_d});
          const std::string line =
              fmt::format("{} k_p1={} k_p2={}: {} polylines, {} points, max|g| = {:.3g} N, max|(45) residual| = {:.3g} m/s, "
                          "max|eps2 - eps2_(45)(eps1)| = {:.4g} deg",
                          to_string(zc), k1, k2, pl.size(), cmp.points, cmp.max_g, cmp.max_excitation,
                          deg(cmp.max_eps2_offset));
          fmt::print("  {}\n", line);
          meta.emplace_back(fmt::format("zeroset.{}.{}.{}", to_string(zc), k1, k2), line);
          lines.insert(lines.end(), pl.begin(), pl.end());
        }
  }

  // Gain split at fixed total K for each grid point.
  const double k_min = split.k_min;
  meta.emplace_back("gainsplit.k_total", fmt::format("{}", K));
  meta.emplace_back("gainsplit.k_min", fmt::format("{}", k_min));
  meta.emplace_back("gainsplit.method", "closed form: e_f(k_p1) is a Moebius map, optimum at its root or an end point");

  {
    RowWriter w(map_file, meta, {"k_p1", "k_p2", "eps1", "eps2", "f", "df1", "df2", "deviation"},
                {"m/(N s)", "m/(N s)", "rad", "rad", "N", "N", "N", "N"});
    for (std::size_t a = 0; a < s.k_p1.size(); ++a)
      for (std::size_t b = 0; b < s.k_p2.size(); ++b)
        for (std::size_t i = 0; i < s.eps1.n; ++i)
          for (std::size_t j = 0; j < s.eps2.n; ++j) {
            const std::size_t k = m.index(a, b, i, j);
            w.row("{},{},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g}", s.k_p1[a], s.k_p2[b], s.eps1.at(i),
                  s.eps2.at(j), m.f[k], m.df1[k], m.df2[k], m.f[k] + s.f_d);
          }
    w.flush();
  }
  if (zs_file) {
    RowWriter w(*zs_file, meta, {"curve", "k_p1", "k_p2", "polyline", "closed", "point", "eps1", "eps2", "g", "excitation45"},
                {"", "m/(N s)", "m/(N s)", "", "", "", "rad", "rad", "N", "m/s"});
    for (std::size_t l = 0; l < lines.size(); ++l) {
      const auto& pl = lines[l];
      const ForceControl fc{pl.k_p1, pl.k_p2, s.f_d};
      for (std::size_t p = 0; p < pl.points.size(); ++p) {
        const auto& q = pl.points[p];
        w.row("{},{},{},{},{},{},{:.15g},{:.15g},{:.3g},{:.3g}", to_string(pl.curve), pl.k_p1, pl.k_p2, l,
              pl.closed ? 1 : 0, p, q[0], q[1], zero_function(pl.curve, q[0], q[1], s.v_o, s.v_omega_hat, fc),
              excitation_residual(q[0], q[1], s.v_o, s.v_omega_hat));
      }
    }
    w.flush();
  }
  std::size_t interior = 0, to_worse = 0, decided = 0;
  {
    RowWriter w(gs_file, meta,
                {"eps1", "eps2", "k_total", "k_p1", "k_p2", "share1", "deviation", "deviation_equal", "interior"},
                {"rad", "rad", "m/(N s)", "m/(N s)", "m/(N s)", "1", "N", "N", ""});
    for (std::size_t i = 0; i < s.eps1.n; ++i)
      for (std::size_t j = 0; j < s.eps2.n; ++j) {
        const double e1 = s.eps1.at(i), e2 = s.eps2.at(j);
        const auto g = optimal_split(e1, e2, s.v_o, s.v_omega_hat, s.f_d, K, k_min);
        interior += g.interior;
        if (std::abs(std::abs(e1) - std::abs(e2)) > 1e-9 && std::abs(g.k_p1 - g.k_p2) > 1e-12 * K &&
            std::abs(g.deviation_equal) > 1e-9) {  // ties: e_f ~ 0 for every split
          ++decided;
          const bool arm1_worse = std::abs(e1) > std::abs(e2);
          to_worse += (g.k_p1 > g.k_p2) == arm1_worse;
        }
        w.row("{:.12g},{:.12g},{},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{}", e1, e2, K, g.k_p1, g.k_p2, g.k_p1 / K,
              g.deviation, g.deviation_equal, g.interior ? 1 : 0);
      }
    w.flush();
  }
  fmt::print("gain split (K = {}, k_min = {}): optimum interior (e_f = 0) at {} of {} points; where |eps1| != |eps2| "
             "the larger gain goes to the worse-estimate arm at {} of {} points (ties |e_f| < 1e-9 N and |eps1| = |eps2| excluded)\n",
             K, k_min, interior, s.eps1.n * s.eps2.n, to_worse, decided);
  map_file.commit();
  if (zs_file) zs_file->commit();
  gs_file.commit();
  fmt::print(stderr, "comanip forcemap: {} points -> {}, {}{}\n", s.points(), o.out, zs_file ? zs_path + ", " : "",
             gs_path);
  if (o.plot) {
    const std::string cmd = fmt::format("/usr/bin/python3 '{}' '{}'", (studies_dir() / "forcemap.py").string(), o.out);
    fmt::print(stderr, "comanip forcemap: {}\n", cmd);
    if (std::system(cmd.c_str()) != 0) throw std::runtime_error("plot script failed: " + cmd);
  }
  return 0;
}

}  // namespace

std::function<int()> add_forcemap(CLI::App& app) {
  auto* sub = app.add_subcommand("forcemap", "interaction force and force errors over (eps1, eps2, k_p1, k_p2)");
  auto o = std::make_shared<ForcemapOptions>();
  o->config.add_to(*sub, "fig5");
  sub->add_option("--model", o->model,
                  "reduced (closed form, default) | narm: the N-arm model's forces over arm 1's and arm 2's orientation "
                  "errors (eps_1, eps_2) at t = 0, arms 3..N at their configured eps_i(0); map only (docs/narm.md)");
  sub->add_option("--eps1-deg", o->eps1, "eps1 grid MIN:MAX:N in degrees")->capture_default_str();
  sub->add_option("--eps2-deg", o->eps2, "eps2 grid MIN:MAX:N in degrees")->capture_default_str();
  sub->add_option("--kp1", o->k_p1, "k_p1 values [m/(N s)], comma separated (default: force.k_p1)")->delimiter(',');
  sub->add_option("--kp2", o->k_p2, "k_p2 values [m/(N s)], comma separated (default: force.k_p2)")->delimiter(',');
  sub->add_option("--kp-total", o->kp_total, "total gain K = k_p1 + k_p2 for the split (default: first k_p1 + k_p2)");
  sub->add_option("--kp-min-fraction", o->kp_min_fraction, "smallest gain of either arm in the split, as a fraction of K")
      ->capture_default_str();
  sub->add_option("--max-points", o->max_points, "refuse grids with more points (memory guard)")->capture_default_str();
  sub->add_option("--out", o->out, "map CSV; _zeroset.csv and _gainsplit.csv are written beside it")
      ->capture_default_str();
  sub->add_flag("--no-zeroset", o->no_zeroset, "skip the zero-set polylines (no OUT_zeroset.csv)");
  sub->add_flag("--plot", o->plot, "run studies/forcemap.py (/usr/bin/python3, matplotlib) on the CSVs");
  return [o] { return run_forcemap(*o); };
}

}  // namespace comanip::cli
