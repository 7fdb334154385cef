// The Table 1 half-car of the reference paper as one linear model, shared by the estimator's
// Kalman filter and the simulated plant.
//
// Coordinates (ISO 8855, deviations from static equilibrium): z body CG heave (up), theta body
// pitch (positive nose-down), z_wf, z_wr unsprung-mass heave; q = [z, theta, z_wf, z_wr].
// Body points above the axles (small angles): z_bf = z - l_f theta, z_br = z + l_r theta.
//   suspension force on the body (up)  F_sf = -k_f (z_bf - z_wf) - c_f (dz_bf - dz_wf)  (same rear)
//   tyre force on the wheel (up)       F_t = k_t (w - z_w) + c_t (dw - dz_w)   in contact
//                                      F_t = -W (the static load)              airborne
//   M ddz = F_sf + F_sr,  I_y ddtheta = -l_f F_sf + l_r F_sr + M_x,  m ddz_w = -F_s + F_t
// with M_x = -M a_x h_cg the pitch moment of a longitudinal acceleration (braking pitches the
// nose down). In state space x = [q, dq]: dx/dt = A x + B u, u = [w_f, dw_f, w_r, dw_r, M_x, 1].
#pragma once

#include <Eigen/Dense>

#include "core/params.hpp"

namespace roadprofile {

constexpr double kGravityMps2 = 9.80665;

struct HalfCarModel {
  using StateMatrix = Eigen::Matrix<double, 8, 8>;
  using InputMatrix = Eigen::Matrix<double, 8, 6>;
  enum Input { kRoadFront = 0, kRoadFrontRate, kRoadRear, kRoadRearRate, kPitchMoment, kConstant };

  explicit HalfCarModel(const VehicleParams& vehicle);

  // The continuous-time model with each tyre in contact with the road or airborne.
  StateMatrix A(bool front_in_contact = true, bool rear_in_contact = true) const;
  InputMatrix B(bool front_in_contact = true, bool rear_in_contact = true) const;

  double front_static_load_n() const { return w_f_; }
  double rear_static_load_n() const { return w_r_; }
  const VehicleParams& vehicle() const { return v_; }

 private:
  void generalised(bool front, bool rear, Eigen::Matrix4d* K, Eigen::Matrix4d* C,
                   Eigen::Matrix<double, 4, 6>* F) const;
  VehicleParams v_;
  Eigen::Matrix4d mass_inv_;
  double w_f_, w_r_;
};

}  // namespace roadprofile
