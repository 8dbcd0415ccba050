#pragma once
// Gain tuning of the adaptive law (37) for the fastest convergence of delta_hat
// (issue 6, docs/tune.md).
//
// Objective of one run (reduced model (39), output grid dt_out, horizon T):
//   r(t)    = |d_hat(t) - d| / (tol d)                     (tol = 0.02: the 2 % band)
//   T_2     = the last output time with r > 1 (the time after which the 2 % band holds
//             for good); infinite if r(T) > 1
//   T_soft  = int_0^T max_{s >= t} sigma((r(s) - 1) / w) dt,  sigma the logistic
//             function, w the softness (0.1): the "for good" time with the band's
//             indicator smoothed; continuous in the gains, -> T_2 as w -> 0
//   J       = T_soft + T log(1 + max(0, r(T) - 1))  (distinguishes runs not converged by T)
// Constraints (each g <= 0), the worst over the samples of a run:
//   g_force     = max_t max_i |df_i| / max_df - 1
//   g_speed     = max_t max_i ||v_i^r|| / max_speed - 1       (commanded end-effector speed)
//   g_certified = V_w(x0) / c* - 1   (start inside the certified set, when c* > 0 is known)
// Robust mode: J and every g are the maxima over a set of scenarios (true d x
// initial d_hat(0) / d).
// Objective "emulation": the same measures from the 1 kHz experiment emulation
// (model/experiment.hpp: low-pass, noise, delay, play) instead of (39), over
// `realisations` noise seeds; T_2, T_soft and J are their `quantile` (nearest rank,
// 1: the worst), peaks and constraints their maxima.
// Margin (robust to gain error): with margin m > 0 every measure is the worst case
// over the gains g_i (1 + s_i), i in {k_eps1, k_eps2, k_delta}, s_i on an n-point grid
// of [-m, m] per gain (n >= 2 includes the 2^3 corners); gain_margin() reports that
// worst case and a central-difference sensitivity for any gains. A failed run (singular set, domain exit, solver failure,
// non-finite state, step limit) gets J = failure_penalty * T (1 + (T - t_end) / T)
// and its reason recorded; nothing NaN reaches the optimiser.
// Algorithms that take no nonlinear constraints see the exact L1 penalty
//   J + penalty_weight T sum max(0, g);
// ISRES and COBYLA get g as native inequality constraints. Gains are searched in
// log10 space within their bounds.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "comanip/analysis/progress.hpp"
#include "comanip/integrate/options.hpp"
#include "comanip/io/config.hpp"
#include "comanip/model/experiment.hpp"
#include "comanip/model/narm_params.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip {

/// The tunable quantities, in this order in every vector of values.
enum class Gain { k_eps1, k_eps2, k_delta, k_p, excitation };
constexpr int n_gains = 5;
const char* to_string(Gain g);
Gain gain_from_string(const std::string& s);  ///< throws std::invalid_argument

using GainValues = std::array<double, n_gains>;  ///< k_eps1 [1/s], k_eps2 [1/s], k_delta, k_p [m/(N s)], amplitude [rad/s]

/// The gains currently in params (k_p: k_p1; excitation: phi_dot^d's amplitude).
GainValues gains_of(const ModelParams& p);
/// params with the gains applied (k_p sets k_p1 and scales k_p2 by the same factor).
ModelParams with_gains(ModelParams p, const GainValues& g);
/// The N-arm model's gains (docs/tune.md "N arms"): k_eps1 = k_eps2 = arm 1's k_eps (every arm's,
/// TuneSpec::validate checks they are equal), k_delta, k_p = arm 1's k_p, the excitation amplitude.
GainValues gains_of(const NArmParams& p);
/// The N-arm parameters with the gains applied: every arm's k_eps = k_eps1 (k_eps2 is tied to it),
/// k_delta, every arm's k_p and k_t scaled by k_p / (arm 1's k_p), phi_dot^d's amplitude.
NArmParams with_gains(NArmParams p, const GainValues& g);

struct GainBounds {
  double lo = 0, hi = 0;
};

