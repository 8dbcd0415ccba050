#include "comanip/io/config.hpp"

#include <charconv>
#include <limits>
#include <cmath>
#include <numbers>
#include <fmt/format.h>
#include <stdexcept>
#include <toml++/toml.h>

#include "comanip/model/geometry.hpp"

namespace comanip {
namespace {

using Type = ConfigValue::Type;

std::string num(double v) { return fmt::format("{}", v); }  // shortest round-trip form

/// A value stored as user * scale (deg -> rad), printed in the user's unit: the
/// shortest decimal y with y * scale == stored, which is what the user gave
/// (30 for 30 deg, not 29.999999999999996) and reads back through --set to the
/// same double; the plain quotient if no decimal of up to 17 digits does.
std::string scaled_num(double stored, double scale) {
  const double x = stored / scale;
  if (scale == 1.0 || !std::isfinite(x)) return num(x);
  for (int digits = 1; digits <= 17; ++digits) {
    const double y = std::stod(fmt::format("{:.{}g}", x, digits));
    if (y * scale == stored) return num(y);
  }
  return num(x);
}

double parse_number(const std::string& key, const std::string& s) {
  double v = 0;
  const char* b = s.data();
  const char* e = b + s.size();
  auto [p, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || p != e || s.empty())
    throw std::invalid_argument(fmt::format("{} must be a number, got '{}'", key, s));
  return v;
}

template <class Get>
ConfigKey number_key(std::string name, std::string unit, std::string desc, Get ref, double scale = 1.0) {
  return {name, unit, desc, Type::number,
          [ref, scale](Config& c, const ConfigValue& v) { ref(c) = v.number * scale; },
          [ref, scale](const Config& c) { return scaled_num(ref(const_cast<Config&>(c)), scale); }};
}

template <class Get>
ConfigKey alias_key(std::string name, std::string unit, std::string desc, Get set_both) {
  return {name, unit, desc, Type::number, [set_both](Config& c, const ConfigValue& v) { set_both(c, v.number); }, {}};
}

Signal::Kind signal_kind(const std::string& key, const std::string& s) {
  if (s == "constant") return Signal::Kind::constant;
  if (s == "sinusoid") return Signal::Kind::sinusoid;
  if (s == "step") return Signal::Kind::step;
  throw std::invalid_argument(fmt::format("{} must be constant, sinusoid or step, got '{}'", key, s));
}

void add_signal(std::vector<ConfigKey>& keys, const std::string& prefix, Signal Motion::*member,
                const std::string& unit) {
  auto sig = [member](Config& c) -> Signal& { return c.params.motion.*member; };
  keys.push_back({prefix + ".kind", "", "constant | sinusoid | step", Type::text,
                  [sig, prefix](Config& c, const ConfigValue& v) { sig(c).kind = signal_kind(prefix + ".kind", v.text); },
                  [sig](const Config& c) { return std::string(to_string(sig(const_cast<Config&>(c)).kind)); }});
  keys.push_back(number_key(prefix + ".value", unit, "constant part (before the step)",
                            [sig](Config& c) -> double& { return sig(c).value; }));
  keys.push_back(number_key(prefix + ".amplitude", unit, "sinusoid amplitude or step height",
                            [sig](Config& c) -> double& { return sig(c).amplitude; }));
  keys.push_back(number_key(prefix + ".omega", "rad/s", "sinusoid angular frequency",
                            [sig](Config& c) -> double& { return sig(c).omega; }));
  keys.push_back(number_key(prefix + ".phase_deg", "deg", "sinusoid phase",
                            [sig](Config& c) -> double& { return sig(c).phase; }, std::numbers::pi / 180));
  keys.push_back(number_key(prefix + ".t_step", "s", "step time",
                            [sig](Config& c) -> double& { return sig(c).t_step; }));
}

template <class E>
ConfigKey variant_key(std::string name, std::string desc, E Variants::*member, E derived, E printed,
                      const char* derived_name) {
  return {name, "", desc, Type::text,
          [=](Config& c, const ConfigValue& v) {
            if (v.text == derived_name) c.params.variants.*member = derived;
            else if (v.text == "printed") c.params.variants.*member = printed;
            else throw std::invalid_argument(fmt::format("{} must be {} or printed, got '{}'", name, derived_name, v.text));
          },
          [=](const Config& c) { return std::string(to_string(c.params.variants.*member)); }};
}

std::vector<ConfigKey> make_keys() {
  constexpr double deg = std::numbers::pi / 180;
  std::vector<ConfigKey> k;
#define REF(expr) [](Config & c) -> double& { return c.expr; }
  k.push_back({"run.model", "", "reduced | full | compliant | narm", Type::text,
               [](Config& c, const ConfigValue& v) { c.model = model_from_string(v.text); },
               [](const Config& c) { return std::string(to_string(c.model)); }});
  k.push_back({"run.integrator", "", "cvode | odeint | dop853", Type::text,
               [](Config& c, const ConfigValue& v) { c.backend = backend_from_string(v.text); },
               [](const Config& c) { return std::string(to_string(c.backend)); }});
  k.push_back(number_key("plant.d", "m", "true grasp distance d", REF(params.plant.d)));
  k.push_back(number_key("plant.stiffness", "N/m", "compliant object stiffness K", REF(params.plant.stiffness)));
  k.push_back(number_key("plant.theta1_deg", "deg", "rotation of arm 1's base frame", REF(params.plant.theta1), deg));
  k.push_back(number_key("plant.theta2_deg", "deg", "rotation of arm 2's base frame", REF(params.plant.theta2), deg));
  k.push_back(number_key("initial.eps1_deg", "deg", "angular error eps1(0)", REF(initial.eps1), deg));
  k.push_back(number_key("initial.eps2_deg", "deg", "angular error eps2(0)", REF(initial.eps2), deg));
  k.push_back(number_key("initial.d_hat", "m", "distance estimate d_hat(0)", REF(initial.d_hat)));
  k.push_back(number_key("initial.phi_o_deg", "deg", "object angle phi_o(0)", REF(initial.phi_o), deg));
  k.push_back(number_key("force.k_p1", "m/(N s)", "force gain of arm 1", REF(params.force.k_p1)));
  k.push_back(number_key("force.k_p2", "m/(N s)", "force gain of arm 2", REF(params.force.k_p2)));
  k.push_back(alias_key("force.k_p", "m/(N s)", "both force gains", [](Config& c, double v) {
    c.params.force.k_p1 = c.params.force.k_p2 = v;
  }));
  k.push_back(number_key("force.f_d", "N", "desired force f^d", REF(params.force.f_d)));
  k.push_back({"adapt.enabled", "", "adaptive law (37) on at t_on", Type::boolean,
               [](Config& c, const ConfigValue& v) { c.params.adapt.enabled = v.boolean; },
               [](const Config& c) { return std::string(c.params.adapt.enabled ? "true" : "false"); }});
  k.push_back(number_key("adapt.k_eps1", "1/s", "adaptive gain k_eps1", REF(params.adapt.k_eps1)));
  k.push_back(number_key("adapt.k_eps2", "1/s", "adaptive gain k_eps2", REF(params.adapt.k_eps2)));
  k.push_back(alias_key("adapt.k_eps", "1/s", "both k_eps gains", [](Config& c, double v) {
    c.params.adapt.k_eps1 = c.params.adapt.k_eps2 = v;
  }));
  k.push_back(number_key("adapt.k_delta", "1/m^2", "adaptive gain k_delta", REF(params.adapt.k_delta)));
  k.push_back(number_key("adapt.t_on", "s", "time the adaptive law switches on", REF(params.adapt.t_on)));
  k.push_back(number_key("adapt.t_off", "s", "time it switches off (inf: never)", REF(params.adapt.t_off)));
  add_signal(k, "motion.v_o", &Motion::v_o, "m/s");
  add_signal(k, "motion.phi_dot", &Motion::phi_dot, "rad/s");
  k.push_back(variant_key("variants.psi", "psi (34): derived | printed", &Variants::psi, Variants::Psi::derived,
                          Variants::Psi::printed, "derived"));
  k.push_back(variant_key("variants.force", "force (24): derived | printed", &Variants::force,
                          Variants::Force::derived, Variants::Force::printed, "derived"));
  k.push_back(variant_key("variants.sensing", "sensing (44): wrapped | printed", &Variants::sensing,
                          Variants::Sensing::wrapped, Variants::Sensing::printed, "wrapped"));
  k.push_back({"narm.sensing", "", "N-arm eps_i: force (44) | exact", Type::text,
               [](Config& c, const ConfigValue& v) {
                 if (v.text == "force") c.narm.sensing = NArmSensing::force;
                 else if (v.text == "exact") c.narm.sensing = NArmSensing::exact;
                 else throw std::invalid_argument(fmt::format("narm.sensing must be force or exact, got '{}'", v.text));
               },
               [](const Config& c) { return std::string(to_string(c.narm.sensing)); }});
  k.push_back({"narm.law", "", "N-arm scale law: shared (37) | per_arm", Type::text,
               [](Config& c, const ConfigValue& v) {
                 if (v.text == "shared") c.narm.law = NArmAdaptation::Law::shared;
                 else if (v.text == "per_arm") c.narm.law = NArmAdaptation::Law::per_arm;
                 else throw std::invalid_argument(fmt::format("narm.law must be shared or per_arm, got '{}'", v.text));
               },
               [](const Config& c) { return std::string(to_string(c.narm.law)); }});
  k.push_back(number_key("load.force_x", "N", "external force on the object, x in {R}", REF(narm.load.force[0])));
  k.push_back(number_key("load.force_y", "N", "external force on the object, y in {R}", REF(narm.load.force[1])));
  k.push_back(number_key("load.point_x", "m", "where it acts, x in the object frame", REF(narm.load.point[0])));
  k.push_back(number_key("load.point_y", "m", "where it acts, y in the object frame", REF(narm.load.point[1])));
  k.push_back(number_key("load.torque", "N m", "pure external torque", REF(narm.load.torque)));
  k.push_back({"load.compensate", "", "arms add their estimated load share to their desired force", Type::boolean,
               [](Config& c, const ConfigValue& v) { c.narm.load.compensate = v.boolean; },
               [](const Config& c) { return std::string(c.narm.load.compensate ? "true" : "false"); }});
  k.push_back(number_key("integrator.rtol", "", "relative tolerance", REF(integrator.rtol)));
  k.push_back(number_key("integrator.atol", "", "absolute tolerance", REF(integrator.atol)));
  k.push_back({"integrator.max_steps", "", "total internal steps allowed", Type::number,
               [](Config& c, const ConfigValue& v) {
                 if (!(v.number >= 1 && v.number <= 1e15) || v.number != std::floor(v.number))
                   throw std::invalid_argument(fmt::format("integrator.max_steps must be a positive integer, got {}", v.number));
                 c.integrator.max_steps = static_cast<long>(v.number);
               },
               [](const Config& c) { return std::to_string(c.integrator.max_steps); }});
  k.push_back(number_key("integrator.horizon", "s", "final time", REF(integrator.horizon)));
  k.push_back(number_key("integrator.dt_out", "s", "output step", REF(integrator.dt_out)));
#undef REF
  return k;
}

const ConfigKey& find_key(const std::string& key) {
  for (const auto& k : config_keys())
    if (k.name == key) return k;
  throw std::invalid_argument(fmt::format("unknown config key '{}'", key));
}

/// A rejection is one line: control characters quoted from the input (a newline
/// in a key, a string value or toml++'s "saw '\n'") are shown as escapes.
std::string printable(std::string_view s) {
  std::string out;
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '\n') out += "\\n";
    else if (ch == '\t') out += "\\t";
    else if (ch == '\r') out += "\\r";
    else if (u < 0x20 || u == 0x7f) out += fmt::format("\\x{:02x}", u);
    else out += ch;
  }
  return out;
}

