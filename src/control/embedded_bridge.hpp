#pragma once
// The C++ side of cats_embedded (embedded/include/cats_embedded/cats_embedded.h): one traits
// struct per scalar type naming its C functions, so that the controllers' sampled paths are
// written once for double and float. Internal to src/control.
#include <cmath>
#include <limits>
#include <span>

#include "cats/control/controller.hpp"
#include "cats_embedded/cats_embedded.h"

namespace cats::embedded {

template <class R>
struct Api;

#define CATS_EMBEDDED_API(REAL, S)                                                   \
  template <>                                                                        \
  struct Api<REAL> {                                                                 \
    using Measurement = cats_measurement##S;                                         \
    using Reference = cats_reference##S;                                             \
    using Range = cats_measurement_range##S;                                         \
    using Pid = cats_pid##S;                                                         \
    using PidParams = cats_pid_params##S;                                            \
    using PidMemory = cats_pid_memory##S;                                            \
    using Dobapc = cats_dobapc##S;                                                   \
    using DobapcParams = cats_dobapc_params##S;                                      \
    using DobapcMemory = cats_dobapc_memory##S;                                      \
    using DobapcTerms = cats_dobapc_terms##S;                                        \
    using Adrc = cats_adrc##S;                                                       \
    using AdrcParams = cats_adrc_params##S;                                          \
    using AdrcMemory = cats_adrc_memory##S;                                          \
    static constexpr auto pid_defaults = &cats_pid_default_params##S;                \
    static constexpr auto pid_init = &cats_pid_init##S;                              \
    static constexpr auto pid_command = &cats_pid_command##S;                        \
    static constexpr auto pid_advance = &cats_pid_advance##S;                        \
    static constexpr auto pid_update = &cats_pid_update##S;                          \
    static constexpr auto dobapc_defaults = &cats_dobapc_default_params##S;          \
    static constexpr auto dobapc_init = &cats_dobapc_init##S;                        \
    static constexpr auto dobapc_evaluate = &cats_dobapc_evaluate##S;                \
    static constexpr auto dobapc_command = &cats_dobapc_command##S;                  \
    static constexpr auto dobapc_advance = &cats_dobapc_advance##S;                  \
    static constexpr auto dobapc_update = &cats_dobapc_update##S;                    \
    static constexpr auto adrc_defaults = &cats_adrc_default_params##S;              \
    static constexpr auto adrc_init = &cats_adrc_init##S;                            \
    static constexpr auto adrc_command = &cats_adrc_command##S;                      \
    static constexpr auto adrc_advance = &cats_adrc_advance##S;                      \
    static constexpr auto adrc_update = &cats_adrc_update##S;                        \
  };
CATS_EMBEDDED_API(double, _d)
CATS_EMBEDDED_API(float, _f)
#undef CATS_EMBEDDED_API

template <class R>
[[nodiscard]] typename Api<R>::Measurement measurement(const Measurement& y) noexcept {
  return {static_cast<R>(y.x_m), static_cast<R>(y.v_mps), static_cast<R>(y.p1_pa), static_cast<R>(y.p2_pa)};
}

template <class R>
[[nodiscard]] typename Api<R>::Reference reference(const Reference& r) noexcept {
  return {static_cast<R>(r.x_m), static_cast<R>(r.v_mps), static_cast<R>(r.a_mps2), static_cast<R>(r.j_mps3)};
}

// The simulator checks nothing at the controller's input (its sensors, faults and safety net do):
// the laws run on every sample, as they did before the library.
template <class R>
[[nodiscard]] typename Api<R>::Range unlimited_range() noexcept {
  constexpr R inf = std::numeric_limits<R>::infinity();
  return {-inf, inf, inf, -inf, inf};
}

// An init that fails here is a cats bug (the C++ params validated first): make the law's
// command NaN, which the simulator reports as a diverged run, rather than run on garbage.
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace cats::embedded
