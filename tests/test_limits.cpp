// Inputs that would make a run hang or exhaust memory are input errors, named by key.
#include <gtest/gtest.h>

#include "cats/scenario/scenario.hpp"

namespace cats {
namespace {

const std::string kPaper = std::string(CATS_SOURCE_DIR) + "/scenarios/paper.toml";

void expect_rejected(const std::vector<std::string>& overrides, const std::string& key) {
  try {
    (void)load_scenario(kPaper, overrides);
    ADD_FAILURE() << "accepted: " << overrides.back();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

TEST(WorkLimits, TinyPeriodsAndHugeDurationsAreRejectedByKey) {
  expect_rejected({"scenario.output_period_s=1e-300"}, "scenario.output_period_s");
  expect_rejected({"scenario.duration_s=1e15"}, "scenario.duration_s");  // beyond its range (1e6 s)
  expect_rejected({"scenario.duration_s=1e5"}, "output rows");           // in range, 1e8 rows at 1 ms
  expect_rejected({"control.mode=sampled", "control.sample_period_s=1e-300"}, "control.sample_period_s");
  expect_rejected({"integrator.max_step_s=1e-300"}, "integrator.max_step_s");
  expect_rejected({"integrator.method=rk4", "integrator.step_s=1e-300"}, "integrator.step_s");
}

TEST(WorkLimits, ValuesJustInsideTheLimitsAreAccepted) {
  EXPECT_NO_THROW((void)load_scenario(kPaper, {"scenario.output_period_s=1e-6"}));  // 1e7 rows
  EXPECT_NO_THROW((void)load_scenario(kPaper, {"integrator.method=rk4", "integrator.step_s=1e-8"}));  // 1e9 steps
}

TEST(WorkLimits, InitialTorqueEstimateMustLieWithinTheProjectionBounds) {
  expect_rejected({"dobapc.t_hat0_nm=1e300"}, "dobapc.t_hat0_nm");
  expect_rejected({"dobapc.t_max_nm=1e6", "dobapc.t_hat0_nm=2e6"}, "dobapc.t_hat0_nm");
  EXPECT_NO_THROW((void)load_scenario(kPaper, {"dobapc.t_hat0_nm=2e6"}));
}

}  // namespace
}  // namespace cats
