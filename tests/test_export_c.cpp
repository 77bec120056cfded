// `cats export c` (app/cmd_export_c.cpp, docs/embedded.md): the exported folder compiles with a
// plain C compiler (cc, -std=c99 -pedantic -Werror), its example runs, and its controller —
// compiled by cc into a shared object, loaded with dlopen and stepped by cats' simulator in
// closed loop against cats' plant — gives `cats run`'s sampled trajectory to the last bit.
#include <gtest/gtest.h>

#include <dlfcn.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "cats/registry.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/simulate.hpp"
#include "cats_embedded/cats_embedded.h"
#include "stepped_controller.hpp"
#include "support.hpp"

namespace cats {
namespace {

using test::run_shell;
using test::shell_quote;

const std::filesystem::path kScenarios = std::filesystem::path(CATS_SOURCE_DIR) / "scenarios";

bool have_cc() { return run_shell("command -v cc").status == 0; }

std::string export_c(const std::filesystem::path& scenario, const std::string& controller,
                     const std::filesystem::path& out, const std::string& extra = "") {
  const test::ShellOutcome o = run_shell(shell_quote(CATS_CLI) + " export c " + shell_quote(scenario.string()) +
                                         " --controller " + controller + " --out " + shell_quote(out.string()) + extra);
  EXPECT_EQ(o.status, 0) << o.out;
  return o.out;
}

// dlopen with the handle closed at the end of the scope.
class Library {
 public:
  explicit Library(const std::filesystem::path& file) : handle_(dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL)) {}
  ~Library() {
    if (handle_ != nullptr) dlclose(handle_);
  }
  Library(const Library&) = delete;
  Library& operator=(const Library&) = delete;
  [[nodiscard]] bool ok() const noexcept { return handle_ != nullptr; }
  template <class F>
  [[nodiscard]] F get(const char* name) const {
    return reinterpret_cast<F>(dlsym(handle_, name));
  }