/// Runs f, rethrowing its std::invalid_argument with a one-line message.
template <class F>
void one_line_errors(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(printable(e.what()));
  }
}

/// One `[[arm]]` table (docs/narm.md); i is 0-based.
NArm parse_arm(const toml::node& node, std::size_t i, const std::string& source) {
  constexpr double deg = std::numbers::pi / 180;
  const auto* t = node.as_table();
  if (!t)
    throw std::invalid_argument(
        fmt::format("{}:{}: arm[{}] must be a table ([[arm]])", source, node.source().begin.line, i + 1));
  NArm a;
  a.d_hat0 = std::numeric_limits<double>::quiet_NaN();  // initial.d_hat unless given
  for (const auto& [k, n] : *t) {
    const toml::node& v = n;
    const std::string name = fmt::format("arm[{}].{}", i + 1, std::string(k.str()));
    const std::string where = fmt::format("{}:{}", source, v.source().begin.line);
    auto number = [&]() {
      if (auto x = v.value<double>()) return *x;
      throw std::invalid_argument(fmt::format("{}: {} must be a number", where, name));
    };
    const std::string field(k.str());
    if (field == "r") {
      const auto* arr = v.as_array();
      if (!arr || arr->size() != 2 || !(*arr)[0].value<double>() || !(*arr)[1].value<double>())
        throw std::invalid_argument(fmt::format("{}: {} must be [x, y] in m", where, name));
      a.r = {*(*arr)[0].value<double>(), *(*arr)[1].value<double>()};
    } else if (field == "theta_deg") a.theta = number() * deg;
    else if (field == "axis_deg") a.axis = number() * deg;
    else if (field == "k_p") a.k_p = number();
    else if (field == "k_t") a.k_t = number();
    else if (field == "f_d") a.f_d = number();
    else if (field == "k_eps") a.k_eps = number();
    else if (field == "eps_deg") a.eps0 = number() * deg;
    else if (field == "d_hat") a.d_hat0 = number();
    else
      throw std::invalid_argument(fmt::format(
          "{}: unknown key '{}' (an [[arm]] has r, theta_deg, axis_deg, k_p, k_t, f_d, k_eps, eps_deg, d_hat)", where,
          name));
  }
  return a;
}

