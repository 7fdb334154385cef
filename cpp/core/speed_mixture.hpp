// Speed and distance travelled with a two-component prior on the x accelerometer's offset.
// Why: the offset the speed filter must learn at the start is the accelerometer's zero-g bias
// (a few mg, accel_bias_sigma) plus g times the IMU's mounting pitch, which nobody calibrates to
// a tenth of a degree (1 deg is 0.17 m/s^2). A Gaussian prior narrow enough for the first case
// makes the second a 3-6 sigma surprise: the filter then takes seconds to learn the offset while
// its speed is 10-20 cm/s off (15 cm over 10 m at 30 km/h, three times what integrating the GPS
// alone gives). A wide prior for every start costs the usual case its accuracy in the first
// seconds instead.
// So the prior is a Gaussian sum: weight 1 - p on the narrow one, p on a wide one
// (accel_bias_outlier_sigma). The posterior is then the same sum of two Kalman filters
// (SpeedEstimator), each weighted by how well it predicted the GPS so far: w_i <- w_i N(z; v_i, S_i)
// (a Gaussian-sum filter). The speed is the weighted mean; the distance integrates the weighted
// mean of the filters' own distance steps (their late-GPS corrections included), so that a
// change of weights moves no road point already measured. Once one weight is below 5 % the
// lighter filter is dropped (kPruneWeight in the .cpp): from then on, and with p = 0 (or mode
// paper) from the start, it is one SpeedEstimator.
#pragma once

#include <array>
#include <cstdint>

#include "core/speed_estimator.hpp"

namespace roadprofile {

class SpeedMixture {
 public:
  SpeedMixture(bool fused, const SpeedNoise& noise, double min_speed_mps, double history_s);

  void propagate(int64_t utime, double accel_x_mps2);
  bool add_gps(int64_t utime, double speed_mps);

  bool initialised() const { return filters_[0].initialised(); }
  double speed_mps() const { return mean([](const SpeedEstimator& f) { return f.speed_mps(); }); }
  double distance_m() const { return s_; }
  double accel_bias_mps2() const { return mean([](const SpeedEstimator& f) { return f.accel_bias_mps2(); }); }
  double accel_mps2() const { return mean([](const SpeedEstimator& f) { return f.accel_mps2(); }); }
  // Of the mixture: the filters' variances and the spread of their means.
  double speed_sigma_mps() const;
  bool stopped() const { return dominant().stopped(); }
  double measured_mps() const { return filters_[0].measured_mps(); }
  int64_t utime() const { return filters_[0].utime(); }
  // The wide component's weight (0 without one or once pruned; 1 once the narrow one is).
  double wide_weight() const { return count_ > 1 ? weight_[1] : (wide_won_ ? 1.0 : 0.0); }

 private:
  template <class F>
  double mean(F&& f) const {
    double m = 0.0;
    for (int i = 0; i < count_; ++i) m += weight_[i] * f(filters_[i]);
    return m;
  }
  const SpeedEstimator& dominant() const { return count_ > 1 && weight_[1] > weight_[0] ? filters_[1] : filters_[0]; }
  // After a change of the filters' distances: the mixture's distance moves by their weighted step.
  void follow_distances();

  std::array<SpeedEstimator, 2> filters_;
  std::array<double, 2> weight_{1.0, 0.0};
  std::array<double, 2> last_distance_m_{0.0, 0.0};
  int count_ = 1;
  bool wide_won_ = false;  // pruned to the wide filter
  double s_ = 0.0;
};

}  // namespace roadprofile
