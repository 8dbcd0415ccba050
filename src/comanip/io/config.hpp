#pragma once
// Run configuration: every parameter a subcommand reads, addressed by a dotted
// key ("force.k_p1"). TOML files and `--set key=value` go through the same
// registry of keys, so both accept exactly the same names, units and checks.
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "comanip/integrate/options.hpp"
#include "comanip/model/narm_params.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip {

enum class ModelKind { reduced, full, compliant, narm };
const char* to_string(ModelKind m);
ModelKind model_from_string(const std::string& s);  ///< throws std::invalid_argument

/// The N-arm model's settings (docs/narm.md). TOML `[[arm]]` tables fill `arms`
/// (fields r = [x, y] in m, theta_deg, axis_deg, k_p, k_t, f_d, k_eps, eps_deg, d_hat);
/// without them `--model narm` is the paper's two arms from plant/force/adapt/initial.
struct NArmConfig {
  std::vector<NArm> arms;  ///< d_hat0 NaN: initial.d_hat
  NArmLoad load;
  NArmAdaptation::Law law = NArmAdaptation::Law::shared;
  NArmSensing sensing = NArmSensing::force;
};

struct Config {
  std::string scenario = "custom";
  std::string description;
  ModelKind model = ModelKind::reduced;
  Backend backend = Backend::cvode;
  ModelParams params;
  Initial initial;
  IntegratorOptions integrator;
  NArmConfig narm;
  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// The N-arm parameters of a config (not validated).
NArmParams narm_params(const Config& c);

/// A config value as written: TOML numbers and booleans arrive typed, `--set`
/// values arrive as text and are parsed by the key's type.
struct ConfigValue {
  enum class Type { number, text, boolean } type = Type::number;
  double number = 0;
  std::string text;
  bool boolean = false;
};

struct ConfigKey {
  std::string name;         ///< dotted key, e.g. "force.k_p1"
  std::string unit;         ///< SI unit or "deg", "" for dimensionless/text
  std::string description;
  ConfigValue::Type type;
  std::function<void(Config&, const ConfigValue&)> set;
  std::function<std::string(const Config&)> get;  ///< empty for aliases (not in metadata)
};

/// All keys, in metadata order.
const std::vector<ConfigKey>& config_keys();

/// Sets one key; throws std::invalid_argument for an unknown key or a bad value.
void set_key(Config& c, const std::string& key, const ConfigValue& v);
/// `--set key=value`.
void apply_assignment(Config& c, const std::string& assignment);
/// Applies every key of a TOML file; throws std::invalid_argument for unreadable
/// or malformed files and unknown keys (message names file, line, key).
void apply_toml_file(Config& c, const std::string& path);
void apply_toml_string(Config& c, const std::string& text, const std::string& source = "config");

/// (key, value, unit) for every canonical key, for metadata.
std::vector<std::array<std::string, 3>> describe(const Config& c);

}  // namespace comanip