void walk(Config& c, const toml::table& t, const std::string& prefix, const std::string& source) {
  for (const auto& [k, n] : t) {
    const toml::node& node = n;  // a plain reference: clang 14 cannot capture a structured binding
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const auto where = [&] {
      const auto& s = node.source().begin;
      return fmt::format("{}:{}", source, s.line);
    };
    if (key == "arm") {  // [[arm]] tables replace the scenario's arms
      const auto* arr = node.as_array();
      if (!arr) throw std::invalid_argument(fmt::format("{}: arm must be an array of tables ([[arm]])", where()));
      c.narm.arms.clear();
      for (std::size_t i = 0; i < arr->size(); ++i) c.narm.arms.push_back(parse_arm((*arr)[i], i, source));
      continue;
    }
    if (const auto* sub = node.as_table()) {
      walk(c, *sub, key, source);
      continue;
    }
    try {
      const ConfigKey& ck = find_key(key);
      ConfigValue v;
      v.type = ck.type;
      if (ck.type == Type::number) {
        if (auto d = node.value<double>()) v.number = *d;
        else throw std::invalid_argument(fmt::format("{} must be a number", key));
      } else if (ck.type == Type::boolean) {
        if (auto b = node.value<bool>()) v.boolean = *b;
        else throw std::invalid_argument(fmt::format("{} must be true or false", key));
      } else {
        if (auto s = node.value<std::string>()) v.text = *s;
        else throw std::invalid_argument(fmt::format("{} must be a string", key));
      }
      ck.set(c, v);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("{}: {}", where(), e.what()));
    }
  }
}

}  // namespace

