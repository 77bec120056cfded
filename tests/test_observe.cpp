// cats observe (docs/observe.md): a log replayed through a controller in shadow, and the paper's
// observer as a virtual torque sensor.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>

#include "cats/io/register_map.hpp"
#include "cats/io/results.hpp"
#include "cats/observe.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "support.hpp"

namespace cats {
namespace {

using test::TempDir;

// The shortest text that reads back to v.
std::string shortest(double v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

// The paper's test sampled at 1 ms with ideal sensors: what the log of a machine running
// `controller` looks like (one row per sample, the sensors as the controller read them).
Scenario sampled_paper(double duration_s) {
  return load_scenario(test::paper_scenario(),
                       std::vector<std::string>{
                           "control.mode=\"sampled\"", "control.sample_period_s=1e-3", "scenario.output_period_s=1e-3",
                           "scenario.duration_s=" + shortest(duration_s), "dobapc.discretisation=\"zoh\""});
}

struct Replay {
  ConditionedLog log;
  Trajectory rows;
  ObserveStats stats;
};

Replay observe_file(const Scenario& sc, const std::filesystem::path& file, const std::string& controller) {
  Replay r;
  r.log = condition_log(read_machine_log(file));
  ShadowRunner runner(sc, controller, r.log.period_s, r.log.velocity_derived, !r.log.load_torque_nm.empty());
  TrajectoryRecorder rec;
  r.stats = observe_log(r.log, runner, rec);
  r.rows = std::move(rec.trajectory());
  return r;
}

Trajectory closed_loop(const Scenario& sc, const std::string& controller, const std::filesystem::path& csv) {
  RunOutput out = run_scenario(sc, controller);
  EXPECT_TRUE(out.result.complete) << out.result.error;
  write_trajectory_csv(csv, out.result.trajectory);
  return out.result.trajectory;
}

TEST(Observe, DobapcLogGivesTheClosedLoopsEstimatesAndCommand) {
  TempDir dir;
  const Scenario sc = sampled_paper(2.0);
  const Trajectory run = closed_loop(sc, "dobapc", dir / "log.csv");
  const Replay r = observe_file(sc, dir / "log.csv", "dobapc");
  EXPECT_EQ(r.log.period_s, 1e-3);
  EXPECT_EQ(r.log.resampled_count, 0u);
  ASSERT_EQ(r.rows.rows(), run.rows());
  const std::array<std::pair<const char*, const char*>, 4> same = {{{"shadow_t_hat_nm", "t_hat_nm"},
                                                                    {"shadow_b_hat_n_m_s", "b_hat_n_m_s"},
                                                                    {"shadow_v_hat_mps", "v_hat_mps"},
                                                                    {"u_shadow_v", "u_v"}}};
  for (const auto& [mine, theirs] : same) {
    const std::vector<double> a = r.rows.column_values(mine), b = run.column_values(theirs);
    double scale = 0.0;
    for (double v : b) scale = std::max(scale, std::abs(v));
    for (std::size_t k = 0; k < a.size(); ++k) {
      // The log holds the shortest text of every double, which reads back to the same bits, and
      // the replay makes the same calls in the same order: equal to rounding (in fact to the bit).
      ASSERT_NEAR(a[k], b[k], 1e-12 * scale) << mine << " at row " << k;
    }
  }
  EXPECT_EQ(r.stats.max_abs_u_difference_v, 0.0);
}

TEST(Observe, VirtualTorqueSensorTracksAPidRunWithinTheDerivedBound) {
  TempDir dir;
  const Scenario sc = sampled_paper(4.0);
  const Trajectory run = closed_loop(sc, "pid", dir / "log.csv");
  const Replay r = observe_file(sc, dir / "log.csv", "dobapc");
  const std::vector<double> t_hat = r.rows.column_values("observer_t_hat_nm");
  const std::vector<double> b_hat = r.rows.column_values("observer_b_hat_n_m_s");
  const std::vector<double> torque = run.column_values("load_torque_nm");
  const std::vector<double> v = run.column_values("v_mps"), p1 = run.column_values("p1_pa");
  // The bound of include/cats/observe.hpp, written out again from the gains.
  const auto& m = sc.params<DobapcParams>("dobapc").model;
  const double ts = 1e-3, alpha = sc.params<DobapcParams>("dobapc").alpha;
  const double k = m.lever_arm_m / m.inertia_kg_m2,
               a = 2.0 * m.piston_area_m2 * m.lever_arm_m * m.lever_arm_m / m.inertia_kg_m2;
  const double c = std::exp(-alpha * ts), phi = (1.0 - c) / alpha;
  const double beta1 = alpha * (1.0 - c) / (4.0 * k * k * ts);
  const std::size_t first = 300;  // 0.3 s: the transient ∝ k·z0^k, z0 = (1 + c)/2 ≈ 0.57, is gone
  double max_dt = 0.0, max_w = 0.0, max_err = 0.0, rms_load = 0.0;
  std::vector<double> w(torque.size(), 0.0);
  for (std::size_t i = 0; i + 1 < torque.size(); ++i) {
    w[i] = v[i + 1] - v[i] -
           ts * (a * (p1[i] - m.passive_pressure_pa) - k * torque[i] - v[i] * b_hat[i] / m.inertia_kg_m2);
    if (i >= first) {
      max_dt = std::max(max_dt, std::abs(torque[i + 1] - torque[i]));
      max_w = std::max(max_w, std::abs(w[i]));
    }
  }
  const double bound = 4.0 / (1.0 - c) * max_dt + max_w / (ts * k);
  for (std::size_t i = first; i < torque.size(); ++i) {
    max_err = std::max(max_err, std::abs(t_hat[i] - torque[i]));
    rms_load += torque[i] * torque[i];
  }
  rms_load = std::sqrt(rms_load / static_cast<double>(torque.size() - first));
  EXPECT_LE(max_err, bound);
  EXPECT_NEAR(r.stats.torque_error_bound_nm, bound, 1e-9 * bound);
  EXPECT_EQ(r.stats.max_abs_torque_error_nm, max_err);  // the same samples: from 0.3 s on
  // A bound worth having: a few per cent of the load at most.
  EXPECT_LT(bound, 0.05 * rms_load) << "bound " << bound << " N·m, rms load " << rms_load << " N·m";
  // And the error is the one of the linear recursion the bound comes from (to rounding), from the
  // observer's start x̂2 = v, T̂ = 0, B̂ = 0.
  double e1 = 0.0, e2 = torque[0];
  double max_dev = 0.0;
  for (std::size_t i = 0; i + 1 < torque.size(); ++i) {
    const double n1 = c * e1 - ts * k * e2 + w[i];
    const double n2 = e2 + beta1 * k * phi * e1 + (torque[i + 1] - torque[i]);
    e1 = n1;
    e2 = n2;
    max_dev = std::max(max_dev, std::abs(e2 - (torque[i + 1] - t_hat[i + 1])));
  }
  EXPECT_LT(max_dev, 1e-6 * rms_load);
  // The shadow dobapc's own T̂ is not a torque estimate here: its adaptation integrates the PID's
  // sliding surface (γ1 of eq. 21), which no loop of ours drives to 0.
  EXPECT_GT(r.stats.max_abs_shadow_torque_error_nm, 10.0 * max_err);
}

// Row i of a regular log at 1 ms (t, x, v, p1, p2, u, load).
std::string row_at(int i) {
  return shortest(i * 1e-3) + "," + shortest(1e-5 * i) + ",0.01," + shortest(1e6 + 1e4 * i) + ",5e5," +
         shortest(0.1 * i) + ",1e6";
}

// Eleven such rows, row i changed by edit (cleared: dropped).
std::string log_text(const std::function<void(int, std::string&)>& edit = {}) {
  std::string text = "t_s,x_m,v_mps,p1_pa,p2_pa,u_v,load_torque_nm\n";
  for (int i = 0; i <= 10; ++i) {
    std::string row = row_at(i);
    if (edit) edit(i, row);
    if (!row.empty()) text += row + "\n";
  }
  return text;
}

std::string error_of(const std::filesystem::path& file) {
  try {
    (void)condition_log(read_machine_log(file));
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(ObserveLog, AGapIsInterpolatedUpToTheLimitAndRejectedBeyond) {
  TempDir dir;
  // Rows 4–6 missing: instants interpolated, u held from row 3.
  const auto short_gap = dir.write("short.csv", log_text([](int i, std::string& row) {
                                     if (i >= 4 && i <= 6) row.clear();
                                   }));
  const ConditionedLog log = condition_log(read_machine_log(short_gap));
  ASSERT_EQ(log.samples.size(), 11u);
  EXPECT_EQ(log.resampled_count, 3u);
  EXPECT_EQ(log.resampled[5], 1);
  EXPECT_NEAR(log.samples[5].y.p1_pa, 1e6 + 5e4, 1e-6);
  EXPECT_NEAR(log.samples[5].y.x_m, 5e-5, 1e-15);
  EXPECT_DOUBLE_EQ(log.samples[5].u_v, 0.3);
  // Row 8 goes to t = 0.030: a gap of 23 periods.
  const auto long_gap = dir.write("long.csv", log_text([](int i, std::string& row) {
                                    if (i == 8) row = "0.030,0,0,1e6,5e5,0,1e6";
                                    if (i > 8) row.clear();
                                  }));
  const std::string e = error_of(long_gap);
  EXPECT_NE(e.find("long.csv:10: a gap of"), std::string::npos) << e;
  EXPECT_NE(e.find("after line 9"), std::string::npos) << e;
}

TEST(ObserveLog, ARepeatedRowIsDroppedAndAConflictingOneRejected) {
  TempDir dir;
  std::string text = log_text();
  const std::string row3 = row_at(3) + "\n";
  std::string dup = text;
  dup.insert(dup.find(row3) + row3.size(), row3);
  const ConditionedLog log = condition_log(read_machine_log(dir.write("dup.csv", dup)));
  EXPECT_EQ(log.samples.size(), 11u);
  EXPECT_EQ(log.duplicates_dropped, 1u);
  ASSERT_EQ(log.warnings.size(), 1u);
  EXPECT_NE(log.warnings[0].find("dup.csv:6: repeats line 5"), std::string::npos) << log.warnings[0];
  std::string conflict = text;
  conflict.insert(conflict.find(row3) + row3.size(), "0.003,0,0,1e6,5e5,0,1e6\n");
  const std::string e = error_of(dir.write("conflict.csv", conflict));
  EXPECT_NE(e.find("conflict.csv:6: time 0.003 repeats line 5 with different values"), std::string::npos) << e;
  const std::string back = error_of(dir.write("back.csv", log_text([](int i, std::string& row) {
                                                if (i == 6) row = "0.001,0,0,1e6,5e5,0,1e6";
                                              })));
  EXPECT_NE(back.find("back.csv:8: column 't_s': time 0.001 goes back from 0.005 at line 7"), std::string::npos)
      << back;
}

TEST(ObserveLog, AMissingValueDropsTheRowAndATextCellIsAnError) {
  TempDir dir;
  const auto nan = dir.write("nan.csv", log_text([](int i, std::string& row) {
                               if (i == 4) row = "0.004,4e-5,NaN,1.04e6,5e5,0.4,1e6";
                             }));
  const ConditionedLog log = condition_log(read_machine_log(nan));
  EXPECT_EQ(log.missing_dropped, 1u);
  EXPECT_EQ(log.resampled_count, 1u);
  EXPECT_EQ(log.resampled[4], 1);
  EXPECT_NEAR(log.samples[4].y.v_mps, 1e-2, 1e-15);
  ASSERT_EQ(log.warnings.size(), 1u);
  EXPECT_NE(log.warnings[0].find("nan.csv:6: a missing value"), std::string::npos) << log.warnings[0];
  const std::string e = error_of(dir.write("text.csv", log_text([](int i, std::string& row) {
                                             if (i == 2) row = "0.002,2e-5,0.01,oops,5e5,0.2,1e6";
                                           })));
  EXPECT_NE(e.find("text.csv:4: column 'p1_pa': expected a finite number, got 'oops'"), std::string::npos) << e;
  const std::string t = error_of(dir.write("t.csv", log_text([](int i, std::string& row) {
                                             if (i == 2) row = ",2e-5,0.01,1e6,5e5,0.2,1e6";
                                           })));
  EXPECT_NE(t.find("t.csv:4: column 't_s': expected a time"), std::string::npos) << t;
}

TEST(ObserveLog, IrregularTimesAreResampledOntoTheMedianPeriod) {
  TempDir dir;
  // Row 5 is 0.4 ms late: instant 5 is interpolated between rows 4 and 5 and the period stays 1 ms.
  const auto late = dir.write("late.csv", log_text([](int i, std::string& row) {
                                if (i == 5) row = "0.0054,5.4e-5,0.01,1.054e6,5e5,0.5,1e6";
                              }));
  const ConditionedLog log = condition_log(read_machine_log(late));
  EXPECT_EQ(log.period_s, 1e-3);
  EXPECT_EQ(log.resampled_count, 1u);
  EXPECT_NEAR(log.samples[5].t_s, 5e-3, 1e-15);
  EXPECT_NEAR(log.samples[5].y.p1_pa, 1.05e6, 1e-6);
  EXPECT_DOUBLE_EQ(log.samples[5].u_v, 0.4);
}

TEST(ObserveCli, WritesTheReplayAndRefusesABadLogWithExit2) {
  TempDir dir;
  const Scenario sc = sampled_paper(0.5);
  (void)closed_loop(sc, "pid", dir / "log.csv");
  const std::string cli = test::shell_quote(CATS_CLI);
  const std::string scenario = test::shell_quote(test::paper_scenario().string());
  const auto ok =
      test::run_shell(cli + " observe " + test::shell_quote((dir / "log.csv").string()) + " --scenario " + scenario +
                      " --controller adrc --no-figures --out " + test::shell_quote((dir / "out").string()));
  ASSERT_EQ(ok.status, 0) << ok.out;
  const nlohmann::json j = nlohmann::json::parse(test::read_text(dir / "out" / "observe.json"));
  EXPECT_EQ(j["samples"], 501);
  EXPECT_EQ(j["controller"], "adrc");
  EXPECT_NE(test::read_text(dir / "out" / "observe.csv").find("shadow_f_hat_mps3"), std::string::npos);
  const auto bad = dir.write("bad.csv", log_text([](int i, std::string& row) {
                               if (i == 6) row = "0.001,0,0,1e6,5e5,0,1e6";
                             }));
  const auto refused = test::run_shell(cli + " observe " + test::shell_quote(bad.string()) + " --scenario " + scenario +
                                       " --out " + test::shell_quote((dir / "bad").string()));
  EXPECT_EQ(refused.status, 2) << refused.out;
  EXPECT_NE(refused.out.find("bad.csv:8:"), std::string::npos) << refused.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad"));
}

std::filesystem::path shipped_map();

TEST(ShadowCli, RefusesAnotherHostWithoutAllowRemoteAndABadMapWithExit2) {
  TempDir dir;
  const std::string cli = test::shell_quote(CATS_CLI);
  const std::string scenario = test::shell_quote(test::paper_scenario().string());
  const std::string map = test::shell_quote(shipped_map().string());
  const auto remote =
      test::run_shell(cli + " shadow --scenario " + scenario + " --map " + map +
                      " --modbus 192.0.2.7:502 --duration-s 1 --out " + test::shell_quote((dir / "a").string()));
  EXPECT_EQ(remote.status, 2) << remote.out;
  EXPECT_NE(remote.out.find("192.0.2.7 is not on this machine (127.0.0.0/8)"), std::string::npos) << remote.out;
  const auto listen = test::run_shell(cli + " plc-sim --scenario " + scenario + " --map " + map +
                                      " --modbus-listen 0.0.0.0:1502 --out " + test::shell_quote((dir / "b").string()));
  EXPECT_EQ(listen.status, 2) << listen.out;
  const auto bad = dir.write("bad.toml", "[sensors]\nstart = 0\ncount = 4\n");
  const auto map_error =
      test::run_shell(cli + " shadow --scenario " + scenario + " --map " + test::shell_quote(bad.string()) +
                      " --duration-s 1 --out " + test::shell_quote((dir / "c").string()));
  EXPECT_EQ(map_error.status, 2) << map_error.out;
  EXPECT_NE(map_error.out.find("bad.toml:1: [sensors.fields]: missing (expected a table)"), std::string::npos)
      << map_error.out;
  for (const char* leaf : {"a", "b", "c"}) EXPECT_FALSE(std::filesystem::exists(dir / leaf)) << leaf;
}

std::filesystem::path shipped_map() {
  return std::filesystem::path(CATS_SOURCE_DIR) / "scenarios" / "shadow" / "plc-map.toml";
}

TEST(RegisterMap, ShippedMapReadsAndValuesRoundTripToTheirResolution) {
  const RegisterMap map = load_register_map(shipped_map());
  EXPECT_EQ(map.sensor_table, RegisterTable::input);
  EXPECT_EQ(map.shadow.start, 100);
  ASSERT_NE(map.sensors.find("p1_pa"), nullptr);
  std::vector<std::uint16_t> regs(static_cast<std::size_t>(map.sensors.count), 0);
  for (double v : {-0.123456789, 0.0, 0.4999999, -1e-7}) {
    encode_field(map.sensors, *map.sensors.find("x_m"), v, regs);
    EXPECT_NEAR(decode_field(map.sensors, *map.sensors.find("x_m"), regs), v, 0.5e-7);
  }
  // High word first, two's complement: -1 raw is 0xFFFF 0xFFFF; 65536 raw is 0x0001 0x0000.
  const RegisterField& counter = *map.sensors.find("counter");
  encode_field(map.sensors, counter, -1.0, regs);
  EXPECT_EQ(regs[0], 0xFFFF);
  EXPECT_EQ(regs[1], 0xFFFF);
  encode_field(map.sensors, counter, 65536.0, regs);
  EXPECT_EQ(regs[0], 1);
  EXPECT_EQ(regs[1], 0);
  EXPECT_EQ(decode_raw(map.sensors, counter, regs), 65536);
  encode_field(map.sensors, counter, 1e300, regs);  // saturates
  EXPECT_EQ(decode_raw(map.sensors, counter, regs), 2147483647);
}

TEST(RegisterMap, BadMapsAreRefusedWithFileAndLine) {
  TempDir dir;
  const std::string good = test::read_text(shipped_map());
  auto error_of_map = [&](const std::string& text) {
    try {
      (void)load_register_map(dir.write("m.toml", text));
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  EXPECT_EQ(error_of_map(good), "");
  EXPECT_THAT(error_of_map(replaced("heartbeat = { address = 108 }", "heartbeat = { address = 110 }")),
              ::testing::HasSubstr("shadow.fields.heartbeat.address: expected an integer in [100, 108]"));
  EXPECT_THAT(error_of_map(replaced("heartbeat = { address = 108 }", "heartbeat = { address = 107 }")),
              ::testing::HasSubstr("register 107 is also the field at"));
  EXPECT_THAT(error_of_map(replaced("u_v = { address = 10", "u_volts = { address = 10")),
              ::testing::HasSubstr("sensors.fields.u_volts: unknown field"));
  EXPECT_THAT(error_of_map(replaced("count = 10", "count = 200")),
              ::testing::HasSubstr("shadow.count: expected an integer in [2, 123]"));
  const std::string e = error_of_map(replaced("scale = 1e-6 }\nt_hat", "scale = 0 }\nt_hat"));
  EXPECT_THAT(e, ::testing::HasSubstr("m.toml:"));
  EXPECT_THAT(e, ::testing::HasSubstr("u_shadow_v.scale: expected a non-zero number"));
  // A shadow block over holding-register sensors.
  std::string overlap = replaced("table = \"input\"", "table = \"holding\"");
  overlap.replace(overlap.find("count = 14"), 10, "count = 110");
  EXPECT_THAT(error_of_map(overlap),
              ::testing::HasSubstr("shadow: the block [100, 110) overlaps the sensors' holding registers [0, 110)"));
}

}  // namespace
}  // namespace cats
