#include "core/braking_gain.hpp"

#include <algorithm>
#include <cmath>

namespace roadprofile {

double BrakingGainEstimator::step(double gyro_rate, double road_rate, double unit_brake_rate, double dt) {
  const double k = std::min(1.0, kHighpassRadps * dt);
  const double y = gyro_.step(gyro_rate, k) - road_.step(road_rate, k);
  const double x = brake_.step(unit_brake_rate, k);
  if (std::abs(x) > kMinBrakeRateRadps) {
    sxx_ += x * x * dt;
    sxy_ += x * y * dt;
  }
  gain_ = std::clamp((kPriorWeightRad2PerS + sxy_) / (kPriorWeightRad2PerS + sxx_), kMinGain, kMaxGain);
  return gain_;
}

}  // namespace roadprofile