const char* to_string(ModelKind m) {
  switch (m) {
    case ModelKind::reduced: return "reduced";
    case ModelKind::full: return "full";
    case ModelKind::compliant: return "compliant";
    case ModelKind::narm: return "narm";
  }
  return "?";
}

ModelKind model_from_string(const std::string& s) {
  if (s == "reduced") return ModelKind::reduced;
  if (s == "full") return ModelKind::full;
  if (s == "compliant") return ModelKind::compliant;
  if (s == "narm") return ModelKind::narm;
  throw std::invalid_argument(fmt::format("model must be reduced, full, compliant or narm, got '{}'", s));
}

void Config::validate() const {
  params.validate();
  initial.validate();
  integrator.validate();
  if (model == ModelKind::narm) narm_params(*this).validate();
}

NArmParams narm_params(const Config& c) {
  NArmParams p = from_paper(c.params, c.initial);
  if (!c.narm.arms.empty()) {
    p.arms = c.narm.arms;
    for (auto& a : p.arms)
      if (std::isnan(a.d_hat0)) a.d_hat0 = c.initial.d_hat;
  }
  p.load = c.narm.load;
  p.adapt.law = c.narm.law;
  p.sensing = c.narm.sensing;
  return p;
}

const std::vector<ConfigKey>& config_keys() {
  static const std::vector<ConfigKey> keys = make_keys();
  return keys;
}

