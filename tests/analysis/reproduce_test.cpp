// Regression: every study under studies/ re-run and compared with its reference
// CSVs in data/<study>/ within the tolerances stated in the study's [reference]
// table (and repeated in each reference file's metadata). Regenerate with
//   ./build/bin/comanip reproduce --out out --no-plots --write-references data
// Also: the study runner's placeholders, metrics and errors, and the CLI.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "comanip/studies/study.hpp"

namespace fs = std::filesystem;
using namespace comanip;
using namespace comanip::studies;

namespace {

const fs::path source = COMANIP_SOURCE_DIR;

std::string status_of(const Metadata& m) {
  for (const auto& [k, v] : m)
    if (k == "status") return v;
  return "";
}

class StudyRegression : public ::testing::TestWithParam<std::string> {};

TEST_P(StudyRegression, MatchesReference) {
  const Study s = load_study((source / "studies" / (GetParam() + ".toml")).string());
  const StudyResult r = evaluate(s);
  ASSERT_FALSE(r.failed());
  for (const auto& out : r.outputs) {
    const fs::path ref = source / "data" / s.name / (out.name + ".csv");
    ASSERT_TRUE(fs::exists(ref)) << ref << " missing: regenerate the references (see this file's header)";
    const auto [meta, table] = read_csv(ref.string());
    EXPECT_EQ(status_of(meta), to_string(out.status)) << s.name << "/" << out.name;
    for (const auto& diff : compare(table, out.table, s.reference)) ADD_FAILURE() << s.name << "/" << out.name << ": " << diff;
  }
}

std::vector<std::string> study_names() {
  std::vector<std::string> names;
  for (const auto& f : study_files((source / "studies").string())) names.push_back(fs::path(f).stem().string());
  return names;
}

INSTANTIATE_TEST_SUITE_P(Studies, StudyRegression, ::testing::ValuesIn(study_names()),
                         [](const auto& info) { return info.param; });

TEST(Study, EveryStudyHasAReferenceForEveryOutput) {
  for (const auto& name : study_names()) {
    const Study s = load_study((source / "studies" / (name + ".toml")).string());
    for (const auto& r : s.runs) EXPECT_TRUE(fs::exists(source / "data" / name / (r.name + ".csv"))) << name << "/" << r.name;
    for (const auto& w : s.sweeps) EXPECT_TRUE(fs::exists(source / "data" / name / (w.name + ".csv"))) << name << "/" << w.name;
    EXPECT_FALSE(s.reference.columns.empty()) << name;
  }
}

Table ramp(double d) {  // d_hat enters the 2 % band at t = 3 s and stays; eps below 1 deg from t = 2 s
  Table t;
  t.columns = {"t", "eps1", "eps2", "d_hat", "f"};
  for (int i = 0; i <= 5; ++i) {
    const double dh = i < 3 ? 1.5 * d : 1.01 * d;
    const double e = i < 2 ? 0.1 : 0.001;
    for (double v : {double(i), e, -e, dh, 5.0 - i}) t.data.push_back(v);
  }
  return t;
}

TEST(Study, TrajectoryMetricsFindTheLastEntryIntoTheBand) {
  const auto m = trajectory_metrics(ramp(0.5), 0.5);
  EXPECT_EQ(m.at("t_2pct"), 3.0);
  EXPECT_EQ(m.at("t_eps_1deg"), 2.0);
  EXPECT_EQ(m.at("f_max"), 5.0);
  EXPECT_EQ(m.at("f_min"), 0.0);
  EXPECT_DOUBLE_EQ(m.at("d_hat_end"), 0.505);
  EXPECT_TRUE(std::isnan(trajectory_metrics(ramp(0.9), 0.9 * 1.5 * 1.5).at("t_2pct")));  // never in the band
}

// Two arms: the errors of arm 2 leave their bands last (d_hat at t = 3 s, eps at t = 2 s).
Table narm_ramp(double d) {
  Table t;
  t.columns = {"t", "f_int", "V_w", "eps1", "d_hat1_err", "df1", "dft1", "eps2", "d_hat2_err", "df2", "dft2"};
  for (int i = 0; i <= 5; ++i) {
    const double e2 = i < 2 ? -0.1 : 0.001, dh2 = i < 3 ? 0.5 * d : -0.01 * d;
    const double v = i == 4 ? 2.0 : 1.0 / (i + 1);  // rises by 1.75 from row 3 to row 4
    for (double x : {double(i), 10.0 - i, v, 0.0, 0.0, 3.0, 4.0 - i, e2, dh2, -1.0, 0.0}) t.data.push_back(x);
  }
  return t;
}

TEST(Study, NArmMetricsTakeTheWorstArm) {
  const double d = 0.5;
  const auto m = narm_trajectory_metrics(narm_ramp(d), d);
  EXPECT_EQ(m.at("arms"), 2.0);
  EXPECT_EQ(m.at("t_2pct"), 3.0);
  EXPECT_EQ(m.at("t_eps_1deg"), 2.0);
  EXPECT_DOUBLE_EQ(m.at("eps_max_deg"), 0.1 * 180 / std::numbers::pi);
  EXPECT_EQ(m.at("peak_df"), 5.0);  // |(3, 4)| at t = 0
  EXPECT_DOUBLE_EQ(m.at("df_end"), std::sqrt(10.0));  // arm 1's |(3, -1)| at t = 5
  EXPECT_DOUBLE_EQ(m.at("d_hat_err_end"), 0.01 * d);
  EXPECT_EQ(m.at("f_int_max"), 10.0);
  EXPECT_DOUBLE_EQ(m.at("V_w_max_rise"), 2.0 - 0.25);
  EXPECT_TRUE(std::isnan(narm_trajectory_metrics(narm_ramp(d), 0.1 * d).at("t_2pct")));  // never in the band
}

TEST(Study, RunConfigTakesArmTables) {
  const Study s = load_study((source / "studies" / "narm.toml").string());
  ASSERT_EQ(s.runs.size(), 3u);
  ASSERT_EQ(s.runs[0].config.narm.arms.size(), 2u);  // [[run.config.arm]] replaces the triangle's three arms
  EXPECT_DOUBLE_EQ(s.runs[0].config.narm.arms[1].eps0, -5.0 * std::numbers::pi / 180);
  EXPECT_EQ(s.runs[0].config.narm.arms[1].r[0], 0.2425);
  EXPECT_EQ(s.runs[1].config.narm.arms.size(), 3u);
  EXPECT_EQ(s.runs[2].config.narm.arms.size(), 4u);
}

TEST(Study, FillReplacesPlaceholdersAndNamesUnknownOnes) {
  StudyResult r;
  r.outputs.push_back(Output{});
  r.outputs.back().name = "a";
  r.metrics["a"]["x"] = 1.23456;
  r.metrics["a"]["never"] = std::nan("");
  EXPECT_EQ(fill("x = {a:x}, {a:x:.2f}, {a:never}, {a:status}", r), "x = 1.235, 1.23, never, completed");
  try {
    fill("{a:y}", r);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "report: output 'a' has no metric 'y'");
  }
}

