// Timings of the pieces the integrator calls millions of times per run, and of whole runs.
//
//   build/bench/bench_cats                               all of them
//   build/bench/bench_cats --benchmark_filter=Scenario/  every shipped scenario × controller
//   build/bench/bench_cats --benchmark_format=json       machine-readable
//
// The scenario runs read scenarios/*.toml from the source tree (CATS_SOURCE_DIR) or from the
// directory in the environment variable CATS_SCENARIO_DIR: one case Scenario/<file>/<controller>
// for each file and each of pid, dobapc and any other registered controller the file has a
// section for (the 12 shipped runs of tests/data/shipped_metrics.json, and more if added).
#include <algorithm>
#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include <benchmark/benchmark.h>

#include "cats/control/dobapc.hpp"
#include "cats/control/pid.hpp"
#include "cats/io/results.hpp"
#include "cats/plant/reduced.hpp"
#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/closed_loop.hpp"

namespace {

// A point in the middle of the paper's run: small displacement, moving, P1 holding the load.
constexpr std::array<double, 3> kPlantState{1e-5, 2e-4, 3.0e6};
constexpr double kTime_s = 2.3;  // past t = 1 s, so the load is the sine branch of eq. (28)

cats::ReducedPlant paper_plant() {
  return cats::ReducedPlant(cats::ReducedParams{}, cats::ReducedInitialState{}, cats::Signal::paper_load(), 5.0);
}

cats::Measurement paper_measurement() {
  return {kTime_s, kPlantState[0], kPlantState[1], kPlantState[2], cats::ReducedParams{}.passive_pressure_pa};
}

void BM_ReducedPlantDerivative(benchmark::State& state) {
  const cats::ReducedPlant plant = paper_plant();
  std::array<double, 3> x = kPlantState;
  std::array<double, 3> dxdt{};
  double t = kTime_s;
  double u = 0.5;
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    benchmark::DoNotOptimize(t);
    benchmark::DoNotOptimize(u);
    plant.derivative(t, x, u, dxdt);
    benchmark::DoNotOptimize(dxdt);
  }
}
BENCHMARK(BM_ReducedPlantDerivative);

// One controller evaluation as the continuous loop does it: command, then memory rates.
void controller_step(benchmark::State& state, const cats::Controller& controller) {
  std::array<double, cats::kMaxControllerStates> xc_storage{};
  std::array<double, cats::kMaxControllerStates> dxc_storage{};
  const std::span<double> xc(xc_storage.data(), controller.state_size());
  const std::span<double> dxc(dxc_storage.data(), controller.state_size());
  controller.initial_state(xc);
  cats::Measurement y = paper_measurement();
  cats::Reference r{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(xc_storage);
    benchmark::DoNotOptimize(y);
    benchmark::DoNotOptimize(r);
    const double u = cats::limit_command(controller.command(xc, y, r), 10.0);
    controller.derivative(xc, y, r, u, dxc);
    benchmark::DoNotOptimize(u);
    benchmark::DoNotOptimize(dxc_storage);
  }
}

void BM_PidStep(benchmark::State& state) {
  const cats::Pid pid(cats::PidParams{});
  controller_step(state, pid);
}
BENCHMARK(BM_PidStep);

void BM_DobapcStep(benchmark::State& state) {
  const cats::Dobapc dobapc(cats::DobapcParams{});
  controller_step(state, dobapc);
}
BENCHMARK(BM_DobapcStep);

// The closed-loop right-hand side: measure, reference, command, controller rates, plant rates,
// all through the virtual interfaces, as the integrator sees it.
void closed_loop_rhs(benchmark::State& state, const cats::Controller& controller) {
  const cats::ReducedPlant plant = paper_plant();
  const cats::Signal reference = cats::Signal::constant(0.0);
  const cats::ClosedLoop loop(plant, controller, reference, 10.0);
  std::array<double, 3 + cats::kMaxControllerStates> z_storage{};
  std::array<double, 3 + cats::kMaxControllerStates> dz_storage{};
  const std::span<double> z(z_storage.data(), loop.size());
  const std::span<double> dz(dz_storage.data(), loop.size());
  loop.initial_state(z);
  for (std::size_t i = 0; i < kPlantState.size(); ++i) z[i] = kPlantState[i];
  double t = kTime_s;
  for (auto _ : state) {
    benchmark::DoNotOptimize(z_storage);
    benchmark::DoNotOptimize(t);
    loop.rhs(t, z, dz);
    benchmark::DoNotOptimize(dz_storage);
  }
}

void BM_ClosedLoopRhs_Pid(benchmark::State& state) {
  const cats::Pid pid(cats::PidParams{});
  closed_loop_rhs(state, pid);
}
BENCHMARK(BM_ClosedLoopRhs_Pid);

