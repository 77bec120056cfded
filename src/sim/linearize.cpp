#include "cats/sim/linearize.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace cats {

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
  if (loop.mode() != ControlMode::continuous) throw std::invalid_argument("linearize needs a continuous-mode loop");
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
  // Eigenvalues of D⁻¹·J·D, D = diag(scale): the same spectrum, but entries of comparable size
  // (the raw Jacobian mixes metres and pascals and spans twenty decades).
  const Eigen::Map<const Eigen::VectorXd> d(scale.data(), static_cast<Eigen::Index>(n));
  const Eigen::MatrixXd balanced = d.cwiseInverse().asDiagonal() * lin.jacobian * d.asDiagonal();
  const Eigen::EigenSolver<Eigen::MatrixXd> solver(balanced, false);
  for (const std::complex<double>& ev : solver.eigenvalues()) {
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
