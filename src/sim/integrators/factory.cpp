// make_integrator(): the integrator named in the settings.
#include "integrators.hpp"

namespace cats {

std::unique_ptr<Integrator> make_integrator(const OdeSystem& system, const IntegratorSettings& settings,
                                            std::span<const double> scale) {
  switch (settings.method) {
    case IntegratorMethod::rk4: return integrators::make_rk4(system, settings);
    case IntegratorMethod::dopri5: return integrators::make_dopri5(system, settings, scale);
    case IntegratorMethod::cvode: return integrators::make_cvode(system, settings, scale);
    case IntegratorMethod::automatic: break;  // simulate() resolves it (resolve_integrator)
  }
  return integrators::make_dopri5(system, settings, scale);
}

const char* run_status_name(RunStatus status) noexcept {
  switch (status) {
    case RunStatus::ok: return "ok";
    case RunStatus::diverged: return "diverged";
    case RunStatus::step_too_small: return "step_too_small";
    case RunStatus::interrupted: return "interrupted";
    case RunStatus::solver_failed: return "solver_failed";
  }
  return "?";
}

}  // namespace cats
