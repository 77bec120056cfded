// cats sweep --shard K/N and cats merge (docs/slurm.md): the shards split the
// rows exactly once, a shard's rows are the whole sweep's rows, the merge gives
// back the one-machine sweep.csv and summary, and refuses a missing,
// duplicated, incomplete or foreign shard, naming it.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cats/scenario/scenario.hpp"
#include "cats/sweep.hpp"
#include "support.hpp"

namespace cats {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::size_t b = 0;
  while (b < text.size()) {
    const std::size_t e = text.find('\n', b);
    out.push_back(text.substr(b, e - b));
    if (e == std::string::npos) break;
    b = e + 1;
  }
  return out;
}

// Every line of a sweep.csv with its last column (wall_time_s) cut off.
std::vector<std::string> without_wall_time(const std::string& text) {
  std::vector<std::string> out = lines_of(text);
  for (auto& l : out) l = l.substr(0, l.rfind(','));
  return out;
}

TEST(Shard, TheShardsCoverEveryRowExactlyOnceAndEvenly) {
  for (const std::size_t total : {0u, 1u, 2u, 3u, 7u, 64u, 1001u}) {
    for (const std::uint64_t n : {1u, 2u, 3u, 4u, 5u, 7u, 16u, 63u, 64u, 65u, 1000u, 5000u}) {
      std::vector<int> seen(total, 0);
      std::size_t smallest = total, largest = 0;
      for (std::uint64_t k = 1; k <= n; ++k) {
        const std::vector<std::size_t> rows = shard_rows(total, {k, n});
        smallest = std::min(smallest, rows.size());
        largest = std::max(largest, rows.size());
        for (std::size_t j = 0; j < rows.size(); ++j) {
          ASSERT_LT(rows[j], total);
          EXPECT_EQ(rows[j] % n, k - 1) << "row " << rows[j] << " in shard " << k << "/" << n;
          if (j > 0) {
            EXPECT_LT(rows[j - 1], rows[j]);
          }
          ++seen[rows[j]];
        }
      }
      for (std::size_t i = 0; i < total; ++i) ASSERT_EQ(seen[i], 1) << "row " << i << " of " << total << ", N = " << n;
      EXPECT_LE(largest - std::min(smallest, largest), 1u) << total << " rows, N = " << n;  // N > rows: empty shards
    }
  }
  EXPECT_TRUE(shard_rows(10, {0, 4}).empty());  // not a shard
  EXPECT_TRUE(shard_rows(10, {5, 4}).empty());
}

TEST(Shard, AShardIsKOfNWithOneAtMostKAtMostN) {
  const SweepShard s = parse_shard("3/4");
  EXPECT_EQ(s.index, 3u);
  EXPECT_EQ(s.count, 4u);
  EXPECT_EQ(parse_shard("1/1").count, 1u);
  EXPECT_EQ(parse_shard(fmt::format("{0}/{0}", kMaxShards)).index, kMaxShards);
  for (const char* bad : {"0/4", "5/4", "4", "/4", "3/", "a/b", "1/0", "-1/4", "1/4x", " 1/4", "1/4/4", "1.5/4",
                          "1/1000001", "18446744073709551617/2"}) {
    try {
      (void)parse_shard(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find("--shard"), std::string::npos) << e.what();
    }
  }
}

SweepSpec small_sweep() {
  SweepSpec spec;
  spec.scenario = test::paper_scenario();
  spec.axes = {parse_sweep_axis("scenario.duration_s=0.4"), parse_sweep_axis("control.mode=sampled"),
               parse_sweep_axis("control.sample_period_s=5e-4,2e-3"),
               parse_sweep_axis("dobapc.discretisation=euler,zoh"),
               parse_sweep_axis("sensors.displacement_noise_m=1e-7"),
               // a value the loader refuses: a row that did not run (its error
               // in the row)
               parse_sweep_axis("plant.bulk_modulus_pa=1e9,-5")};
  spec.controllers = {"pid", "dobapc"};
  spec.seeds = 2;
  return spec;
}

