// The body's response to braking and accelerating, from the half-car model (Table 1) on a flat
// road: the pitch moment M_x = -M h_cg a_x (braking pitches the nose down) drives the linear
// 4-DOF model. Its pitch is the complementary pitch filter's low-frequency reference: unlike a
// plain integrator it holds a steady pitch under steady braking, and unlike the static gain
// alone it follows the body's pitch mode, so the blend has little to correct.
#pragma once

#include <Eigen/Dense>

#include "core/params.hpp"

namespace roadprofile {

class PitchLoadModel {
 public:
  PitchLoadModel(const VehicleParams& vehicle, double nominal_dt_s);
  void reset() { x_.setZero(); }
  // Advances by dt with the longitudinal acceleration a_x (m/s^2), held over the step.
  void step(double accel_x_mps2, double dt_s);
  double pitch_rad() const { return x_(1); }
  double heave_m() const { return x_(0); }
  // Steady pitch per m/s^2 of longitudinal acceleration (rad s^2 / m), with tyre compliance.
  double static_pitch_per_accel() const { return static_gain_; }

 private:
  Eigen::Matrix<double, 8, 8> a_, phi_;
  Eigen::Matrix<double, 8, 1> b_, gam_;
  Eigen::Matrix<double, 8, 1> x_ = Eigen::Matrix<double, 8, 1>::Zero();
  double nominal_dt_;
  double moment_per_accel_;
  double static_gain_;
};

}  // namespace roadprofile
