#include "modbus.hpp"

#include <arpa/inet.h>
#include <dlfcn.h>
#include <fmt/format.h>
#include <modbus/modbus.h>
#include <sys/select.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include "cats/scenario/scenario.hpp"

namespace cats::cli {

namespace {

// libmodbus is opened when a Modbus command first needs it, not linked: every other cats command
// then starts without mapping it (about 0.5-1 ms a process on this machine, measured with
// `cats --version`; issue 10 keeps start-up short).
struct ModbusLibrary {
// clang-format off
#define CATS_MODBUS_FUNCTIONS(X)                                                                             \
  X(modbus_new_tcp) X(modbus_set_slave) X(modbus_set_response_timeout) X(modbus_set_error_recovery)         \
  X(modbus_free) X(modbus_connect) X(modbus_close) X(modbus_strerror) X(modbus_read_input_registers)         \
  X(modbus_read_registers) X(modbus_write_registers) X(modbus_mapping_new) X(modbus_mapping_free)            \
  X(modbus_tcp_listen) X(modbus_get_header_length) X(modbus_tcp_accept) X(modbus_set_socket)                 \
  X(modbus_receive) X(modbus_reply)
// clang-format on
#define CATS_MODBUS_POINTER(f) decltype(&::f) f = nullptr;
  CATS_MODBUS_FUNCTIONS(CATS_MODBUS_POINTER)
#undef CATS_MODBUS_POINTER
};

const ModbusLibrary& mb() {
  static const ModbusLibrary lib = [] {
    void* h = dlopen("libmodbus.so.5", RTLD_NOW | RTLD_LOCAL);
    if (h == nullptr) {
      const char* why = dlerror();
      throw std::runtime_error(
          fmt::format("cannot load libmodbus (Debian: libmodbus5): {}", why != nullptr ? why : "?"));
    }
    ModbusLibrary l;
#define CATS_MODBUS_RESOLVE(f)                         \
  l.f = reinterpret_cast<decltype(l.f)>(dlsym(h, #f)); \
  if (l.f == nullptr) throw std::runtime_error(fmt::format("libmodbus.so.5 has no {}", #f));
    CATS_MODBUS_FUNCTIONS(CATS_MODBUS_RESOLVE)
#undef CATS_MODBUS_RESOLVE
    return l;
  }();
  return lib;
}

}  // namespace

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_until_ns(std::int64_t t_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

Endpoint parse_endpoint(const std::string& text, std::string_view option, bool allow_remote) {
  const auto colon = text.rfind(':');
  auto bad = [&](std::string_view why) {
    return ScenarioError(
        fmt::format("{} {}: expected HOST:PORT with HOST an IPv4 address and PORT in 1…65535 ({})", option, text, why));
  };
  if (colon == std::string::npos || colon == 0) throw bad("no ':'");
  Endpoint e;
  e.host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos)
    throw bad("the port");
  e.port = std::stoi(port);
  if (e.port < 1 || e.port > 65535) throw bad("the port");
  in_addr addr{};
  if (inet_pton(AF_INET, e.host.c_str(), &addr) != 1) throw bad("the host");
  const bool loopback = (ntohl(addr.s_addr) >> 24) == 127;
  if (!loopback && !allow_remote) {
    throw ScenarioError(
        fmt::format("{} {}: {} is not on this machine (127.0.0.0/8); cats talks to another host only "
                    "with --allow-remote",
                    option, text, e.host));
  }
  return e;
}

ModbusClient::ModbusClient(const Endpoint& at, int unit_id, double timeout_s) {
  ctx_ = mb().modbus_new_tcp(at.host.c_str(), at.port);
  if (ctx_ == nullptr) throw std::runtime_error(fmt::format("modbus_new_tcp: {}", mb().modbus_strerror(errno)));
  mb().modbus_set_slave(ctx_, unit_id);
  const double t = std::clamp(timeout_s, 1e-4, 10.0);
  const auto sec = static_cast<std::uint32_t>(t);
  const auto usec = static_cast<std::uint32_t>((t - sec) * 1e6);
  mb().modbus_set_response_timeout(ctx_, sec, usec);
  mb().modbus_set_error_recovery(ctx_, MODBUS_ERROR_RECOVERY_NONE);
}

ModbusClient::~ModbusClient() {
  close();
  mb().modbus_free(ctx_);
}

bool ModbusClient::connect() noexcept {
  if (connected_) return true;
  if (mb().modbus_connect(ctx_) == -1) {
    error_ = mb().modbus_strerror(errno);
    return false;
  }
  connected_ = true;
  return true;
}

void ModbusClient::close() noexcept {
  if (connected_) mb().modbus_close(ctx_);
  connected_ = false;
}

bool ModbusClient::read(RegisterTable table, int start, std::span<std::uint16_t> regs) noexcept {
  const int n = static_cast<int>(regs.size());
  const int got = table == RegisterTable::input ? mb().modbus_read_input_registers(ctx_, start, n, regs.data())
                                                : mb().modbus_read_registers(ctx_, start, n, regs.data());
  if (got != n) {
    error_ = got == -1 ? mb().modbus_strerror(errno) : fmt::format("{} registers of {}", got, n);
    return false;
  }
  return true;
}

bool ModbusClient::write(int start, std::span<const std::uint16_t> regs) noexcept {
  const int n = static_cast<int>(regs.size());
  const int put = mb().modbus_write_registers(ctx_, start, n, regs.data());
  if (put != n) {
    error_ = put == -1 ? mb().modbus_strerror(errno) : fmt::format("{} registers of {}", put, n);
    return false;
  }
  return true;
}

ModbusServer::ModbusServer(const Endpoint& at, const RegisterMap& map) : map_(map) {
  clients_.fill(-1);
  ctx_ = mb().modbus_new_tcp(at.host.c_str(), at.port);
  if (ctx_ == nullptr) throw std::runtime_error(fmt::format("modbus_new_tcp: {}", mb().modbus_strerror(errno)));
  const bool holding_sensors = map.sensor_table == RegisterTable::holding;
  const int holding =
      std::max(map.shadow.start + map.shadow.count, holding_sensors ? map.sensors.start + map.sensors.count : 0);
  const int input = holding_sensors ? 0 : map.sensors.start + map.sensors.count;
  mapping_ = mb().modbus_mapping_new(0, 0, holding, input);
  if (mapping_ == nullptr) throw std::runtime_error(fmt::format("modbus_mapping_new: {}", mb().modbus_strerror(errno)));
  request_.resize(MODBUS_TCP_MAX_ADU_LENGTH);
}

ModbusServer::~ModbusServer() {
  drop_all();
  mb().modbus_mapping_free(mapping_);
  mb().modbus_free(ctx_);
}

void ModbusServer::listen() {
  listen_fd_ = mb().modbus_tcp_listen(ctx_, static_cast<int>(kMaxClients));
  if (listen_fd_ < 0) throw std::runtime_error(fmt::format("modbus_tcp_listen: {}", mb().modbus_strerror(errno)));
}

void ModbusServer::drop_all() noexcept {
  for (int& fd : clients_) {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
  if (listen_fd_ >= 0) ::close(listen_fd_);
  listen_fd_ = -1;
}

std::span<std::uint16_t> ModbusServer::sensor_registers() noexcept {
  std::uint16_t* table =
      map_.sensor_table == RegisterTable::input ? mapping_->tab_input_registers : mapping_->tab_registers;
  return {table + map_.sensors.start, static_cast<std::size_t>(map_.sensors.count)};
}

void ModbusServer::record_writes(const std::uint8_t* req, int length) noexcept {
  const int h = mb().modbus_get_header_length(ctx_);
  if (length < h + 5) return;
  auto word = [&](int i) { return (static_cast<int>(req[h + i]) << 8) | req[h + i + 1]; };
  const int function = req[h];
  int address = -1, count = 0;
  switch (function) {
    case MODBUS_FC_WRITE_SINGLE_REGISTER:
    case MODBUS_FC_MASK_WRITE_REGISTER:
      address = word(1), count = 1;
      break;
    case MODBUS_FC_WRITE_MULTIPLE_REGISTERS:
      address = word(1), count = word(3);
      break;
    case MODBUS_FC_WRITE_AND_READ_REGISTERS:
      if (length >= h + 9) address = word(5), count = word(7);
      break;
    case MODBUS_FC_WRITE_SINGLE_COIL:
    case MODBUS_FC_WRITE_MULTIPLE_COILS:
      ++coil_writes_;
      return;
    default:
      return;
  }
  for (int a = address; a >= 0 && a < address + count && a <= 65535; ++a) ++holding_writes_[a];
}

void ModbusServer::serve_until(std::int64_t deadline_ns) noexcept {
  while (true) {
    const std::int64_t left = deadline_ns - monotonic_ns();
    if (left <= 0) return;
    fd_set set;
    FD_ZERO(&set);
    int top = -1;
    if (listen_fd_ >= 0) {
      FD_SET(listen_fd_, &set);
      top = listen_fd_;
    }
    for (int fd : clients_) {
      if (fd >= 0) {
        FD_SET(fd, &set);
        top = std::max(top, fd);
      }
    }
    timeval tv{static_cast<time_t>(left / 1'000'000'000), static_cast<suseconds_t>((left % 1'000'000'000) / 1000)};
    const int ready = select(top + 1, &set, nullptr, nullptr, &tv);
    if (ready <= 0) {
      if (ready < 0 && errno != EINTR) return;
      continue;
    }
    if (listen_fd_ >= 0 && FD_ISSET(listen_fd_, &set)) {
      int fd = listen_fd_;
      const int client = mb().modbus_tcp_accept(ctx_, &fd);
      if (client >= 0) {
        auto slot = std::find(clients_.begin(), clients_.end(), -1);
        if (slot == clients_.end()) {
          ::close(client);  // full: refused
        } else {
          *slot = client;
          ++connections_;
        }
      }
    }
    for (int& fd : clients_) {
      if (fd < 0 || !FD_ISSET(fd, &set)) continue;
      mb().modbus_set_socket(ctx_, fd);
      const int n = mb().modbus_receive(ctx_, request_.data());
      if (n > 0) {
        ++requests_;
        record_writes(request_.data(), n);
        mb().modbus_reply(ctx_, request_.data(), n, mapping_);
      } else if (n == -1) {
        ::close(fd);  // the client went away (or sent garbage)
        fd = -1;
      }
    }
  }
}

}  // namespace cats::cli
