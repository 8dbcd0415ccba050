// `comanip tune --model narm` (docs/tune.md "N arms"): a tiny search on the triangle ends no
// worse than its start; options with no N-arm meaning exit 2 with one line naming them.
#include <fmt/format.h>

#include <cstdlib>
#include <sstream>

#include "cli/cli_fixture.hpp"

namespace {

using namespace comanip_cli_test;

std::size_t column(const std::string& header, const std::string& name) {
  const auto f = fields(header);
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f[i] == name) return i;
  ADD_FAILURE() << "no column " << name << " in " << header;
  return 0;
}

TEST_F(Cli, TuneNArmTriangleSearchIsNoWorseThanItsStart) {
  const Outcome r = run("tune --scenario narm-triangle --max-evals 10 --quiet --out T.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string evals = slurp(dir / "T.csv"), best = slurp(dir / "T-best.csv");
  for (const char* s : {"# tune.model: narm\n", "# narm.arms: 3\n", "# tune.certified: false\n",
                        "# tune.tie_k_eps: true\n", "# arm[3].k_eps: 0.5\n"})
    EXPECT_NE(evals.find(s), std::string::npos) << s;
  const auto rows = data_lines(evals);
  ASSERT_GE(rows.size(), 3u);
  ASSERT_LE(rows.size(), 11u);
  const std::size_t J = column(rows[0], "objective"), fe = column(rows[0], "feasible"), e1 = column(rows[0], "k_eps1"),
                    e2 = column(rows[0], "k_eps2");
  const auto start = fields(rows[1]);
  EXPECT_EQ(rows[1].rfind("0,0,0.5,0.5,33,", 0), 0u) << rows[1];  // the config's gains first
  double best_feasible = std::strtod(start[J].c_str(), nullptr);
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const auto f = fields(rows[k]);
    EXPECT_EQ(f[e1], f[e2]) << rows[k];  // one k_eps for every arm
    if (f[fe] == "1") best_feasible = std::min(best_feasible, std::strtod(f[J].c_str(), nullptr));
  }
  EXPECT_LE(best_feasible, std::strtod(start[J].c_str(), nullptr));
  const auto b = data_lines(best);
  ASSERT_EQ(b.size(), 3u) << best;  // header, the best's and the config's search rows: no re-validation
  EXPECT_EQ(b[1].rfind("best,search,", 0), 0u) << b[1];
  EXPECT_EQ(b[2].rfind("config,search,0.5,0.5,33,", 0), 0u) << b[2];
  EXPECT_EQ(r.out.find("re-validation"), std::string::npos) << r.out;
}

TEST_F(Cli, TuneNArmRefusesOptionsWithoutAnNArmMeaning) {
  const std::string tri = "tune --scenario narm-triangle --max-evals 4 --out T.csv";
  expect_bad_input(tri + " --objective emulation", "tune.objective = emulation has no N-arm meaning");
  expect_bad_input(tri + " --robust-d 0.3,0.5", "tune.robust_d / tune.robust_ratio has no N-arm meaning");
  expect_bad_input(tri + " --margin 0.1", "tune.margin = 0.1 has no N-arm meaning");
  expect_bad_input(tri + " --margin-eval 0.1", "tune.margin_eval = 0.1 has no N-arm meaning");
  expect_bad_input(tri + " --free k_eps2,k_delta", "tune.free: k_eps2 untied has no N-arm meaning");
  expect_bad_input(tri + " --grid k_eps2=0.1:1:3", "--grid k_eps2 has no N-arm meaning of its own");
  expect_bad_input("tune --scenario fig8 --model full --out T.csv", "--model: tune tunes reduced or narm, got 'full'");
  write("uneq.toml", "[run]\nmodel = \"narm\"\n[[arm]]\nr = [-0.2, 0.0]\n[[arm]]\nr = [0.2, 0.0]\nk_eps = 0.8\n");
  expect_bad_input("tune --config uneq.toml --out T.csv", "arm[2].k_eps = 0.8 must equal arm[1].k_eps = 0.5");
}

}  // namespace
