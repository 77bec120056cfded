#pragma once
// The closed loop's Jacobian about a state, by central differences, and its eigenvalues.
#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "cats/sim/closed_loop.hpp"

namespace cats {

struct Eigenmode {
  std::complex<double> eigenvalue;  // 1/s
  double natural_frequency_hz;      // |λ|/2π
  double damping_ratio;             // −Re λ/|λ|: 1 for a stable real pole, < 0 when unstable
};

struct Linearization {
  double t_s = 0.0;
  std::vector<std::string> state_names;
  std::vector<double> state;  // the point z about which the loop is linearised
  Eigen::MatrixXd jacobian;   // ∂(dz/dt)/∂z, continuous control, time frozen at t_s
  std::vector<Eigenmode> modes;  // sorted by real part, largest (least stable) first

  // Real parts within this of zero count as zero (round-off of the differences): 1e-9·max|λ|.
  [[nodiscard]] double zero_tolerance() const noexcept;
  // Any Re λ > zero_tolerance().
  [[nodiscard]] bool unstable() const noexcept;
  // Any |Re λ| <= zero_tolerance(): a direction the loop neither damps nor excites.
  [[nodiscard]] bool marginal() const noexcept;
};

// Linearises loop (which must be in continuous mode) about z at time t_s. Each state is perturbed
// by ±1e-6 of max(|z_i|, scale_i).
[[nodiscard]] Linearization linearize(const ClosedLoop& loop, double t_s, std::span<const double> z,
                                      std::span<const double> scale);

}  // namespace cats
