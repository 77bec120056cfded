// cats export fmu SCENARIO --unit controller|plant [--controller NAME] [--overlay tuned.toml] --out FILE.fmu
//
// An FMI 2.0 co-simulation FMU (docs/fmu.md): modelDescription.xml, the binary cats built
// (cats_fmu.so, as binaries/linux64/<modelIdentifier>.so) and the scenario merged with its
// overlays and --set (resources/scenario.toml), zipped into a temporary file beside FILE.fmu that
// replaces it with one rename.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <iostream>
#include <iterator>

#include <fmt/format.h>
#include <zip.h>

#include "cats/fmu/fmu.hpp"
#include "cats/io/output.hpp"
#include "commands.hpp"

namespace cats::cli {
namespace {

struct Options : ScenarioOptions {
  std::string unit;
  std::string controller;
  std::string binary;
};

// The binary built with cats: beside the cats executable (the build tree), or where `cmake
// --install` puts it (<prefix>/<libdir>/cats/).
std::filesystem::path default_binary() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw OutputError("/proc/self/exe", "read the executable's path", ec.value());
  const std::filesystem::path dir = exe.parent_path();
  for (const std::filesystem::path& p : {dir / "cats_fmu.so", dir / ".." / CATS_INSTALL_LIBDIR / "cats" / "cats_fmu.so"}) {
    if (std::filesystem::is_regular_file(p, ec)) return p;
  }
  throw ScenarioError(fmt::format("the FMU binary cats_fmu.so is neither beside {} nor in {}; build the cats_fmu target or "
                                  "give --binary",
                                  exe.string(), (dir / ".." / CATS_INSTALL_LIBDIR / "cats").lexically_normal().string()));
}

std::string read_binary(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ScenarioError(fmt::format("{}: cannot read the FMU binary", file.string()));
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A temporary folder beside the target, removed with everything in it unless released.
class TempDir {
 public:
  explicit TempDir(const std::filesystem::path& target) {
    const std::filesystem::path parent = target.parent_path().empty() ? std::filesystem::path(".") : target.parent_path();
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec) throw OutputError(parent, "create folder", ec.value());
    for (int i = 0; i < 1000; ++i) {
      path_ = parent / fmt::format(".{}.cats-tmp-{}-{}", target.filename().string(), ::getpid(), i);
      if (std::filesystem::create_directory(path_, ec)) return;
      if (ec) throw OutputError(path_, "create folder", ec.value());
    }
    throw OutputError(path_, "create a unique temporary folder", EEXIST);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// The FMU's zip (deflated; fixed 1980-01-01 timestamps, so that the same input gives the same file).
class ZipWriter {
 public:
  explicit ZipWriter(std::filesystem::path file) : file_(std::move(file)) {
    zip_ = zipOpen64(file_.c_str(), APPEND_STATUS_CREATE);
    if (zip_ == nullptr) throw OutputError(file_, "create zip", errno);
  }
  ~ZipWriter() {
    if (zip_ != nullptr) zipClose(zip_, nullptr);
  }
  ZipWriter(const ZipWriter&) = delete;
  ZipWriter& operator=(const ZipWriter&) = delete;

  void add(const std::string& name, std::string_view data, bool executable = false) {
    zip_fileinfo info{};
    info.tmz_date.tm_year = 1980;
    info.tmz_date.tm_mday = 1;
    info.external_fa = (executable ? 0100755UL : 0100644UL) << 16;
    if (zipOpenNewFileInZip(zip_, name.c_str(), &info, nullptr, 0, nullptr, 0, nullptr, Z_DEFLATED, Z_DEFAULT_COMPRESSION) != ZIP_OK ||
        zipWriteInFileInZip(zip_, data.data(), static_cast<unsigned>(data.size())) != ZIP_OK || zipCloseFileInZip(zip_) != ZIP_OK) {
      throw OutputError(file_, fmt::format("write {} into the zip", name), errno);
    }
  }
  void close() {
    const int rc = zipClose(zip_, nullptr);
    zip_ = nullptr;
    if (rc != ZIP_OK) throw OutputError(file_, "close zip", errno);
    const int fd = ::open(file_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || ::fsync(fd) != 0) {
      const int e = errno;
      if (fd >= 0) ::close(fd);
      throw OutputError(file_, "fsync", e);
    }
    ::close(fd);
  }

 private:
  std::filesystem::path file_;
  zipFile zip_ = nullptr;
};

void cmd_export_fmu(const Options& o) {
  const std::optional<fmu::UnitKind> unit = enum_value(fmu::unit_kind_names(), o.unit);
  if (!unit) throw ScenarioError(fmt::format("--unit {}: expected controller or plant", o.unit));
  if (!o.controller.empty() && *unit == fmu::UnitKind::plant) {
    throw ScenarioError("--controller is for --unit controller (the plant unit has no controller)");
  }
  const std::filesystem::path out = o.out;
  if (out.extension() != ".fmu") throw ScenarioError(fmt::format("--out {}: expected a file name ending in .fmu", o.out));
  // The controller unit is the sampled law: its embedded scenario says so, so that the controller
  // is validated for the sampled loop (ADRC's Euler observer needs ω_o·Ts < 2, PID's τ = 0 is
  // allowed) in the FMU exactly as `cats run` would validate it.
  std::vector<std::string> overrides = o.overrides;
  if (*unit == fmu::UnitKind::controller) {
    const Scenario as_given = load_scenario(o.scenario, o.overrides, o.overlay_paths());
    if (as_given.sim.mode != ControlMode::sampled) {
      std::cerr << fmt::format("cats: note: the scenario runs continuous control; the controller FMU is its sampled law "
                               "at control.sample_period_s = {} s\n",
                               as_given.sim.sample_period_s);
      overrides.emplace_back("control.mode=\"sampled\"");
    }
  }
  const Scenario sc = load_scenario(o.scenario, overrides, o.overlay_paths());
  print_warnings(sc);
  const std::string text = merged_scenario_toml(o.scenario, overrides, o.overlay_paths());
  // What the units do not carry (docs/fmu.md): the master's own business, or not exported yet.
  if (sc.sim.sampling.any()) {
    std::cerr << "cats: warning: the scenario's sampling effects (sensor noise and quantisation, DAC, delay) are not in the "
                 "FMUs: model them in the master\n";
  }
  if (!sc.sim.faults.empty()) std::cerr << "cats: warning: the scenario's [[fault]] entries are not in the FMUs\n";
  if (sc.sim.safety.enabled) std::cerr << "cats: warning: the safety net ([safety]) is not in the controller FMU\n";

  const std::filesystem::path binary = o.binary.empty() ? default_binary() : std::filesystem::path(o.binary);
  const std::string so = read_binary(binary);
  const TempDir tmp(out);
  const std::filesystem::path scenario_file = tmp.path() / fmu::kScenarioResource;
  write_file(scenario_file, text);
  const fmu::Description d = fmu::describe(scenario_file, text, *unit, o.controller, sc.name);
  const std::filesystem::path zip_file = tmp.path() / "fmu.zip";
  ZipWriter zip(zip_file);
  zip.add("modelDescription.xml", fmu::model_description_xml(d));
  zip.add(fmt::format("binaries/linux64/{}.so", d.model_identifier), so, true);
  zip.add(fmt::format("resources/{}", fmu::kScenarioResource), text);
  zip.add(fmt::format("resources/{}", fmu::kManifestResource), fmu::manifest_text(d));
  zip.close();
  std::error_code ec;
  std::filesystem::rename(zip_file, out, ec);
  if (ec) throw OutputError(out, "rename the finished FMU into place", ec.value());
  std::cout << fmt::format("{}: {} unit{}, modelIdentifier {}, {} variables, guid {}\n", out.string(), o.unit,
                           *unit == fmu::UnitKind::controller ? fmt::format(" '{}' at Ts = {} s", d.controller, d.sample_period_s)
                                                              : fmt::format(" '{}'", d.plant),
                           d.model_identifier, d.variables.size(), d.guid);
}

}  // namespace

void register_export_fmu(CLI::App& export_cmd) {
  static Options o;
  CLI::App* cmd = export_cmd.add_subcommand(
      "fmu", "An FMI 2.0 co-simulation FMU of the scenario's controller (sampled, one doStep per sample) or plant "
             "(with its own integrator and the scenario's load): docs/fmu.md");
  add_scenario_options(cmd, o);
  cmd->add_option("--unit", o.unit, "controller or plant")->required()->check(CLI::IsMember({"controller", "plant"}));
  cmd->add_option("--controller", o.controller, "The controller (default: the scenario's [control] controller)");
  cmd->add_option("--out", o.out, "The FMU file to write (FILE.fmu)")->required();
  cmd->add_option("--binary", o.binary, "The FMU binary to embed (default: the cats_fmu.so built or installed with cats)");
  cmd->callback([] { guarded([] { cmd_export_fmu(o); }); });
}

}  // namespace cats::cli