void set_key(Config& c, const std::string& key, const ConfigValue& v) { find_key(key).set(c, v); }

void apply_assignment(Config& c, const std::string& assignment) {
  one_line_errors([&] {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument(fmt::format("--set expects key=value, got '{}'", assignment));
    const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
    const ConfigKey& k = find_key(key);
    ConfigValue v;
    v.type = k.type;
    if (k.type == Type::number) {
      v.number = parse_number(key, text);
    } else if (k.type == Type::boolean) {
      if (text == "true" || text == "1") v.boolean = true;
      else if (text == "false" || text == "0") v.boolean = false;
      else throw std::invalid_argument(fmt::format("{} must be true or false, got '{}'", key, text));
    } else {
      v.text = text;
    }
    k.set(c, v);
  });
}

void apply_toml_string(Config& c, const std::string& text, const std::string& source) {
  one_line_errors([&] {
    toml::table t;
    try {
      t = toml::parse(text, source);
    } catch (const toml::parse_error& e) {
      throw std::invalid_argument(fmt::format("{}:{}: malformed TOML: {}", source, e.source().begin.line, e.description()));
    }
    walk(c, t, "", source);
  });
}

void apply_toml_file(Config& c, const std::string& path) {
  one_line_errors([&] {
    toml::table t;
    try {
      t = toml::parse_file(path);
    } catch (const toml::parse_error& e) {
      const auto& d = e.description();
      if (e.source().begin.line == 0 || d.find("File could not be opened") != std::string_view::npos)
        throw std::invalid_argument(fmt::format("cannot read config file '{}': {}", path, d));
      throw std::invalid_argument(fmt::format("{}:{}: malformed TOML: {}", path, e.source().begin.line, d));
    }
    walk(c, t, "", path);
  });
}

std::vector<std::array<std::string, 3>> describe(const Config& c) {
  std::vector<std::array<std::string, 3>> out;
  for (const auto& k : config_keys())
    if (k.get) out.push_back({k.name, k.get(c), k.unit});
  for (std::size_t i = 0; i < c.narm.arms.size(); ++i) {
    const NArm& a = c.narm.arms[i];
    auto key = [&](const char* f) { return fmt::format("arm[{}].{}", i + 1, f); };
    out.push_back({key("r"), fmt::format("[{}, {}]", a.r[0], a.r[1]), "m"});
    out.push_back({key("theta_deg"), num(deg(a.theta)), "deg"});
    out.push_back({key("axis_deg"), std::isnan(a.axis) ? std::string("direction of r") : num(deg(a.axis)), "deg"});
    out.push_back({key("k_p"), num(a.k_p), "m/(N s)"});
    out.push_back({key("k_t"), num(a.k_t), "m/(N s)"});
    out.push_back({key("f_d"), num(a.f_d), "N"});
    out.push_back({key("k_eps"), num(a.k_eps), "1/s"});
    out.push_back({key("eps_deg"), num(deg(a.eps0)), "deg"});
    out.push_back({key("d_hat"), num(std::isnan(a.d_hat0) ? c.initial.d_hat : a.d_hat0), "m"});
  }
  return out;
}

}  // namespace comanip
