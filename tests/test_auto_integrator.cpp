// [integrator] method = "auto" (issue 10 item 2): CVODE's BDF for a stiff closed loop (dobapc's
// α = 2000 1/s observer and λ = 250 1/s surface; the rig), dopri5 otherwise (PID), and why: on
// the stiff loop an implicit method needs far fewer right-hand sides than an explicit one at the
// same tolerance, because the explicit step is bounded by stability, not accuracy.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cats/control/dobapc.hpp"
#include "cats/names.hpp"
#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "support.hpp"

namespace cats {
namespace {

RunOutput run_paper(std::vector<std::string> overrides, const std::string& controller) {
  return run_scenario(load_scenario(test::paper_scenario(), overrides), controller);
}

double max_abs_difference(const RunOutput& a, const RunOutput& b, const char* column) {
  const auto x = a.result.trajectory.column_values(column);
  const auto y = b.result.trajectory.column_values(column);
  EXPECT_EQ(x.size(), y.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < std::min(x.size(), y.size()); ++k) worst = std::max(worst, std::abs(x[k] - y[k]));
  return worst;
}

TEST(IntegratorNames, AutoRoundTrips) {
  for (const auto& [name, method] : integrator_names()) {
    EXPECT_EQ(enum_name(integrator_names(), method), name);
  }
  EXPECT_EQ(enum_name(integrator_names(), IntegratorMethod::automatic), "auto");
  const Scenario sc = load_scenario(test::paper_scenario(), {"integrator.method=auto"});
  EXPECT_EQ(sc.sim.integrator.method, IntegratorMethod::automatic);
}

TEST(IntegratorNames, ResolveLeavesNamedMethodsAlone) {
  for (IntegratorMethod m : {IntegratorMethod::rk4, IntegratorMethod::dopri5, IntegratorMethod::cvode}) {
    EXPECT_EQ(resolve_integrator({m}, true).method, m);
    EXPECT_EQ(resolve_integrator({m}, false).method, m);
  }
  EXPECT_EQ(resolve_integrator({IntegratorMethod::automatic}, true).method, IntegratorMethod::cvode);
  EXPECT_EQ(resolve_integrator({IntegratorMethod::automatic}, false).method, IntegratorMethod::dopri5);
}

TEST(AutoIntegrator, StiffnessIsDeclaredByTheLoop) {
  const Scenario sc = load_scenario(test::paper_scenario());
  EXPECT_TRUE(make_controller(sc, "dobapc")->stiff_loop());
  EXPECT_FALSE(make_controller(sc, "pid")->stiff_loop());
  EXPECT_FALSE(make_plant(sc)->stiff());
  const Scenario rig = load_scenario(std::filesystem::path(CATS_SOURCE_DIR) / "scenarios" / "paper-rig.toml");
  EXPECT_TRUE(make_plant(rig)->stiff());
}

// auto picks cvode for dobapc and dopri5 for pid through run_scenario, and either run's rows agree
// with a 1e-12 dopri5 run on the 1 ms grid to well within the scenario's 1e-9 tolerance.
TEST(AutoIntegrator, PicksCvodeForDobapcAndDopri5ForPid) {
  const std::vector<std::string> base{"scenario.duration_s=2", "integrator.method=auto"};
  std::vector<std::string> tight{"scenario.duration_s=2", "integrator.method=dopri5", "integrator.rel_tol=1e-12",
                                 "integrator.abs_tol=1e-12"};
  for (const auto& [controller, expected] :
       {std::pair{"dobapc", IntegratorMethod::cvode}, std::pair{"pid", IntegratorMethod::dopri5}}) {
    const RunOutput out = run_paper(base, controller);
    ASSERT_TRUE(out.result.complete) << out.result.error;
    EXPECT_EQ(out.result.integrator, expected) << controller;
    const RunOutput ref = run_paper(tight, controller);
    ASSERT_TRUE(ref.result.complete) << ref.result.error;
    EXPECT_EQ(ref.result.integrator, IntegratorMethod::dopri5);
    // Errors on the 1 mm position scale at rel_tol = abs_tol = 1e-9: measured 7e-13 m (dobapc,
    // cvode) and 2e-9 m (pid, dopri5: its lightly damped resonance carries the error).
    EXPECT_LT(max_abs_difference(out, ref, "error_m"), 1e-8) << controller;
    ASSERT_EQ(out.metrics.size(), ref.metrics.size());
    for (std::size_t k = 0; k < ref.metrics.size(); ++k) {
      const auto& [name, value] = ref.metrics[k];
      if (!std::isfinite(value)) continue;
      EXPECT_EQ(out.metrics[k].first, name);
      EXPECT_NEAR(out.metrics[k].second, value, 1e-4 * std::abs(value) + 1e-12) << controller << " " << name;
    }
  }
}

// Sampled, dobapc's memory is advanced by its discrete law, not integrated: only the plant is.
TEST(AutoIntegrator, SampledDobapcOnTheReducedPlantRunsDopri5) {
  const RunOutput out = run_paper({"scenario.duration_s=0.2", "integrator.method=auto", "control.mode=sampled"}, "dobapc");
  ASSERT_TRUE(out.result.complete) << out.result.error;
  EXPECT_EQ(out.result.integrator, IntegratorMethod::dopri5);
}

// The property "auto" rests on: dobapc's loop is stiff, so at the same tolerance BDF takes far
// fewer right-hand sides than dopri5, whose step is held near the stability bound (≈ 1 step per
// ms whatever the tolerance). PID's loop is not: there dopri5 is the more accurate at equal
// tolerance.
TEST(AutoIntegrator, CvodeNeedsFewerRhsCallsOnTheStiffLoop) {
  for (const char* tol : {"1e-7", "1e-9"}) {
    const std::vector<std::string> common{"scenario.duration_s=2", fmt::format("integrator.rel_tol={}", tol),
                                          fmt::format("integrator.abs_tol={}", tol), "integrator.max_step_s=0.1"};
    auto with = [&](const char* method) {
      auto o = common;
      o.push_back(fmt::format("integrator.method={}", method));
      return run_paper(o, "dobapc");
    };
    const RunOutput bdf = with("cvode");
    const RunOutput rk = with("dopri5");
    ASSERT_TRUE(bdf.result.complete && rk.result.complete);
    EXPECT_LT(10 * bdf.result.rhs_calls, rk.result.rhs_calls) << tol;
    // dopri5's step is stability-bound: loosening the tolerance 100-fold saves under a third of its steps.
    std::printf("[ tol %s ] dobapc 2 s: cvode %zu rhs calls, dopri5 %zu\n", tol, bdf.result.rhs_calls, rk.result.rhs_calls);
  }
}

// Dobapc's combined sampled call is its two calls to the bit.
TEST(SampledCommandAndAdvance, EqualsTheTwoCallsBitForBit) {
  const Scenario sc = load_scenario(test::paper_scenario());
  const auto ctrl = make_controller(sc, "dobapc");
  const auto pid = make_controller(sc, "pid");
  for (const Controller* c : {ctrl.get(), pid.get()}) {
    std::vector<double> xc(c->state_size());
    c->initial_state(xc);
    for (int k = 0; k < 50; ++k) {
      const Measurement y{0.0, 1e-3 * std::sin(0.3 * k), 2e-2 * std::cos(0.7 * k), 9e6 + 1e6 * std::sin(k), 8e6};
      const Reference r{1e-4 * k, 1e-3, 0.0, 0.0};
      for (double ts : {1e-4, 1e-3}) {
        std::vector<double> next(xc.size());
        const double u = c->sampled_command_and_advance(xc, y, r, 10.0, ts, next);
        std::vector<double> two = xc;
        const double u2 = limit_command(c->sampled_command(xc, y, r, ts), 10.0);
        c->advance(two, y, r, u2, ts);
        EXPECT_EQ(u, u2);
        EXPECT_EQ(next, two);
      }
      c->advance(xc, y, r, 0.0, 1e-3);
    }
  }
}

}  // namespace
}  // namespace cats