struct TuneSpec {
  std::string algorithm = "bobyqa";  ///< direct-l | crs2 | isres | mlsl | bobyqa | cobyla | sbplx
  std::string local = "bobyqa";      ///< MLSL's local optimiser: bobyqa | cobyla | sbplx
  long max_evals = 200;              ///< evaluation budget (model runs), over all starts
  std::uint64_t seed = 1;            ///< NLopt's seed (stochastic algorithms) and the multi-start points
  long starts = 1;                   ///< local algorithms: independent starts (the first at the config's gains)
  std::array<bool, n_gains> free{true, true, true, false, false};  ///< which gains are searched
  bool tie_k_eps = false;            ///< k_eps2 follows k_eps1 (one search variable)
  std::array<GainBounds, n_gains> bounds{{{0.02, 20}, {0.02, 20}, {1, 1000}, {2e-4, 5e-3}, {0.01, 0.2}}};
  double tol = 0.02;                 ///< the band: |d_hat - d| <= tol d
  double softness = 0.1;             ///< w of T_soft
  double max_df = 5.0;               ///< limit on max |df_i| [N]
  double max_speed = 0.05;           ///< limit on max ||v_i^r|| [m/s]
  bool certified = true;             ///< require the start inside {V_w < c*} when c* > 0
  double penalty_weight = 10.0;      ///< L1 penalty weight (times the horizon)
  double failure_penalty = 10.0;     ///< a failed run's J (times the horizon)
  std::vector<double> robust_d;      ///< robust mode: true distances [m] (empty: the config's d only)
  std::vector<double> robust_ratio;  ///< robust mode: d_hat(0) / d (empty: the config's d_hat(0) only)
  double xtol_rel = 1e-4;            ///< local algorithms: relative step tolerance in log-space
  std::string objective = "continuous";  ///< continuous (reduced model (39), CVODE) | emulation (experiment.hpp)
  int realisations = 4;              ///< emulation: noise realisations, seeds noise_seed, noise_seed + 1, ...
  std::uint64_t noise_seed = 1;      ///< emulation: the first realisation's seed
  double quantile = 1.0;             ///< emulation: T_2, T_soft, J over the realisations at this quantile (1: worst)
  bool play = true;                  ///< emulation: 0.5 mm play at the grasps (with low-pass, noise, 8 ms delay)
  double noise_sigma = 0.05;         ///< emulation: force noise per axis and sample [N] (0: none)
  double margin = 0;                 ///< > 0: optimise the worst case over gains g_i (1 + s_i), |s_i| <= margin
  double margin_eval = 0.1;          ///< gain_margin(): the reported relative perturbation
  int margin_points = 3;             ///< points per gain axis of the margin grid (2: the 2^3 corners only)
  double sensitivity_step = 0.01;    ///< gain_margin(): relative step h of the central difference
  /// Set: tune the N-arm model (model/narm.hpp) at these parameters instead of (39) on `base`
  /// (docs/tune.md "N arms"): the band is on max_i |d_hat_i - d| / d, no certified set, and the
  /// options without an N-arm meaning (emulation, robust sets, margins, k_eps2 untied) are rejected.
  std::optional<NArmParams> narm;
  int n_free() const;
  void validate() const;             ///< throws std::invalid_argument naming the field
  /// validate(), and that the free gains exist in `base` (excitation: a sinusoidal motion.phi_dot).
  void validate(const ModelParams& base) const;
};

/// The `free` flags of a list of gain names ("k_eps1", ...); throws std::invalid_argument for an unknown name.
std::array<bool, n_gains> free_gains(const std::vector<std::string>& names);
/// "GAIN=LO:HI" (pieces 2, --bound) or "GAIN=LO:HI:N" (pieces 3, --grid) as (gain, numbers); `field` names the
/// option in the message of std::invalid_argument.
std::pair<Gain, std::vector<double>> gain_assignment(const std::string& field, const std::string& text, std::size_t pieces);
/// "1,2.5,3" as numbers; throws std::invalid_argument naming `field`.
std::vector<double> number_list(const std::string& field, const std::string& text);
/// The sweep of `--grid GAIN=LO:HI:N ...`: each axis log-spaced from LO to HI (HI exact), the Cartesian
/// product with the first axis slowest, the other gains at `base`; with `tie`, k_eps2 follows k_eps1.
std::vector<GainValues> tune_grid(const std::vector<std::string>& grid, const GainValues& base, bool tie);
/// The first progress line of a search (sweep_points = 0) or of a sweep of that many points.
std::string tune_start_line(const TuneSpec& spec, std::size_t sweep_points = 0);

