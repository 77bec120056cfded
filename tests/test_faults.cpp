// Faults ([[fault]] tables, cats/sim/faults.hpp): each does exactly what it says on a known
// signal, onsets and ends land on the samples, the integrator stops at them, the runs stay
// deterministic, and bad tables are input errors.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/faults.hpp"
#include "support.hpp"

namespace cats {
namespace {

constexpr double kTs = 1e-3;

// paper.toml with the given [[fault]] tables (and overrides, e.g. sampled mode).
Scenario with_faults(const test::TempDir& dir, const std::string& faults, std::vector<std::string> overrides = {}) {
  const std::string text = test::read_text(test::paper_scenario()) + "\n" + faults;
  return load_scenario(dir.write("faulty.toml", text), overrides);
}

const std::vector<std::string> kSampled = {"control.mode=\"sampled\"", "control.sample_period_s=1e-3"};

Fault fault(FaultKind kind, FaultTarget target, double start_s, double end_s, double value = 0.0) {
  Fault f;
  f.kind = kind;
  f.target = target;
  f.start_s = start_s;
  f.end_s = end_s;
  f.value = value;
  return f;
}

// Drives a FaultRuntime the way simulate() does in sampled mode, on the known signal
// x(t_k) = 1 + k (m), v = 2k, p1 = 1e6 + k, p2 = 5e5: returns what the controller sees at each
// sample, and the command the valve receives for the held command u_k = 0.1·k.
struct SampledTrace {
  std::vector<Measurement> seen;
  std::vector<double> received;
  std::vector<std::uint64_t> mask;
};

SampledTrace drive_sampled(std::vector<Fault> faults, std::size_t samples, std::uint64_t seed = 7) {
  test::TempDir dir;
  const Scenario sc = load_scenario(test::paper_scenario());
  const auto plant = make_plant(sc);
  const auto ctrl = make_controller(sc, "pid");
  const ClosedLoop loop(*plant, *ctrl, sc.reference_m, sc.sim.command_limit_v);
  std::vector<double> z(loop.size());
  loop.initial_state(z);
  FaultRuntime rt(std::move(faults), seed, kTs);
  SampledTrace out;
  for (std::size_t k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * kTs;
    double held = 0.1 * static_cast<double>(k);
    rt.begin_instant(t, 1e-12, loop, z, &held);
    Measurement y{t, 1.0 + static_cast<double>(k), 2.0 * static_cast<double>(k), 1e6 + static_cast<double>(k), 5e5};
    rt.sense_sample(t, y, true, true);
    rt.end_sample();
    out.seen.push_back(y);
    out.received.push_back(rt.received(held));
    out.mask.push_back(rt.active_mask());
  }
  return out;
}

TEST(SensorFaults, SampledOnsetAndEndLandOnTheSampleAndStuckHoldsTheOnsetSampleExactly) {
  // Stuck x over [10 ms, 20 ms): samples 10..19 read x(t_10) = 11 exactly; 9 and 20 are true.
  const SampledTrace tr = drive_sampled({fault(FaultKind::stuck, FaultTarget::x, 10 * kTs, 20 * kTs)}, 30);
  for (std::size_t k = 0; k < 30; ++k) {
    const double truth = 1.0 + static_cast<double>(k);
    EXPECT_EQ(tr.seen[k].x_m, k >= 10 && k < 20 ? 11.0 : truth) << "sample " << k;
    EXPECT_EQ(tr.mask[k], k >= 10 && k < 20 ? 1U : 0U) << "sample " << k;
    EXPECT_EQ(tr.seen[k].v_mps, 2.0 * static_cast<double>(k));  // other channels untouched
  }
}

TEST(SensorFaults, BiasGainAndDriftAreExact) {
  const SampledTrace tr = drive_sampled({fault(FaultKind::bias, FaultTarget::p1, 5 * kTs, 1.0, 2.5e5),
                                         fault(FaultKind::gain, FaultTarget::v, 5 * kTs, 1.0, 0.5),
                                         fault(FaultKind::drift, FaultTarget::x, 5 * kTs, 1.0, 3.0)},
                                        40);
  for (std::size_t k = 0; k < 40; ++k) {
    const double kd = static_cast<double>(k);
    const bool on = k >= 5;
    EXPECT_EQ(tr.seen[k].p1_pa, (1e6 + kd) + (on ? 2.5e5 : 0.0));
    EXPECT_EQ(tr.seen[k].v_mps, on ? 0.5 * 2.0 * kd : 2.0 * kd);
    const double t = kd * kTs;
    // drift: the added error is rate·(t − start), slope 3 m/s exactly (to round-off of t).
    EXPECT_NEAR(tr.seen[k].x_m - (1.0 + kd), on ? 3.0 * (t - 5 * kTs) : 0.0, 1e-14);
  }
  // The slope between two samples far apart is the rate.
  const double slope = ((tr.seen[35].x_m - 36.0) - (tr.seen[15].x_m - 16.0)) / (20 * kTs);
  EXPECT_NEAR(slope, 3.0, 1e-9);
}

TEST(SensorFaults, OverlappingFaultsApplyInFileOrder) {
  // gain ×2 then bias +1: 2·x + 1; the other order: 2·(x + 1).
  const SampledTrace a = drive_sampled(
      {fault(FaultKind::gain, FaultTarget::x, 0.0, 1.0, 2.0), fault(FaultKind::bias, FaultTarget::x, 0.0, 1.0, 1.0)}, 5);
  const SampledTrace b = drive_sampled(
      {fault(FaultKind::bias, FaultTarget::x, 0.0, 1.0, 1.0), fault(FaultKind::gain, FaultTarget::x, 0.0, 1.0, 2.0)}, 5);
  for (std::size_t k = 0; k < 5; ++k) {
    const double x = 1.0 + static_cast<double>(k);
    EXPECT_EQ(a.seen[k].x_m, 2.0 * x + 1.0);
    EXPECT_EQ(b.seen[k].x_m, 2.0 * (x + 1.0));
    EXPECT_EQ(a.mask[k], 3U);
  }
}

TEST(SensorFaults, DropoutLosesSamplesWithItsProbabilityAndHoldsOrZeroes) {
  // 20,000 samples at p = 0.3: the count of lost samples is Binomial(n, p); at a fixed seed it
  // lies within 5 standard deviations of n·p (a bound a correct generator misses with 6e-7).
  const std::size_t n = 20000;
  Fault hold = fault(FaultKind::dropout, FaultTarget::p1, 0.0, 1e9);
  hold.probability = 0.3;
  Fault zero = hold;
  zero.target = FaultTarget::p2;
  zero.hold_last = false;
  const SampledTrace tr = drive_sampled({hold, zero}, n);
  std::size_t lost_hold = 0, lost_zero = 0;
  for (std::size_t k = 1; k < n; ++k) {
    const double p1 = 1e6 + static_cast<double>(k);
    if (tr.seen[k].p1_pa != p1) {
      ++lost_hold;
      EXPECT_EQ(tr.seen[k].p1_pa, tr.seen[k - 1].p1_pa) << "hold-last holds the previous delivered value";
    }
    if (tr.seen[k].p2_pa != 5e5) {
      ++lost_zero;
      EXPECT_EQ(tr.seen[k].p2_pa, 0.0);
    }
  }
  const double mean = 0.3 * static_cast<double>(n - 1);
  const double sd = std::sqrt(static_cast<double>(n - 1) * 0.3 * 0.7);
  EXPECT_LT(std::abs(static_cast<double>(lost_hold) - mean), 5.0 * sd) << lost_hold;
  EXPECT_LT(std::abs(static_cast<double>(lost_zero) - mean), 5.0 * sd) << lost_zero;
  // The two faults draw from their own streams (fault index in the key): not the same samples.
  std::size_t both = 0;
  for (std::size_t k = 1; k < n; ++k) both += (tr.seen[k].p1_pa != 1e6 + static_cast<double>(k)) && tr.seen[k].p2_pa == 0.0;
  EXPECT_LT(std::abs(static_cast<double>(both) - 0.09 * static_cast<double>(n - 1)), 5.0 * std::sqrt(0.09 * 0.91 * (n - 1)));
}

TEST(SensorFaults, NoiseBurstHasItsSigmaAndSpikesTheirRate) {
  const std::size_t n = 20000;
  Fault noise = fault(FaultKind::noise_burst, FaultTarget::x, 0.0, 1e9, 0.01);
  Fault spikes = fault(FaultKind::spikes, FaultTarget::p1, 0.0, 1e9, 1e5);
  spikes.rate_hz = 50.0;  // per-sample probability 1 − e^(−0.05)
  const SampledTrace tr = drive_sampled({noise, spikes}, n);
  double sum = 0.0, sum_sq = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double d = tr.seen[k].x_m - (1.0 + static_cast<double>(k));
    sum += d;
    sum_sq += d * d;
    const double s = tr.seen[k].p1_pa - (1e6 + static_cast<double>(k));
    if (s != 0.0) {
      ++count;
      EXPECT_EQ(std::abs(s), 1e5);
    }
  }
  const double sigma = std::sqrt(sum_sq / n);
  EXPECT_NEAR(sigma, 0.01, 0.01 * 5.0 / std::sqrt(2.0 * n));  // σ̂ has sd σ/√(2n)
  EXPECT_NEAR(sum / n, 0.0, 0.01 * 5.0 / std::sqrt(static_cast<double>(n)));
  const double p = -std::expm1(-0.05);
  EXPECT_LT(std::abs(static_cast<double>(count) - p * n), 5.0 * std::sqrt(n * p * (1 - p))) << count;
}

TEST(ValveFaults, EachTransformsTheReceivedCommandExactly) {
  // Held command u_k = 0.1·k; faults over [5, 10) samples, one at a time.
  auto received = [](Fault f, std::size_t k) { return drive_sampled({f}, 15).received[k]; };
  for (std::size_t k : {4U, 5U, 9U, 10U}) {
    const double u = 0.1 * static_cast<double>(k);
    const bool on = k >= 5 && k < 10;
    EXPECT_EQ(received(fault(FaultKind::stuck_spool, FaultTarget::valve, 5 * kTs, 10 * kTs), k), on ? 0.1 * 5 : u);
    EXPECT_EQ(received(fault(FaultKind::null_shift, FaultTarget::valve, 5 * kTs, 10 * kTs, 0.25), k), on ? u + 0.25 : u);
    EXPECT_EQ(received(fault(FaultKind::gain_loss, FaultTarget::valve, 5 * kTs, 10 * kTs, 0.5), k), on ? 0.5 * u : u);
    EXPECT_EQ(received(fault(FaultKind::broken_wire, FaultTarget::valve, 5 * kTs, 10 * kTs, -1.5), k), on ? -1.5 : u);
    EXPECT_EQ(received(fault(FaultKind::dead_zone, FaultTarget::valve, 5 * kTs, 10 * kTs, 0.65), k),
              on ? std::max(u - 0.65, 0.0) : u);
  }
}

TEST(Faults, CounterBasedDrawsDependOnTheirKeyOnly) {
  EXPECT_EQ(fault_uniform(1, 2, 3, 0), fault_uniform(1, 2, 3, 0));
  EXPECT_NE(fault_uniform(1, 2, 3, 0), fault_uniform(2, 2, 3, 0));
  EXPECT_NE(fault_uniform(1, 2, 3, 0), fault_uniform(1, 3, 3, 0));
  EXPECT_NE(fault_uniform(1, 2, 3, 0), fault_uniform(1, 2, 4, 0));
}

TEST(FaultRuns, ContinuousBrokenWireAndStuckSpoolReachThePlantAtTheirInstants) {
  test::TempDir dir;
  const Scenario sc = with_faults(dir, R"([[fault]]
kind = "broken_wire"
start_s = 1.0005
duration_s = 0.5
fail_safe_v = 0.5
[[fault]]
kind = "stuck_spool"
start_s = 3.0
)");
  const RunOutput run = run_scenario(sc, "pid");
  ASSERT_TRUE(run.result.complete) << run.result.error;
  const Trajectory& tr = run.result.trajectory;
  const std::size_t t_col = tr.column("t_s"), u_col = tr.column("u_v"), f_col = tr.column("faults_active");
  double stuck_u = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t r = 0; r < tr.rows(); ++r) {
    const double t = tr.at(r, t_col);
    const double mask = tr.at(r, f_col);
    if (t >= 1.0005 - 1e-12 && t < 1.5005 - 1e-12) {
      EXPECT_EQ(tr.at(r, u_col), 0.5) << t;
      EXPECT_EQ(mask, 1.0) << t;
    } else if (t >= 3.0) {
      if (std::isnan(stuck_u)) stuck_u = tr.at(r, u_col);
      EXPECT_EQ(tr.at(r, u_col), stuck_u) << t;
      EXPECT_EQ(mask, 2.0) << t;
    } else {
      EXPECT_EQ(mask, 0.0) << t;
    }
  }
  // The spool stuck where the command was just before: continuous, so the row before t = 3 s is close.
  EXPECT_LE(std::abs(stuck_u - tr.at(2999, u_col)), 2.0 * std::abs(tr.at(2999, u_col) - tr.at(2998, u_col)));
  EXPECT_GT(metric(run.metrics, "fault0_max_abs_error_m"), metric(run.metrics, "max_abs_error_after_0p3s_m") * 0.0);
  EXPECT_TRUE(std::isfinite(metric(run.metrics, "fault0_recovery_s")) || std::isnan(metric(run.metrics, "fault0_recovery_s")));
}