TEST(Shard, AShardsRowsAreTheWholeSweepsRowsAtItsIndices) {
  const SweepSpec spec = small_sweep();
  validate_sweep(spec);
  const std::vector<SweepRow> all = run_sweep(spec, 2);
  ASSERT_EQ(all.size(), 2u * 2 * 2 * (1 + 2));
  const SweepCsv csv(spec);
  std::size_t covered = 0, failed = 0;
  for (std::uint64_t k = 1; k <= 3; ++k) {
    const std::vector<std::size_t> which = shard_rows(all.size(), {k, 3});
    const std::vector<SweepRow> part = run_sweep_rows(spec, which, 1);
    ASSERT_EQ(part.size(), which.size());
    for (std::size_t j = 0; j < part.size(); ++j) {
      const std::string a = csv.row(part[j]), b = csv.row(all[which[j]]);
      EXPECT_EQ(a.substr(0, a.rfind(',')), b.substr(0, b.rfind(','))) << "row " << which[j];
      failed += part[j].ran ? 0 : 1;
    }
    covered += part.size();
  }
  EXPECT_EQ(covered, all.size());
  EXPECT_EQ(failed, all.size() / 2);  // bulk modulus -5: refused, every second grid point
  EXPECT_THROW((void)run_sweep_rows(spec, {all.size()}, 1), ScenarioError);
}

TEST(Shard, ReadingASweepCsvBackGivesItByteForByte) {
  // What cats merge does with each shard's lines: plan the rows, parse the
  // results into them, and write sweep.csv again: the same bytes, wall times
  // and a refused row's error included.
  for (const bool monte_carlo : {false, true}) {
    SweepSpec spec = small_sweep();
    if (monte_carlo) {
      spec.axes.erase(spec.axes.begin() + 2, spec.axes.begin() + 4);
      spec.monte_carlo.keys = {parse_sampled_key("plant.inertia_kg_m2=uniform(1.96e6,2.94e6)"),
                               parse_sampled_key("dobapc.model.bulk_modulus_pa=uniform(8e8,1.2e9)")};
      spec.monte_carlo.runs = 3;
    }
    validate_sweep(spec);
    const std::vector<SweepRow> all = run_sweep(spec, 2);
    const std::string text = sweep_csv(spec, all);
    std::vector<SweepRow> rows = plan_sweep(spec);
    ASSERT_EQ(rows.size(), all.size());
    const SweepCsv csv(spec);
    const std::vector<std::string> lines = lines_of(text);
    ASSERT_EQ(lines.size(), 1 + all.size());
    EXPECT_EQ(lines[0] + "\n", csv.header());
    for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(csv.parse_row(lines[1 + i], rows[i]), "") << lines[1 + i];
    EXPECT_EQ(sweep_csv(spec, rows), text);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      EXPECT_EQ(rows[i].metrics, all[i].metrics) << "row " << i;  // names, order and values
      EXPECT_EQ(rows[i].spec.pass, all[i].spec.pass);
      EXPECT_EQ(violated_keys(rows[i].spec), violated_keys(all[i].spec));
      EXPECT_EQ(rows[i].seed, all[i].seed);
    }
  }
}

TEST(Shard, ALineOfAnotherSweepOrADamagedLineIsRefusedSayingWhy) {
  const SweepSpec spec = small_sweep();
  validate_sweep(spec);
  const std::vector<SweepRow> all = run_sweep_rows(spec, {0, 1}, 1);
  const SweepCsv csv(spec);
  std::string line = csv.row(all[0]);
  line.pop_back();
  std::vector<SweepRow> plan = plan_sweep(spec);
  EXPECT_EQ(csv.parse_row(line, plan[0]), "");
  // Row 0's line read as row 1's (another controller or grid point): the round
  // trip differs.
  EXPECT_NE(csv.parse_row(line, plan[1]).find("not this sweep's row"), std::string::npos)
      << csv.parse_row(line, plan[1]);
  EXPECT_NE(csv.parse_row(line + ",1", plan[0]).find("fields, expected"), std::string::npos);
  EXPECT_NE(csv.parse_row("\"unclosed," + line, plan[0]).find("double quote"), std::string::npos);
  std::string bad_seed = line;
  const std::size_t at = bad_seed.find(",pid,");
  ASSERT_NE(at, std::string::npos);
  bad_seed.replace(bad_seed.rfind(',', at - 1) + 1, at - bad_seed.rfind(',', at - 1) - 1, "x");
  EXPECT_NE(csv.parse_row(bad_seed, plan[0]).find("seed 'x'"), std::string::npos) << csv.parse_row(bad_seed, plan[0]);
}

// ---- the command ----

test::ShellOutcome cats(const std::string& args) { return test::run_shell(std::string(CATS_CLI) + " " + args); }