bool native_constraints(const std::string& algorithm);  ///< isres, cobyla
std::vector<std::string> tune_algorithms();

/// One scenario's (or the worst case's) measures.
struct TuneMeasures {
  double t2 = 0;          ///< T_2 [s] (inf if not converged)
  double soft = 0;        ///< T_soft [s]
  double objective = 0;   ///< J (or the failure penalty) [s]
  double iae = 0;         ///< (1/T) int |d_hat - d| / d dt
  double rms_eps = 0;     ///< sqrt((1/T) int (eps1^2 + eps2^2)/2 dt) [rad]
  double peak_df = 0;     ///< [N]
  double peak_speed = 0;  ///< [m/s] (emulation: hypot(v_o -+ d_hat phi_dot^d / 2, k_p |f + f^d|), a proxy)
  long excursions = 0;    ///< maximal runs of output samples outside the band; the last one ends at T_2
  double g_force = 0, g_speed = 0, g_certified = -1;
  bool failed = false;
  std::string status = "completed";  ///< the integrator's status ("completed" or the worst failure)
  std::string reason;                ///< why, for failures
};

struct TuneEval {
  long index = 0;         ///< global evaluation number (start-major)
  long start = 0;         ///< which start of a multi-start
  GainValues gains{};
  TuneMeasures m;         ///< worst case over the scenarios
  double merit = 0;       ///< what the optimiser saw (J, plus the penalty where not native)
  bool feasible = false;  ///< not failed and every g <= 0
};

/// The factors (1 + s_k_eps1, 1 + s_k_eps2, 1 + s_k_delta) of the margin grid: n points per gain
/// evenly spaced in [1 - margin, 1 + margin], k_eps1 slowest; margin 0 gives {1, 1, 1} alone.
std::vector<std::array<double, 3>> margin_factors(double margin, int points);
/// g with k_eps1, k_eps2, k_delta multiplied by f.
GainValues perturbed(const GainValues& g, const std::array<double, 3>& f);

/// Evaluates gains on the scenarios with one CVODE memory per OpenMP thread.
/// Scenario results are combined in scenario order, so nothing depends on the thread count.
class TuneEvaluator {
 public:
  TuneEvaluator(const ModelParams& base, const Initial& initial, const IntegratorOptions& opt, const TuneSpec& spec);
  ~TuneEvaluator();
  TuneEvaluator(const TuneEvaluator&) = delete;
  TuneEvaluator& operator=(const TuneEvaluator&) = delete;
  /// Worst case over the scenarios: parallel over them when `parallel`, else all on stepper `slot`.
  TuneMeasures evaluate(const GainValues& g, bool parallel = true, int slot = 0);
  /// The emulation options of one realisation (objective "emulation").
  ExperimentOptions emulation(int realisation) const;
  /// One scenario with a given stepper slot (thread).
  TuneMeasures evaluate_scenario(const GainValues& g, std::size_t scenario, int slot);
  /// Same, with the certified level c* already known (0: none).
  TuneMeasures evaluate_scenario(const GainValues& g, std::size_t scenario, int slot, double certified_level);
  std::size_t n_scenarios() const;
  int slots() const;  ///< steppers (OpenMP threads at construction)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct TuneResult {
  std::vector<TuneEval> evals;   ///< every evaluation, in (start, call) order
  TuneEval best;                 ///< lowest J among feasible evaluations (else lowest merit)
  bool found_feasible = false;
  /// Per start: NLopt's result (xtol_reached, maxeval_reached, roundoff_limited, ...; the budget
  /// guard's forced stop reads maxeval_reached), or "failed: <NLopt's message>" when NLopt refused
  /// the problem or failed (such a start may have made no evaluation at all).
  std::vector<std::string> stop_reasons;
};

/// Called after every evaluation with (evaluations done, budget, best feasible J so far or inf);
/// serialised, from whichever thread ran the evaluation.
using TuneProgress = std::function<void(long, long, double)>;