void BM_ClosedLoopRhs_Dobapc(benchmark::State& state) {
  const cats::Dobapc dobapc(cats::DobapcParams{});
  closed_loop_rhs(state, dobapc);
}
BENCHMARK(BM_ClosedLoopRhs_Dobapc);

std::filesystem::path scenario_dir() {
  if (const char* dir = std::getenv("CATS_SCENARIO_DIR")) return dir;
  return std::filesystem::path(CATS_SOURCE_DIR) / "scenarios";
}

// Each iteration is one complete run of the scenario with its metrics.
void time_runs(benchmark::State& state, const cats::Scenario& scenario, const std::string& controller) {
  std::size_t steps = 0;
  for (auto _ : state) {
    cats::RunOutput run = cats::run_scenario(scenario, controller);
    if (!run.result.complete) {
      state.SkipWithError(run.result.error.c_str());
      break;
    }
    steps = run.result.steps;
    benchmark::DoNotOptimize(run);
  }
  state.counters["steps"] = static_cast<double>(steps);
}

// A scenario file of scenarios/, read once; false (and the benchmark skipped) if it cannot be.
bool load(benchmark::State& state, const char* file, cats::Scenario& scenario) {
  try {
    scenario = cats::load_scenario(scenario_dir() / file);
    return true;
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return false;
  }
}

// The paper scenario, 10 s, with the given integrator (its shipped dopri5: Scenario/paper.toml/*).
void BM_PaperScenario(benchmark::State& state, const std::string& controller, cats::IntegratorMethod method) {
  cats::Scenario scenario;
  if (!load(state, "paper.toml", scenario)) return;
  scenario.sim.integrator.method = method;
  if (method == cats::IntegratorMethod::rk4) scenario.sim.integrator.step_s = 1e-5;
  time_runs(state, scenario, controller);
}
BENCHMARK_CAPTURE(BM_PaperScenario, pid_rk4, std::string("pid"), cats::IntegratorMethod::rk4)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenario, dobapc_rk4, std::string("dobapc"), cats::IntegratorMethod::rk4)
    ->Unit(benchmark::kMillisecond);

// The virtual test rig (10 states) from scenarios/paper-rig.toml, at its initial state.
void BM_RigDerivative(benchmark::State& state) {
  cats::Scenario scenario;
  if (!load(state, "paper-rig.toml", scenario)) return;
  const std::unique_ptr<cats::Plant> plant = cats::make_plant(scenario);
  std::vector<double> x(plant->state_size()), dxdt(plant->state_size());
  plant->initial_state(x);
  double t = kTime_s;
  double u = 0.5;
  for (auto _ : state) {
    benchmark::DoNotOptimize(x.data());
    benchmark::DoNotOptimize(t);
    benchmark::DoNotOptimize(u);
    plant->derivative(t, x, u, dxdt);
    benchmark::DoNotOptimize(dxdt.data());
  }
}
BENCHMARK(BM_RigDerivative);

// Writing trajectory.csv of the paper's 10 s dobapc run (10,001 rows, 16 columns) into the
// temporary directory, fsync included; bytes per second in the counters.
void BM_WriteTrajectoryCsv(benchmark::State& state) {
  cats::Scenario scenario;
  if (!load(state, "paper.toml", scenario)) return;
  const cats::RunOutput run = cats::run_scenario(scenario, "dobapc");
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("cats-bench-" + std::to_string(::getpid()) + ".csv");
  for (auto _ : state) cats::write_trajectory_csv(file, run.result.trajectory);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(std::filesystem::file_size(file)));
  state.counters["rows"] = static_cast<double>(run.result.trajectory.rows());
  std::filesystem::remove(file);
}
BENCHMARK(BM_WriteTrajectoryCsv)->Unit(benchmark::kMillisecond);

// The controllers a shipped scenario is run with: pid and dobapc (as tests/test_shipped_metrics
// does), and any other registered controller whose section the file has.
std::vector<std::string> scenario_controllers(const std::filesystem::path& file) {
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> out;
  for (const std::string& name : cats::controller_names()) {
    if (name == "pid" || name == "dobapc" || text.find("[" + name + "]") != std::string::npos) out.push_back(name);
  }
  return out;
}

// One case per shipped scenario × controller: the whole run_scenario as `cats run` does it,
// without writing files.
void register_scenario_cases() {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(scenario_dir(), ec)) {
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    for (const std::string& controller : scenario_controllers(file)) {
      const std::string name = "Scenario/" + file.filename().string() + "/" + controller;
      benchmark::RegisterBenchmark(name.c_str(), [file, controller](benchmark::State& state) {
        cats::Scenario scenario;
        if (!load(state, file.filename().string().c_str(), scenario)) return;
        time_runs(state, scenario, controller);
      })->Unit(benchmark::kMillisecond);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_scenario_cases();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
