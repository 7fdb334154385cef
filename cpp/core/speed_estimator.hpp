// Speed and distance travelled.
//  - fused (default): a Kalman filter on x = [v, b] (speed, x-accelerometer bias):
//      propagate  v' = a_x - b, b' = w_b;  F = [[1, -dt], [0, 1]],  Q = diag(q_a dt, q_b dt)
//      update     z = v_gps + n, n ~ (0, R)
//    A GPS sample arrives ~0.1 s late but carries its sample instant: the innovation is taken
//    against the estimate *at that instant* (kept with its covariance in a short history), and
//    the correction is carried forward to now through F (speed, bias and distance).
//    The bias's random walk is what the accelerometer's drift allows, but the offset the filter
//    sees is also g times the error of the pitch that projects gravity out of the accelerometer,
//    and that pitch's reference cannot see a grade that changes slowly (a long hill: the grade
//    moves less in a few seconds than the body pitches on its springs). While the GPS
//    innovations stay offset to one side (InnovationMonitor), the offset is moving faster than
//    the model says: the bias's random walk is then kBiasDriftBoost times larger in variance.
//  - hold (mode paper): the newest GPS speed, held, integrated.
// Stopped car: below min_speed no new road is measured (stopped()); the distance stops only
// once the speed is near zero (standing: below kStandingEnterFraction * min_speed, until above
// kStandingLeaveFraction * min_speed), and while standing the GPS update is a zero-velocity
// update (no drift while standing).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/innovation_monitor.hpp"
#include "core/params.hpp"

namespace roadprofile {

constexpr double kStandingEnterFraction = 0.1;
constexpr double kStandingLeaveFraction = 0.2;
// The GPS innovations' mean over kInnovationTimeConstantS (10 samples at 5 Hz: a standard
// deviation of 0.23 for a right model) beyond kInnovationThreshold (3 sigma: a false alarm 0.3 %
// of the time, which would add a little noise to the speed): the bias's random walk grows
// by kBiasDriftBoost in variance (0.001 -> 0.03 m/s^2 per root second, so that it can follow the
// 0.015 m/s^3 by which g times a long hill's grade changes at 30 km/h).
constexpr double kInnovationTimeConstantS = 2.0;
constexpr double kInnovationThreshold = 0.7;
constexpr double kBiasDriftBoost = 1000.0;

struct SpeedNoise {
  double gps_speed_sigma_mps = 0.05;
  double accel_noise_density_mps2_per_rthz = 0.005;
  double accel_bias_sigma_mps2 = 0.05;
  double accel_bias_drift_mps2_per_rts = 0.001;
  // The prior's wide component (speed_mixture.hpp): its sigma, and its probability (0: none).
  double accel_bias_outlier_sigma_mps2 = 0.3;
  double accel_bias_outlier_probability = 0.0;
  // The prior's mean (the config's accel_x_offset_mps2), for both components.
  double accel_bias_mean_mps2 = 0.0;
};

// The config's noise figures for this model (the causal filter and the offline smoother).
SpeedNoise speed_noise(const EstimatorParams& e);

// The variance rate of the bias's random walk (m^2/s^5): the accelerometer's drift, or
// kBiasDriftBoost times it while the GPS innovations are biased. The causal filter and the
// offline smoother both use it.
inline double bias_walk_variance_rate(const SpeedNoise& noise, const InnovationMonitor& innovations) {
  return noise.accel_bias_drift_mps2_per_rts * noise.accel_bias_drift_mps2_per_rts *
         (innovations.biased() ? kBiasDriftBoost : 1.0);
}

class SpeedEstimator {
 public:
  SpeedEstimator(bool fused, const SpeedNoise& noise, double min_speed_mps, double history_s);

  // Advances to utime with the measured longitudinal acceleration (m/s^2, gravity removed).
  void propagate(int64_t utime, double accel_x_mps2);
  // A GPS sample for instant `utime` (may be in the past). Returns false if it is older than the
  // history (too late to use).
  bool add_gps(int64_t utime, double speed_mps);

  bool initialised() const { return have_gps_; }
  double speed_mps() const { return v_; }
  double distance_m() const { return s_; }
  double accel_bias_mps2() const { return b_; }
  double speed_sigma_mps() const;
  // Longitudinal acceleration with the bias removed.
  double accel_mps2() const { return a_; }
  bool stopped() const { return stopped_; }
  // The speed measurement the last add_gps used (zero while standing): what the offline
  // smoother must see too.
  double measured_mps() const { return measured_mps_; }
  int64_t utime() const { return t_; }
  // log p(z) of the last GPS update's measurement under this filter's prediction (0 for the
  // first sample, which initialises the speed, and for mode paper).
  double last_log_likelihood() const { return log_likelihood_; }

 private:
  struct Entry { int64_t utime; double v, pvv, pvb, pbb; };
  bool entry_at(int64_t utime, Entry* out) const;
  void push() { push({t_, v_, pvv_, pvb_, pbb_}); }
  void push(const Entry& e);
  Entry& newest_entry() { return hist_[(head_ + hist_.size() - 1) % hist_.size()]; }
  // f(entry) for each history entry at or after utime, newest first.
  template <class F>
  void for_entries_since(int64_t utime, F&& f) {
    for (size_t n = 0, i = (head_ + hist_.size() - 1) % hist_.size(); n < count_;
         ++n, i = (i + hist_.size() - 1) % hist_.size()) {
      if (hist_[i].utime < utime) break;
      f(hist_[i]);
    }
  }

  bool fused_;
  SpeedNoise noise_;
  double min_speed_;
  std::vector<Entry> hist_;  // ring buffer
  size_t head_ = 0, count_ = 0;
  bool have_gps_ = false, started_ = false, stopped_ = true, standing_ = false;
  int64_t t_ = 0, t_start_ = 0;
  double v_ = 0.0, s_ = 0.0, b_ = 0.0, a_ = 0.0, gps_hold_ = 0.0, measured_mps_ = 0.0, log_likelihood_ = 0.0;
  double pvv_ = 0.0, pvb_ = 0.0, pbb_ = 0.0;  // covariance of [v, b]
  double pre_gps_integral_mps_ = 0.0;  // before the first GPS sample: the accelerometer's integral
  InnovationMonitor innovations_{kInnovationTimeConstantS, kInnovationThreshold};
};

}  // namespace roadprofile
