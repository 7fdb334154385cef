// The Gaussian-sum speed filter (speed_mixture.hpp): one Kalman filter without a wide component,
// and an accelerometer offset far outside the narrow prior learnt from the start.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <vector>

#include "constant_speed_drive.hpp"
#include "core/speed_estimator.hpp"
#include "core/speed_mixture.hpp"

using namespace roadprofile;

namespace {

constexpr double kGpsSigma = 0.05;
constexpr double kV0 = 30 / 3.6;
constexpr int64_t kLatencyUs = 100000;

SpeedNoise noise(double outlier_probability) {
  SpeedNoise n{kGpsSigma, 0.005, 0.05, 0.001};
  n.accel_bias_outlier_sigma_mps2 = 0.3;
  n.accel_bias_outlier_probability = outlier_probability;
  return n;
}

struct StartDrift {
  double worst_10m_drift_m = 0.0;  // over the first 5 s
  double wide_weight_at_3s = 0.0;
};

// 5 s at 30 km/h with an accelerometer reading a constant offset; the distance error's worst
// change over 10 m (1.2 s).
template <class Filter>
StartDrift drive(Filter* f, double offset_mps2, unsigned seed) {
  std::vector<double> err;
  StartDrift r;
  drive_at_constant_speed(
      f, kV0, 5.0, kLatencyUs, seed, kGpsSigma, [&](double) { return offset_mps2; },
      [&](int k, const Filter& e) {
        if (k % 20 == 0) err.push_back(e.distance_m() - kV0 * k * 0.005);
        if constexpr (std::is_same_v<Filter, SpeedMixture>) {
          if (k == 600) r.wide_weight_at_3s = e.wide_weight();
        }
      },
      [](int64_t, bool) {});
  for (size_t i = 0; i + 12 < err.size(); ++i)
    r.worst_10m_drift_m = std::max(r.worst_10m_drift_m, std::abs(err[i + 12] - err[i]));
  return r;
}

// The mixture (wide weight 10 %) against the narrow filter alone, on the same 5 seeds.
struct SeedsCompared {
  double mixture_worst = 0.0, narrow_worst = 0.0;  // worst 10 m drift over the seeds
  double weight_least = 1.0, weight_most = 0.0;    // the wide weight at 3 s
};

SeedsCompared compare_over_seeds(double offset_mps2) {
  SeedsCompared c;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SpeedMixture mixture(true, noise(0.1), 0.5, 1.0);
    SpeedEstimator narrow(true, noise(0.0), 0.5, 1.0);
    const StartDrift m = drive(&mixture, offset_mps2, seed), n = drive(&narrow, offset_mps2, seed);
    c.mixture_worst = std::max(c.mixture_worst, m.worst_10m_drift_m);
    c.narrow_worst = std::max(c.narrow_worst, n.worst_10m_drift_m);
    c.weight_least = std::min(c.weight_least, m.wide_weight_at_3s);
    c.weight_most = std::max(c.weight_most, m.wide_weight_at_3s);
  }
  return c;
}

}  // namespace

TEST(SpeedMixture, WithoutAWideComponentItIsTheKalmanFilter) {
  SpeedMixture mixture(true, noise(0.0), 0.5, 1.0);
  SpeedEstimator single(true, noise(0.0), 0.5, 1.0);
  const StartDrift a = drive(&mixture, 0.03, 1), b = drive(&single, 0.03, 1);
  EXPECT_EQ(a.worst_10m_drift_m, b.worst_10m_drift_m);
  EXPECT_EQ(mixture.distance_m(), single.distance_m());
  EXPECT_EQ(mixture.wide_weight(), 0.0);
}

TEST(SpeedMixture, AnOffsetFarOutsideTheNarrowPriorIsLearntFromTheStart) {
  // GIVEN: an x accelerometer offset of 0.3 m/s^2 (6 sigma of the narrow 0.05 prior: an IMU
  // pitched 1.5 deg), 5 seeds of GPS noise
  const SeedsCompared c = compare_over_seeds(0.3);
  // THEN: the GPS innovations have moved the weight to the wide filter within 3 s, and the worst
  // 10 m of the start drifts less than with the narrow filter alone
  EXPECT_GT(c.weight_least, 0.9);
  EXPECT_LT(c.mixture_worst, 0.75 * c.narrow_worst);
}

TEST(SpeedMixture, AnOffsetInsideTheNarrowPriorKeepsTheNarrowFilter) {
  // GIVEN: an offset of 0.03 m/s^2, well inside the narrow prior
  const SeedsCompared c = compare_over_seeds(0.03);
  // THEN: the wide filter loses weight (it predicts the same GPS with more spread), and the
  // drift is the narrow filter's within 1 cm
  EXPECT_LT(c.weight_most, 0.1);
  EXPECT_LT(std::abs(c.mixture_worst - c.narrow_worst), 0.01);
}

TEST(SpeedMixture, AnOffsetThatThePriorMeanKnowsIsNoSurprise) {
  // GIVEN: the 0.3 m/s^2 offset, and the config's accel_x_offset_mps2 (the prior's mean) set to
  // it, as roadprofile-calibrate writes it
  SpeedNoise known = noise(0.1);
  known.accel_bias_mean_mps2 = 0.3;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    SpeedMixture with_mean(true, known, 0.5, 1.0), no_offset(true, noise(0.1), 0.5, 1.0);
    const StartDrift a = drive(&with_mean, 0.3, seed), b = drive(&no_offset, 0.0, seed);
    // THEN: the start is that of an accelerometer without an offset (to rounding)
    EXPECT_NEAR(a.worst_10m_drift_m, b.worst_10m_drift_m, 1e-6);
  }
}