TEST(FaultRuns, SampledBrokenWireHoldsTheFailSafeCommandFromItsSample) {
  test::TempDir dir;
  const Scenario sc = with_faults(dir, R"([[fault]]
kind = "broken_wire"
start_s = 2.0
end_s = 2.1
)",
                                  kSampled);
  const RunOutput run = run_scenario(sc, "dobapc");
  ASSERT_TRUE(run.result.complete) << run.result.error;
  const Trajectory& tr = run.result.trajectory;
  const std::size_t t_col = tr.column("t_s"), u_col = tr.column("u_v");
  std::size_t zeros = 0;
  for (std::size_t r = 0; r < tr.rows(); ++r) {
    const double t = tr.at(r, t_col);
    if (t >= 2.0 - 1e-9 && t < 2.1 - 1e-9) {
      EXPECT_EQ(tr.at(r, u_col), 0.0) << t;
      ++zeros;
    }
  }
  EXPECT_EQ(zeros, 100U);
  EXPECT_NE(tr.at(2100, u_col), 0.0);  // the wire is back at 2.1 s
}

TEST(FaultRuns, TwoRunsAreBitIdenticalAndFaultFreeRunsHaveNoFaultColumn) {
  test::TempDir dir;
  const std::string faults = R"([[fault]]
kind = "noise_burst"
target = "x"
start_s = 1.0
duration_s = 1.0
sigma_m = 1e-5
[[fault]]
kind = "dropout"
target = "p1"
start_s = 0.5
probability = 0.2
hold = "zero"
)";
  const RunOutput a = run_scenario(with_faults(dir, faults, kSampled), "dobapc");
  const RunOutput b = run_scenario(with_faults(dir, faults, kSampled), "dobapc");
  ASSERT_TRUE(a.result.complete) << a.result.error;
  EXPECT_EQ(a.result.trajectory.values, b.result.trajectory.values);
  const RunOutput clean = run_scenario(load_scenario(test::paper_scenario(), kSampled), "dobapc");
  EXPECT_FALSE(clean.result.trajectory.has_column("faults_active"));
  EXPECT_NE(a.result.trajectory.values.size(), clean.result.trajectory.values.size());
  // Before the first onset the faulty run is the clean one, row for row.
  const std::size_t ca = a.result.trajectory.columns.size(), cc = clean.result.trajectory.columns.size();
  for (std::size_t r = 0; r < 500; ++r) {
    for (std::size_t c = 0; c < cc; ++c) ASSERT_EQ(a.result.trajectory.values[r * ca + c], clean.result.trajectory.values[r * cc + c]);
  }
}

