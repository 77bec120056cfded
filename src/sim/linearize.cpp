#include "cats/sim/linearize.hpp"

#include "cats/control/dobapc.hpp"
#include "cats/control/pid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "cats/sim/simulate.hpp"
#include "cats/scenario/scenario.hpp"

namespace cats {
namespace {

// Eigenvalues of D⁻¹·J·D, D = diag(scale): the same spectrum, but entries of comparable size
// (the raw Jacobian mixes metres and pascals and spans twenty decades).
Eigen::VectorXcd balanced_eigenvalues(const Eigen::MatrixXd& jacobian, std::span<const double> scale) {
  const Eigen::Map<const Eigen::VectorXd> d(scale.data(), static_cast<Eigen::Index>(scale.size()));
  const Eigen::MatrixXd balanced = d.cwiseInverse().asDiagonal() * jacobian * d.asDiagonal();
  return Eigen::EigenSolver<Eigen::MatrixXd>(balanced, false).eigenvalues();
}

// One sample period of the sampled loop (linearize.hpp): z = [x_p, x_c, q_1 … q_d] → z_next.
class SampledMap {
 public:
  SampledMap(const Plant& plant, const Controller& controller, const Signal& reference_m, double limit_v,
             double period_s, int delay, double t_s)
      : plant_(plant), controller_(controller), limit_v_(limit_v), period_s_(period_s), delay_(delay), t_s_(t_s),
        r_(reference_at(reference_m, t_s)), x_(plant.state_size()), k1_(x_.size()), k2_(x_.size()), k3_(x_.size()),
        k4_(x_.size()), tmp_(x_.size()) {}

  [[nodiscard]] std::size_t size() const noexcept {
    return plant_.state_size() + controller_.state_size() + static_cast<std::size_t>(delay_);
  }

  void operator()(std::span<const double> z, std::span<double> out) {
    const std::size_t n = plant_.state_size();
    const std::size_t m = controller_.state_size();
    const auto xp = z.first(n);
    const Measurement y = plant_.measure(t_s_, xp);
    const double u = limit_command(controller_.sampled_command(z.subspan(n, m), y, r_, period_s_), limit_v_);
    std::copy(z.begin(), z.end(), out.begin());
    controller_.advance(out.subspan(n, m), y, r_, u, period_s_);
    const double applied = delay_ > 0 ? z[n + m] : u;
    for (int i = 0; i + 1 < delay_; ++i) out[n + m + static_cast<std::size_t>(i)] = z[n + m + static_cast<std::size_t>(i) + 1];
    if (delay_ > 0) out[n + m + static_cast<std::size_t>(delay_) - 1] = u;
    // RK4 in equal steps of at most 1 µs over the period, the command held.
    const auto steps = static_cast<int>(std::ceil(period_s_ / 1e-6));
    const double h = period_s_ / steps;
    std::copy(xp.begin(), xp.end(), x_.begin());
    for (int k = 0; k < steps; ++k) {
      const double t = t_s_ + k * h;
      plant_.derivative(t, x_, applied, k1_);
      for (std::size_t i = 0; i < n; ++i) tmp_[i] = x_[i] + 0.5 * h * k1_[i];
      plant_.derivative(t + 0.5 * h, tmp_, applied, k2_);
      for (std::size_t i = 0; i < n; ++i) tmp_[i] = x_[i] + 0.5 * h * k2_[i];
      plant_.derivative(t + 0.5 * h, tmp_, applied, k3_);
      for (std::size_t i = 0; i < n; ++i) tmp_[i] = x_[i] + h * k3_[i];
      plant_.derivative(t + h, tmp_, applied, k4_);
      for (std::size_t i = 0; i < n; ++i) x_[i] += h / 6.0 * (k1_[i] + 2.0 * k2_[i] + 2.0 * k3_[i] + k4_[i]);
    }
    std::copy(x_.begin(), x_.end(), out.begin());
  }

