// cats merge SHARD_DIR... [--out DIR]: the shards of one `cats sweep --shard
// K/N` into the result folder the sweep writes on one machine (docs/slurm.md).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <map>

#include "cats/io/results.hpp"
#include "commands.hpp"
#include "montecarlo_report.hpp"
#include "sweep_cli.hpp"

namespace cats::cli {
namespace {

struct MergeOptions {
  std::vector<std::string> shards;
  std::string out;
  OutputFormat format = OutputFormat::csv;  // of the merged table, whatever the shards' sweep.csv
};

struct ShardFolder {
  std::filesystem::path dir;
  nlohmann::json record;
  SweepShard shard;
};

// The command a shard ran, as one line to paste (its --shard and --out
// included); with `shard`, that shard's instead of its own.
std::string command_of(const nlohmann::json& record, const std::string& shard = {}) {
  std::string out;
  if (record.contains("command") && record["command"].is_array()) {
    bool next_is_shard = false;
    for (const auto& w : record["command"]) {
      if (!w.is_string()) continue;
      std::string word = w.get<std::string>();
      if (!shard.empty() && next_is_shard) word = shard;
      if (!shard.empty() && word.starts_with("--shard=")) word = "--shard=" + shard;
      next_is_shard = word == "--shard";
      out += (out.empty() ? "" : " ") + shell_word(word);
    }
  }
  return out.empty() ? "(not recorded)" : out;
}

ShardFolder read_shard(const std::filesystem::path& dir) {
  std::error_code ec;
  const std::filesystem::path file = dir / kShardRecord;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw ScenarioError(
        fmt::format("{}: no such shard folder (a shard killed "
                    "before it finished leaves none: "
                    "rerun that shard alone)",
                    dir.string()));
  }
  if (!std::filesystem::is_regular_file(file, ec) || !std::filesystem::is_regular_file(dir / kResultMarker, ec)) {
    throw ScenarioError(fmt::format("{}: not a folder of cats sweep --shard (no {} and {} in it)", dir.string(),
                                    kShardRecord, kResultMarker));
  }
  ShardFolder s;
  s.dir = dir;
  std::ifstream in(file, std::ios::binary);
  try {
    s.record = nlohmann::json::parse(in);
    s.shard.index = s.record.at("shard").at("index").get<std::uint64_t>();
    s.shard.count = s.record.at("shard").at("count").get<std::uint64_t>();
    (void)s.record.at("rows_total").get<std::uint64_t>();
    (void)s.record.at("rows").at("count").get<std::uint64_t>();
    if (!s.record.at("sweep").is_object()) throw std::runtime_error("sweep: not an object");
  } catch (const std::exception& e) {
    throw ScenarioError(fmt::format("{}: not a shard record: {}", file.string(), e.what()));
  }
  if (s.shard.index < 1 || s.shard.index > s.shard.count || s.shard.count > kMaxShards) {
    throw ScenarioError(fmt::format("{}: shard {}/{}: expected 1 <= K <= N <= {}", file.string(), s.shard.index,
                                    s.shard.count, kMaxShards));
  }
  if (const auto& stop = s.record.value("interrupted", nlohmann::json()); !stop.is_null()) {
    throw ScenarioError(
        fmt::format("{}: shard {}/{} is incomplete (interrupted by {}); rerun "
                    "it alone:\n    {}",
                    dir.string(), s.shard.index, s.shard.count, stop.dump(), command_of(s.record)));
  }
  return s;
}

// "sweep.set is [...] there, [...] in FIRST" for the first field in which two
// shards differ, or "".
std::string first_difference(const ShardFolder& a, const ShardFolder& b) {
  if (a.record["rows_total"] != b.record["rows_total"]) {
    return fmt::format("it has {} rows in all, {} has {}", a.record["rows_total"].dump(), b.dir.string(),
                       b.record["rows_total"].dump());
  }
  if (a.shard.count != b.shard.count) {
    return fmt::format("it is one of {} shards, {} one of {}", a.shard.count, b.dir.string(), b.shard.count);
  }
  const nlohmann::json& x = a.record["sweep"];
  const nlohmann::json& y = b.record["sweep"];
  for (const auto& [key, value] : y.items()) {
    if (!x.contains(key) || x[key] != value) {
      return fmt::format("sweep.{} is {} there, {} in {}", key, x.contains(key) ? x[key].dump() : "missing",
                         value.dump(), b.dir.string());
    }
  }
  for (const auto& [key, value] : x.items()) {
    if (!y.contains(key)) return fmt::format("sweep.{} is {} there, missing in {}", key, value.dump(), b.dir.string());
  }
  return "";
}

// "rows 2, 6, 10, …": the first rows of shard K of N (without listing them all: total is not
// checked against the sweep yet).
std::string row_list(std::uint64_t total, SweepShard shard) {
  std::vector<std::uint64_t> head;
  for (std::uint64_t i = shard.index - 1; i < total && head.size() < 5; i += shard.count) head.push_back(i);
  if (head.empty()) return "no row";
  const bool more = head.size() > 4;
  if (more) head.pop_back();
  return fmt::format("{} {}{}", head.size() == 1 ? "row" : "rows", fmt::join(head, ", "), more ? ", …" : "");
}

// Fills rows (plan_sweep's) from the shard's sweep.csv; throws ScenarioError
// naming file and line.
void read_rows(const ShardFolder& s, const SweepCsv& csv, std::uint64_t total, std::vector<SweepRow>& rows) {
  const std::filesystem::path file = s.dir / "sweep.csv";
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ScenarioError(fmt::format("{}: cannot be read", file.string()));
  const std::vector<std::size_t> which = shard_rows(static_cast<std::size_t>(total), s.shard);
  std::string line;
  std::string header = csv.header();
  header.pop_back();
  if (!std::getline(in, line) || line != header) {
    throw ScenarioError(fmt::format("{}:1: not the header of this sweep's sweep.csv", file.string()));
  }
  const nlohmann::json& errors = s.record.value("errors", nlohmann::json::object());
  std::size_t j = 0;
  for (std::size_t number = 2; std::getline(in, line); ++number, ++j) {
    if (line.starts_with("# incomplete")) {
      throw ScenarioError(fmt::format("{}:{}: shard {}/{} is incomplete ({}); rerun it alone:\n    {}", file.string(),
                                      number, s.shard.index, s.shard.count, line.substr(2), command_of(s.record)));
    }
    if (j >= which.size()) {
      throw ScenarioError(fmt::format("{}:{}: more rows than shard {}/{} of {} rows has ({})", file.string(), number,
                                      s.shard.index, s.shard.count, total, which.size()));
    }
    SweepRow& row = rows[which[j]];
    if (const std::string why = csv.parse_row(line, row); !why.empty()) {
      throw ScenarioError(fmt::format("{}:{}: row {} of the sweep: {}", file.string(), number, which[j], why));
    }
    const std::string key = std::to_string(which[j]);
    if (errors.contains(key) && errors[key].is_string())
      row.error = errors[key].get<std::string>();  // line breaks kept
  }
  if (j != which.size() || j != s.record["rows"]["count"].get<std::uint64_t>()) {
    throw ScenarioError(
        fmt::format("{}: {} rows, shard {}/{} of {} rows has "
                    "{} ({}); rerun it alone:\n    {}",
                    file.string(), j, s.shard.index, s.shard.count, total, which.size(), row_list(total, s.shard),
                    command_of(s.record)));
  }
}

void cmd_merge(const MergeOptions& o) {
  // The shards: each readable and complete, all of one sweep, each K once,
  // every K there.
  std::vector<ShardFolder> shards;
  for (const auto& d : o.shards) shards.push_back(read_shard(d));
  const ShardFolder& first = shards.front();
  for (const ShardFolder& s : shards) {
    if (const std::string why = first_difference(s, first); !why.empty()) {
      throw ScenarioError(
          fmt::format("{}: a shard of another sweep than {}: {}", s.dir.string(), first.dir.string(), why));
    }
  }
  std::map<std::uint64_t, const ShardFolder*> by_index;
  for (const ShardFolder& s : shards) {
    const auto [it, fresh] = by_index.emplace(s.shard.index, &s);
    if (!fresh) {
      throw ScenarioError(fmt::format("{} and {} are both shard {}/{}: give each shard once", it->second->dir.string(),
                                      s.dir.string(), s.shard.index, s.shard.count));
    }
  }
  const std::uint64_t total = first.record["rows_total"].get<std::uint64_t>();
  std::vector<std::string> missing;
  std::string first_missing;
  for (std::uint64_t k = 1; k <= first.shard.count && missing.size() < 10; ++k) {
    if (!by_index.count(k)) {
      if (first_missing.empty()) first_missing = fmt::format("{}/{}", k, first.shard.count);
      missing.push_back(fmt::format("shard {}/{} ({})", k, first.shard.count, row_list(total, {k, first.shard.count})));
    }
  }
  if (!missing.empty()) {
    throw ScenarioError(
        fmt::format("missing {}{}: run each alone as {} ran, with its own --shard and "
                    "--out, e.g.\n    {}",
                    fmt::join(missing, ", "), missing.size() == 10 ? " and maybe more" : "", first.dir.string(),
                    command_of(first.record, first_missing)));
  }

  // The sweep as its shards ran it: the same options, the same scenario.
  const std::string where = (first.dir / kShardRecord).string();
  SweepOptions so = sweep_options_from_json(first.record["sweep"], where);
  so.format = o.format;
  const SweepSpec spec = make_sweep_spec(so);
  if (const std::string hash = scenario_hash(spec); hash != first.record["sweep"]["scenario_hash"]) {
    throw ScenarioError(
        fmt::format("{}: the scenario {} (with its overlays) is not the one the shards ran "
                    "({} now, {} "
                    "in {}); run cats merge where the shards ran ({}), with the same files",
                    so.scenario, so.scenario, hash, first.record["sweep"]["scenario_hash"].dump(), where,
                    first.record.value("working_directory", std::string("not recorded"))));
  }
  if (sweep_runs(spec) != total) {
    throw ScenarioError(
        fmt::format("{}: {} rows in all, but the sweep it records has {}", where, total, sweep_runs(spec)));
  }
  std::vector<SweepRow> rows = plan_sweep(spec);
  const SweepCsv csv(spec);
  for (const auto& [k, s] : by_index) read_rows(*s, csv, total, rows);

  const Scenario base = load_scenario(spec.scenario, {}, spec.overlays);
  const std::filesystem::path dir = o.out.empty() ? default_out(base, "sweep") : std::filesystem::path(o.out);
  OutputTransaction tx = prepare_out_dir(dir, "sweep");
  write_sweep_result(tx, dir, spec, rows, so, sweep_csv(spec, rows), 0);
}

}  // namespace

void register_merge(CLI::App& app) {
  static MergeOptions o;
  CLI::App* cmd = app.add_subcommand("merge",
                                     "Merge the shard folders of one cats sweep --shard K/N into the "
                                     "result folder the sweep writes on one "
                                     "machine: the same sweep.csv, summary.md and plot "
                                     "(docs/slurm.md). Refuses a missing, duplicated, "
                                     "incomplete or foreign shard, naming it.");
  cmd->add_option("shards", o.shards,
                  "The shard folders (cats sweep --shard K/N --out DIR), every "
                  "K of 1 … N once")
      ->required();
  cmd->add_option("--out", o.out,
                  "Output folder (default: results/<scenario name>/sweep, as "
                  "cats sweep); replaced as a whole, and "
                  "only if it is empty or a cats result");
  add_format_option(cmd, o.format);
  cmd->callback([] { guarded([] { cmd_merge(o); }); });
}

}  // namespace cats::cli