TEST(Study, LoadNamesFileLineAndKey) {
  const fs::path dir = fs::temp_directory_path() / "comanip_study_test";
  fs::create_directories(dir);
  const fs::path f = dir / "bad.toml";
  std::ofstream(f) << "title = \"x\"\n[[run]]\nname = \"r\"\nscenario = \"fig8\"\n[run.config]\nforce.k_q = 1\n";
  try {
    load_study(f.string());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), f.string() + ":6: unknown config key 'force.k_q'");
  }
  fs::remove_all(dir);
}

TEST(Study, Fig4SqueezesForPositiveTranslation) {  // the paper's words; f > 0 = compression
  const StudyResult r = evaluate(load_study((source / "studies" / "fig4.toml").string()));
  const auto& m = r.metrics.at("force");
  EXPECT_GT(m.at("f_vmax_1"), 0.0);
  EXPECT_NEAR(m.at("f_vmax_1") / m.at("f_vmax_3"), 2.0, 1e-12);  // k_p 0.005 vs 0.010: f ~ 1/k_p
  EXPECT_LT(m.at("max_abs_diff_full"), 1e-12);
}

int run(const std::string& args) {
  const int rc = std::system((std::string(COMANIP_BINARY) + " reproduce " + args + " 2>/dev/null").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(ReproduceCli, OnlyRunsOneStudyAndWritesTheReport) {
  const fs::path out = fs::temp_directory_path() / "comanip_reproduce_only";
  fs::remove_all(out);
  EXPECT_EQ(run("--only fig4 --no-plots --out " + out.string()), 0);
  EXPECT_TRUE(fs::exists(out / "report.md"));
  EXPECT_TRUE(fs::exists(out / "fig4" / "force.csv"));
  EXPECT_TRUE(fs::exists(out / "fig4" / "metrics.csv"));
  EXPECT_FALSE(fs::exists(out / "fig7"));
  EXPECT_EQ(run("--only nosuch --out " + out.string()), 2);
  fs::remove_all(out);
}

TEST(ReproduceCli, AFailingStudyIsReportedAndTheOthersStillRun) {
  const fs::path dir = fs::temp_directory_path() / "comanip_reproduce_fail";
  fs::remove_all(dir);
  fs::create_directories(dir / "studies");
  fs::copy_file(source / "studies" / "fig4.toml", dir / "studies" / "b_fig4.toml");
  std::ofstream(dir / "studies" / "a_broken.toml") << "title = \"broken\"\n[[run]]\nname = \"r\"\nscenario = \"nosuch\"\n";
  EXPECT_EQ(run("--no-plots --studies " + (dir / "studies").string() + " --out " + (dir / "out").string()), 1);
  EXPECT_TRUE(fs::exists(dir / "out" / "b_fig4" / "force.csv"));
  std::ifstream rep(dir / "out" / "report.md");
  const std::string text((std::istreambuf_iterator<char>(rep)), {});
  EXPECT_NE(text.find("**FAILED:**"), std::string::npos);
  EXPECT_NE(text.find("unknown scenario 'nosuch'"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
