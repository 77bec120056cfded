// cats serve's API, spoken over HTTP to the real server: `cats serve` started as a process on a
// free port of loopback, stopped by its pid with SIGTERM. The numbers it returns are compared with
// what `cats run` and `cats sweep` write for the same scenario and keys.
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support.hpp"

namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

std::string scenarios_dir() { return (fs::path(CATS_SOURCE_DIR) / "scenarios").string(); }

// `cats serve --port 0 ARGS…` as a child process; the port it bound is read from its first line.
class ServeProcess {
 public:
  explicit ServeProcess(std::vector<std::string> args) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out[1], STDOUT_FILENO);
      ::close(out[0]);
      ::close(out[1]);
      std::vector<std::string> all = {CATS_CLI, "serve", "--port", "0"};
      all.insert(all.end(), args.begin(), args.end());
      std::vector<char*> argv;
      for (auto& a : all) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(CATS_CLI, argv.data());
      ::_exit(127);
    }
    ::close(out[1]);
    FILE* f = ::fdopen(out[0], "r");
    char line[1024] = {};
    if (f == nullptr || std::fgets(line, sizeof line, f) == nullptr)
      throw std::runtime_error("cats serve printed nothing");
    out_ = f;
    first_line_ = line;
    const auto colon = first_line_.find("127.0.0.1:");
    if (colon == std::string::npos) throw std::runtime_error("unexpected first line: " + first_line_);
    port_ = std::stoi(first_line_.substr(colon + 10));
  }
  ~ServeProcess() {
    if (pid_ > 0 && status_ < 0) (void)stop();
    if (out_ != nullptr) std::fclose(out_);
  }
  ServeProcess(const ServeProcess&) = delete;
  ServeProcess& operator=(const ServeProcess&) = delete;

  // SIGTERM, then the exit status (128 + signal if it died of one).
  int stop() {
    ::kill(pid_, SIGTERM);
    int raw = 0;
    ::waitpid(pid_, &raw, 0);
    status_ = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    return status_;
  }
  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(120);
    return c;
  }
  // VmHWM (peak resident memory) of the server in kB.
  [[nodiscard]] long peak_rss_kb() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  int status_ = -1;
  FILE* out_ = nullptr;
  std::string first_line_;
};

// The NDJSON lines of a streamed answer.
std::vector<json> lines_of(const std::string& body) {
  std::vector<json> out;
  std::istringstream in(body);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) out.push_back(json::parse(line));
  }
  return out;
}

httplib::Result post(httplib::Client& c, const std::string& path, const json& body) {
  return c.Post(path.c_str(), body.dump(), "application/json");
}

// `cats run SCENARIO --set …` (run in the scenarios folder, as the server names the file) and its metrics.json.
json cli_run(const std::string& scenario, const std::vector<std::string>& sets, const std::string& controller = "") {
  const cats::test::TempDir tmp;
  std::string cmd = "cd " + cats::test::shell_quote(scenarios_dir()) + " && " + cats::test::shell_quote(CATS_CLI) +
                    " run " + scenario + " --out " + cats::test::shell_quote((tmp / "out").string());
  if (!controller.empty()) cmd += " --controller " + controller;
  for (const auto& s : sets) cmd += " --set " + cats::test::shell_quote(s);
  const auto o = cats::test::run_shell(cmd);
  EXPECT_EQ(o.status, 0) << o.out;
  return json::parse(cats::test::read_text(tmp / "out" / "metrics.json"));
}

// The CLI's message for an invalid scenario: its "cats: error: …" line without the prefix.
std::string cli_error(const std::string& scenario, const std::vector<std::string>& sets) {
  const cats::test::TempDir tmp;
  std::string cmd = "cd " + cats::test::shell_quote(scenarios_dir()) + " && " + cats::test::shell_quote(CATS_CLI) +
                    " run " + scenario + " --out " + cats::test::shell_quote((tmp / "out").string());
  for (const auto& s : sets) cmd += " --set " + cats::test::shell_quote(s);
  const auto o = cats::test::run_shell(cmd);
  EXPECT_EQ(o.status, 2) << o.out;
  const std::string prefix = "cats: error: ";
  const auto at = o.out.find(prefix);
  if (at == std::string::npos) return o.out;
  std::string msg = o.out.substr(at + prefix.size());
  while (!msg.empty() && msg.back() == '\n') msg.pop_back();
  return msg;
}

json status_of(const ServeProcess& s) {
  auto c = s.client();
  const auto r = c.Get("/api/status");
  if (!r || r->status != 200) return json::object();
  return json::parse(r->body);
}

