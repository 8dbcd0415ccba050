#include "comanip/model/experiment.hpp"

#include <cmath>
#include <deque>
#include <fmt/format.h>
#include <numbers>
#include <random>
#include <stdexcept>

#include "comanip/model/arm.hpp"
#include "comanip/model/coordination.hpp"
#include "comanip/model/end_effector.hpp"
#include "comanip/model/geometry.hpp"

namespace comanip {
namespace {

void require(bool ok, const char* field, double v, const char* what) {
  if (!ok) throw std::invalid_argument(fmt::format("experiment.{} must be {}, got {}", field, what, v));
}

/// Standard normal numbers from an explicit seed; Box-Muller over mt19937_64, whose
/// output sequence the standard fixes (std::normal_distribution's is not).
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : gen_(seed) {}
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(gen_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(gen_() >> 11) * 0x1.0p-53;          // [0, 1)
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  std::mt19937_64 gen_;
  double spare_ = 0;
  bool has_spare_ = false;
};

struct Command {
  Vec2<double> v;      ///< v_i^r in {R} [m/s]
  Vec2<double> v_cal;  ///< extra grasp velocity from the tool-centre-point offset [m/s]
};

}  // namespace

void ExperimentOptions::validate() const {
  require(std::isfinite(T_s) && T_s > 0 && T_s <= 0.1, "T_s", T_s, "finite, > 0 and <= 0.1 s");
  require(std::isfinite(stiffness) && stiffness > 0, "stiffness", stiffness, "finite and > 0");
  require(std::isfinite(f_c) && f_c > 0, "f_c", f_c, "finite and > 0");
  require(std::isfinite(noise_sigma) && noise_sigma >= 0, "noise_sigma", noise_sigma, "finite and >= 0");
  require(delay_samples >= 0 && delay_samples <= 100000, "delay_samples", delay_samples, "in [0, 100000]");
  require(std::isfinite(play) && play >= 0, "play", play, "finite and >= 0");
  require(std::isfinite(tcp_offset1), "tcp_offset1", tcp_offset1, "finite");
  require(std::isfinite(tcp_offset2), "tcp_offset2", tcp_offset2, "finite");
}

ExperimentRun run_experiment(const ModelParams& p, const Initial& ini, const ExperimentOptions& o, double horizon,
                             double dt_out) {
  p.validate();
  ini.validate();
  o.validate();
  require(std::isfinite(horizon) && horizon > 0, "horizon", horizon, "finite and > 0");
  require(std::isfinite(dt_out) && dt_out >= o.T_s, "dt_out", dt_out, "finite and >= T_s");

  ExperimentRun run;
  run.columns = {"t", "eps1", "eps2", "d_hat", "delta_hat", "f", "eps1_sensed", "eps2_sensed", "phi_o"};
  run.units = {"s", "rad", "rad", "m", "1/m", "N", "rad", "rad", "rad"};

  const double K = o.stiffness, d = p.plant.d, Ts = o.T_s;
  const auto R1 = rotation(p.plant.theta1), R2 = rotation(p.plant.theta2);
  // Start as the continuous model does, preloaded with the rigid object's force.
  const FullModel rigid(p);
  const FullModel::State x0 = rigid.initial_state(ini);
  const double f0 = rigid.snapshot(0.0, x0).f;
  const Vec2<double> c0 = unit(ini.phi_o);
  const double half = 0.5 * (d - f0 / K);
  Vec2<double> p1 = -half * c0, p2 = half * c0;  // grasp points
  Vec2<double> q1 = p1, q2 = p2;                 // arms' commanded points (differ by the play)
  double phi_hat1 = x0[FullModel::phi_hat1], phi_hat2 = x0[FullModel::phi_hat2];
  double delta_hat = x0[FullModel::delta_hat];

  const double alpha = o.lowpass ? 1.0 - std::exp(-2.0 * std::numbers::pi * o.f_c * Ts) : 1.0;
  Vec2<double> fm1 = R1.transpose() * (-f0 * c0), fm2 = R2.transpose() * (f0 * c0);  // filter states
  Gaussian noise(o.seed);
  std::deque<std::array<Command, 2>> queue;
  const int lag = o.delay ? o.delay_samples : 0;
  for (int i = 0; i < lag; ++i) queue.push_back({Command{Vec2<double>::Zero(), Vec2<double>::Zero()}, Command{Vec2<double>::Zero(), Vec2<double>::Zero()}});

  const long n_samples = std::lround(horizon / Ts);
  const long out_every = std::max(1L, std::lround(dt_out / Ts));
  for (long k = 0; k <= n_samples; ++k) {
    const double t = k * Ts;
    const Vec2<double> r = p2 - p1;
    const double length = r.norm();
    const Vec2<double> c_o = r / length;
    const double f = K * (d - length);
    Vec2<double> s1 = R1.transpose() * (-f * c_o), s2 = R2.transpose() * (f * c_o);
    if (o.noise && o.noise_sigma > 0) {
      for (Vec2<double>* s : {&s1, &s2}) {
        (*s)[0] += o.noise_sigma * noise();
        (*s)[1] += o.noise_sigma * noise();
      }
    }
    fm1 += alpha * (s1 - fm1);
    fm2 += alpha * (s2 - fm2);

    const Vec2<double> ch1 = unit(phi_hat1), ch2 = unit(phi_hat2);  // in {1}, {2}
    const double e1 = sensed_eps<double>(ch1, fm1, p.variants.sensing);
    const double e2 = sensed_eps<double>(ch2, fm2, p.variants.sensing);
    const double v_o = p.motion.v_o(t), w = p.motion.phi_dot(t);
    const double v_w = v_omega_hat<double>(1.0 / delta_hat, w);
    const double ps = psi(Errors<double>{e1, e2, v_w, v_o}, p.force, p.variants.psi);
    const auto a1 = arm_command<double>(-1, ch1, fm1, v_w, v_o, p.force.k_p1, p.force.f_d);
    const auto a2 = arm_command<double>(+1, ch2, fm2, v_w, v_o, p.force.k_p2, p.force.f_d);

    const double phi_o = std::atan2(r.y(), r.x());
    const double g1 = wrap(phi_hat1 + p.plant.theta1 - phi_o), g2 = wrap(phi_hat2 + p.plant.theta2 - phi_o);
    if (k % out_every == 0 || k == n_samples) {
      for (double v : {t, g1, g2, 1.0 / delta_hat, delta_hat, f, e1, e2, phi_o}) run.data.push_back(v);
    }
    run.t_end = t;
    run.samples = k + 1;
    if (!std::isfinite(f) || !std::isfinite(delta_hat) || !std::isfinite(ps)) {
      run.status = Status::non_finite;
      run.message = fmt::format("non-finite state at t = {:.9g} s", t);
      return run;
    }
    if (std::cos(g1) <= 0 || std::cos(g2) <= 0 || delta_hat <= 0) {
      run.status = delta_hat <= 0 ? Status::singular_set : Status::domain_exit;
      run.message = fmt::format("{} at t = {:.9g} s", delta_hat <= 0 ? "delta_hat_zero" : "|eps_i| >= pi/2", t);
      return run;
    }
    if (k == n_samples) break;

    double w1 = w, w2 = w, dd = 0;
    if (p.adapt.active(t)) {  // (37), one Euler step
      w1 = delta_hat * ps - p.adapt.k_eps1 * e1;
      w2 = delta_hat * ps - p.adapt.k_eps2 * e2;
      dd = -p.adapt.k_delta * (e1 + e2) * ps;
    }
    phi_hat1 += Ts * w1;
    phi_hat2 += Ts * w2;
    delta_hat += Ts * dd;

    // The grasp joint sits rho_i outward of the tool-centre point (-c_hat_1 for arm 1, +c_hat_2
    // for arm 2) and turns with the end effector at phi_hat_dot_i.
    const Vec2<double> cal1 = o.calibration ? Vec2<double>(w1 * -o.tcp_offset1 * normal<double>(R1 * ch1))
                                            : Vec2<double>::Zero();
    const Vec2<double> cal2 = o.calibration ? Vec2<double>(w2 * o.tcp_offset2 * normal<double>(R2 * ch2))
                                            : Vec2<double>::Zero();
    queue.push_back({Command{R1 * a1.v_r, cal1}, Command{R2 * a2.v_r, cal2}});
    const auto performed = queue.front();
    queue.pop_front();
    const Vec2<double> v1 = performed[0].v + performed[0].v_cal, v2 = performed[1].v + performed[1].v_cal;
    q1 += Ts * v1;
    q2 += Ts * v2;
    if (o.backlash) {
      for (auto [q, g] : {std::pair{&q1, &p1}, std::pair{&q2, &p2}}) {
        const Vec2<double> gap = *q - *g;
        const double n = gap.norm();
        if (n > o.play) *g = *q - o.play * gap / n;
      }
    } else {
      p1 = q1;
      p2 = q2;
    }
  }
  return run;
}

}  // namespace comanip