 private:
  void* handle_;
};

// R = float: exported with --precision float, against cats' run with precision = "float".
template <class C, class R = double>
void expect_export_is_cats_run(const std::filesystem::path& scenario, const std::string& controller,
                               const std::vector<std::string>& overrides = {}) {
  const test::TempDir tmp;
  const std::filesystem::path dir = tmp / "export";
  std::string set;
  for (const std::string& o : overrides) set += " --set " + shell_quote(o);
  constexpr bool single = std::is_same_v<R, float>;
  if (single) set += " --precision float";
  export_c(scenario, controller, dir, set);
  // The folder compiles as plain C99, warning-free (the law's file and cats_export.c; the other
  // laws' files are there for another export); the example runs on one sample.
  const std::string flags = "-std=c99 -pedantic -Wall -Wextra -Werror -O2 -fPIC -Iinclude -I.";
  const std::string cd = "cd " + shell_quote(dir.string()) + " && ";
  const test::ShellOutcome so =
      run_shell(cd + "cc " + flags + " -c src/" + controller + ".c cats_export.c example.c && cc -shared -Wl,-Bsymbolic " +
                controller + ".o cats_export.o -o libexport.so -lm && cc " + controller +
                ".o cats_export.o example.o -o example -lm");
  ASSERT_EQ(so.status, 0) << so.out;
  const test::ShellOutcome run = run_shell(cd + "echo '0 0 5e5 5e5' | ./example");
  ASSERT_EQ(run.status, 0) << run.out;
  std::istringstream line(run.out);
  double u = 0.0;
  unsigned faults = 1;
  line >> u >> faults;
  EXPECT_TRUE(std::isfinite(u)) << run.out;
  EXPECT_EQ(faults, 0u) << run.out;

  // Closed loop: cats' plant and sampled I/O, the exported step in the controller's place.
  const Library lib(dir / "libexport.so");
  ASSERT_TRUE(lib.ok()) << dlerror();
  const auto init = lib.get<cats_status (*)(C*, const char**)>("cats_export_init");
  const auto step = lib.get<typename test::SteppedController<C, R>::Step>("cats_export_step");
  const auto memory = lib.get<typename test::SteppedController<C, R>::Memory>("cats_export_memory");
  ASSERT_TRUE(init != nullptr && step != nullptr && memory != nullptr);
  C c{};
  const char* bad = nullptr;
  ASSERT_EQ(init(&c, &bad), CATS_OK) << (bad ? bad : "");

  std::vector<std::string> run_overrides = overrides;
  if (single) run_overrides.push_back(controller + ".precision=\"float\"");
  const Scenario sc = load_scenario(scenario, run_overrides);
  ASSERT_EQ(sc.sim.mode, ControlMode::sampled);
  const auto plant = make_plant(sc);
  const auto own = make_controller(sc, controller);
  const SimulationResult expected = simulate(*plant, *own, sc.reference_m, sc.sim);  // what `cats run` runs
  ASSERT_TRUE(expected.complete) << expected.error;
  const test::SteppedController<C, R> exported(*own, c, step, memory);
  const SimulationResult got = simulate(*plant, exported, sc.reference_m, sc.sim);
  ASSERT_TRUE(got.complete) << got.error;
  EXPECT_EQ(test::first_difference(expected.trajectory, got.trajectory), "") << scenario << " / " << controller;
  EXPECT_EQ(expected.trajectory.rows(), 10001u);
  EXPECT_EQ(exported.embedded().faults, 0u);
}

TEST(ExportC, ExportedControllerIsCatsSampledRunToTheBit) {
  if (!have_cc()) GTEST_SKIP() << "no C compiler 'cc' on PATH";
  expect_export_is_cats_run<cats_pid_d>(kScenarios / "paper-plc.toml", "pid");
  expect_export_is_cats_run<cats_dobapc_d>(kScenarios / "paper-plc.toml", "dobapc");
  expect_export_is_cats_run<cats_adrc_d>(kScenarios / "paper-plc.toml", "adrc");
  expect_export_is_cats_run<cats_pid_d>(kScenarios / "paper-plc.toml", "pid",
                                        {"pid.derivative_source=\"filtered_difference\"", "pid.anti_windup=true"});
  expect_export_is_cats_run<cats_dobapc_d>(kScenarios / "rig-plc.toml", "dobapc", {"dobapc.b_max_n_m_s=1e5"});
}

TEST(ExportC, FloatExportIsCatsFloatRunToTheBit) {
  if (!have_cc()) GTEST_SKIP() << "no C compiler 'cc' on PATH";
  expect_export_is_cats_run<cats_pid_f, float>(kScenarios / "paper-plc.toml", "pid");
  expect_export_is_cats_run<cats_dobapc_f, float>(kScenarios / "paper-plc.toml", "dobapc");
  expect_export_is_cats_run<cats_adrc_f, float>(kScenarios / "paper-plc.toml", "adrc");
}

TEST(ExportC, AnOverlaySetsTheExportedParameters) {
  const test::TempDir tmp;
  const auto overlay = tmp.write("tuned.toml", "[pid]\nkp_v_per_m = 1234.5678901234567\n");
  export_c(kScenarios / "paper-plc.toml", "pid", tmp / "export", " --overlay " + shell_quote(overlay.string()));
  const std::string source = test::read_text(tmp / "export" / "cats_export.c");
  EXPECT_NE(source.find("p->kp_v_per_m = 1234.5678901234567;"), std::string::npos) << source;
  const std::string header = test::read_text(tmp / "export" / "cats_export.h");
  EXPECT_NE(header.find("#define CATS_EXPORT_SAMPLE_PERIOD_S 0.001"), std::string::npos) << header;
}

TEST(ExportC, RefusesAContinuousScenarioAndAForeignFolder) {
  const test::TempDir tmp;
  test::ShellOutcome o = run_shell(shell_quote(CATS_CLI) + " export c " + shell_quote((kScenarios / "paper.toml").string()) +
                                   " --controller dobapc --out " + shell_quote((tmp / "x").string()));
  EXPECT_EQ(o.status, 2) << o.out;
  EXPECT_NE(o.out.find("control.mode"), std::string::npos) << o.out;
  EXPECT_FALSE(std::filesystem::exists(tmp / "x"));
  tmp.write("mine.txt", "not a cats result");
  o = run_shell(shell_quote(CATS_CLI) + " export c " + shell_quote((kScenarios / "paper-plc.toml").string()) +
                " --out " + shell_quote(tmp.path().string()));
  EXPECT_EQ(o.status, 2) << o.out;
  EXPECT_TRUE(std::filesystem::exists(tmp / "mine.txt"));
}

}  // namespace
}  // namespace cats