// Polls /api/status until pred holds (true) or 60 s pass (false).
template <class Pred>
bool wait_for(const ServeProcess& s, Pred pred) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < until) {
    if (pred(status_of(s))) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

// A run of paper.toml that takes minutes (10^9 rk4 steps): it ends only if it is stopped.
const std::vector<std::string> kLongRun = {"scenario.duration_s=10000", "scenario.output_period_s=0.01",
                                           "integrator.method=\"rk4\"", "integrator.step_s=1e-5"};

// Starts a long run on its own thread and reads its stream until `reads` lines came, then hangs
// up (the content receiver returns false: the client closes the connection).
std::thread start_long_run(const ServeProcess& s, int reads, std::atomic<int>* lines_seen = nullptr) {
  return std::thread([&s, reads, lines_seen] {
    auto c = s.client();
    int seen = 0;
    httplib::Request req;
    req.method = "POST";
    req.path = "/api/run";
    req.set_header("Content-Type", "application/json");
    req.body = json{{"scenario", "paper.toml"}, {"overrides", kLongRun}}.dump();
    req.content_receiver = [&](const char* data, std::size_t n, std::uint64_t, std::uint64_t) {
      seen += static_cast<int>(std::count(data, data + n, '\n'));
      if (lines_seen) *lines_seen = seen;
      return seen < reads;
    };
    (void)c.send(req);
  });
}

TEST(Serve, RunGivesTheMetricsOfCatsRunAndTheRowsTheyComeFrom) {
  ServeProcess s({"--scenarios", scenarios_dir()});
  auto c = s.client();
  const std::vector<std::string> sets = {"pid.kp_v_per_m=3000"};
  const auto r = post(c, "/api/run", {{"scenario", "paper.toml"}, {"overrides", sets}});
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const auto lines = lines_of(r->body);
  ASSERT_FALSE(lines.empty());
  const json& result = lines.back();
  ASSERT_EQ(result["type"], "result") << r->body.substr(0, 500);
  const json cli = cli_run("paper.toml", sets);
  for (const char* key : {"max_abs_error_m", "rms_error_m", "max_abs_error_after_0p3s_m", "max_abs_u_v"}) {
    EXPECT_EQ(result["metrics"][key].get<double>(), cli[key].get<double>()) << key;
  }
  EXPECT_EQ(result["metrics"]["spec"]["pass"], cli["spec"]["pass"]);
  // Every row of the 10 s run at 1 ms (10001), and the metric is their maximum |e|.
  const auto& cols = result["columns"];
  const auto e_col = std::find(cols.begin(), cols.end(), "error_m") - cols.begin();
  ASSERT_LT(static_cast<std::size_t>(e_col), cols.size());
  EXPECT_EQ(result["stride"], 1);
  EXPECT_EQ(result["total_rows"], 10001);
  double max_e = 0.0;
  for (const auto& v : result["data"][e_col]) max_e = std::max(max_e, std::abs(v.get<double>()));
  EXPECT_EQ(max_e, cli["max_abs_error_m"].get<double>());
  EXPECT_EQ(s.stop(), 0);
}

TEST(Serve, AnInvalidValueAnswers400WithTheMessageOfTheCli) {
  ServeProcess s({"--scenarios", scenarios_dir()});
  auto c = s.client();
  const std::vector<std::string> sets = {"pid.kp_v_per_m=-1"};
  const std::string expected = cli_error("paper.toml", sets);
  ASSERT_NE(expected.find("kp_v_per_m"), std::string::npos) << expected;
  const auto r = post(c, "/api/run", {{"scenario", "paper.toml"}, {"overrides", sets}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_EQ(json::parse(r->body)["error"], expected);
  // The form's check gives the same text beside the field, and only there.
  const auto v = post(c, "/api/scenario",
                      {{"scenario", "paper.toml"}, {"overrides", {"pid.kp_v_per_m=-1", "pid.ki_v_per_m_s=600"}}});
  ASSERT_TRUE(v);
  EXPECT_EQ(v->status, 400);
  const json fields = json::parse(v->body)["fields"];
  EXPECT_EQ(fields.size(), 1u) << fields.dump();
  EXPECT_EQ(fields["pid.kp_v_per_m"], expected);
  // An uploaded text with a syntax error: the loader's file:line message, named after the upload.
  const auto u = post(c, "/api/run", {{"toml", "[pid]\nkp_v_per_m = = 3\n"}, {"filename", "mine.toml"}});
  ASSERT_TRUE(u);
  EXPECT_EQ(u->status, 400);
  EXPECT_EQ(json::parse(u->body)["error"].get<std::string>().rfind("mine.toml:2:", 0), 0u) << u->body;
  // Malformed requests are refused, never a crash: not JSON, not an object, not JSON's type.
  for (const std::string& body : {std::string("{"), std::string("[1]"), std::string("\"x\"")}) {
    const auto m = c.Post("/api/run", body, "application/json");
    ASSERT_TRUE(m);
    EXPECT_EQ(m->status, 400) << body;
  }
  const auto t = c.Post("/api/run", json{{"scenario", "paper.toml"}}.dump(), "text/plain");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->status, 400);
  const auto k = post(c, "/api/run", {{"scenario", "paper.toml"}, {"controller", "nope"}});
  ASSERT_TRUE(k);
  EXPECT_EQ(k->status, 400);
  EXPECT_NE(k->body.find("unknown controller"), std::string::npos) << k->body;
  EXPECT_EQ(s.stop(), 0);
}

TEST(Serve, AnOversizeBodyIsRefusedAndTheServerGoesOn) {
  ServeProcess s({"--scenarios", scenarios_dir(), "--max-body-bytes", "65536"});
  auto c = s.client();
  const std::string big = json{{"toml", std::string(70000, '#')}}.dump();
  const auto r = c.Post("/api/run", big, "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413);
  const auto ok = c.Get("/api/schema");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200);
  EXPECT_EQ(s.stop(), 0);
}

TEST(Serve, NoFileOutsideTheScenariosFolderIsRead) {
  const cats::test::TempDir tmp;
  fs::create_directories(tmp / "scenarios");
  fs::copy_file(cats::test::paper_scenario(), tmp / "scenarios" / "paper.toml");
  // A valid scenario outside the folder, and a link to it inside.
  tmp.write("outside.toml", "[scenario]\nname = \"outside\"\n");
  fs::create_symlink(tmp / "outside.toml", tmp / "scenarios" / "link.toml");
  tmp.write("secret.csv", "t_s,value_n\n0,1\n1,1\n");
  ServeProcess s({"--scenarios", (tmp / "scenarios").string()});
  auto c = s.client();
  for (const char* path :
       {"/api/scenarios/..%2Foutside.toml", "/api/scenarios/../outside.toml", "/api/scenarios/link.toml",
        "/api/scenarios/%2E%2E%2Foutside.toml", "/api/scenarios/.hidden.toml", "/../outside.toml"}) {
    const auto r = c.Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_GE(r->status, 400) << path;
    EXPECT_EQ(r->body.find("outside\""), std::string::npos) << path;
  }
  for (const char* name : {"../outside.toml", "link.toml", "/etc/passwd", "..", "paper.toml/../../outside.toml"}) {
    const auto r = post(c, "/api/run", {{"scenario", name}});
    ASSERT_TRUE(r) << name;
    EXPECT_EQ(r->status, 400) << name << ": " << r->body;
  }
  // A scenario text that names a file (a CSV signal) is refused before the file is opened,
  // also when an override names it; an upload's name is only a name.
  const std::string csv = (tmp / "secret.csv").string();
  const auto u = post(c, "/api/run",
                      {{"toml", "[load]\ntype = \"csv\"\nfile = \"" + csv +
                                    "\"\ntime_column = \"t_s\"\nvalue_column = \"value_n\"\n"}});
  ASSERT_TRUE(u);
  EXPECT_EQ(u->status, 400);
  EXPECT_NE(u->body.find("type = \\\"csv\\\""), std::string::npos) << u->body;
  const auto o = post(c, "/api/run",
                      {{"scenario", "paper.toml"}, {"overrides", {"load.type=\"csv\"", "load.file=\"" + csv + "\""}}});
  ASSERT_TRUE(o);
  EXPECT_EQ(o->status, 400) << o->body;
  const auto n = post(c, "/api/scenario", {{"toml", "[scenario]\nduration_s = 1\n"}, {"filename", "../../etc/x.toml"}});
  ASSERT_TRUE(n);
  EXPECT_EQ(n->status, 200) << n->body;
  EXPECT_EQ(json::parse(n->body)["name"], "upload");
  // The shipped file itself is served.
  const auto p = c.Get("/api/scenarios/paper.toml");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->status, 200);
  EXPECT_EQ(p->body, cats::test::read_text(cats::test::paper_scenario()));
  EXPECT_EQ(s.stop(), 0);
}

TEST(Serve, OnlyLoopbackHostsAreAnsweredAndBindingElsewhereNeedsAFlag) {
  ServeProcess s({"--scenarios", scenarios_dir()});
  auto c = s.client();
  const auto evil = c.Get("/api/schema", httplib::Headers{{"Host", "evil.example:80"}});
  ASSERT_TRUE(evil);
  EXPECT_EQ(evil->status, 403);
  EXPECT_EQ(s.stop(), 0);
  const auto o = cats::test::run_shell(cats::test::shell_quote(CATS_CLI) + " serve --host 0.0.0.0 --port 0");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.out.find("--allow-remote"), std::string::npos) << o.out;
}

