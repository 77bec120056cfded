#pragma once
// Modbus TCP for cats shadow (client) and cats plc-sim (server), on Debian's libmodbus
// (docs/observe.md). The register layout is the map's (cats/io/register_map.hpp).
#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "cats/io/register_map.hpp"

struct _modbus;
struct _modbus_mapping_t;

namespace cats::cli {

// "HOST:PORT" with HOST an IPv4 address. Without allow_remote a host outside 127.0.0.0/8 is
// refused (ScenarioError): by default cats talks to this machine only.
struct Endpoint {
  std::string host;
  int port = 0;
};
[[nodiscard]] Endpoint parse_endpoint(const std::string& text, std::string_view option, bool allow_remote);

class ModbusClient {
 public:
  // timeout_s: how long a request may wait for its answer.
  ModbusClient(const Endpoint& at, int unit_id, double timeout_s);
  ~ModbusClient();
  ModbusClient(const ModbusClient&) = delete;
  ModbusClient& operator=(const ModbusClient&) = delete;
  bool connect() noexcept;
  void close() noexcept;
  [[nodiscard]] bool connected() const noexcept { return connected_; }
  // false on failure (error() says why).
  bool read(RegisterTable table, int start, std::span<std::uint16_t> regs) noexcept;
  bool write(int start, std::span<const std::uint16_t> regs) noexcept;
  [[nodiscard]] const std::string& error() const noexcept { return error_; }

 private:
  _modbus* ctx_ = nullptr;
  bool connected_ = false;
  std::string error_;
};

// A Modbus TCP server with the map's registers, serving up to kMaxClients connections from one
// thread, and counting every write per holding-register address (and any coil write).
class ModbusServer {
 public:
  static constexpr std::size_t kMaxClients = 4;
  ModbusServer(const Endpoint& at, const RegisterMap& map);
  ~ModbusServer();
  ModbusServer(const ModbusServer&) = delete;
  ModbusServer& operator=(const ModbusServer&) = delete;
  void listen();             // throws std::runtime_error when the address cannot be bound
  void drop_all() noexcept;  // closes every connection and the listening socket (a simulated outage)
  [[nodiscard]] bool listening() const noexcept { return listen_fd_ >= 0; }
  // The sensor block's registers, written before they are served.
  [[nodiscard]] std::span<std::uint16_t> sensor_registers() noexcept;
  // Serves requests until the monotonic clock reaches deadline_ns.
  void serve_until(std::int64_t deadline_ns) noexcept;
  [[nodiscard]] const std::map<int, std::uint64_t>& holding_writes() const noexcept { return holding_writes_; }
  [[nodiscard]] std::uint64_t coil_writes() const noexcept { return coil_writes_; }
  [[nodiscard]] std::uint64_t requests() const noexcept { return requests_; }
  [[nodiscard]] std::uint64_t connections() const noexcept { return connections_; }

 private:
  void record_writes(const std::uint8_t* req, int length) noexcept;
  _modbus* ctx_ = nullptr;
  _modbus_mapping_t* mapping_ = nullptr;
  const RegisterMap& map_;
  int listen_fd_ = -1;
  std::array<int, kMaxClients> clients_{};
  std::vector<std::uint8_t> request_;
  std::map<int, std::uint64_t> holding_writes_;
  std::uint64_t coil_writes_ = 0, requests_ = 0, connections_ = 0;
};

// CLOCK_MONOTONIC in nanoseconds.
[[nodiscard]] std::int64_t monotonic_ns() noexcept;
// Sleeps until the monotonic clock reaches t_ns (clock_nanosleep, TIMER_ABSTIME).
void sleep_until_ns(std::int64_t t_ns) noexcept;

}  // namespace cats::cli
