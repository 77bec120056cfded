#pragma once
// The factories behind make_integrator() (cats/sim/integrator.hpp), one per file.
#include <memory>
#include <span>
#include <vector>

#include "cats/sim/integrator.hpp"

namespace cats::integrators {

using State = std::vector<double>;

[[nodiscard]] std::unique_ptr<Integrator> make_rk4(const OdeSystem& system, const IntegratorSettings& settings);
[[nodiscard]] std::unique_ptr<Integrator> make_dopri5(const OdeSystem& system, const IntegratorSettings& settings,
                                                      std::span<const double> scale);
[[nodiscard]] std::unique_ptr<Integrator> make_cvode(const OdeSystem& system, const IntegratorSettings& settings,
                                                     std::span<const double> scale);

// Boost.Odeint's system signature on an OdeSystem.
struct OdeintSystem {
  const OdeSystem* system;
  void operator()(const State& z, State& dz, double t_s) const noexcept { system->rhs(t_s, z, dz); }
};

}  // namespace cats::integrators
