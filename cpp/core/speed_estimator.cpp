#include "core/speed_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace roadprofile {

SpeedEstimator::SpeedEstimator(bool fused, double tau_s, double min_speed, double history_s)
    : fused_(fused), min_speed_(min_speed) {
  // Second-order complementary filter, critically damped-ish (zeta 0.7), natural 1/tau.
  const double w = 1.0 / tau_s;
  k1_ = 2.0 * 0.7 * w;
  k2_ = w * w;
  hist_.resize(static_cast<size_t>(std::max(16.0, history_s * 400.0)));
}

void SpeedEstimator::propagate(int64_t utime, double accel_x) {
  if (!started_) { t_ = t_start_ = utime; started_ = true; }
  const double dt = (utime - t_) * 1e-6;
  if (dt < 0) return;
  t_ = utime;
  if (!have_gps_) return;  // no speed yet: distance stays where it is
  double v_prev = v_;
  if (fused_) {
    a_ = accel_x - b_;
    v_ += a_ * dt;
  } else {
    v_ = gps_hold_;
    a_ = 0.0;
  }
  const bool stopped_now = std::max(v_, gps_hold_) < min_speed_;
  stopped_ = stopped_now;
  if (!stopped_) s_ += 0.5 * (std::max(v_prev, 0.0) + std::max(v_, 0.0)) * dt;
  hist_[head_] = {utime, v_};
  head_ = (head_ + 1) % hist_.size();
  count_ = std::min(count_ + 1, hist_.size());
}

double SpeedEstimator::interpolate_v(int64_t utime, bool* ok) const {
  *ok = false;
  if (count_ == 0) return 0.0;
  // Walk back from the newest entry.
  size_t i = (head_ + hist_.size() - 1) % hist_.size();
  const Entry* newer = &hist_[i];
  if (utime >= newer->utime) { *ok = true; return newer->v; }
  for (size_t n = 1; n < count_; ++n) {
    i = (i + hist_.size() - 1) % hist_.size();
    const Entry& older = hist_[i];
    if (older.utime <= utime) {
      const double f = double(utime - older.utime) / double(std::max<int64_t>(1, newer->utime - older.utime));
      *ok = true;
      return older.v + f * (newer->v - older.v);
    }
    newer = &older;
  }
  return 0.0;
}

bool SpeedEstimator::add_gps(int64_t utime, double speed) {
  gps_hold_ = speed;
  if (!have_gps_) {
    have_gps_ = true;
    v_ = speed;
    // The first speed arrives late: assume it held since the estimator started, so distance
    // counts from the start and not from this arrival.
    s_ = started_ ? speed * std::max(0.0, (t_ - t_start_) * 1e-6) : 0.0;
    hist_[head_] = {utime, v_};
    head_ = (head_ + 1) % hist_.size();
    count_ = std::min(count_ + 1, hist_.size());
    return true;
  }
  if (!fused_) return true;
  bool ok = false;
  const double v_then = interpolate_v(utime, &ok);
  if (!ok) return false;
  const double e = speed - v_then;
  // Discrete update at the 5 Hz GPS rate (gains times the GPS period).
  const double dt_gps = 0.2;
  const double dv = k1_ * dt_gps * e;
  const double db = -k2_ * dt_gps * e;
  const double lag_s = std::max(0.0, (t_ - utime) * 1e-6);
  v_ += dv - db * lag_s;  // the speed correction, and the bias correction carried to now
  b_ += db;
  if (!stopped_) s_ += dv * lag_s;
  // Shift the history after the GPS instant by the same correction, so that the next (late)
  // sample is compared against the corrected estimate.
  for (size_t n = 0, i = (head_ + hist_.size() - 1) % hist_.size(); n < count_;
       ++n, i = (i + hist_.size() - 1) % hist_.size()) {
    if (hist_[i].utime < utime) break;
    hist_[i].v += dv - db * (hist_[i].utime - utime) * 1e-6;
  }
  return true;
}

}  // namespace roadprofile
