#include "output_row.hpp"

#include <algorithm>

#include "cats/sim/columns.hpp"

namespace cats {

RowEmitter::RowEmitter(const ClosedLoop& loop, const SampledLoopState* sampled, RowSink& sink, bool safety)
    : loop_(loop), sampled_(sampled), sink_(sink), columns_(trajectory_columns(loop.controller())),
      safety_(safety && sampled != nullptr) {
  if (loop.faults() != nullptr) columns_.emplace_back("faults_active");  // faults.hpp: only with faults
  if (safety_) columns_.emplace_back("safety_tripped");                  // safety.hpp: only with the net on
  row_.resize(columns_.size());
}

void RowEmitter::emit(double t_s, std::span<const double> z) noexcept {
  const Plant& plant = loop_.plant();
  const Controller& controller = loop_.controller();
  const auto xc = loop_.controller_part(z);
  const Measurement y = plant.measure(t_s, loop_.plant_part(z));
  const Reference r = reference_at(loop_.reference(), t_s);
  const FaultRuntime* faults = loop_.faults();
  const std::size_t extra = (faults != nullptr ? 1 : 0) + (safety_ ? 1 : 0);  // faults_active, safety_tripped
  const std::span<double> signals =
      std::span<double>(row_).subspan(kBaseColumns + xc.size(), row_.size() - kBaseColumns - xc.size() - extra);
  // The command applied from t_s on: the held one (sampled), or the law's, limited (continuous);
  // with faults, as the valve receives it, and the law's from what the sensors show.
  const double u_v = sampled_ != nullptr
                         ? (controller.signals(xc, y, r, signals), loop_.received(sampled_->held_u_v))
                         : loop_.received(limit_command(controller.command_and_signals(xc, loop_.sensed(t_s, y), r, signals),
                                                        loop_.command_limit_v()));
  const double base[kBaseColumns] = {t_s,     r.x_m, y.x_m, y.v_mps, y.p1_pa, y.p2_pa,
                                     u_v,     loop_.load_torque_nm(t_s), y.x_m - r.x_m};
  std::copy(std::begin(base), std::end(base), row_.begin());
  std::copy(xc.begin(), xc.end(), row_.begin() + kBaseColumns);
  if (faults != nullptr) row_[kBaseColumns + xc.size() + signals.size()] = static_cast<double>(faults->active_mask());
  if (safety_) row_.back() = static_cast<double>(sampled_->safety.code);
  sink_.row(row_);
}

}  // namespace cats
