#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <fstream>
#include <iostream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/io/results.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace cats::cli {

int& exit_status() {
  static int status = 0;
  return status;
}

void guarded(const std::function<void()>& f) {
  try {
    f();
  } catch (const ScenarioError& e) {
    std::cerr << "cats: error: " << e.what() << '\n';
    exit_status() = kExitInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "cats: failure: " << e.what() << '\n';
    exit_status() = kExitFailure;
  }
}

void add_scenario_options(CLI::App* cmd, ScenarioOptions& o) {
  cmd->add_option("scenario", o.scenario, "Scenario file (TOML)")->required();
  cmd->add_option("--set", o.overrides,
                  "Override a scenario key before validation, e.g. --set plant.bulk_modulus_pa=8e8 "
                  "or --set control.mode=sampled (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--overlay", o.overlays,
                  "A TOML file of sections and keys merged into the scenario before --set and validation, e.g. "
                  "the tuned.toml of cats tune (repeatable, in order; docs/tune.md)")
      ->allow_extra_args(false);
}

std::vector<std::string> controller_list(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto comma = text.find(',', start);
    std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (item.empty()) throw ScenarioError(fmt::format("--controllers '{}': expected comma-separated names, got an empty one", text));
    if (std::find(out.begin(), out.end(), item) != out.end()) {
      throw ScenarioError(fmt::format("--controllers '{}': '{}' is named twice", text, item));
    }
    out.push_back(std::move(item));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

CLI::Validator positive_integer() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::size_t used = 0;
        long long v = 0;
        try {
          v = std::stoll(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || text.empty() || v < 1) return "expected an integer >= 1, got '" + text + "'";
        return {};
      },
      "INT>=1");
}

int final_exit_status() {
  const int status = exit_status();
  const int signal = stop_requested();
  if (signal != 0 && status != kExitInvalidInput && status != kExitFailure) return kExitSignalBase + signal;
  return status;
}

namespace {
extern "C" void on_stop_signal(int signal) { request_stop(signal); }
}  // namespace

void install_stop_handlers() {
  for (int signal : {SIGINT, SIGTERM}) {
    struct sigaction old {};
    if (sigaction(signal, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;  // e.g. a background job
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART | SA_RESETHAND;  // the second signal ends the process at once
    sigaction(signal, &sa, nullptr);
  }
}

void add_progress_options(CLI::App* cmd) {
  ProgressSettings& s = progress_settings();
  cmd->add_flag("--progress", s.lines,
                "Progress lines on stderr (cats: progress … t=…/… s …% elapsed … eta …) also on a terminal; "
                "off a terminal they are always printed");
  cmd->add_option("--progress-interval-s", s.interval_s, "Seconds between progress lines (default 5; 0: none)")
      ->envname("CATS_PROGRESS_INTERVAL_S")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            std::size_t used = 0;
            double v = -1.0;
            try {
              v = std::stod(text, &used);
            } catch (const std::exception&) {
              used = 0;
            }
            if (used != text.size() || !std::isfinite(v) || v < 0.0) return "expected seconds >= 0, got '" + text + "'";
            return {};
          },
          "SECONDS>=0"));
}

void add_format_option(CLI::App* cmd, OutputFormat& format) {
  cmd->add_option_function<std::string>(
         "--format", [&format](const std::string& name) { format = *enum_value(output_format_names(), name); },
         "File format of the trajectory (and of a sweep's table): csv (default), mat (MATLAB v5: MATLAB, Octave, "
         "scipy.io.loadmat) or h5 (HDF5: h5py, MATLAB); metrics.json in every case (docs/formats.md)")
      ->check(CLI::IsMember(enum_names(output_format_names())));
}

OutputTransaction prepare_out_dir(const std::filesystem::path& dir, std::string_view kind) {
  try {
    return OutputTransaction(dir, kind);
  } catch (const OutputError& e) {
    const int n = e.error_number();
    if (n == ENOSPC || n == EDQUOT || n == EIO) throw;  // the disk, not the path: exit 4
    throw ScenarioError(fmt::format("--out {}: {}", dir.string(), e.what()));
  }
}

RunOutput run_and_write(const Scenario& sc, const std::string& controller, const std::filesystem::path& dir,
                        bool keep_trajectory, OutputFormat format) {
  RunOutput out;
  {
    Progress bar(fmt::format("{} {}", sc.name, controller), sc.sim.duration_s, "s", "t=");
    out = run_into(dir, sc, controller, RunOptions{keep_trajectory, nullptr, [&bar](double f) { bar(f); }}, format);
  }
  if (!out.result.complete) {
    std::cerr << fmt::format("cats: {} on {}: {}\n", controller, sc.file.string(), out.result.error);
  }
  return out;
}

void say_if_partial(const RunOutput& out, const std::filesystem::path& dir) {
  if (out.result.complete) return;
  std::cerr << fmt::format("cats: partial results (to t = {:.6g} s) in {}, marked incomplete\n", out.result.end_time_s,
                           dir.string());
}

std::filesystem::path default_out(const Scenario& sc, const std::string& leaf) {
  // load_scenario rejects such names; a Scenario built in code is checked here, so that the
  // default folder never leaves results/.
  if (const std::string why = scenario_name_problem(sc.name); !why.empty()) {
    throw ScenarioError(fmt::format("scenario name '{}' cannot name a folder below results/ ({}): use --out", sc.name, why));
  }
  return std::filesystem::path("results") / sc.name / leaf;
}

void print_warnings(const Scenario& sc) {
  for (const std::string& w : sc.warnings) std::cerr << "cats: warning: " << w << '\n';
}

}  // namespace cats::cli