TEST(FaultRuns, AStuckPressureSensorMovesDobapcsTorqueEstimateAsTheObserverPredicts) {
  // dobapc's observer, eq. (9) (src/control/dobapc.cpp, terms_with_acceleration):
  //   dx̂2/dt = a·(x3_meas − P2) − (L/J)·T̂ − (x2/J)·B̂ + α·x̃2,   x̃2 = x2 − x̂2,   a = 2AL²/J,
  // and the plant, eq. (7): dx2/dt = a·(x3 − P2) − (L/J)·T − (x2/J)·B.
  // With x̃2 at rest (the observer converged, dx̃2/dt = 0) and B̂ ≈ B, subtracting gives
  //   (L/J)·(T̂ − T) = a·(x3_meas − x3)   ⇒   T̂ − T = 2AL·(x3_meas − x3).
  // The adaptation eq. (11), dT̂/dt = −β1·(L/J)·x̃2 + γ1, drives T̂ to that point: a p1 sensor
  // stuck below the true pressure pulls T̂ below the true torque, and above it pushes T̂ above.
  test::TempDir dir;
  const Scenario sc = with_faults(dir, R"([[fault]]
kind = "stuck"
target = "p1"
start_s = 2.0
)");
  const RunOutput faulty = run_scenario(sc, "dobapc");
  const Trajectory& tr = faulty.result.trajectory;
  const std::size_t t_col = tr.column("t_s"), p_col = tr.column("p1_pa"), that_col = tr.column("t_hat_nm"),
                    load_col = tr.column("load_torque_nm");
  const double p1_stuck = tr.at(2000, p_col);  // the true p1 at onset is what the sensor holds
  const double two_al = 2.0 * sc.reduced.piston_area_m2 * sc.reduced.lever_arm_m;
  std::size_t checked = 0, agree = 0;
  for (std::size_t r = 2000; r < tr.rows(); ++r) {
    if (!(tr.at(r, t_col) <= tr.at(tr.rows() - 1, t_col))) break;
    const double predicted = two_al * (p1_stuck - tr.at(r, p_col));  // T̂ − T
    if (std::abs(predicted) < 0.2 * std::abs(tr.at(r, load_col)) + 1e4) continue;  // only where the offset is large
    ++checked;
    agree += (tr.at(r, that_col) - tr.at(r, load_col)) * predicted > 0.0;
  }
  ASSERT_GT(checked, 100U);
  EXPECT_GT(static_cast<double>(agree), 0.95 * static_cast<double>(checked)) << agree << " of " << checked;
}