 private:
  const Plant& plant_;
  const Controller& controller_;
  double limit_v_, period_s_;
  int delay_;
  double t_s_;
  Reference r_;
  std::vector<double> x_, k1_, k2_, k3_, k4_, tmp_;
};

}  // namespace

double Linearization::zero_tolerance() const noexcept {
  double largest = 0.0;
  for (const Eigenmode& m : modes) largest = std::max(largest, std::abs(m.eigenvalue));
  return 1e-9 * largest;
}

bool Linearization::unstable() const noexcept {
  const double tol = zero_tolerance();
  return std::any_of(modes.begin(), modes.end(), [tol](const Eigenmode& m) { return m.eigenvalue.real() > tol; });
}

bool Linearization::marginal() const noexcept {
  const double tol = zero_tolerance();
  return std::any_of(modes.begin(), modes.end(),
                     [tol](const Eigenmode& m) { return std::abs(m.eigenvalue.real()) <= tol; });
}

Linearization linearize(const ClosedLoop& loop, double t_s, std::span<const double> z, std::span<const double> scale) {
  const std::size_t n = z.size();
  Linearization lin;
  lin.t_s = t_s;
  lin.state.assign(z.begin(), z.end());
  lin.jacobian.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  std::vector<double> zp(z.begin(), z.end()), zm(z.begin(), z.end()), fp(n), fm(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double h = 1e-6 * std::max(std::abs(z[j]), scale[j]);
    zp[j] = z[j] + h;
    zm[j] = z[j] - h;
    loop.rhs(t_s, zp, fp);
    loop.rhs(t_s, zm, fm);
    for (std::size_t i = 0; i < n; ++i) {
      lin.jacobian(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = (fp[i] - fm[i]) / (2.0 * h);
    }
    zp[j] = z[j];
    zm[j] = z[j];
  }
  for (const std::complex<double>& ev : balanced_eigenvalues(lin.jacobian, scale)) {
    const double mag = std::abs(ev);
    lin.modes.push_back({ev, mag / (2.0 * std::numbers::pi), mag > 0.0 ? -ev.real() / mag : 1.0});
  }
  std::sort(lin.modes.begin(), lin.modes.end(), [](const Eigenmode& a, const Eigenmode& b) {
    return a.eigenvalue.real() != b.eigenvalue.real() ? a.eigenvalue.real() > b.eigenvalue.real()
                                                      : a.eigenvalue.imag() > b.eigenvalue.imag();
  });
  return lin;
}

}  // namespace cats

namespace cats {

bool SampledLinearization::unstable() const noexcept {
  return std::any_of(modes.begin(), modes.end(),
                     [](const SampledEigenmode& m) { return m.magnitude > 1.0 + kUnitCircleTolerance; });
}

bool SampledLinearization::marginal() const noexcept {
  return std::any_of(modes.begin(), modes.end(),
                     [](const SampledEigenmode& m) { return std::abs(m.magnitude - 1.0) <= kUnitCircleTolerance; });
}

SampledLinearization linearize_sampled(const Plant& plant, const Controller& controller, const Signal& reference_m,
                                       double command_limit_v, double period_s, int delay_samples, double t_s,
                                       std::span<const double> z, double u0_v) {
  if (!(period_s > 0.0) || delay_samples < 0) throw std::invalid_argument("linearize_sampled: bad period or delay");
  SampledMap map(plant, controller, reference_m, command_limit_v, period_s, delay_samples, t_s);
  const std::size_t n = map.size();
  const std::size_t nz = plant.state_size() + controller.state_size();
  if (z.size() != nz) throw std::invalid_argument("linearize_sampled: state size");
  SampledLinearization lin;
  lin.t_s = t_s;
  lin.period_s = period_s;
  lin.delay_samples = delay_samples;
  for (auto s : plant.state_names()) lin.state_names.emplace_back(s);
  for (auto s : controller.state_names()) lin.state_names.emplace_back(s);
  for (int i = 1; i <= delay_samples; ++i) lin.state_names.push_back(fmt::format("queued_u{}_v", i));
  lin.state.assign(z.begin(), z.end());
  lin.state.resize(n, u0_v);
  std::vector<double> scale(n, 1.0);
  plant.state_scale(std::span<double>(scale).first(plant.state_size()));
  controller.state_scale(std::span<double>(scale).subspan(plant.state_size(), controller.state_size()));
  lin.jacobian.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  std::vector<double> zp = lin.state, zm = lin.state, fp(n), fm(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double h = 1e-6 * std::max(std::abs(lin.state[j]), scale[j]);
    zp[j] = lin.state[j] + h;
    zm[j] = lin.state[j] - h;
    map(zp, fp);
    map(zm, fm);
    for (std::size_t i = 0; i < n; ++i) {
      lin.jacobian(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = (fp[i] - fm[i]) / (2.0 * h);
    }
    zp[j] = lin.state[j];
    zm[j] = lin.state[j];
  }
  for (const std::complex<double>& mu : balanced_eigenvalues(lin.jacobian, scale)) {
    const double mag = std::abs(mu);
    lin.modes.push_back({mu, mag, std::abs(std::arg(mu)) / (2.0 * std::numbers::pi * period_s),
                         mag > 0.0 ? std::log(mag) / period_s : -std::numeric_limits<double>::infinity()});
  }
  std::sort(lin.modes.begin(), lin.modes.end(), [](const SampledEigenmode& a, const SampledEigenmode& b) {
    return a.magnitude != b.magnitude ? a.magnitude > b.magnitude : a.multiplier.imag() > b.multiplier.imag();
  });
  return lin;
}

ScenarioLinearization linearize_scenario(const Scenario& scenario, const std::string& controller_name, double at_s,
                                         bool sampled) {
  if (!(at_s >= 0.0 && at_s <= scenario.sim.duration_s)) {
    throw ScenarioError(fmt::format("--at: expected a time within the scenario's [0, duration_s = {}] s, got {}",
                                    scenario.sim.duration_s, at_s));
  }
  const double delay = scenario.sim.sampling.delay_samples;
  if (sampled && delay != std::floor(delay)) {
    throw ScenarioError(fmt::format(
        "control.delay_samples: the sampled linearisation needs a whole number of samples, got {}", delay));
  }
  // The operating point: a continuous-control run with the sensors as configured. The controller
  // is the same object in both linearisations; only the sampled map gives it a sample period.
  Scenario sc = scenario;
  sc.sim.mode = ControlMode::continuous;
  sc.sim.sampling = SamplingEffects{};
  const auto plant = make_plant(sc);
  // Built for the scenario's own loop (a sampled PID may have τ = 0), which the sampled map runs.
  const auto controller = make_controller(scenario, controller_name);
  ScenarioLinearization out;
  for (auto n : plant->state_names()) out.state_names.emplace_back(n);
  for (auto n : controller->state_names()) out.state_names.emplace_back(n);
  std::vector<double> z(plant->state_size() + controller->state_size());
  const ClosedLoop loop(*plant, *controller, sc.reference_m, sc.sim.command_limit_v);
  if (at_s > 0.0) {
    SimulationSettings settings = sc.sim;
    settings.duration_s = at_s;
    settings.output_period_s = at_s;
    const SimulationResult run = simulate(*plant, *controller, sc.reference_m, settings);
    if (!run.complete) throw std::runtime_error(fmt::format("the run to t = {} s failed: {}", at_s, run.error));
    z = run.final_state;
  } else {
    loop.initial_state(z);
  }
  // The derivatives: the same loop with the sensor quantisers removed (only the rig has any in
  // continuous mode; sampled-mode sensor effects are not part of either linearisation).
  Scenario smooth = sc;
  RigSensors& rs = smooth.rig.sensors;
  out.quantisers_removed = sc.plant_model == "rig" && !rs.ideal &&
                           (rs.displacement_resolution_m > 0.0 || rs.pressure_resolution_pa > 0.0);
  rs.displacement_resolution_m = 0.0;
  rs.pressure_resolution_pa = 0.0;
  const auto smooth_plant = make_plant(smooth);
  const ClosedLoop smooth_loop(*smooth_plant, *controller, sc.reference_m, sc.sim.command_limit_v);
  if (sampled) {
    out.sampled = linearize_sampled(*smooth_plant, *controller, sc.reference_m, sc.sim.command_limit_v,
                                    sc.sim.sample_period_s, static_cast<int>(delay), at_s, z,
                                    smooth_loop.applied_command(at_s, z));
    out.state_names = out.sampled.state_names;
  } else {
    std::vector<double> scale(loop.size());
    smooth_loop.state_scale(scale);
    out.continuous = linearize(smooth_loop, at_s, z, scale);
  }
  return out;
}

}  // namespace cats
