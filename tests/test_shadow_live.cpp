// cats shadow against cats plc-sim on loopback (docs/observe.md): both really started, 10 s at
// 1 ms, a connection outage in the middle; every process stopped by its id.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "support.hpp"

extern char** environ;

namespace cats {
namespace {

using test::TempDir;

// A child process started with an argument vector (no shell), its output in a file; stopped by its pid.
class Child {
 public:
  Child(std::vector<std::string> args, const std::filesystem::path& log) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Child() { stop(); }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  [[nodiscard]] pid_t pid() const { return pid_; }
  // Waits up to timeout for the exit; returns the exit status, or -1 (still running: killed).
  int wait_for(std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (pid_ > 0) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      if (std::chrono::steady_clock::now() > end) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    stop();
    return -1;
  }
  // SIGTERM, then its exit status.
  int terminate(std::chrono::seconds timeout) {
    if (pid_ > 0) kill(pid_, SIGTERM);
    return wait_for(timeout);
  }
  void stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

int free_port() {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  close(s);
  return ntohs(a.sin_port);
}

bool accepts(int port) {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool ok = connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  close(s);
  return ok;
}

// The named columns of a CSV cats wrote.
std::map<std::string, std::vector<double>> read_columns(const std::filesystem::path& file,
                                                        const std::vector<std::string>& names) {
  std::istringstream in(test::read_text(file));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::stringstream h(line); std::getline(h, line, ',');) header.push_back(line);
  std::map<std::string, std::vector<double>> out;
  std::vector<std::size_t> idx;
  for (const std::string& n : names) {
    const auto it = std::find(header.begin(), header.end(), n);
    EXPECT_NE(it, header.end()) << n << " in " << file;
    idx.push_back(static_cast<std::size_t>(it - header.begin()));
  }
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    for (std::stringstream r(line); std::getline(r, line, ',');) cells.push_back(line);
    for (std::size_t i = 0; i < names.size(); ++i) out[names[i]].push_back(std::stod(cells.at(idx[i])));
  }
  return out;
}

TEST(ShadowLive, TenSecondsAtOneMillisecondBesidePlcSimWithAnOutage) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats command was not built";
  TempDir dir;
  const int port = free_port();
  const std::string endpoint = "127.0.0.1:" + std::to_string(port);
  const std::string scenario = test::paper_scenario().string();
  const std::string map = (std::filesystem::path(CATS_SOURCE_DIR) / "scenarios" / "shadow" / "plc-map.toml").string();
  // The PLC's plant runs 13 s (the shadow starts after it listens); its connections drop at 5 s for 0.3 s.
  Child plc({CATS_CLI, "plc-sim", "--scenario", scenario, "--set", "scenario.duration_s=13", "--set",
             "control.sample_period_s=1e-3", "--map", map, "--modbus-listen", endpoint, "--drop-at-s", "5",
             "--outage-s", "0.3", "--out", (dir / "plc").string()},
            dir / "plc.log");
  ASSERT_GT(plc.pid(), 0);
  bool up = false;
  for (int i = 0; i < 600 && !up; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    up = accepts(port);
  }
  ASSERT_TRUE(up) << test::read_text(dir / "plc.log");
  Child shadow({CATS_CLI, "shadow", "--scenario", scenario, "--set", "control.sample_period_s=1e-3", "--modbus",
                endpoint, "--map", map, "--duration-s", "10", "--out", (dir / "shadow").string()},
               dir / "shadow.log");
  ASSERT_GT(shadow.pid(), 0);
  ASSERT_EQ(shadow.wait_for(std::chrono::seconds(60)), 0) << test::read_text(dir / "shadow.log");
  const int plc_status = plc.terminate(std::chrono::seconds(30));
  EXPECT_TRUE(plc_status == 0 || plc_status == 143) << plc_status << test::read_text(dir / "plc.log");
  const std::string shadow_log = test::read_text(dir / "shadow.log");

