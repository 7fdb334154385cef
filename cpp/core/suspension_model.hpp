// The estimator's model of the car: the linear 4-DOF half-car (Table 1 of the reference paper)
// driven by the road under each wheel and by the pitch moment of braking/accelerating,
// M_x = -M h_cg a_x (braking pitches the nose down). The wheels roll over road the lasers measured
// a moment before (the preview map), so the model predicts the body's heave and pitch with no
// integration drift; the complementary filters use it as their low-frequency reference and take
// only what it misses from the accelerometers and the gyro.
//
// State x = [z, theta, z_wf, z_wr, dz, dtheta, dz_wf, dz_wr], inputs u = [z_rf, dz_rf, z_rr, dz_rr,
// M_x]; suspension deflections z - l_f theta - z_wf (front) and z + l_r theta - z_wr (rear), tyres
// k_t (z_r - z_w) + c_t (dz_r - dz_w). Discretised exactly (matrix exponential) at the nominal
// sample interval with inputs linear over the step.
#pragma once

#include <Eigen/Dense>

#include "core/params.hpp"

namespace roadprofile {

class SuspensionModel {
 public:
  using State = Eigen::Matrix<double, 8, 1>;
  using Input = Eigen::Matrix<double, 5, 1>;

  SuspensionModel(const VehicleParams& vehicle, double nominal_dt_s);
  void reset() { x_.setZero(); have_u_ = false; }
  // Advances by dt_s to the inputs u (the previous step's inputs are remembered).
  void step(const Input& u, double dt_s);
  double heave_m() const { return x_(0); }
  double pitch_rad() const { return x_(1); }
  double pitch_rate_radps() const { return x_(5); }
  // Body heave acceleration of the current state and inputs (m/s^2).
  double heave_accel_mps2() const { return (a_.row(4) * x_ + b_.row(4) * u_prev_)(0); }
  double moment_per_accel() const { return moment_per_accel_; }
  // Steady pitch per m/s^2 of longitudinal acceleration (rad s^2 / m), tyre compliance included.
  double static_pitch_per_accel() const { return static_gain_; }

 private:
  Eigen::Matrix<double, 8, 8> a_, phi_;
  Eigen::Matrix<double, 8, 5> b_, gam0_, gam1_;
  State x_ = State::Zero();
  Input u_prev_ = Input::Zero();
  bool have_u_ = false;
  double nominal_dt_;
  double moment_per_accel_;
  double static_gain_;
};

}  // namespace roadprofile
