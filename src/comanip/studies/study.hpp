#pragma once
// Studies: one TOML file per paper figure under studies/ (a list of runs, each a
// built-in scenario plus config overrides; static force sweeps; the report text
// with {run:metric} placeholders; the regression reference layout).
// load_study() reads the TOML; evaluate() runs the study and returns its tables
// and metrics without writing anything (the `reproduce` subcommand writes).
//
//   title, order (position in the report), plot (script), report (markdown)
//   [[run]]  name, label, scenario, kind = "simulate" | "experiment"
//            [run.config]      same keys as `comanip simulate --config`
//            [[run.config.arm]] the N-arm [[arm]] tables of a config file (docs/narm.md)
//            [run.experiment]  ExperimentOptions fields (model/experiment.hpp)
//   [[sweep]] name, label, eps1_deg, eps2_deg, f_d, k_p = [..], v_o_min, v_o_max, points
//            f(v_o^d) from the closed form (23)/(24) and from FullModel's constraint solve
//   [[tune]] name, label, scenario, algorithm, max_evals, seed, starts, max_df, max_speed,
//            certified, free = [..], sweep_k_eps = [..] (a sweep over k_eps1 = k_eps2
//            instead of a search), [tune.config]: a gain search (analysis/tune.hpp), its
//            evaluations as the output table, best gains re-validated as metrics
//   [reference] every = N (keep every N-th row and the last), columns = [..],
//               [reference.tolerance] column = atol, rtol = r   (|a - b| <= atol + rtol |b|),
//               skip_above = x (values beyond |x|, e.g. a force at a singular stop, are ill-conditioned)
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "comanip/analysis/tune.hpp"
#include "comanip/integrate/result.hpp"
#include "comanip/io/config.hpp"
#include "comanip/io/csv.hpp"
#include "comanip/model/experiment.hpp"

namespace comanip::studies {

struct RunSpec {
  std::string name, label;
  enum class Kind { simulate, experiment } kind = Kind::simulate;
  Config config;
  ExperimentOptions experiment;
};

struct ForceSweep {
  std::string name, label;
  double eps1 = 0, eps2 = 0;  ///< [rad]
  double f_d = 0;             ///< [N]
  std::vector<double> k_p;    ///< both arms' gain, one curve each [m/(N s)]
  double v_o_min = -0.05, v_o_max = 0.05;  ///< [m/s]
  int points = 41;
  double plant_d = 0.5;       ///< grasp distance for the full-model cross-check [m]
};

struct TuneRun {
  std::string name, label;
  Config config;
  TuneSpec spec;
  std::vector<double> sweep_k_eps;  ///< non-empty: evaluate these k_eps1 = k_eps2 values instead of searching
};

struct Reference {
  int every = 20;                          ///< keep every N-th row (and the last)
  std::vector<std::string> columns;        ///< columns kept (all runs and sweeps that have them)
  std::map<std::string, double> atol;      ///< per column
  double rtol = 1e-6;
  double skip_above = std::numeric_limits<double>::infinity();  ///< |reference| beyond this is not compared
};

struct Study {
  std::string name;         ///< file stem, e.g. "fig8"
  std::string title;
  int order = 100;          ///< position in the report (then by name)
  std::string plot;         ///< plot script under the study directory, "" for none
  std::string report;       ///< markdown with {run:metric[:fmt]} placeholders
  std::vector<RunSpec> runs;
  std::vector<ForceSweep> sweeps;
  std::vector<TuneRun> tunes;
  Reference reference;
};

/// Reads studies/<name>.toml. @throws std::invalid_argument naming file, line and key.
Study load_study(const std::string& path);
/// The *.toml files of a directory, sorted by name.
std::vector<std::string> study_files(const std::string& dir);

struct Output {
  std::string name;   ///< run or sweep name; the CSV is <name>.csv
  std::string label;
  Metadata meta;
  Table table;
  Status status = Status::completed;
  std::string message;
  double wall_seconds = 0;
  bool failed() const {
    return status == Status::solver_failure || status == Status::non_finite || status == Status::step_limit;
  }
};

using Metrics = std::map<std::string, std::map<std::string, double>>;  ///< output name -> metric -> value

struct StudyResult {
  std::vector<Output> outputs;
  Metrics metrics;
  bool failed() const;
};

/// Runs every run and sweep of the study; `cancel` is polled before each of them (true: throws Cancelled).
StudyResult evaluate(const Study& s, const Cancel& cancel = {});

/// Per-run metrics from a trajectory table (d is the true grasp distance):
/// t_end, d_hat_end, d_hat_mean_last20, t_2pct (d_hat stays within 2 % of d from then on; NaN: never),
/// eps1_end_deg, eps2_end_deg, eps_max_deg, t_eps_1deg (both |eps_i| <= 1 deg from then on),
/// f_end, f_max, f_min.
std::map<std::string, double> trajectory_metrics(const Table& t, double d);

/// Per-run metrics of an N-arm table (columns of `simulate --model narm`, d the model's scale):
/// arms, t_end, t_2pct (every |d_hat_i - d| <= 2 % of d from then on; NaN: never), t_eps_1deg
/// (every |eps_i| <= 1 deg from then on), eps_max_deg, d_hat_err_end = max_i |d_hat_i - d| at the end,
/// peak_df = max over samples and arms of |(df_i, dft_i)| (the force error's norm in the arm's
/// estimated frame), df_end (the same at the end), f_int_max, V_w_end, V_w_max_rise (the largest
/// increase of V_w between consecutive samples, 0 if it never rises).
std::map<std::string, double> narm_trajectory_metrics(const Table& t, double d);

/// Replaces {output:metric} and {output:metric:fmt} (fmt a {fmt} spec such as .3f) and
/// {output:status}; NaN prints "never". @throws std::invalid_argument for an unknown name.
std::string fill(const std::string& text, const StudyResult& r);

/// Every metric as tidy CSV text: "output,metric,value".
std::string metrics_csv(const StudyResult& r);

/// The reference rows of one output: column "row" (index into the full table) and the kept columns.
Table downsample(const Table& t, const Reference& ref);
/// Differences beyond tolerance, one line each ("" entries never); empty when they agree.
std::vector<std::string> compare(const Table& reference, const Table& fresh, const Reference& ref);

/// Reads a CSV written by write_csv (metadata lines, header, numeric rows). @throws std::invalid_argument.
std::pair<Metadata, Table> read_csv(const std::string& path);

}  // namespace comanip::studies
