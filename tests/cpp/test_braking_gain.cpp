// The braking gain fit on synthetic pitch rates: a braking onset the body answers 20 % harder than
// the model says, seen through a biased gyro on a road that pitches the body at its modes.
#include <gtest/gtest.h>

#include <cmath>

#include "core/braking_gain.hpp"

using namespace roadprofile;

namespace {
// The model's pitch rate for a braking onset at t0 at gain 1: a smooth 20 mrad pitch in 0.5 s.
double unit_brake_rate(double t, double t0) {
  const double d = 0.5, theta = 0.02;
  if (t < t0 || t > t0 + d) return 0.0;
  return theta / d * (1.0 - std::cos(2 * M_PI * (t - t0) / d));
}

double fit(double true_gain, double gyro_bias_radps, bool brake, bool road_model_wrong) {
  BrakingGainEstimator g;
  const double dt = 0.005;
  for (int k = 0; k < 200 * 20; ++k) {
    const double t = k * dt;
    const double x = brake ? unit_brake_rate(t, 5.0) : 0.0;
    // The road pitches the body at 1.1 and 1.5 Hz; the model gets it right or 20 % off.
    const double road = 0.004 * std::cos(2 * M_PI * 1.1 * t) + 0.003 * std::cos(2 * M_PI * 1.5 * t + 1.0);
    const double model_road = road_model_wrong ? 0.8 * road : road;
    g.step(true_gain * x + road + gyro_bias_radps, model_road, x, dt);
  }
  return g.gain();
}
}  // namespace

TEST(BrakingGain, LearnsTheGainFromOneBrakingOnsetWhateverTheGyroBias) {
  // GIVEN: the body pitches 1.2 times what the model predicts, the gyro reads 0.1 deg/s of bias
  // THEN: one onset gives the gain to 1 % (the high-pass removes the bias; the prior weighs 5 %)
  EXPECT_NEAR(fit(1.2, 0.0017, true, false), 1.2, 0.012);
  EXPECT_NEAR(fit(0.9, -0.0017, true, false), 0.9, 0.01);
  // AND: a model wrong about the road's pitching (uncorrelated with braking) costs little
  EXPECT_NEAR(fit(1.2, 0.0017, true, true), 1.2, 0.03);
}

TEST(BrakingGain, WithoutBrakingStaysAtTheModelsGain) {
  // GIVEN: no change of longitudinal acceleration, a road the model gets 20 % wrong
  // THEN: nothing informs the gain: it stays at its prior, 1
  EXPECT_DOUBLE_EQ(fit(1.2, 0.0017, false, true), 1.0);
}

TEST(BrakingGain, IsClampedToPhysicalValues) {
  EXPECT_DOUBLE_EQ(fit(5.0, 0.0, true, false), BrakingGainEstimator::kMaxGain);
  EXPECT_DOUBLE_EQ(fit(-1.0, 0.0, true, false), BrakingGainEstimator::kMinGain);
}
