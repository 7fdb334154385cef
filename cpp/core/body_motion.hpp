// Body heave and pitch estimators, one per mode. Each takes one inertial sample at a time.
#pragma once

#include "core/params.hpp"
#include "core/pitch_load_model.hpp"
#include "core/signal_filters.hpp"

namespace roadprofile {

// One fused inertial sample at the CG.
struct InertialInput {
  double dt_s = 0.0;
  double accel_x_mps2 = 0.0;   // specific force along body x (IMU)
  double accel_z_mps2 = 0.0;   // specific force along body z (IMU and corners fused)
  double accel_z_imu_mps2 = 0.0;  // the IMU's alone (mode paper uses only this)
  double pitch_rate_radps = 0.0;
  double speed_mps = 0.0;
  double long_accel_mps2 = 0.0;   // longitudinal acceleration estimate (bias removed)
};

struct BodyMotion {
  double heave_m = 0.0;
  double pitch_rad = 0.0;
};

constexpr double kGravityMps2 = 9.80665;

// The paper: z = Int(Int(f_z - g)), phi = Int(q), Int(s) = 1 / (s + beta), beta = 2 pi f (eq. 7).
class PaperBodyMotion {
 public:
  explicit PaperBodyMotion(const EstimatorParams& p);
  BodyMotion step(const InertialInput& in);

 private:
  LeakyIntegrator vel_, pos_, pitch_;
  double a_prev_ = 0.0, v_prev_ = 0.0, q_prev_ = 0.0;
  bool started_ = false;
};

// Default mode.
// Pitch: a PI complementary filter, theta' = q - b + k1 (theta_ref - theta), b' = -k2 (theta_ref -
// theta), with theta_ref the half-car model's pitch under the measured longitudinal acceleration
// (PitchLoadModel): high frequencies from the gyro, low frequencies from the load model, and the
// gyro bias b estimated on the way.
// Heave: the vertical acceleration in the path frame, a_z = cos(theta) f_z - sin(theta) f_x - g
// (so gravity and braking do not leak in through pitch), double-integrated by a third-order
// high-pass whose corner is scheduled on speed: f_c = v / wavelength, clamped, so it removes the
// same road wavelengths at every speed and stays far below the body modes.
class ComplementaryBodyMotion {
 public:
  ComplementaryBodyMotion(const EstimatorParams& p, const VehicleParams& v, double nominal_dt_s);
  BodyMotion step(const InertialInput& in);
  double gyro_bias_radps() const { return bias_; }
  double heave_corner_hz() const { return heave_.corner_radps() / (2 * M_PI); }

 private:
  EstimatorParams p_;
  PitchLoadModel load_;
  HighPassDoubleIntegrator heave_;
  double pitch_ = 0.0, bias_ = 0.0, q_prev_ = 0.0;
  double elapsed_s_ = 0.0;
  bool started_ = false;
};

// Start-up: a filter with a 0.02 Hz corner would take a minute to forget that it started from one
// noisy sample (as the accelerometer bias) and an unknown gyro bias. So the corners start at
// kWarmupHeaveCornerHz and kWarmupPitchRateRadps and relax to their configured values with time
// constant kWarmupTimeConstantS.
constexpr double kWarmupTimeConstantS = 2.0;
constexpr double kWarmupHeaveCornerHz = 1.0;
constexpr double kWarmupPitchRateRadps = 2.0;

}  // namespace roadprofile
