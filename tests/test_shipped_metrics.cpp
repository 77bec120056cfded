// Every shipped scenario gives the metrics it gave before the registry, the sampling channel and
// the spec (issue 9): tests/data/shipped_metrics.json holds them, recorded from the command's
// metrics.json on main before that change. Values are compared to 1e-9 relative (the runs are
// deterministic, so a difference is a change of the computation, not noise); counts exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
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
  std::size_t compared = 0;
  for (const auto& [key, value] : want.items()) {
    if (key == "complete") continue;
    const double w = value.get<double>();
    const std::optional<double> got = key == "end_time_s"         ? std::optional(run.result.end_time_s)
                                      : key == "integrator_steps" ? std::optional(static_cast<double>(run.result.steps))
                                                                  : metric(run.metrics, key);
    ASSERT_TRUE(got.has_value()) << id << ": metric " << key << " is gone";
    if (key == "integrator_steps") {
      EXPECT_EQ(*got, w) << id << ": " << key;
    } else if (std::isnan(w)) {
      EXPECT_TRUE(std::isnan(*got)) << id << ": " << key;
    } else {
      EXPECT_NEAR(*got, w, 1e-9 * std::abs(w)) << id << ": " << key;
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
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string name = info.param;
                           for (char& ch : name) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace cats
