#include "core/speed_mixture.hpp"

#include <algorithm>
#include <cmath>

namespace roadprofile {

namespace {
// Gaussian-sum pruning: once a component's weight is below this, it is dropped and the filter is
// the other Kalman filter alone. Why: a component that light moves the speed by at most 5 % of
// the two filters' difference, and a single filter meets the later faults (an inertial gap, a GPS
// step) as it does without a mixture; two filters reset by the same fault at different moments
// hand the weight back and forth.
constexpr double kPruneWeight = 0.05;

SpeedNoise with_bias_sigma(SpeedNoise n, double sigma) {
  n.accel_bias_sigma_mps2 = sigma;
  return n;
}
}  // namespace

SpeedMixture::SpeedMixture(bool fused, const SpeedNoise& noise, double min_speed_mps, double history_s)
    : filters_{SpeedEstimator(fused, noise, min_speed_mps, history_s),
               SpeedEstimator(fused, with_bias_sigma(noise, noise.accel_bias_outlier_sigma_mps2), min_speed_mps,
                              history_s)} {
  if (fused && noise.accel_bias_outlier_probability > 0.0) {
    count_ = 2;
    weight_ = {1.0 - noise.accel_bias_outlier_probability, noise.accel_bias_outlier_probability};
  }
}

void SpeedMixture::follow_distances() {
  double step = 0.0;
  for (int i = 0; i < count_; ++i) {
    step += weight_[i] * (filters_[i].distance_m() - last_distance_m_[i]);
    last_distance_m_[i] = filters_[i].distance_m();
  }
  s_ += step;
}

void SpeedMixture::propagate(int64_t utime, double accel_x_mps2) {
  for (int i = 0; i < count_; ++i) filters_[i].propagate(utime, accel_x_mps2);
  follow_distances();
}

bool SpeedMixture::add_gps(int64_t utime, double speed_mps) {
  bool used = true;
  for (int i = 0; i < count_; ++i) used = filters_[i].add_gps(utime, speed_mps) && used;
  if (count_ > 1 && used) {
    // Bayes on the weights, in logs against the larger one (no underflow).
    const double l0 = filters_[0].last_log_likelihood(), l1 = filters_[1].last_log_likelihood();
    const double top = std::max(l0, l1);
    const double w0 = weight_[0] * std::exp(l0 - top), w1 = weight_[1] * std::exp(l1 - top);
    weight_ = {w0 / (w0 + w1), w1 / (w0 + w1)};
  }
  follow_distances();
  if (count_ > 1 && std::min(weight_[0], weight_[1]) < kPruneWeight) {
    if (weight_[1] > weight_[0]) {
      filters_[0] = filters_[1];
      last_distance_m_[0] = last_distance_m_[1];
      wide_won_ = true;
    }
    count_ = 1;
    weight_ = {1.0, 0.0};
  }
  return used;
}

double SpeedMixture::speed_sigma_mps() const {
  const double v = speed_mps();
  double var = 0.0;
  for (int i = 0; i < count_; ++i) {
    const double d = filters_[i].speed_mps() - v, s = filters_[i].speed_sigma_mps();
    var += weight_[i] * (s * s + d * d);
  }
  return std::sqrt(var);
}

}  // namespace roadprofile
