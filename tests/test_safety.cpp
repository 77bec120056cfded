// The safety net ([safety], cats/sim/safety.hpp) and dobapc's adaptation rate limits: each check
// trips exactly when its condition holds on a known signal, the fault-free PLC runs never trip
// (and then run bit-identically to the runs without a net), the command after a trip is the
// documented fail-safe, the rate limit bounds ΔT̂ per sample, and bad input names its key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cats/control/controller.hpp"
#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/safety.hpp"
#include "support.hpp"

namespace cats {
namespace {

constexpr double kTs = 1e-3;

std::filesystem::path plc_scenario() { return std::filesystem::path(CATS_SOURCE_DIR) / "scenarios" / "paper-plc.toml"; }

// paper-plc.toml with extra text (sections, [[fault]] tables) and overrides.
Scenario plc_with(const test::TempDir& dir, const std::string& extra, std::vector<std::string> overrides = {}) {
  return load_scenario(dir.write("safety.toml", test::read_text(plc_scenario()) + "\n" + extra), overrides);
}

Measurement sample(double x, double v, double p1, double p2) { return Measurement{0.0, x, v, p1, p2}; }

// Feeds samples to a net; returns the index of the sample at which it tripped, or -1.
long first_trip(const SafetyNet& net, SafetyState& st, const std::vector<Measurement>& ys) {
  for (std::size_t k = 0; k < ys.size(); ++k) {
    if (net.check(st, static_cast<double>(k) * kTs, ys[k])) return static_cast<long>(k);
  }
  return -1;
}

TEST(SafetyChecks, RangeTripsAtTheFirstSampleOutsideWithItsCode) {
  SafetySettings s;
  s.enabled = true;
  const SafetyNet net(s, kTs);
  // p2 ramps by 5e4 Pa per sample (well inside the rate limit) from 2.69e7 (all exact in double):
  // k = 2 reads 2.7e7, the bound itself, still inside; k = 3 is the first above it and trips,
  // code 4 (range, p2).
  std::vector<Measurement> ys;
  for (int k = 0; k < 5; ++k) ys.push_back(sample(0.0, 0.0, 1e6, 2.69e7 + 5e4 * k));
  SafetyState st;
  EXPECT_EQ(first_trip(net, st, ys), 3);
  EXPECT_EQ(st.code, safety_trip_code(SafetyCheck::range, 3));
  EXPECT_EQ(st.code, 4);
  EXPECT_DOUBLE_EQ(st.trip_s, 3 * kTs);
  // Latched: a plausible sample afterwards does not clear it, and the code stays the first one.
  EXPECT_TRUE(net.check(st, 1.0, sample(0.0, 0.0, 1e6, 1e6)));
  EXPECT_EQ(st.code, 4);
  // A NaN sample fails the range check (x: code 1).
  SafetyState nan_state;
  EXPECT_TRUE(net.check(nan_state, 0.0, sample(std::numeric_limits<double>::quiet_NaN(), 0.0, 1e6, 5e5)));
  EXPECT_EQ(nan_state.code, 1);
}

TEST(SafetyChecks, RateTripsJustAboveItsLimitAndNotJustBelow) {
  SafetySettings s;
  s.enabled = true;
  s.max_rate[0] = 0.05;  // x: at most 50 µm per 1 ms sample
  s.max_rate[2] = 1e9;   // p1: at most 1e6 Pa per 1 ms sample
  const SafetyNet net(s, kTs);
  auto run_with_step = [&](double step_pa) {
    SafetyState st;
    const std::vector<Measurement> ys = {sample(0.0, 0.0, 1e6, 5e5), sample(0.0, 0.0, 1e6 + step_pa, 5e5),
                                         sample(0.0, 0.0, 1e6 + step_pa, 5e5)};
    const long k = first_trip(net, st, ys);
    return std::pair{k, st.code};
  };
  EXPECT_EQ(run_with_step(0.999e6).first, -1);
  EXPECT_EQ(run_with_step(-0.999e6).first, -1);
  EXPECT_EQ(run_with_step(1.001e6), (std::pair<long, int>{1, safety_trip_code(SafetyCheck::rate, 2)}));
  EXPECT_EQ(run_with_step(-1.001e6), (std::pair<long, int>{1, 7}));
  SafetyState st;
  EXPECT_EQ(first_trip(net, st, {sample(0.0, 0, 1e6, 5e5), sample(49e-6, 0, 1e6, 5e5), sample(49e-6 + 51e-6, 0, 1e6, 5e5)}), 2);
  EXPECT_EQ(st.code, 5);
}

TEST(SafetyChecks, StuckTripsAfterExactlyNRepeatsAndARepeatNeedsTheCommand) {
  SafetySettings s;
  s.enabled = true;
  s.stuck_samples = {0, 0, 5, 0};  // p1 only
  const SafetyNet net(s, kTs);
  // p1 changes for 10 samples, then reads the same value: samples 10..14 are the 5 repeats of
  // sample 9, so the net trips at sample 14, not 13.
  std::vector<Measurement> ys;
  for (int k = 0; k < 30; ++k) ys.push_back(sample(0.0, 0.0, 1e6 + 100.0 * std::min(k, 9), 5e5));
  SafetyState st;
  EXPECT_EQ(first_trip(net, st, ys), 14);
  EXPECT_EQ(st.code, safety_trip_code(SafetyCheck::stuck, 2));
  EXPECT_EQ(st.code, 11);
  // Four repeats, a change, four repeats: never 5 in a row.
  std::vector<Measurement> broken;
  for (int k = 0; k < 10; ++k) broken.push_back(sample(0.0, 0.0, k < 5 ? 1e6 : 2e6, 5e5));
  SafetyState st2;
  EXPECT_EQ(first_trip(net, st2, broken), -1);
  // With stuck_min_command_v, a repeat counts only after a command at least that large.
  s.stuck_min_command_v = 1.0;
  const SafetyNet gated(s, kTs);
  SafetyState st3;
  for (std::size_t k = 0; k < ys.size(); ++k) {
    // The previous sample's command: 0.5 V up to sample 19, 2 V from then on, so that repeats
    // count from sample 20's check: 20..24 are the 5.
    SafetyNet::record_command(st3, k < 20 ? 0.5 : 2.0);
    if (gated.check(st3, static_cast<double>(k) * kTs, ys[k])) {
      EXPECT_EQ(k, 24U);
      break;
    }
    ASSERT_LT(k, 24U);
  }
  EXPECT_TRUE(st3.tripped);
  // A band: changes of at most 100 Pa count as repeats.
  s.stuck_min_command_v = 0.0;
  s.stuck_band[2] = 100.0;
  const SafetyNet banded(s, kTs);
  SafetyState st4;
  EXPECT_EQ(first_trip(banded, st4, ys), 5);  // samples 1..5 each move by 100 Pa
}

TEST(SafetyFailSafe, ZeroIsZeroVoltsAndHoldIsAPositionLoopThatDistrustsATrippedX) {
  SafetySettings s;
  s.enabled = true;
  s.fail_safe = FailSafe::hold;
  s.hold_kp_v_per_m = 500.0;
  const Reference r{1e-3, 0.0, 0.0, 0.0};
  const Measurement y = sample(-1e-3, 0.01, 1e6, 5e5);
  SafetyState p1_tripped;
  p1_tripped.tripped = true;
  p1_tripped.code = safety_trip_code(SafetyCheck::stuck, 2);
  const SafetyNet hold(s, kTs);
  EXPECT_DOUBLE_EQ(hold.fail_safe_command(p1_tripped, y, r, 10.0), 500.0 * 2e-3);
  EXPECT_EQ(hold.fail_safe_command(p1_tripped, sample(-1.0, 0, 1e6, 5e5), r, 10.0), 10.0);  // limited
  s.hold_kd_v_s_per_m = 100.0;
  const SafetyNet hold_pd(s, kTs);
  EXPECT_DOUBLE_EQ(hold_pd.fail_safe_command(p1_tripped, y, r, 10.0), 500.0 * 2e-3 - 100.0 * 0.01);
  SafetyState v_tripped = p1_tripped;
  v_tripped.code = safety_trip_code(SafetyCheck::rate, 1);
  EXPECT_DOUBLE_EQ(hold_pd.fail_safe_command(v_tripped, y, r, 10.0), 500.0 * 2e-3);  // no kd on a bad v
  for (SafetyCheck c : {SafetyCheck::range, SafetyCheck::rate, SafetyCheck::stuck}) {
    SafetyState x_tripped = p1_tripped;
    x_tripped.code = safety_trip_code(c, 0);
    EXPECT_EQ(hold.fail_safe_command(x_tripped, y, r, 10.0), 0.0) << safety_check_name(c);
  }
  s.fail_safe = FailSafe::zero;
  const SafetyNet zero(s, kTs);
  EXPECT_EQ(zero.fail_safe_command(p1_tripped, y, r, 10.0), 0.0);
}

TEST(SafetyRuns, TheFaultFreePlcRunsNeverTripAndRunAsWithoutTheNet) {
  test::TempDir dir;
  const Scenario with_net = plc_with(dir, "[safety]\nenabled = true\n");
  const Scenario without = load_scenario(plc_scenario());
  for (const char* c : {"pid", "adrc", "dobapc"}) {
    const RunOutput a = run_scenario(with_net, c);
    const RunOutput b = run_scenario(without, c);
    ASSERT_TRUE(a.result.complete) << a.result.error;
    EXPECT_TRUE(std::isnan(a.result.safety_trip_s)) << c << " tripped at " << a.result.safety_trip_s << " s, code "
                                                    << a.result.safety_trip_code;
    const Trajectory& ta = a.result.trajectory;
    const Trajectory& tb = b.result.trajectory;
    ASSERT_TRUE(ta.has_column("safety_tripped"));
    EXPECT_FALSE(tb.has_column("safety_tripped"));
    ASSERT_EQ(ta.columns.size(), tb.columns.size() + 1);
    ASSERT_EQ(ta.rows(), tb.rows());
    const std::size_t flag = ta.column("safety_tripped");
    for (std::size_t r = 0; r < ta.rows(); ++r) {
      ASSERT_EQ(ta.at(r, flag), 0.0) << c << " row " << r;
      for (std::size_t k = 0; k < tb.columns.size(); ++k) ASSERT_EQ(ta.at(r, k), tb.at(r, k)) << c << " row " << r;
    }
    const auto code = std::find_if(a.metrics.begin(), a.metrics.end(), [](const auto& m) { return m.first == "safety_trip_code"; });
    ASSERT_NE(code, a.metrics.end());
    EXPECT_EQ(code->second, 0.0);
  }
}

constexpr const char* kStuckP1 = "[[fault]]\nkind = \"stuck\"\ntarget = \"p1\"\nstart_s = 2.0\n";

TEST(SafetyRuns, AStuckP1TripsAfterNSamplesAndZeroCommandsZeroVoltsWithTheMemoryFrozen) {
  test::TempDir dir;
  const Scenario sc = plc_with(dir, std::string("[safety]\nenabled = true\nfail_safe = \"zero\"\n") + kStuckP1);
  const RunOutput out = run_scenario(sc, "dobapc");
  ASSERT_TRUE(out.result.complete) << out.result.error;
  // Onset sample 2000 (t = 2 s) holds the value; samples 2001..2050 are the 50 repeats.
  EXPECT_NEAR(out.result.safety_trip_s, 2.050, 1e-12);
  EXPECT_EQ(out.result.safety_trip_code, safety_trip_code(SafetyCheck::stuck, 2));
  const Trajectory& tr = out.result.trajectory;
  const std::size_t t_col = tr.column("t_s"), u_col = tr.column("u_v"), flag = tr.column("safety_tripped");
  const std::size_t that = tr.column("t_hat_nm"), vhat = tr.column("v_hat_mps");
  const std::size_t trip_row = 2050;
  ASSERT_NEAR(tr.at(trip_row, t_col), 2.050, 1e-12);
  EXPECT_EQ(tr.at(trip_row - 1, flag), 0.0);
  for (std::size_t r = trip_row; r < tr.rows(); ++r) {
    ASSERT_EQ(tr.at(r, flag), 11.0) << "row " << r;
    // One sample of delay: the valve receives the fail-safe 0 V from the next sample on.
    if (r > trip_row) {
      ASSERT_EQ(tr.at(r, u_col), 0.0) << "row " << r;
    }
    // The memory the trip sample left is kept to the end.
    ASSERT_EQ(tr.at(r, that), tr.at(trip_row, that)) << "row " << r;
    ASSERT_EQ(tr.at(r, vhat), tr.at(trip_row, vhat)) << "row " << r;
  }
  EXPECT_NE(tr.at(trip_row, u_col), 0.0);  // the command computed before the trip is still held
}

TEST(DobapcRateLimit, BoundsTheTorqueEstimatesStepPerSampleExactly) {
  test::TempDir dir;
  const double limit = 1e6;  // N·m/s: 1000 N·m per 1 ms sample
  const Scenario sc = plc_with(dir, "", {"dobapc.t_hat_rate_limit_nm_per_s=1e6"});
  const RunOutput out = run_scenario(sc, "dobapc");
  ASSERT_TRUE(out.result.complete) << out.result.error;
  const Trajectory& tr = out.result.trajectory;
  const std::size_t that = tr.column("t_hat_nm");
  double largest = 0.0;
  // Rows are the samples (output period = Ts), each logging the memory T̂_k of its sample.
  for (std::size_t r = 1; r + 1 < tr.rows(); ++r) largest = std::max(largest, std::abs(tr.at(r, that) - tr.at(r - 1, that)));
  EXPECT_LE(largest, limit * kTs * (1.0 + 1e-9));
  EXPECT_GE(largest, limit * kTs * (1.0 - 1e-6));  // the limit is reached: the paper's T̂ moves faster
  // Without the limit T̂ moves more than the limit allows in some sample.
  const RunOutput free = run_scenario(load_scenario(plc_scenario()), "dobapc");
  const Trajectory& tf = free.result.trajectory;
  double free_largest = 0.0;
  for (std::size_t r = 1; r + 1 < tf.rows(); ++r) free_largest = std::max(free_largest, std::abs(tf.at(r, that) - tf.at(r - 1, that)));
  EXPECT_GT(free_largest, 2.0 * limit * kTs);
}

// max |T̂(t) − T̂(t_from)| over t_from ≤ t ≤ t_to.
double torque_estimate_excursion(const RunOutput& out, double t_from, double t_to) {
  const Trajectory& tr = out.result.trajectory;
  const std::size_t t_col = tr.column("t_s"), that = tr.column("t_hat_nm");
  double start = std::numeric_limits<double>::quiet_NaN(), worst = 0.0;
  for (std::size_t r = 0; r < tr.rows(); ++r) {
    const double t = tr.at(r, t_col);
    if (t < t_from - 1e-9 || t > t_to + 1e-9) continue;
    if (std::isnan(start)) start = tr.at(r, that);
    worst = std::max(worst, std::abs(tr.at(r, that) - start));
  }
  return worst;
}

TEST(DobapcRateLimit, AStuckP1MovesTheTorqueEstimateLessWithTheNetWhichFreezesIt) {
  // A stuck p1 makes the observer read a constant load (T̂ − T = 2AL·(p1_stuck − p1), test_faults):
  // T̂ wanders as the true p1 does. The net trips 50 samples after the onset and freezes T̂ there.
  test::TempDir dir;
  const RunOutput free = run_scenario(plc_with(dir, kStuckP1), "dobapc");
  const RunOutput net = run_scenario(plc_with(dir, std::string("[safety]\nenabled = true\n") + kStuckP1), "dobapc");
  ASSERT_TRUE(free.result.complete && net.result.complete);
  const double e_free = torque_estimate_excursion(free, 2.0, 10.0), e_net = torque_estimate_excursion(net, 2.0, 10.0);
  EXPECT_LT(e_net, 0.5 * e_free) << e_net << " vs " << e_free;
  EXPECT_EQ(torque_estimate_excursion(net, 2.050, 10.0), 0.0);  // frozen from the trip on
}

TEST(DobapcRateLimit, AWrongP1MovesTheTorqueEstimateAtMostAtTheLimit) {
  // A +5 MPa bias on p1 shifts the observer's load by 2AL·5 MPa ≈ 1.4e7 N·m within a few
  // observer time constants (1/α = 0.5 ms); with the limit 1e7 N·m/s T̂ moves at most
  // 1e7·(t − 2 s), exactly, sample by sample.
  test::TempDir dir;
  const std::string bias = "[[fault]]\nkind = \"bias\"\ntarget = \"p1\"\nstart_s = 2.0\noffset_pa = 5e6\n";
  const RunOutput free = run_scenario(plc_with(dir, bias), "dobapc");
  const RunOutput limited = run_scenario(plc_with(dir, bias, {"dobapc.t_hat_rate_limit_nm_per_s=1e7"}), "dobapc");
  ASSERT_TRUE(free.result.complete && limited.result.complete);
  const double window_s = 0.1;
  const double e_free = torque_estimate_excursion(free, 2.0, 2.0 + window_s);
  const double e_limited = torque_estimate_excursion(limited, 2.0, 2.0 + window_s);
  EXPECT_LE(e_limited, 1e7 * window_s * (1.0 + 1e-9));
  EXPECT_GT(e_free, 2.0 * 1e7 * window_s) << e_free;
}

TEST(SafetyInput, BadSafetyKeysAreErrorsNamingTheKey) {
  test::TempDir dir;
  auto error_of = [&](const std::string& extra, std::vector<std::string> o = {}) {
    try {
      (void)plc_with(dir, extra, std::move(o));
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // A continuous run has no samples to check (paper.toml is continuous).
  std::string cont2;
  try {
    (void)load_scenario(dir.write("c.toml", test::read_text(test::paper_scenario()) + "\n[safety]\nenabled = true\n"));
  } catch (const ScenarioError& e) {
    cont2 = e.what();
  }
  EXPECT_NE(cont2.find("safety.enabled: expected false in continuous mode"), std::string::npos) << cont2;
  EXPECT_NE(cont2.find("c.toml:"), std::string::npos) << cont2;
  EXPECT_EQ(plc_with(dir, "[safety]\nenabled = true\n").sim.safety.fail_safe, FailSafe::zero);  // the default
  const std::string fs = error_of("[safety]\nfail_safe = \"stop\"\n");
  EXPECT_NE(fs.find("safety.fail_safe: expected one of hold, zero, got \"stop\""), std::string::npos) << fs;
  const std::string n = error_of("[safety]\nstuck_samples_p1 = -1\n");
  EXPECT_NE(n.find("safety.stuck_samples_p1: expected an integer in [0, 1000000000], got -1"), std::string::npos) << n;
  const std::string rate = error_of("[safety]\nmax_rate_x_mps = 0\n");
  EXPECT_NE(rate.find("safety.max_rate_x_mps: expected"), std::string::npos) << rate;
  const std::string unknown = error_of("[safety]\nstuck_samples = 3\n");
  EXPECT_NE(unknown.find("stuck_samples"), std::string::npos) << unknown;
  const std::string lim = error_of("", {"dobapc.t_hat_rate_limit_nm_per_s=-1"});
  EXPECT_NE(lim.find("dobapc.t_hat_rate_limit_nm_per_s: expected"), std::string::npos) << lim;
}

}  // namespace
}  // namespace cats
