// `comanip simulate --model narm`: [[arm]] tables, the N-arm scenarios, per-arm columns,
// and bad N-arm configs as one line with exit status 2.
#include <gtest/gtest.h>

#include <string>

#include "cli_fixture.hpp"

namespace comanip_cli_test {
namespace {

const char* triangle_toml = R"(
[run]
model = "narm"
[integrator]
horizon = 5.0
[[arm]]
r = [-0.28, 0.0]
eps_deg = 10.0
[[arm]]
r = [0.14, -0.2425]
eps_deg = -5.0
[[arm]]
r = [0.14, 0.2425]
k_p = 0.002
)";

TEST_F(Cli, NArmFromArmTables) {
  write("tri.toml", triangle_toml);
  const Outcome r = run("simulate --config tri.toml --set narm.sensing=exact --out tri.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string csv = slurp(dir / "tri.csv");
  for (const char* s : {"# run.model: narm", "# arm[3].k_p: 0.002", "# unit.arm[1].r: m", "# unit.f3_x: N",
                        "# unit.min_pivot: m/(N s)", "# narm.sensing: exact", "# status: completed"})
    EXPECT_NE(csv.find(s), std::string::npos) << s;
  EXPECT_NE(csv.find("\nt,p_ox,p_oy,phi_o,"), std::string::npos);
  EXPECT_NE(csv.find(",f3_x,f3_y,df3,dft3,eps3,eps3_used,d_hat3_err,share3"), std::string::npos);
  EXPECT_EQ(csv.find("f4_x"), std::string::npos);
}

TEST_F(Cli, NArmScenariosListedAndRun) {
  const Outcome list = run("simulate --list");
  ASSERT_EQ(list.status, 0);
  for (const char* n : {"narm-fig8:", "narm-fig9:", "narm-triangle:", "narm-square:", "narm-bar:", "narm-load:"})
    EXPECT_NE(list.out.find(n), std::string::npos) << n;
  for (const char* n : {"narm-triangle", "narm-square", "narm-bar", "narm-load"}) {
    const Outcome r = run(std::string("simulate --scenario ") + n + " --set integrator.horizon=2 --out x.csv");
    EXPECT_EQ(r.status, 0) << n << ": " << r.err;
    EXPECT_NE(slurp(dir / "x.csv").find("# status: completed"), std::string::npos) << n;
  }
}

TEST_F(Cli, NArmBadConfigsNameTheField) {
  write("one.toml", "[run]\nmodel = \"narm\"\n[[arm]]\nr = [0.1, 0.0]\n");
  expect_bad_input("simulate --config one.toml", "arm: the N-arm model needs 2 to 6 [[arm]] tables, got 1");
  write("same.toml", "[run]\nmodel = \"narm\"\n[[arm]]\nr = [0.1, 0.0]\n[[arm]]\nr = [0.1, 0.0]\n");
  expect_bad_input("simulate --config same.toml", "arm[2].r = [0.1, 0] coincides with arm[1].r");
  write("gain.toml", "[run]\nmodel = \"narm\"\n[[arm]]\nr = [-0.1, 0.0]\n[[arm]]\nr = [0.1, 0.0]\nk_p = -1.0\n");
  expect_bad_input("simulate --config gain.toml", "arm[2].k_p must be finite and >= 0, got -1");
  write("nan.toml", "[run]\nmodel = \"narm\"\n[[arm]]\nr = [-0.1, 0.0]\nk_eps = nan\n[[arm]]\nr = [0.1, 0.0]\n");
  expect_bad_input("simulate --config nan.toml", "arm[1].k_eps must be finite and >= 0, got nan");
  write("est.toml",
        "[run]\nmodel = \"narm\"\n[narm]\nlaw = \"per_arm\"\n[[arm]]\nr = [-0.2, 0.0]\nd_hat = 0.4\n[[arm]]\n"
        "r = [-0.4, 0.0]\nd_hat = 0.2\n");
  expect_bad_input("simulate --config est.toml", "arm[2].d_hat = 0.2 puts the estimated grasp on arm[1]'s");
  write("key.toml", "[run]\nmodel = \"narm\"\n[[arm]]\nr = [-0.1, 0.0]\nkp = 1\n[[arm]]\nr = [0.1, 0.0]\n");
  expect_bad_input("simulate --config key.toml", "unknown key 'arm[1].kp'");
  write("r.toml", "[run]\nmodel = \"narm\"\n[[arm]]\nr = 0.1\n[[arm]]\nr = [0.1, 0.0]\n");
  expect_bad_input("simulate --config r.toml", "arm[1].r must be [x, y] in m");
}

}  // namespace
}  // namespace comanip_cli_test