const std::string kSweep = test::shell_quote(test::paper_scenario().string()) +
                           " --set scenario.duration_s=0.4 --set control.mode=sampled "
                           "--set control.sample_period_s=5e-4,2e-3 --set "
                           "dobapc.discretisation=euler,zoh "
                           "--set sensors.displacement_noise_m=1e-7 --seeds 2";
const std::string kMonteCarlo = test::shell_quote(test::paper_scenario().string()) +
                                " --set scenario.duration_s=0.4 --controllers pid,dobapc "
                                "--sample 'plant.inertia_kg_m2=uniform(1.96e6,2.94e6)' --runs 5 --seed 4";

TEST(Merge, TheMergedShardsAreTheOneMachineSweep) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const test::TempDir tmp;
  for (const std::string& sweep : {kSweep, kMonteCarlo}) {
    const fs::path one = tmp / "one", merged = tmp / "merged";
    const auto whole = cats("sweep " + sweep + " --jobs 2 --no-figures --out " + one.string());
    ASSERT_EQ(whole.status, 0) << whole.out;
    std::string dirs;
    std::vector<std::string> shard_lines;  // every shard's data lines, by row index
    const std::size_t rows = lines_of(test::read_text(one / "sweep.csv")).size() - 1;
    shard_lines.resize(rows);
    for (int k = 1; k <= 4; ++k) {
      const fs::path d = tmp / fmt::format("shard-{}", k);
      const auto s = cats(fmt::format("sweep {} --no-figures --shard {}/4 --out {}", sweep, k, d.string()));
      ASSERT_EQ(s.status, 0) << s.out;
      ASSERT_TRUE(fs::exists(d / "shard.json"));
      EXPECT_FALSE(fs::exists(d / "summary.md"));  // the merge's
      const auto lines = lines_of(test::read_text(d / "sweep.csv"));
      const auto which = shard_rows(rows, {static_cast<std::uint64_t>(k), 4});
      ASSERT_EQ(lines.size(), 1 + which.size());
      for (std::size_t j = 0; j < which.size(); ++j) shard_lines[which[j]] = lines[1 + j];
      dirs = d.string() + " " + dirs;  // in reverse: the order given does not matter
    }
    const auto m = cats("merge " + dirs + "--out " + merged.string());
    ASSERT_EQ(m.status, 0) << m.out;
    const std::string csv = test::read_text(merged / "sweep.csv");
    // Row for row the one-machine sweep (wall time aside), and byte for byte
    // the shards' lines.
    EXPECT_EQ(without_wall_time(csv), without_wall_time(test::read_text(one / "sweep.csv")));
    const auto merged_lines = lines_of(csv);
    ASSERT_EQ(merged_lines.size(), 1 + rows);
    for (std::size_t i = 0; i < rows; ++i) EXPECT_EQ(merged_lines[1 + i], shard_lines[i]) << "row " << i;
    EXPECT_EQ(test::read_text(merged / "summary.md"), test::read_text(one / "summary.md"));
    EXPECT_EQ(test::read_text(merged / ".cats-result"), "cats sweep\n");
    fs::remove_all(merged);
  }
}

struct Shards {
  fs::path dir[5];  // 1 … 4
};

Shards run_shards(const test::TempDir& tmp, const std::string& sweep, const std::string& prefix) {
  Shards s;
  for (int k = 1; k <= 4; ++k) {
    s.dir[k] = tmp / fmt::format("{}{}", prefix, k);
    const auto o = cats(fmt::format("sweep {} --no-figures --shard {}/4 --out {}", sweep, k, s.dir[k].string()));
    EXPECT_EQ(o.status, 0) << o.out;
  }
  return s;
}

