// cats plc-sim --scenario SCENARIO --map MAP.toml [--modbus-listen 127.0.0.1:PORT]: a PLC stand-in for
// cats shadow (docs/observe.md). The scenario's plant runs under its own controller (default pid)
// in sampled mode; its samples are served over Modbus TCP in real time (or --time-scale faster).
// The shadow's commands never act on this plant, so the run is computed first and then served.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cats/io/register_map.hpp"
#include "cats/io/results.hpp"
#include "commands.hpp"
#include "modbus.hpp"

namespace cats::cli {
namespace {

struct Options : ScenarioOptions {
  std::string controller = "pid";
  std::string map;
  std::string listen = "127.0.0.1:1502";
  bool allow_remote = false;
  double time_scale = 1.0;
  double drop_at_s = -1.0;
  double outage_s = 0.5;
};

void cmd_plc_sim(const Options& o) {
  install_stop_handlers();
  const RegisterMap map = load_register_map(o.map);
  const Endpoint at = parse_endpoint(o.listen, "--modbus-listen", o.allow_remote);
  if (!(o.time_scale >= 0.01 && o.time_scale <= 1000.0)) {
    throw ScenarioError(fmt::format("--time-scale: expected a number in [0.01, 1000], got {}", o.time_scale));
  }
  const double ts = load_scenario(o.scenario, o.overrides, o.overlay_paths()).sim.sample_period_s;
  std::vector<std::string> overrides = o.overrides;
  overrides.emplace_back("control.mode=\"sampled\"");
  overrides.push_back(fmt::format("scenario.output_period_s={}", ts));  // one row per sample
  const Scenario sc = load_scenario(o.scenario, overrides, o.overlay_paths());
  print_warnings(sc);
  (void)make_controller(sc, o.controller);
  const std::filesystem::path dir = o.out.empty() ? default_out(sc, "plc-sim") : std::filesystem::path(o.out);
  OutputTransaction tx = prepare_out_dir(dir, "plc-sim");
  RunOutput run;
  tx.write([&] { run = run_into(tx.dir(), sc, o.controller, RunOptions{true, nullptr, {}}); });
  if (!run.result.complete) throw std::runtime_error(fmt::format("the run stopped early: {}", run.result.error));
  const Trajectory& tr = run.result.trajectory;
  const RegisterField* counter = map.sensors.find("counter");
  std::vector<std::pair<const RegisterField*, std::size_t>> fields;  // field, trajectory column
  for (const RegisterField& f : map.sensors.fields) {
    if (f.name != "counter") fields.emplace_back(&f, tr.column(f.name));
  }

  ModbusServer server(at, map);
  server.listen();
  std::cerr << fmt::format("cats: plc-sim {} / {}: serving {} samples at {} s on {}:{}\n", sc.name, o.controller,
                           tr.rows(), ts, at.host, at.port);
  const auto period_ns = static_cast<std::int64_t>(std::llround(ts / o.time_scale * 1e9));
  const std::int64_t t0 = monotonic_ns();
  std::int64_t reopen_ns = -1;
  std::size_t served = 0;
  for (std::size_t k = 0; k < tr.rows() && stop_requested() == 0; ++k) {
    const std::span<std::uint16_t> regs = server.sensor_registers();
    encode_field(map.sensors, *counter, static_cast<double>(k), regs);
    for (const auto& [f, col] : fields) encode_field(map.sensors, *f, tr.at(k, col), regs);
    ++served;
    const double t = static_cast<double>(k) * ts;
    if (o.drop_at_s >= 0.0 && reopen_ns < 0 && t >= o.drop_at_s && server.listening()) {
      server.drop_all();  // a simulated outage: every connection closed, nothing listening
      reopen_ns = monotonic_ns() + static_cast<std::int64_t>(o.outage_s / o.time_scale * 1e9);
      std::cerr << fmt::format("cats: plc-sim: connections dropped at t = {} s for {} s\n", t, o.outage_s);
    }
    if (reopen_ns >= 0 && !server.listening() && monotonic_ns() >= reopen_ns) server.listen();
    server.serve_until(t0 + static_cast<std::int64_t>(k + 1) * period_ns);
  }
  nlohmann::ordered_json j;
  j["scenario"] = sc.name;
  j["controller"] = o.controller;
  j["period_s"] = ts;
  j["samples_served"] = served;
  j["connections"] = server.connections();
  j["requests"] = server.requests();
  j["coil_writes"] = server.coil_writes();
  nlohmann::ordered_json writes = nlohmann::ordered_json::object();
  for (const auto& [address, count] : server.holding_writes()) writes[std::to_string(address)] = count;
  j["holding_register_writes"] = writes;  // address → number of writes
  tx.write([&] { write_file(tx.dir() / "plc-sim.json", j.dump(2) + "\n"); });
  tx.commit();
  std::cerr << fmt::format("cats: plc-sim: {} samples served, {} requests, {} connections; results in {}\n", served,
                           server.requests(), server.connections(), dir.string());
}

}  // namespace

void register_plc_sim(CLI::App& app) {
  static Options o;
  CLI::App* cmd = app.add_subcommand(
      "plc-sim",
      "A PLC stand-in: the scenario's plant under its own controller, sampled, its sensors served over Modbus TCP in "
      "real time at the map's registers; writes DIR/trajectory.csv and DIR/plc-sim.json with every holding-register "
      "write by address (docs/observe.md).");
  cmd->add_option("--scenario", o.scenario, "Scenario file (TOML); its control.sample_period_s is the PLC's period")
      ->required();
  cmd->add_option("--set", o.overrides, "Override a scenario key before validation (repeatable), as for cats run")
      ->allow_extra_args(false);
  cmd->add_option("--map", o.map, "Register map (TOML, e.g. scenarios/shadow/plc-map.toml)")->required();
  cmd->add_option("--controller", o.controller, "The PLC's own controller (default pid)");
  cmd->add_option("--modbus-listen", o.listen, "Address to listen on (default 127.0.0.1:1502)");
  cmd->add_flag("--allow-remote", o.allow_remote, "Allow an address outside 127.0.0.0/8");
  cmd->add_option("--time-scale", o.time_scale, "Samples served this many times faster than real time (default 1)");
  cmd->add_option(
      "--drop-at-s", o.drop_at_s,
      "At this plant time, close every connection and stop listening for --outage-s (tests connection loss)");
  cmd->add_option("--outage-s", o.outage_s, "How long the outage of --drop-at-s lasts, plant time (default 0.5)");
  cmd->add_option("--out", o.out, "Output folder (default: results/<scenario name>/plc-sim)");
  cmd->callback([] { guarded([] { cmd_plc_sim(o); }); });
}

}  // namespace cats::cli
