#include "core/innovation_monitor.hpp"

#include <algorithm>

namespace roadprofile {

void InnovationMonitor::add(int64_t utime, double z) {
  if (started_ && utime <= last_utime_) return;
  // A first-order low-pass in time, so that the same time constant holds at any sample rate.
  const double weight = started_ ? std::min(1.0, (utime - last_utime_) * 1e-6 / tau_s_) : 0.0;
  // Clamped: a single wild sample (a gate reset) must not hold the mean up for seconds.
  mean_ += (std::clamp(z, -5.0, 5.0) - mean_) * weight;
  last_utime_ = utime;
  started_ = true;
}

}  // namespace roadprofile
