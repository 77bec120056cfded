// In-process timing of one scenario run, for bench/vs-scipy and bench/targets.sh.
//
//   build/bench/cats_time SCENARIO --controller C [--set section.key=value ...] [--repeat N]
//                         [--dump FILE]
//
// Loads the scenario once (overrides as `cats run --set`), then times run_scenario() (plant and
// controller construction, simulation, metrics, spec) N times and prints one JSON object on stdout:
//   {"scenario", "controller", "duration_s", "rel_tol", "abs_tol", "repeat", "best_s", "median_s", "steps",
//    "rhs_calls", "rows", "complete"}
// rhs_calls counts the plant's derivative evaluations in one extra, untimed run of simulate()
// through a counting wrapper (one per closed-loop RHS call in continuous mode). --dump writes
// that run's t_s, x_m, v_mps, p1_pa, u_v and error_m columns as CSV (shortest round-trip digits).
// Exit 2 on bad arguments or a scenario that does not load, 3 if the run does not complete.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"

namespace {

// Forwards to a plant and counts derivative() calls.
class CountingPlant final : public cats::Plant {
 public:
  explicit CountingPlant(const cats::Plant& inner) : inner_(inner) {}
  [[nodiscard]] std::size_t state_size() const noexcept override { return inner_.state_size(); }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override { return inner_.state_names(); }
  void initial_state(std::span<double> x) const noexcept override { inner_.initial_state(x); }
  void state_scale(std::span<double> scale) const noexcept override { inner_.state_scale(scale); }
  [[nodiscard]] bool stiff() const noexcept override { return inner_.stiff(); }  // "auto" picks the same method
  void derivative(double t_s, std::span<const double> x, double u_v, std::span<double> dxdt) const noexcept override {
    ++calls_;
    inner_.derivative(t_s, x, u_v, dxdt);
  }
  [[nodiscard]] cats::Measurement measure(double t_s, std::span<const double> x) const noexcept override {
    return inner_.measure(t_s, x);
  }
  [[nodiscard]] double load_torque_nm(double t_s) const noexcept override { return inner_.load_torque_nm(t_s); }
  [[nodiscard]] std::vector<double> breakpoints_s() const override { return inner_.breakpoints_s(); }
  [[nodiscard]] bool diverged(std::span<const double> x, std::string_view& why) const noexcept override {
    return inner_.diverged(x, why);
  }
  [[nodiscard]] std::size_t calls() const noexcept { return calls_; }

 private:
  const cats::Plant& inner_;
  mutable std::size_t calls_ = 0;
};

int usage(const std::string& why) {
  std::fprintf(stderr,
               "cats_time: %s\nusage: cats_time SCENARIO --controller C [--set section.key=value ...] "
               "[--repeat N] [--dump FILE]\n",
               why.c_str());
  return 2;
}

void dump(const cats::Trajectory& tr, const std::string& file) {
  const char* names[] = {"t_s", "x_m", "v_mps", "p1_pa", "u_v", "error_m"};
  std::vector<std::size_t> cols;
  for (const char* n : names) cols.push_back(tr.column(n));
  std::string text = "t_s,x_m,v_mps,p1_pa,u_v,error_m\n";
  for (std::size_t row = 0; row < tr.rows(); ++row) {
    for (std::size_t i = 0; i < cols.size(); ++i) {
      text += fmt::format("{}{}", i ? "," : "", tr.at(row, cols[i]));
    }
    text += '\n';
  }
  std::ofstream(file, std::ios::binary) << text;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_file, controller, dump_file;
  std::vector<std::string> overrides;
  int repeat = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--controller" && has_value) {
      controller = argv[++i];
    } else if (a == "--set" && has_value) {
      overrides.emplace_back(argv[++i]);
    } else if (a == "--repeat" && has_value) {
      repeat = std::atoi(argv[++i]);
      if (repeat < 1) return usage("--repeat needs a positive integer");
    } else if (a == "--dump" && has_value) {
      dump_file = argv[++i];
    } else if (!a.empty() && a[0] != '-' && scenario_file.empty()) {
      scenario_file = a;
    } else {
      return usage("unexpected argument " + a);
    }
  }
  if (scenario_file.empty() || controller.empty()) return usage("a scenario and --controller are needed");

  cats::Scenario scenario;
  try {
    scenario = cats::load_scenario(scenario_file, overrides);
    (void)cats::make_controller(scenario, controller);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cats_time: %s\n", e.what());
    return 2;
  }

  std::vector<double> times;
  std::size_t steps = 0, rows = 0;
  bool complete = true;
  for (int i = 0; i < repeat; ++i) {
    const auto start = std::chrono::steady_clock::now();
    const cats::RunOutput run = cats::run_scenario(scenario, controller);
    const auto stop = std::chrono::steady_clock::now();
    times.push_back(std::chrono::duration<double>(stop - start).count());
    steps = run.result.steps;
    rows = run.result.trajectory.rows();
    complete = complete && run.result.complete;
  }
  std::sort(times.begin(), times.end());

  const auto plant = cats::make_plant(scenario);
  const auto ctrl = cats::make_controller(scenario, controller);
  const CountingPlant counting(*plant);
  const cats::SimulationResult counted = cats::simulate(counting, *ctrl, scenario.reference_m, scenario.sim);
  if (!dump_file.empty()) dump(counted.trajectory, dump_file);

  fmt::print(
      "{{\"scenario\": \"{}\", \"controller\": \"{}\", \"duration_s\": {}, \"rel_tol\": {}, \"abs_tol\": {}, \"repeat\": {}, "
      "\"best_s\": {}, \"median_s\": {}, \"steps\": {}, \"rhs_calls\": {}, \"rows\": {}, \"complete\": {}}}\n",
      scenario.name, controller, scenario.sim.duration_s, scenario.sim.integrator.rel_tol, scenario.sim.integrator.abs_tol, repeat, times.front(),
      times[times.size() / 2], steps, counting.calls(), rows, complete && counted.complete);
  return complete && counted.complete ? 0 : 3;
}