  // Server side: every register written lies in the shadow block [100, 110), each written by every step's one request.
  const nlohmann::json plc_json = nlohmann::json::parse(test::read_text(dir / "plc" / "plc-sim.json"));
  const nlohmann::json sj = nlohmann::json::parse(test::read_text(dir / "shadow" / "shadow.json"));
  EXPECT_EQ(plc_json["coil_writes"], 0);
  ASSERT_FALSE(plc_json["holding_register_writes"].empty());
  for (const auto& [address, count] : plc_json["holding_register_writes"].items()) {
    const int a = std::stoi(address);
    EXPECT_TRUE(a >= 100 && a < 110) << "register " << a << " written " << count << " times";
    EXPECT_LE(count.get<std::uint64_t>(), sj["steps"].get<std::uint64_t>());
  }
  EXPECT_EQ(plc_json["holding_register_writes"].size(), 10u);

  // The period's accounting: every period ran or was skipped after an overrun.
  const auto periods = sj["periods"].get<std::uint64_t>(), skipped = sj["periods_skipped"].get<std::uint64_t>();
  EXPECT_EQ(periods + skipped, 10000u);
  EXPECT_LE(sj["overruns"].get<std::uint64_t>(), periods);
  EXPECT_LE(sj["overruns"].get<std::uint64_t>(), skipped);
  // The outage: lost, reported, reconnected, and the shadow went on.
  EXPECT_GE(sj["connection_losses"].get<int>(), 1) << shadow_log;
  EXPECT_GE(sj["reconnects"].get<int>(), 1) << shadow_log;
  EXPECT_NE(shadow_log.find("connection lost"), std::string::npos) << shadow_log;
  EXPECT_NE(shadow_log.find("reconnected"), std::string::npos) << shadow_log;
  const auto rows = read_columns(dir / "shadow" / "shadow.csv", {"t_s", "plc_counter", "observer_t_hat_nm",
                                                                 "shadow_t_hat_nm", "u_shadow_v", "load_torque_nm"});
  const std::vector<double>& counter = rows.at("plc_counter");
  ASSERT_GT(counter.size(), 2000u) << shadow_log;  // a loaded CI machine misses samples; every one is counted
  EXPECT_EQ(counter.size(), sj["steps"].get<std::size_t>());
  // The outage is the largest jump of the PLC's counter between two steps, and the shadow went on after it.
  std::size_t jump_at = 0;
  for (std::size_t k = 1; k < counter.size(); ++k) {
    if (counter[k] - counter[k - 1] > counter[jump_at] - (jump_at > 0 ? counter[jump_at - 1] : counter[0])) jump_at = k;
  }
  ASSERT_GT(jump_at, 0u);
  EXPECT_GE(counter[jump_at] - counter[jump_at - 1], 250.0);
  EXPECT_NEAR(counter[jump_at - 1], 5000.0, 50.0);  // dropped at plant time 5 s
  EXPECT_GT(counter.size() - jump_at, 500u) << "too few samples after the outage";
  EXPECT_GE(sj["missed_samples"].get<std::uint64_t>(), 250u);  // the 0.3 s outage, at least

  // cats observe on the shadow's log gives the shadow's estimates and commands, to the bit.
  const auto replay =
      test::run_shell(test::shell_quote(CATS_CLI) + " observe " +
                      test::shell_quote((dir / "shadow" / "shadow.csv").string()) + " --scenario " +
                      test::shell_quote(scenario) + " --no-figures --out " + test::shell_quote((dir / "obs").string()));
  ASSERT_EQ(replay.status, 0) << replay.out;
  const auto obs =
      read_columns(dir / "obs" / "observe.csv", {"t_s", "observer_t_hat_nm", "shadow_t_hat_nm", "u_shadow_v"});
  for (const char* c : {"t_s", "observer_t_hat_nm", "shadow_t_hat_nm", "u_shadow_v"}) {
    ASSERT_EQ(obs.at(c).size(), rows.at(c).size()) << c;
    for (std::size_t k = 0; k < rows.at(c).size(); ++k) ASSERT_EQ(obs.at(c)[k], rows.at(c)[k]) << c << " at row " << k;
  }
  std::cout << "shadow.json: " << sj.dump() << "\n";
}

}  // namespace
}  // namespace cats