TEST(Serve, AClientThatHangsUpCancelsItsRun) {
  ServeProcess s({"--scenarios", scenarios_dir(), "--workers", "1", "--queue", "0", "--run-timeout-s", "600"});
  std::atomic<int> lines{0};
  start_long_run(s, 3, &lines).join();  // queued, progress, progress: then the client is gone
  EXPECT_GE(lines.load(), 3);
  // The run stops (it would take minutes), and the worker is free for the next.
  EXPECT_TRUE(wait_for(s, [](const json& st) { return st.value("stopped", 0) == 1 && st.value("running", 1) == 0; }))
      << status_of(s).dump();
  auto c = s.client();
  const auto r = post(c, "/api/run", {{"scenario", "paper.toml"}, {"overrides", {"scenario.duration_s=0.5"}}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(lines_of(r->body).back()["type"], "result");
  EXPECT_EQ(s.stop(), 0);
}

TEST(Serve, AFullQueueAnswers503AndARunOverItsBudgetStops) {
  ServeProcess s({"--scenarios", scenarios_dir(), "--workers", "1", "--queue", "1", "--run-timeout-s", "2"});
  std::thread first = start_long_run(s, 1000000);
  ASSERT_TRUE(wait_for(s, [](const json& st) { return st.value("running", 0) == 1; }));
  std::thread second = start_long_run(s, 1000000);
  ASSERT_TRUE(wait_for(s, [](const json& st) { return st.value("queued", 0) == 1; }));
  auto c = s.client();
  const auto r = post(c, "/api/run", {{"scenario", "paper.toml"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503);
  EXPECT_NE(r->body.find("busy"), std::string::npos);
  // Each long run is stopped by its 2 s budget (10^9 steps do not fit), and says so.
  first.join();
  second.join();
  // (A worker counts itself free just after the stream's last line.)
  EXPECT_TRUE(wait_for(s, [](const json& st) { return st.value("running", 1) == 0 && st.value("queued", 1) == 0; }));
  const json st = status_of(s);
  EXPECT_EQ(st["stopped"], 2) << st.dump();
  EXPECT_EQ(st["refused"], 1) << st.dump();
  EXPECT_EQ(s.stop(), 0);
}

TEST(Serve, SweepAndMonteCarloGiveTheRowsOfCatsSweep) {
  ServeProcess s({"--scenarios", scenarios_dir()});
  auto c = s.client();
  // pid.* is crossed with pid's runs only: 2 pid rows and 1 dobapc row.
  const auto r = post(c, "/api/sweep",
                      {{"scenario", "paper.toml"},
                       {"overrides", {"scenario.duration_s=2"}},
                       {"controllers", {"pid", "dobapc"}},
                       {"axes", {{{"key", "pid.kp_v_per_m"}, {"values", {"1000", "3000"}}}}}});
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json sweep = lines_of(r->body).back();
  ASSERT_EQ(sweep["type"], "result") << r->body.substr(0, 300);
  ASSERT_EQ(sweep["rows"].size(), 3u);
  EXPECT_EQ(sweep["rows"][1]["values"][0], "3000");
  EXPECT_EQ(sweep["rows"][2]["controller"], "dobapc");
  EXPECT_EQ(sweep["rows"][2]["values"][0], "");
  const json cli = cli_run("paper.toml", {"scenario.duration_s=2", "pid.kp_v_per_m=3000"});
  EXPECT_EQ(sweep["rows"][1]["metrics"]["max_abs_error_m"].get<double>(), cli["max_abs_error_m"].get<double>());

  // Monte Carlo: the draws of cats sweep --sample (the same seed, the same values) and their metrics.
  const std::string sample = "plant.inertia_kg_m2=uniform(1.96e6,2.94e6)";
  const auto m = post(c, "/api/sweep",
                      {{"scenario", "paper.toml"},
                       {"overrides", {"scenario.duration_s=1"}},
                       {"controllers", {"pid"}},
                       {"samples", {sample}},
                       {"runs", 3},
                       {"seed", 7}});
  ASSERT_TRUE(m);
  ASSERT_EQ(m->status, 200) << m->body;
  const json mc = lines_of(m->body).back();
  ASSERT_EQ(mc["rows"].size(), 3u) << m->body.substr(0, 300);
  const cats::test::TempDir tmp;
  const auto o = cats::test::run_shell(
      "cd " + cats::test::shell_quote(scenarios_dir()) + " && " + cats::test::shell_quote(CATS_CLI) +
      " sweep paper.toml --set scenario.duration_s=1 --controllers pid --runs 3 --seed 7 --sample " +
      cats::test::shell_quote(sample) + " --out " + cats::test::shell_quote((tmp / "sw").string()));
  ASSERT_EQ(o.status, 0) << o.out;
  std::istringstream csv(cats::test::read_text(tmp / "sw" / "sweep.csv"));
  std::string header, line;
  std::getline(csv, header);
  std::vector<std::string> names;
  for (std::stringstream h(header); std::getline(h, line, ',');) names.push_back(line);
  const auto col = [&](const std::string& n) { return std::find(names.begin(), names.end(), n) - names.begin(); };
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_TRUE(std::getline(csv, line));
    std::vector<std::string> cells;
    for (std::stringstream l(line); std::getline(l, header, ',');) cells.push_back(header);
    EXPECT_EQ(mc["rows"][i]["drawn"][0].get<double>(), std::stod(cells[col("plant.inertia_kg_m2")])) << i;
    EXPECT_EQ(mc["rows"][i]["metrics"]["max_abs_error_m"].get<double>(), std::stod(cells[col("max_abs_error_m")])) << i;
  }
  // A sweep beyond the server's limit, or with an unknown key, is refused before it runs.
  const auto big = post(c, "/api/sweep", {{"scenario", "paper.toml"}, {"samples", {sample}}, {"runs", 100000}});
  ASSERT_TRUE(big);
  EXPECT_EQ(big->status, 400);
  const auto bad =
      post(c, "/api/sweep", {{"scenario", "paper.toml"}, {"axes", {{{"key", "pid.nope"}, {"values", {"1"}}}}}});
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_EQ(s.stop(), 0);
}

// The bounded load test: 50 concurrent runs of paper.toml on 2 workers and a queue of 4. Every
// answer is the correct result or a 503; the server's peak memory stays bounded; it exits cleanly.
TEST(Serve, FiftyConcurrentRunsAreAnsweredOrRefused) {
  ServeProcess s({"--scenarios", scenarios_dir(), "--workers", "2", "--queue", "4"});
  const json cli = cli_run("paper.toml", {});
  constexpr int kClients = 50;
  std::vector<int> status(kClients, 0);
  std::vector<double> latency_s(kClients, 0.0), max_e(kClients, 0.0);
  std::vector<std::string> errors(kClients);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      auto c = s.client();
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = post(c, "/api/run", {{"scenario", "paper.toml"}});
      latency_s[i] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!r) {
        errors[i] = httplib::to_string(r.error());
        return;
      }
      status[i] = r->status;
      if (r->status == 200) {
        const json last = lines_of(r->body).back();
        if (last["type"] == "result") max_e[i] = last["metrics"]["max_abs_error_m"].get<double>();
      }
    });
  }
  for (auto& t : clients) t.join();
  int ok = 0, refused = 0;
  std::vector<double> served;
  for (int i = 0; i < kClients; ++i) {
    if (status[i] == 200) {
      ++ok;
      EXPECT_EQ(max_e[i], cli["max_abs_error_m"].get<double>()) << i;
      served.push_back(latency_s[i]);
    } else {
      EXPECT_EQ(status[i], 503) << i << ": " << errors[i];
      ++refused;
    }
  }
  EXPECT_GE(ok, 6);  // at least the workers and the queue were served
  std::sort(served.begin(), served.end());
  std::sort(latency_s.begin(), latency_s.end());
  auto pct = [](const std::vector<double>& v, double p) {
    return v.empty() ? NAN : v[static_cast<std::size_t>(p * double(v.size() - 1))];
  };
  const long peak_kb = s.peak_rss_kb();
  std::printf(
      "load: %d requests, %d answered, %d refused (503); latency of answered runs p50 %.3f s, p90 %.3f s, max %.3f s; "
      "of all p50 %.3f s; server peak RSS %ld kB\n",
      kClients, ok, refused, pct(served, 0.5), pct(served, 0.9), pct(served, 1.0), pct(latency_s, 0.5), peak_kb);
  // 6 jobs at most hold a result (~2 MB of JSON each): far below 400 MB whatever the load.
  EXPECT_GT(peak_kb, 0);
  EXPECT_LT(peak_kb, 400 * 1024);
  const json st = status_of(s);
  EXPECT_EQ(st["accepted"].get<int>() + st["refused"].get<int>(), kClients) << st.dump();
  EXPECT_EQ(s.stop(), 0);
}

}  // namespace
