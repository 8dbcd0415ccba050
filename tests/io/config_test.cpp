// The config key registry: --set text and TOML reach every key the same way,
// and every bad input is std::invalid_argument naming the key.
#include <gtest/gtest.h>

#include "problems/messages.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "comanip/io/config.hpp"
#include "comanip/io/scenarios.hpp"

namespace comanip {
namespace {

using testing::message_of;

const ConfigKey& key(const std::string& name) {
  for (const auto& k : config_keys())
    if (k.name == name) return k;
  throw std::logic_error("test asks for unknown key " + name);
}

/// A valid value different from the defaults, as --set text and as a TOML value.
struct Sample {
  std::string text, toml;
};

Sample sample_for(const ConfigKey& k) {
  if (k.type == ConfigValue::Type::boolean) return {"false", "false"};
  if (k.type == ConfigValue::Type::text) {
    std::string v = k.name == "run.model"        ? "full"
                    : k.name == "run.integrator" ? "odeint"
                    : k.name.ends_with(".kind")  ? "step"
                    : k.name == "narm.sensing"   ? "exact"
                    : k.name == "narm.law"       ? "per_arm"
                                                 : "printed";  // variants.*
    return {v, "\"" + v + "\""};
  }
  if (k.name == "integrator.max_steps") return {"1234", "1234"};
  return {"0.375", "0.375"};  // exactly representable; valid for every number key
}

double as_number(const std::string& s) { return std::stod(s); }

void expect_value(const ConfigKey& k, const Config& c, const Sample& v, const char* via) {
  ASSERT_TRUE(k.get) << k.name;
  if (k.type == ConfigValue::Type::number) {
    // _deg keys are stored in rad and read back in deg: x * (pi/180) / (pi/180) is
    // within 2 ulp of x (two correctly rounded operations).
    EXPECT_NEAR(as_number(k.get(c)), as_number(v.text), 2 * std::numeric_limits<double>::epsilon() * 0.375)
        << k.name << " via " << via;
  } else {
    EXPECT_EQ(k.get(c), v.text) << k.name << " via " << via;
  }
}

TEST(Config, EveryKeyRoundTripsThroughSetAndToml) {
  ASSERT_GT(config_keys().size(), 30u);
  for (const auto& k : config_keys()) {
    if (!k.get) continue;  // aliases: below
    const Sample v = sample_for(k);
    Config a;
    ASSERT_NO_THROW(apply_assignment(a, k.name + "=" + v.text)) << k.name;
    expect_value(k, a, v, "--set");
    Config b;
    ASSERT_NO_THROW(apply_toml_string(b, k.name + " = " + v.toml + "\n")) << k.name;
    expect_value(k, b, v, "TOML dotted key");
    // the same key as a [table] section
    const auto dot = k.name.rfind('.');
    Config t;
    ASSERT_NO_THROW(apply_toml_string(t, "[" + k.name.substr(0, dot) + "]\n" + k.name.substr(dot + 1) + " = " + v.toml + "\n"));
    expect_value(k, t, v, "TOML table");
    // what get() prints is accepted back by --set
    Config r;
    ASSERT_NO_THROW(apply_assignment(r, k.name + "=" + k.get(a))) << k.name;
    EXPECT_EQ(k.get(r), k.get(a)) << k.name;
  }
}

TEST(Config, DescribeListsEveryCanonicalKey) {
  const Config c = scenario("fig8");
  const auto d = describe(c);
  std::size_t canonical = 0;
  for (const auto& k : config_keys()) canonical += k.get ? 1 : 0;
  EXPECT_EQ(d.size(), canonical);
  for (const auto& [name, value, unit] : d) EXPECT_EQ(key(name).unit, unit);
}

TEST(Config, AliasesSetBothGains) {
  Config c;
  apply_assignment(c, "force.k_p=0.004");
  EXPECT_EQ(c.params.force.k_p1, 0.004);
  EXPECT_EQ(c.params.force.k_p2, 0.004);
  apply_assignment(c, "adapt.k_eps=2.5");
  EXPECT_EQ(c.params.adapt.k_eps1, 2.5);
  EXPECT_EQ(c.params.adapt.k_eps2, 2.5);
  Config t;
  apply_toml_string(t, "[force]\nk_p = 0.003\n[adapt]\nk_eps = 1.5\n");
  EXPECT_EQ(t.params.force.k_p1, 0.003);
  EXPECT_EQ(t.params.force.k_p2, 0.003);
  EXPECT_EQ(t.params.adapt.k_eps1, 1.5);
  EXPECT_EQ(t.params.adapt.k_eps2, 1.5);
}

TEST(Config, DegreeKeysAreStoredInRadians) {
  Config c;
  apply_assignment(c, "initial.eps1_deg=30");
  EXPECT_DOUBLE_EQ(c.initial.eps1, std::acos(-1.0) / 6);
}

TEST(Config, UnknownKeyNamesTheKey) {
  Config c;
  EXPECT_EQ(message_of([&] { apply_assignment(c, "plant.dd=1"); }), "unknown config key 'plant.dd'");
  EXPECT_EQ(message_of([&] { apply_toml_string(c, "x = 1\n", "my.toml"); }), "my.toml:1: unknown config key 'x'");
  const std::string m2 = message_of([&] { apply_toml_string(c, "[plant]\ndd = 1\n", "my.toml"); });
  EXPECT_EQ(m2, "my.toml:2: unknown config key 'plant.dd'");
}

TEST(Config, MalformedInputs) {
  Config c;
  const std::string m = message_of([&] { apply_toml_string(c, "[plant]\nd = = 1\n", "bad.toml"); });
  EXPECT_EQ(m.rfind("bad.toml:2: malformed TOML", 0), 0u) << m;
  EXPECT_NE(message_of([&] { apply_assignment(c, "plant.d"); }).find("--set expects key=value"), std::string::npos);
  EXPECT_NE(message_of([&] { apply_assignment(c, "=1"); }).find("--set expects key=value"), std::string::npos);
  const std::string f = message_of([&] { apply_toml_file(c, "/nonexistent-dir/missing.toml"); });
  EXPECT_NE(f.find("cannot read config file '/nonexistent-dir/missing.toml'"), std::string::npos) << f;
}

TEST(Config, WrongTypeNamesTheKey) {
  Config c;
  EXPECT_EQ(message_of([&] { apply_assignment(c, "plant.d=abc"); }), "plant.d must be a number, got 'abc'");
  EXPECT_EQ(message_of([&] { apply_assignment(c, "plant.d=1.5x"); }), "plant.d must be a number, got '1.5x'");
  EXPECT_EQ(message_of([&] { apply_assignment(c, "adapt.enabled=maybe"); }),
            "adapt.enabled must be true or false, got 'maybe'");
  EXPECT_EQ(message_of([&] { apply_assignment(c, "run.model=rigid"); }),
            "model must be reduced, full, compliant or narm, got 'rigid'");
  EXPECT_NE(message_of([&] { apply_assignment(c, "integrator.max_steps=2.5"); }).find("integrator.max_steps"),
            std::string::npos);
  EXPECT_EQ(message_of([&] { apply_toml_string(c, "[plant]\nd = \"big\"\n", "t.toml"); }),
            "t.toml:2: plant.d must be a number");
  EXPECT_EQ(message_of([&] { apply_toml_string(c, "adapt.enabled = \"yes\"\n", "t.toml"); }),
            "t.toml:1: adapt.enabled must be true or false");
  EXPECT_EQ(message_of([&] { apply_toml_string(c, "run.model = 3\n", "t.toml"); }),
            "t.toml:1: run.model must be a string");
  EXPECT_NE(message_of([&] { apply_toml_string(c, "motion.v_o.kind = \"ramp\"\n"); }).find("motion.v_o.kind"),
            std::string::npos);
}

/// Applies key=value (by --set or by TOML) to fig8 and validates: the message.
std::string validate_after(const std::string& k, const std::string& v, bool toml) {
  return message_of([&] {
    Config c = scenario("fig8");
    if (toml) apply_toml_string(c, k + " = " + v + "\n");
    else apply_assignment(c, k + "=" + v);
    c.validate();
  });
}

TEST(Config, OutOfRangeAndNonFiniteNameTheKey) {
  const char* positive[] = {"plant.d",       "initial.d_hat", "force.k_p1",      "force.k_p2",
                            "adapt.k_eps1",  "adapt.k_eps2",  "adapt.k_delta",   "integrator.rtol",
                            "integrator.atol", "integrator.horizon", "integrator.dt_out", "plant.stiffness"};
  for (const char* k : positive) {
    for (const char* v : {"0", "-1"}) {
      for (bool toml : {false, true}) {
        const std::string m = validate_after(k, v, toml);
        EXPECT_NE(m.find(std::string(k) + " must be"), std::string::npos) << k << "=" << v << ": " << m;
      }
    }
    for (const char* v : {"nan", "inf"}) {
      for (bool toml : {false, true}) {
        const std::string m = validate_after(k, v, toml);
        EXPECT_NE(m.find(std::string(k) + " must be"), std::string::npos) << k << "=" << v << ": " << m;
      }
    }
  }
  EXPECT_EQ(validate_after("plant.d", "0", false), "plant.d must be finite and > 0, got 0");
  EXPECT_EQ(validate_after("plant.d", "nan", false), "plant.d must be finite and > 0, got nan");
  EXPECT_NE(validate_after("integrator.rtol", "1", false).find("integrator.rtol must be < 1"), std::string::npos);
  EXPECT_NE(validate_after("force.f_d", "nan", false).find("force.f_d must be finite"), std::string::npos);
  EXPECT_NE(validate_after("adapt.t_off", "-1", false).find("adapt.t_off"), std::string::npos);
  EXPECT_NE(validate_after("motion.v_o.value", "inf", false).find("motion.v_o.value must be finite"),
            std::string::npos);
  EXPECT_NE(validate_after("integrator.max_steps", "0", false).find("integrator.max_steps"), std::string::npos);
  // Valid edge values pass.
  EXPECT_EQ(validate_after("adapt.t_off", "inf", false), "no exception");
  EXPECT_EQ(validate_after("force.f_d", "0", false), "no exception");
}

TEST(Config, NonFiniteDegreeKeysNameTheKey) {
  // The user wrote initial.eps1_deg; the message should say so.
  for (const char* k : {"initial.eps1_deg", "initial.eps2_deg", "initial.phi_o_deg", "plant.theta1_deg",
                        "plant.theta2_deg", "motion.phi_dot.phase_deg"}) {
    const std::string m = validate_after(k, "nan", false);
    EXPECT_NE(m, "no exception") << k;
    EXPECT_NE(m.find(k), std::string::npos) << k << " -> '" << m << "'";
  }
}

TEST(Config, ScenariosValidateAndUnknownScenarioListsKnownOnes) {
  for (const auto& n : scenario_names()) EXPECT_NO_THROW(scenario(n).validate()) << n;
  for (const auto& n : narm_scenario_names()) EXPECT_NO_THROW(scenario(n).validate()) << n;
  EXPECT_EQ(message_of([] { scenario("fig6"); }),
            "unknown scenario 'fig6' (known: fig5, fig7, fig8, fig9, narm-fig8, narm-fig9, narm-triangle, narm-square, "
            "narm-bar, narm-load)");
}

}  // namespace
}  // namespace comanip