/// The search. max_evals is the total budget, split evenly over the starts (run in parallel).
/// Throws std::invalid_argument for bad specs; never for a failing run. `cancel` is polled before
/// every evaluation; when it returns true, every start stops at once (NLopt's forced stop) and
/// tune() throws Cancelled.
TuneResult tune(const ModelParams& base, const Initial& initial, const IntegratorOptions& opt, const TuneSpec& spec,
                const TuneProgress& progress = {}, const Cancel& cancel = {});

/// Evaluates a list of gain vectors (a sweep) in parallel, in order; `cancel` is polled before
/// every point (true: the remaining points are skipped and Cancelled is thrown).
std::vector<TuneEval> evaluate_all(const ModelParams& base, const Initial& initial, const IntegratorOptions& opt,
                                   const TuneSpec& spec, const std::vector<GainValues>& points,
                                   const Cancel& cancel = {});

/// `comanip tune --grid`: evaluate_all() on the points; best = the lowest J among the feasible points
/// (else the lowest merit, the first on ties); stop_reasons = {"sweep"}.
TuneResult tune_sweep(const ModelParams& base, const Initial& initial, const IntegratorOptions& opt,
                      const TuneSpec& spec, const std::vector<GainValues>& points, const Cancel& cancel = {});

/// T_2's robustness to gain error at gains g: the tuning measure (spec's objective, scenarios,
/// realisations; spec.margin ignored) on the margin grid of spec.margin_eval x spec.margin_points
/// and at g_i (1 +- spec.sensitivity_step) for the sensitivity.
struct GainMargin {
  double margin = 0;             ///< relative perturbation of each gain
  double t2 = 0;                 ///< T_2 at g [s]
  double t2_worst = 0;           ///< max T_2 over the margin grid [s] (inf if any point does not converge)
  double objective_worst = 0;    ///< max J over the margin grid [s]
  GainValues worst{};            ///< the first grid point (in margin_factors order) with T_2 = t2_worst
  std::array<double, 3> sensitivity{};  ///< (T_2(g_i (1 + h)) - T_2(g_i (1 - h))) / (2 h) [s], i = k_eps1, k_eps2, k_delta
  long points = 0;               ///< grid points evaluated (not counting the 6 of the sensitivity)
  long failed = 0;               ///< grid points whose run failed
};
GainMargin gain_margin(const ModelParams& base, const Initial& initial, const IntegratorOptions& opt,
                       const TuneSpec& spec, const GainValues& g, const Cancel& cancel = {});

/// Indices of the evaluations on the Pareto front of (T_2, peak |df|) among those
/// that did not fail and meet the speed and certified constraints, sorted by T_2.
std::vector<std::size_t> pareto_front(const std::vector<TuneEval>& evals);

/// The merit NLopt sees for measures m (penalty unless the algorithm takes constraints).
double merit_of(const TuneMeasures& m, const TuneSpec& spec, double horizon);

/// Re-validation of gains on one model at the config's tolerances (rtol as set by the caller).
struct TuneCheck {
  std::string model;       ///< reduced | full | experiment
  double t2 = 0;           ///< T_2 [s] from d_hat (inf if not within the band at the end)
  double peak_df = 0;      ///< reduced, full: max |df_i|; experiment: max |f + f^d| (its df proxy) [N]
  double d_hat_end = 0;    ///< [m]
  std::string status;
};
/// Runs gains g on the reduced model, the full model and the discrete-time
/// experiment emulation (1 kHz, 125 Hz low-pass, 0.05 N noise, 8 ms delay, seed 1).
std::vector<TuneCheck> validate_gains(const Config& c, const GainValues& g, double tol);

/// T_2 from a sampled |d_hat - d| / d series on a uniform grid (the same rule as TuneMeasures::t2).
double time_within_for_good(const std::vector<double>& t, const std::vector<double>& rel_err, double tol);
/// Maximal runs of samples with rel_err > tol (or NaN): TuneMeasures::excursions.
long band_excursions(const std::vector<double>& rel_err, double tol);
/// The nearest-rank q-quantile of v (q in (0, 1]; 1: the maximum): sorted v at index ceil(q n) - 1.
double nearest_rank(std::vector<double> v, double q);

}  // namespace comanip