TEST(Merge, AMissingDuplicatedForeignOrDamagedShardIsAnErrorNamingIt) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const test::TempDir tmp;
  const Shards s = run_shards(tmp, kSweep, "s");
  const fs::path out = tmp / "merged";
  auto merge = [&](const std::string& dirs) {
    const auto o = cats("merge " + dirs + " --out " + out.string());
    EXPECT_FALSE(fs::exists(out)) << "written although refused: " << o.out;
    return o;
  };
  const std::string d1 = s.dir[1].string(), d2 = s.dir[2].string(), d3 = s.dir[3].string(), d4 = s.dir[4].string();
  {  // a shard left out
    const auto o = merge(d1 + " " + d2 + " " + d4);
    EXPECT_EQ(o.status, 2) << o.out;
    EXPECT_NE(o.out.find("missing shard 3/4 (rows 2, 6, 10)"), std::string::npos) << o.out;
    EXPECT_NE(o.out.find("--shard 3/4 --out " + d1), std::string::npos) << o.out;  // the command, from shard 1's
  }
  {  // a shard folder that is not there (its shard was killed before it
    // committed)
    const auto o = merge(d1 + " " + d2 + " " + (tmp / "s5").string() + " " + d4);
    EXPECT_EQ(o.status, 2);
    EXPECT_NE(o.out.find((tmp / "s5").string() + ": no such shard folder"), std::string::npos) << o.out;
  }
  {  // the same shard twice, from two folders
    fs::copy(s.dir[2], tmp / "copy-of-2", fs::copy_options::recursive);
    const auto o = merge(d1 + " " + d2 + " " + d3 + " " + d4 + " " + (tmp / "copy-of-2").string());
    EXPECT_EQ(o.status, 2);
    EXPECT_NE(o.out.find(d2 + " and " + (tmp / "copy-of-2").string() + " are both shard 2/4"), std::string::npos)
        << o.out;
  }
  {  // a shard of another sweep: other values of one key, and another seed count
    std::string changed = kSweep;
    changed.replace(changed.find("=1e-7"), 5, "=2e-7");
    const Shards other = run_shards(tmp, changed, "other");
    const auto o = merge(d1 + " " + d2 + " " + other.dir[3].string() + " " + d4);
    EXPECT_EQ(o.status, 2);
    EXPECT_NE(o.out.find(other.dir[3].string() + ": a shard of another sweep than " + d1 + ": sweep.set"),
              std::string::npos)
        << o.out;
    std::string three_seeds = kSweep;
    three_seeds.replace(three_seeds.find("--seeds 2"), 9, "--seeds 3");
    const auto p =
        cats(fmt::format("sweep {} --no-figures --shard 3/4 --out {}", three_seeds, (tmp / "seeds3").string()));
    ASSERT_EQ(p.status, 0) << p.out;
    const auto q = merge(d1 + " " + d2 + " " + (tmp / "seeds3").string() + " " + d4);
    EXPECT_EQ(q.status, 2);
    EXPECT_NE(q.out.find((tmp / "seeds3").string() + ": a shard of another sweep"), std::string::npos) << q.out;
  }
  {  // a shard whose sweep.csv lost a row, or holds a row that is not the
    // sweep's
    const fs::path damaged = tmp / "damaged";
    fs::copy(s.dir[3], damaged, fs::copy_options::recursive);
    auto lines = lines_of(test::read_text(damaged / "sweep.csv"));
    std::string shorter, swapped;
    for (std::size_t i = 0; i + 1 < lines.size(); ++i) shorter += lines[i] + "\n";
    for (std::size_t i = 0; i < lines.size(); ++i) swapped += lines[i == 1 ? 2 : i == 2 ? 1 : i] + "\n";
    std::ofstream(damaged / "sweep.csv", std::ios::trunc) << shorter;
    auto o = merge(d1 + " " + d2 + " " + damaged.string() + " " + d4);
    EXPECT_EQ(o.status, 2);
    EXPECT_NE(o.out.find((damaged / "sweep.csv").string() + ": 2 rows, shard 3/4 of 12 rows has 3"), std::string::npos)
        << o.out;
    std::ofstream(damaged / "sweep.csv", std::ios::trunc) << swapped;
    o = merge(d1 + " " + d2 + " " + damaged.string() + " " + d4);
    EXPECT_EQ(o.status, 2);
    EXPECT_NE(o.out.find((damaged / "sweep.csv").string() + ":2: row 2 of the sweep: it is not this sweep's row"),
              std::string::npos)
        << o.out;
  }
  {  // a shard that a signal interrupted: marked incomplete (what SIGTERM, e.g.
    // scancel, leaves)
    const fs::path cut = tmp / "cut";
    fs::copy(s.dir[4], cut, fs::copy_options::recursive);
    std::ofstream(cut / "sweep.csv", std::ios::app) << "# incomplete: interrupted by SIGTERM; 1 of 3 runs complete\n";
    const auto o = merge(d1 + " " + d2 + " " + d3 + " " + cut.string());
    EXPECT_EQ(o.status, 2);
    EXPECT_NE(o.out.find("shard 4/4 is incomplete (incomplete: interrupted by SIGTERM"), std::string::npos) << o.out;
  }
  // A shard rerun alone (into its own folder) merges with the others.
  const auto rerun = cats(fmt::format("sweep {} --no-figures --shard 3/4 --out {}", kSweep, d3));
  ASSERT_EQ(rerun.status, 0) << rerun.out;
  const auto ok = cats("merge " + d1 + " " + d2 + " " + d3 + " " + d4 + " --out " + out.string());
  EXPECT_EQ(ok.status, 0) << ok.out;
  EXPECT_TRUE(fs::exists(out / "sweep.csv"));
}

