// Every shipped scenario gives the metrics it gave before the registry, the sampling channel and
// the spec (issue 9): tests/data/shipped_metrics.json holds them, recorded from the command's
// metrics.json on main before that change.
//
// Since dense output (issue 10) the rows at output instants are interpolated instead of being
// step ends, so the metrics move by the integrator's error and the step counts drop (fewer step
// ends). Each scenario therefore has its own relative tolerance, derived from its integrator's
// accuracy: for each run, d_rec = the largest relative difference of any metric between the
// recorded values and a run at rel_tol = abs_tol = 1e-11 (1e-12 makes CVODE flip one quantised
// sensor reading on rig-reversal, moving its RMS error by 23 %: 1e-11 is the finest converged
// reference), and d_new = the same for the dense-output run. |new − recorded| <= d_new + d_rec,
// and the bound is 3·(d_rec + d_new), rounded up. Measured (d_rec, d_new):
//   paper-plc dobapc 1.2e-2, 1.2e-2 (max_abs_b_hat: the sampled loop; the run itself is unchanged)
//   paper-plc pid 3.8e-6, 3.8e-6     paper-rig dobapc 2.7e-3, 2.5e-4   paper-rig pid 1.3e-6, 2.4e-7
//   paper dobapc 6.5e-7, 3.5e-7      paper pid 1.6e-6, 2.4e-5 (max_abs_u_v: PID's lightly damped
//   resonance, −0.9 ± 172i, carries the error)   rig-clockwise dobapc 8.9e-4, 1.3e-4
//   rig-clockwise pid 1.3e-6, 2.6e-7 rig-reversal dobapc 9.3e-5, 1.3e-4   rig-reversal pid 1.3e-7, 1.6e-6
//   sine-tracking dobapc 8.7e-7, 5.1e-7   sine-tracking pid 5.6e-5, 3.8e-6
// rig-plc.toml came later (recorded at 57e648c, so d_rec = d_new): dobapc 6.9e-3 (max_abs_b_hat),
// pid 0 against the 1e-11 run (its quantised sensors hide the integrator's error): 1e-6 then.
// (command: scripts/shipped-tolerances.py build/cats). Steps are printed, not compared.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/columns.hpp"
#include "support.hpp"

namespace cats {
namespace {

const std::filesystem::path kSource = CATS_SOURCE_DIR;

nlohmann::json recorded() {
  std::ifstream in(kSource / "tests" / "data" / "shipped_metrics.json");
  return nlohmann::json::parse(in);
}

// A recorded key under today's name: columns renamed since the recording (docs/columns.md,
// column_renames()) renamed their metrics max_abs_<column> and max_abs_<column>_after_0p3s.
std::string renamed(const std::string& key) {
  for (const ColumnRename& r : column_renames()) {
    for (const std::string suffix : {"", "_after_0p3s"}) {
      if (key == "max_abs_" + std::string(r.before) + suffix) return "max_abs_" + std::string(r.now) + suffix;
    }
  }
  return key;
}

std::optional<double> metric(const Metrics& m, const std::string& recorded_name) {
  const std::string name = renamed(recorded_name);
  for (const auto& [n, v] : m) {
    if (n == name) return v;
  }
  return std::nullopt;
}

// 3·(d_rec + d_new) of the comment above, rounded up.
double tolerance(const std::string& id) {
  static const std::vector<std::pair<std::string, double>> table = {
      {"paper-plc.toml/dobapc", 8e-2},   {"paper-plc.toml/pid", 3e-5},     {"paper-rig.toml/dobapc", 9e-3},
      {"paper-rig.toml/pid", 5e-6},      {"paper.toml/dobapc", 3e-6},      {"paper.toml/pid", 8e-5},
      {"rig-clockwise.toml/dobapc", 4e-3}, {"rig-clockwise.toml/pid", 5e-6}, {"rig-reversal.toml/dobapc", 7e-4},
      {"rig-reversal.toml/pid", 6e-6},   {"sine-tracking.toml/dobapc", 5e-6}, {"sine-tracking.toml/pid", 2e-4},
      {"rig-plc.toml/dobapc", 5e-2},     {"rig-plc.toml/pid", 1e-6}};
  for (const auto& [name, tol] : table) {
    if (name == id) return tol;
  }
  ADD_FAILURE() << id << " has no tolerance";
  return 0.0;
}

TEST(ShippedMetricsFile, RenamedMetricsMapToTodaysNames) {
  EXPECT_EQ(renamed("max_abs_s"), "max_abs_s_mps");
  EXPECT_EQ(renamed("max_abs_s_after_0p3s"), "max_abs_s_mps_after_0p3s");
  EXPECT_EQ(renamed("max_abs_b_hat"), "max_abs_b_hat_n_m_s");
  EXPECT_EQ(renamed("max_abs_b_hat_after_0p3s"), "max_abs_b_hat_n_m_s_after_0p3s");
  EXPECT_EQ(renamed("max_abs_v_hat_mps"), "max_abs_v_hat_mps");
}

class ShippedMetrics : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedMetrics, AreTheValuesRecordedBeforeIssueNine) {
  const std::string id = GetParam();  // "<file>/<controller>"
  const nlohmann::json want = recorded().at(id);
  const std::string file = id.substr(0, id.find('/'));
  const std::string controller = id.substr(id.find('/') + 1);
  const Scenario sc = load_scenario(kSource / "scenarios" / file);
  const RunOutput run = run_scenario(sc, controller);
  EXPECT_EQ(run.result.complete, want.at("complete").get<bool>()) << run.result.error;
  const double tol = tolerance(id);
  std::size_t compared = 0;
  for (const auto& [key, value] : want.items()) {
    if (key == "complete") continue;
    const double w = value.get<double>();
    const std::optional<double> got = key == "end_time_s"         ? std::optional(run.result.end_time_s)
                                      : key == "integrator_steps" ? std::optional(static_cast<double>(run.result.steps))
                                                                  : metric(run.metrics, key);
    ASSERT_TRUE(got.has_value()) << id << ": metric " << key << " is gone";
    if (key == "integrator_steps") {
      std::printf("[ %s ] %.0f steps (recorded %.0f)\n", id.c_str(), *got, w);
    } else if (std::isnan(w)) {
      EXPECT_TRUE(std::isnan(*got)) << id << ": " << key;
    } else {
      EXPECT_NEAR(*got, w, tol * std::abs(w)) << id << ": " << key;
    }
    ++compared;
  }
  EXPECT_GE(compared, 8u) << id;
}

std::vector<std::string> recorded_runs() {
  std::vector<std::string> ids;
  const nlohmann::json all = recorded();
  for (const auto& [key, value] : all.items()) {
    if (key.front() != '_') ids.push_back(key);
  }
  return ids;
}

// Every shipped scenario is recorded with both of the paper's controllers.
TEST(ShippedMetricsFile, CoversEveryShippedScenario) {
  const std::vector<std::string> ids = recorded_runs();
  for (const auto& entry : std::filesystem::directory_iterator(kSource / "scenarios")) {
    if (entry.path().extension() != ".toml") continue;
    for (const char* c : {"pid", "dobapc"}) {
      const std::string id = entry.path().filename().string() + "/" + c;
      EXPECT_NE(std::find(ids.begin(), ids.end(), id), ids.end()) << id << " has no recorded metrics";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Recorded, ShippedMetrics, ::testing::ValuesIn(recorded_runs()),
                         [](const ::testing::TestParamInfo<std::string>& run) {
                           std::string name = run.param;
                           for (char& ch : name) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace cats
