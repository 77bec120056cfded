// cats shadow --scenario SCENARIO --modbus HOST:PORT --map MAP.toml [--controller NAME] [--out DIR]:
// a controller in shadow beside a PLC's own (docs/observe.md). Every period it reads the sensor
// block, steps the controller and the virtual torque sensor, writes the command and the estimates
// to the map's shadow block (and nowhere else) and logs everything as it goes.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cats/io/csv_writer.hpp"
#include "cats/io/register_map.hpp"
#include "cats/observe.hpp"
#include "commands.hpp"
#include "modbus.hpp"

namespace cats::cli {
namespace {

struct Options : ScenarioOptions {
  std::string controller = "dobapc";
  std::string map;
  std::string modbus = "127.0.0.1:1502";
  bool allow_remote = false;
  double duration_s = 0.0;
  double reconnect_s = 0.1;
  std::size_t max_messages = 20;
};

// Wake-up lateness in 1 µs bins up to 100 ms (the last bin: later), allocated once.
class LatenessHistogram {
 public:
  LatenessHistogram() : bins_(100'001, 0) {}
  void add(double late_s) noexcept {
    const double us = std::max(0.0, late_s * 1e6);
    ++bins_[static_cast<std::size_t>(std::min(us, 100'000.0))];
    ++n_;
    sum_ += late_s;
    max_ = std::max(max_, late_s);
  }
  [[nodiscard]] double quantile_s(double q) const noexcept {
    const auto target = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(n_)));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < bins_.size(); ++i) {
      seen += bins_[i];
      if (seen >= target && seen > 0) return static_cast<double>(i + 1) * 1e-6;
    }
    return 0.0;
  }
  [[nodiscard]] double mean_s() const noexcept { return n_ == 0 ? 0.0 : sum_ / static_cast<double>(n_); }
  [[nodiscard]] double max_s() const noexcept { return max_; }
  [[nodiscard]] std::uint64_t count() const noexcept { return n_; }

 private:
  std::vector<std::uint64_t> bins_;
  std::uint64_t n_ = 0;
  double sum_ = 0.0, max_ = 0.0;
};

struct Counts {
  std::uint64_t periods = 0, reads = 0, steps = 0, stale = 0, missed_samples = 0, implausible = 0;
  std::uint64_t overruns = 0, periods_skipped = 0, connection_losses = 0, connect_failures = 0, reconnects = 0;
  std::uint64_t write_failures = 0;
};

void cmd_shadow(const Options& o) {
  install_stop_handlers();
  const RegisterMap map = load_register_map(o.map);
  const Endpoint at = parse_endpoint(o.modbus, "--modbus", o.allow_remote);
  const Scenario sc = load_scenario(o.scenario, o.overrides, o.overlay_paths());
  print_warnings(sc);
  if (!(o.duration_s >= 0.0 && o.duration_s <= 1e7)) {
    throw ScenarioError(fmt::format("--duration-s: expected a number in [0, 1e7], got {}", o.duration_s));
  }
  const double ts = sc.sim.sample_period_s;
  const RegisterField* f_counter = map.sensors.find("counter");
  const RegisterField* f_v = map.sensors.find("v_mps");
  const RegisterField* f_load = map.sensors.find("load_torque_nm");
  ShadowRunner runner(sc, o.controller, ts, f_v == nullptr, f_load != nullptr);
  const std::filesystem::path dir = o.out.empty() ? default_out(sc, "shadow") : std::filesystem::path(o.out);
  OutputTransaction tx = prepare_out_dir(dir, "shadow");

  std::vector<std::string> columns(runner.columns().begin(), runner.columns().end());
  for (const char* c : {"plc_counter", "wake_late_s", "cycle_s"}) columns.emplace_back(c);
  CsvTrajectoryWriter csv(tx.dir() / "shadow.csv");
  FileWriter events(tx.dir() / "events.csv");
  events.append("wall_s,event,detail\n");
  csv.begin(columns, 0);
  std::vector<double> row(columns.size());
  const std::size_t n_runner = runner.columns().size();

  ModbusClient client(at, map.unit_id, std::min(0.5, std::max(10.0 * ts, 0.005)));
  std::vector<std::uint16_t> sensors(static_cast<std::size_t>(map.sensors.count));
  std::vector<std::uint16_t> block(static_cast<std::size_t>(map.shadow.count), 0);
  LatenessHistogram late;
  Counts n;
  std::size_t messages = 0;
  const std::int64_t t0 = monotonic_ns();
  auto wall = [t0] { return static_cast<double>(monotonic_ns() - t0) * 1e-9; };
  // Every event goes to events.csv; on stderr, connection events always, the others (missed
  // samples, implausible values) up to max_messages.
  auto event = [&](std::string_view what, const std::string& detail) {
    events.append(fmt::format("{:.6f},{},\"{}\"\n", wall(), what, detail));
    const bool connection = what.starts_with("conn") || what == "reconnected";
    if (connection || messages++ < o.max_messages) {
      std::cerr << fmt::format("cats: shadow: {:.3f} s: {}: {}\n", wall(), what, detail);
    }
    if (!connection && messages == o.max_messages + 1) {
      std::cerr << "cats: shadow: further missed-sample and implausible events only in events.csv\n";
      ++messages;
    }
  };
  const auto period_ns = static_cast<std::int64_t>(std::llround(ts * 1e9));
  const auto periods = static_cast<std::uint64_t>(std::llround(o.duration_s / ts));
  std::int64_t next_connect_ns = t0;
  bool ever_connected = false;
  std::int64_t last_counter = -1;
  std::uint64_t k = 0;
  std::cerr << fmt::format("cats: shadow {} on {}:{} every {} s{}\n", o.controller, at.host, at.port, ts,
                           periods > 0 ? fmt::format(" for {} s", o.duration_s) : " until stopped (SIGINT, SIGTERM)");
  while (stop_requested() == 0 && (periods == 0 || k < periods)) {
    const std::int64_t deadline = t0 + static_cast<std::int64_t>(k) * period_ns;
    sleep_until_ns(deadline);
    const std::int64_t woke = monotonic_ns();
    const double late_s = static_cast<double>(woke - deadline) * 1e-9;
    late.add(late_s);
    ++n.periods;
    if (!client.connected() && woke >= next_connect_ns) {
      if (client.connect()) {
        if (ever_connected) {
          ++n.reconnects;
          event("reconnected", fmt::format("{}:{}", at.host, at.port));
        }
        ever_connected = true;
      } else {
        ++n.connect_failures;
        if (n.connect_failures == 1 || n.connect_failures % 50 == 0) {
          event("connect failed",
                fmt::format("{}:{}: {} ({} failures)", at.host, at.port, client.error(), n.connect_failures));
        }
        next_connect_ns = woke + static_cast<std::int64_t>(o.reconnect_s * 1e9);
      }
    }
    if (client.connected()) {
      if (!client.read(map.sensor_table, map.sensors.start, sensors)) {
        ++n.connection_losses;
        event("connection lost", fmt::format("reading the sensors: {}", client.error()));
        client.close();
        next_connect_ns = monotonic_ns();
      } else {
        ++n.reads;
        const std::int64_t counter = decode_raw(map.sensors, *f_counter, sensors);
        bool usable = true;
        if (counter == last_counter) {
          ++n.stale;  // the PLC has not taken a new sample since the last read
          usable = false;
        } else if (last_counter >= 0 && counter != last_counter + 1) {
          if (counter > last_counter) {
            n.missed_samples += static_cast<std::uint64_t>(counter - last_counter - 1);
          }
          event("samples missed", fmt::format("counter {} after {}", counter, last_counter));
        }
        if (usable) last_counter = counter;
        for (const RegisterField& f : map.sensors.fields) {
          if (!usable) break;
          const double v = decode_field(map.sensors, f, sensors);
          if ((f.min && v < *f.min) || (f.max && v > *f.max)) {
            ++n.implausible;
            event("implausible", fmt::format("{} = {} outside [{}, {}] at counter {}", f.name, v,
                                             f.min.value_or(-INFINITY), f.max.value_or(INFINITY), counter));
            usable = false;
          }
        }
        if (usable) {
          MachineSample s;
          // The controller's clock: one period per step (the PLC's sample is plc_counter).
          s.t_s = static_cast<double>(n.steps) * ts;
          s.y = {s.t_s, decode_field(map.sensors, *map.sensors.find("x_m"), sensors),
                 f_v != nullptr ? decode_field(map.sensors, *f_v, sensors) : NAN,
                 decode_field(map.sensors, *map.sensors.find("p1_pa"), sensors),
                 decode_field(map.sensors, *map.sensors.find("p2_pa"), sensors)};
          s.u_v = decode_field(map.sensors, *map.sensors.find("u_v"), sensors);
          const double load = f_load != nullptr ? decode_field(map.sensors, *f_load, sensors) : 0.0;
          const double u_shadow = runner.step(s, load, false, std::span<double>(row.data(), n_runner));
          ++n.steps;
          const std::array<std::pair<std::string_view, double>, 5> out = {
              {{"u_shadow_v", u_shadow},
               {"t_hat_nm", row[runner.col_t_hat]},
               {"b_hat_n_m_s", row[runner.col_b_hat]},
               {"v_hat_mps", row[runner.col_v_hat]},
               {"heartbeat", static_cast<double>(n.steps)}}};
          for (const auto& [name, value] : out) {
            if (const RegisterField* f = map.shadow.find(name)) encode_field(map.shadow, *f, value, block);
          }
          // The one write: exactly the shadow block.
          if (!client.write(map.shadow.start, block)) {
            ++n.write_failures;
            ++n.connection_losses;
            event("connection lost", fmt::format("writing the shadow block: {}", client.error()));
            client.close();
            next_connect_ns = monotonic_ns();
          }
          row[n_runner] = static_cast<double>(counter);
          row[n_runner + 1] = late_s;
          row[n_runner + 2] = static_cast<double>(monotonic_ns() - woke) * 1e-9;
          csv.row(row);
        }
      }
    }
    ++k;
    const std::int64_t done = monotonic_ns();
    if (done > t0 + static_cast<std::int64_t>(k) * period_ns) {
      ++n.overruns;  // this period's work ran into the next one: skip to the next deadline ahead
      auto next = static_cast<std::uint64_t>((done - t0) / period_ns) + 1;
      if (periods > 0) next = std::min(next, periods);
      n.periods_skipped += next - k;
      k = next;
    }
  }
  client.close();
  const RunEnd how{true, false, {}, static_cast<double>(n.steps) * ts};  // a signal is how a shadow ends
  nlohmann::ordered_json j;
  j["scenario"] = sc.name;
  j["controller"] = o.controller;
  j["modbus"] = fmt::format("{}:{}", at.host, at.port);
  j["period_s"] = ts;
  j["wall_s"] = wall();
  j["periods"] = n.periods;
  j["reads"] = n.reads;
  j["steps"] = n.steps;
  j["stale_reads"] = n.stale;
  j["missed_samples"] = n.missed_samples;
  j["implausible_samples"] = n.implausible;
  j["overruns"] = n.overruns;
  j["periods_skipped"] = n.periods_skipped;
  j["connection_losses"] = n.connection_losses;
  j["connect_failures"] = n.connect_failures;
  j["reconnects"] = n.reconnects;
  j["write_failures"] = n.write_failures;
  j["wake_late_mean_s"] = late.mean_s();
  j["wake_late_p99_s"] = late.quantile_s(0.99);
  j["wake_late_max_s"] = late.max_s();
  j["shadow_block"] = {map.shadow.start, map.shadow.start + map.shadow.count};
  tx.write([&] {
    csv.end(how);
    events.close();
    write_file(tx.dir() / "shadow.json", j.dump(2) + "\n");
  });
  tx.commit();
  std::cout << fmt::format(
      "shadow {}: {} periods, {} steps, {} stale reads, {} samples missed, {} implausible, {} overruns ({} periods "
      "skipped), {} connection losses, {} reconnects; wake-up late by mean {:.1f} µs, p99 {:.0f} µs, max {:.1f} µs\n"
      "results in {}\n",
      o.controller, n.periods, n.steps, n.stale, n.missed_samples, n.implausible, n.overruns, n.periods_skipped,
      n.connection_losses, n.reconnects, late.mean_s() * 1e6, late.quantile_s(0.99) * 1e6, late.max_s() * 1e6,
      dir.string());
}

}  // namespace

void register_shadow(CLI::App& app) {
  static Options o;
  CLI::App* cmd = app.add_subcommand(
      "shadow",
      "Run a controller in shadow beside a PLC over Modbus TCP: read the sensors every sample period, compute the "
      "command and the torque estimate, write them to the map's shadow block only; write DIR/shadow.csv, events.csv "
      "and shadow.json (docs/observe.md).");
  cmd->add_option("--scenario", o.scenario,
                  "Scenario file (TOML): the controllers' parameters, the reference and control.sample_period_s")
      ->required();
  cmd->add_option("--set", o.overrides, "Override a scenario key before validation (repeatable), as for cats run")
      ->allow_extra_args(false);
  cmd->add_option("--modbus", o.modbus, "The PLC's Modbus TCP address (default 127.0.0.1:1502)");
  cmd->add_flag("--allow-remote", o.allow_remote, "Allow an address outside 127.0.0.0/8");
  cmd->add_option("--map", o.map, "Register map (TOML, e.g. scenarios/shadow/plc-map.toml)")->required();
  cmd->add_option("--controller", o.controller, "Controller in shadow (default dobapc)");
  cmd->add_option("--duration-s", o.duration_s, "Stop after this long (default 0: until SIGINT or SIGTERM)");
  cmd->add_option("--out", o.out, "Output folder (default: results/<scenario name>/shadow)");
  cmd->callback([] { guarded([] { cmd_shadow(o); }); });
}

}  // namespace cats::cli