TEST(FaultInput, BadTablesAreErrorsWithFileLineKeyExpectedAndGot) {
  test::TempDir dir;
  auto error_of = [&](const std::string& faults, std::vector<std::string> o = {}) {
    try {
      (void)with_faults(dir, faults, std::move(o));
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string unknown_kind = error_of("[[fault]]\nkind = \"melted\"\ntarget = \"x\"\n");
  EXPECT_NE(unknown_kind.find("faulty.toml:"), std::string::npos) << unknown_kind;
  EXPECT_NE(unknown_kind.find("fault[0].kind"), std::string::npos) << unknown_kind;
  EXPECT_NE(unknown_kind.find("\"melted\""), std::string::npos) << unknown_kind;
  const std::string bad_target = error_of("[[fault]]\nkind = \"bias\"\ntarget = \"torque\"\noffset_m = 1\n");
  EXPECT_NE(bad_target.find("fault[0].target"), std::string::npos) << bad_target;
  const std::string end = error_of("[[fault]]\nkind = \"stuck\"\ntarget = \"x\"\nstart_s = 2\nend_s = 1\n");
  EXPECT_NE(end.find("fault[0].end_s: expected more than start_s = 2 s, got 1 s"), std::string::npos) << end;
  const std::string range = error_of("[[fault]]\nkind = \"dropout\"\ntarget = \"x\"\nprobability = 1.5\n", kSampled);
  EXPECT_NE(range.find("fault[0].probability: expected"), std::string::npos) << range;
  EXPECT_NE(range.find("got 1.5"), std::string::npos) << range;
  const std::string mode = error_of("[[fault]]\nkind = \"dropout\"\ntarget = \"x\"\nprobability = 0.5\n");
  EXPECT_NE(mode.find("needs control.mode = \"sampled\""), std::string::npos) << mode;
  const std::string missing = error_of("[[fault]]\nkind = \"bias\"\ntarget = \"p1\"\n");
  EXPECT_NE(missing.find("fault[0].offset_pa: missing"), std::string::npos) << missing;
  const std::string unknown_key = error_of("[[fault]]\nkind = \"stuck\"\ntarget = \"x\"\noffset_m = 1\n");
  EXPECT_NE(unknown_key.find("unknown key 'offset_m'"), std::string::npos) << unknown_key;
  const std::string valve_target = error_of("[[fault]]\nkind = \"broken_wire\"\ntarget = \"x\"\n");
  EXPECT_NE(valve_target.find("fault[0].target"), std::string::npos) << valve_target;
  const std::string both = error_of("[[fault]]\nkind = \"stuck\"\ntarget = \"x\"\nend_s = 2\nduration_s = 1\n");
  EXPECT_NE(both.find("not both"), std::string::npos) << both;
  std::string table;
  try {
    (void)load_scenario(dir.write("top.toml", "fault = 3\n" + test::read_text(test::paper_scenario())));
  } catch (const ScenarioError& e) {
    table = e.what();
  }
  EXPECT_NE(table.find("top.toml:1: fault: expected [[fault]] tables, got 3"), std::string::npos) << table;
}

TEST(FaultInput, TheCliExitsWith2AndWritesNothing) {
  test::TempDir dir;
  const std::string text = test::read_text(test::paper_scenario()) + "\n[[fault]]\nkind = \"stuck\"\ntarget = \"q\"\n";
  const auto file = dir.write("bad.toml", text);
  const std::string cmd = std::string(CATS_CLI) + " run " + file.string() + " --out " + (dir / "out").string() + " >/dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "trajectory.csv"));
}

}  // namespace
}  // namespace cats
