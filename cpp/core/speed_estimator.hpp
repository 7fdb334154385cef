// Speed and distance travelled.
//  - fused (default): v' = a_x - b + k1 e, b' = -k2 e, e = v_gps - v: the x accelerometer
//    (gravity removed through the pitch estimate) carries the speed between the 5 Hz GPS samples
//    and its bias b is estimated. A GPS sample arrives ~0.1 s late but carries its sample instant:
//    the innovation e is taken against the estimate *at that instant* (kept in a short history),
//    and the correction is carried forward to now (speed and distance).
//  - hold (mode paper): the newest GPS speed, held, integrated.
// Stopped car: below min_speed the distance does not move (no drift while standing).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace roadprofile {

class SpeedEstimator {
 public:
  SpeedEstimator(bool fused, double time_constant_s, double min_speed_mps, double history_s);

  // Advances to utime with the measured longitudinal acceleration (m/s^2, gravity removed).
  void propagate(int64_t utime, double accel_x_mps2);
  // A GPS sample for instant `utime` (may be in the past). Returns false if it is older than the
  // history (too late to use).
  bool add_gps(int64_t utime, double speed_mps);

  bool initialised() const { return have_gps_; }
  double speed_mps() const { return v_; }
  double distance_m() const { return s_; }
  double accel_bias_mps2() const { return b_; }
  // Longitudinal acceleration with the bias removed.
  double accel_mps2() const { return a_; }
  bool stopped() const { return stopped_; }
  int64_t utime() const { return t_; }

 private:
  struct Entry { int64_t utime; double v; };
  double interpolate_v(int64_t utime, bool* ok) const;

  bool fused_;
  double k1_, k2_, min_speed_;
  std::vector<Entry> hist_;  // ring buffer
  size_t head_ = 0, count_ = 0;
  bool have_gps_ = false, started_ = false, stopped_ = true;
  int64_t t_ = 0, t_start_ = 0;
  double v_ = 0.0, s_ = 0.0, b_ = 0.0, a_ = 0.0, gps_hold_ = 0.0;
};

}  // namespace roadprofile
