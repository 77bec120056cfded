// 03: a controller of your own, registered with its own TOML section, then run, compared and
// swept by the library exactly as the built-in ones are.
//
// PositionVelocityP is a proportional position controller with velocity feedback,
//   u = kp·(x_d − x1) + kv·(ẋ_d − v),
// the PID of eq. (29) without its integral. It has no memory, so state_size() is 0; a
// controller with memory declares its states and rates instead (see cats::Pid).
//
//   03_custom_controller [scenario.toml]     default: scenarios/paper.toml of the source tree
// A scenario may then say [control] controller = "pvp" and set [pvp] kp_v_per_m = ….
#include <array>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <string_view>

#include "cats/control/controller.hpp"
#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sweep.hpp"

namespace {

struct PvpParams {
  double kp_v_per_m = 2000.0;   // the PID's kp
  double kv_v_s_per_m = 100.0;  // the PID's kd

  // Every problem, as the built-in parameter structs report them.
  [[nodiscard]] std::vector<cats::ParamProblem> validate() const {
    std::vector<cats::ParamProblem> out;
    cats::Range::non_negative(1e10).check("kp_v_per_m", kp_v_per_m, out);
    cats::Range::non_negative(1e7).check("kv_v_s_per_m", kv_v_s_per_m, out);
    return out;
  }
};

class PositionVelocityP final : public cats::Controller {
 public:
  static constexpr std::array<std::string_view, 1> kSignalNames{"u_position_v"};

  explicit PositionVelocityP(PvpParams p) : p_(p) { cats::throw_if_invalid("pvp", p_.validate()); }

  [[nodiscard]] std::string_view name() const noexcept override { return "pvp"; }
  [[nodiscard]] std::size_t state_size() const noexcept override { return 0; }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override { return {}; }
  void initial_state(std::span<double> /*xc*/) const noexcept override {}
  void state_scale(std::span<double> /*scale*/) const noexcept override {}

  [[nodiscard]] double command(std::span<const double> /*xc*/, const cats::Measurement& y,
                               const cats::Reference& r) const noexcept override {
    return p_.kp_v_per_m * (r.x_m - y.x_m) + p_.kv_v_s_per_m * (r.v_mps - y.v_mps);
  }
  void derivative(std::span<const double> /*xc*/, const cats::Measurement& /*y*/, const cats::Reference& /*r*/,
                  double /*u_applied_v*/, std::span<double> /*dxc*/) const noexcept override {}

  // Optional: internal signals become trajectory columns after the simulator's own.
  [[nodiscard]] std::span<const std::string_view> signal_names() const noexcept override { return kSignalNames; }
  void signals(std::span<const double> /*xc*/, const cats::Measurement& y, const cats::Reference& r,
               std::span<double> out) const noexcept override {
    out[0] = p_.kp_v_per_m * (r.x_m - y.x_m);
  }

 private:
  PvpParams p_;
};

// The registry entry: the name, the [pvp] section's parser (each key with its default, range and
// a line of documentation, which `cats list` would print), its validation and the factory.
cats::ControllerEntry pvp_entry() {
  return cats::controller_entry<PvpParams>(
      "pvp", "proportional position control with velocity feedback (example 03)",
      [](cats::SectionReader& sec, const cats::ControllerContext&) {
        PvpParams p;
        p.kp_v_per_m = sec.number("kp_v_per_m", p.kp_v_per_m, cats::Range::non_negative(1e10), {"position gain"});
        p.kv_v_s_per_m = sec.number("kv_v_s_per_m", p.kv_v_s_per_m, cats::Range::non_negative(1e7), {"velocity gain"});
        if (const auto problems = p.validate(); !problems.empty()) sec.fail(problems);  // adds file and line
        return p;
      },
      [](const PvpParams& p, const cats::Scenario&) { return std::make_unique<PositionVelocityP>(p); });
}

}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path file =
      argc > 1 ? std::filesystem::path(argv[1]) : std::filesystem::path(CATS_SOURCE_DIR) / "scenarios" / "paper.toml";
  try {
    cats::register_controller(pvp_entry());  // before any scenario is loaded
    const cats::Scenario scenario = cats::load_scenario(file, {"pvp.kv_v_s_per_m=100"});  // [pvp] is a section now

    // Compare: the new controller beside the paper's PID.
    for (const cats::RunOutput& run : cats::compare_controllers(scenario, {"pid", "pvp"})) {
      if (!run.result.complete) {
        std::fprintf(stderr, "%s: run stopped: %s\n", run.controller.c_str(), run.result.error.c_str());
        return 1;
      }
      for (const auto& [name, value] : run.metrics) {
        if (name == "max_abs_error_m") std::printf("%-6s max |e| = %.4g mm\n", run.controller.c_str(), value * 1e3);
      }
    }

    // Sweep its own key: pvp.kp_v_per_m is crossed with pvp's runs only.
    cats::SweepSpec spec;
    spec.scenario = file;
    spec.axes = {cats::parse_sweep_axis("pvp.kp_v_per_m=1000,2000,4000")};
    spec.controllers = {"pvp"};
    cats::validate_sweep(spec);
    for (const cats::SweepRow& row : cats::run_sweep(spec, 1)) {
      for (const auto& [name, value] : row.metrics) {
        if (name == "max_abs_error_m") std::printf("pvp kp = %-5s max |e| = %.4g mm\n", row.values[0].c_str(), value * 1e3);
      }
      if (!row.complete) return 1;
    }
  } catch (const std::exception& e) {  // cats::ScenarioError for bad input
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