TEST(Merge, ShardsWithoutOutWriteFoldersOfTheirOwn) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const test::TempDir tmp;
  const std::string cd = "cd " + test::shell_quote(tmp.path().string()) + " && ";
  for (int k = 1; k <= 2; ++k) {
    const auto o = test::run_shell(cd + CATS_CLI + fmt::format(" sweep {} --no-figures --shard {}/2", kSweep, k));
    ASSERT_EQ(o.status, 0) << o.out;
  }
  const fs::path one = tmp / "results/paper/sweep-shard-1-of-2", two = tmp / "results/paper/sweep-shard-2-of-2";
  ASSERT_TRUE(fs::exists(one / "shard.json"));
  ASSERT_TRUE(fs::exists(two / "shard.json"));
  const auto m =
      test::run_shell(cd + CATS_CLI + " merge results/paper/sweep-shard-1-of-2 results/paper/sweep-shard-2-of-2");
  ASSERT_EQ(m.status, 0) << m.out;
  EXPECT_EQ(lines_of(test::read_text(tmp / "results/paper/sweep/sweep.csv")).size(), 1u + 12);
  EXPECT_TRUE(fs::exists(one / "shard.json"));  // the merge's folder, results/paper/sweep, is beside them
}

TEST(Merge, AnInvalidShardIsRefusedBeforeAnythingRuns) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const test::TempDir tmp;
  for (const char* bad : {"0/4", "5/4", "x"}) {
    const auto o = cats(fmt::format("sweep {} --shard {} --out {}", kSweep, bad, (tmp / "o").string()));
    EXPECT_EQ(o.status, 2) << o.out;
    EXPECT_NE(o.out.find("--shard"), std::string::npos) << o.out;
    EXPECT_FALSE(fs::exists(tmp / "o"));
  }
  // A folder that is no shard.
  fs::create_directories(tmp / "plain");
  const auto o = cats("merge " + (tmp / "plain").string() + " --out " + (tmp / "m").string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.out.find("not a folder of cats sweep --shard"), std::string::npos) << o.out;
}


// The merged table in the format asked of cats merge; a shard itself is always sweep.csv.
TEST(Merge, WritesTheFormatAskedOfItAndAShardRefusesAnother) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const test::TempDir tmp;
  const auto refused = cats(fmt::format("sweep {} --no-figures --shard 1/2 --format mat --out {}", kSweep,
                                        (tmp / "m").string()));
  EXPECT_EQ(refused.status, 2) << refused.out;
  EXPECT_NE(refused.out.find("give --format to cats merge"), std::string::npos) << refused.out;
  EXPECT_FALSE(fs::exists(tmp / "m"));
  std::string dirs;
  for (int k = 1; k <= 2; ++k) {
    const fs::path d = tmp / fmt::format("s{}", k);
    const auto o = cats(fmt::format("sweep {} --no-figures --shard {}/2 --out {}", kSweep, k, d.string()));
    ASSERT_EQ(o.status, 0) << o.out;
    dirs += d.string() + " ";
  }
  const auto one = cats("sweep " + kSweep + " --no-figures --format h5 --out " + (tmp / "one").string());
  ASSERT_EQ(one.status, 0) << one.out;
  const auto m = cats("merge " + dirs + "--format h5 --out " + (tmp / "merged").string());
  ASSERT_EQ(m.status, 0) << m.out;
  EXPECT_TRUE(fs::exists(tmp / "merged" / "sweep.h5"));
  EXPECT_FALSE(fs::exists(tmp / "merged" / "sweep.csv"));
  EXPECT_EQ(test::read_text(tmp / "merged" / "summary.md"), test::read_text(tmp / "one" / "summary.md"));
}

}  // namespace
}  // namespace cats
