#include "output_row.hpp"

#include <algorithm>

#include "cats/sim/columns.hpp"

namespace cats {

RowEmitter::RowEmitter(const ClosedLoop& loop, const SampledLoopState* sampled, RowSink& sink)
    : loop_(loop), sampled_(sampled), sink_(sink), columns_(trajectory_columns(loop.controller())) {
  row_.resize(columns_.size());
}

void RowEmitter::emit(double t_s, std::span<const double> z) noexcept {
  const Plant& plant = loop_.plant();
  const Controller& controller = loop_.controller();
  const auto xc = loop_.controller_part(z);
  const Measurement y = plant.measure(t_s, loop_.plant_part(z));
  const Reference r = reference_at(loop_.reference(), t_s);
  const std::span<double> signals = std::span<double>(row_).subspan(kBaseColumns + xc.size());
  // The command applied from t_s on: the held one (sampled), or the law's, limited (continuous).
  const double u_v = sampled_ != nullptr
                         ? (controller.signals(xc, y, r, signals), sampled_->held_u_v)
                         : limit_command(controller.command_and_signals(xc, y, r, signals), loop_.command_limit_v());
  const double base[kBaseColumns] = {t_s,     r.x_m, y.x_m, y.v_mps, y.p1_pa, y.p2_pa,
                                     u_v,     plant.load_torque_nm(t_s), y.x_m - r.x_m};
  std::copy(std::begin(base), std::end(base), row_.begin());
  std::copy(xc.begin(), xc.end(), row_.begin() + kBaseColumns);
  sink_.row(row_);
}

}  // namespace cats
