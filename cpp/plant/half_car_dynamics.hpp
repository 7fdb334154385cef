// Simulated plant: the 4-DOF pitch-plane half-car of the reference paper (Table 1), linear
// suspension, tyres that lift off the road (no tension), integrated by exact discretisation.
//
// Coordinates (ISO 8855, deviations from static equilibrium): z body CG heave (up), theta body
// pitch (positive nose-down), z_wf, z_wr unsprung-mass heave. State x = [z, theta, z_wf, z_wr,
// dz, dtheta, dz_wf, dz_wr]. Body points above the axles (small angles):
//   z_bf = z - l_f theta,   z_br = z + l_r theta.
// Suspension forces on the body (up):  F_sf = -k_f (z_bf - z_wf) - c_f (dz_bf - dz_wf)  (same rear)
// Tyre forces on the wheels (up, deviation from the static load W):
//   in contact  F_t = k_t (z_r - z_w) + c_t (dz_r - dz_w)
//   airborne    F_t = -W   (the total tyre force W + F_t is zero: a tyre cannot pull the road)
// Equations of motion (the paper's eq. 3 with eq. 4 corrected: sin(dphi) there is dphi here,
// and the sign of the pitch moment follows nose-down positive):
//   M ddz        = F_sf + F_sr
//   I_y ddtheta  = -l_f F_sf + l_r F_sr + M_x,      M_x = -M a_x h_cg (braking pitches nose-down)
//   m_f ddz_wf   = -F_sf + F_tf,                     m_r ddz_wr = -F_sr + F_tr
// The tyre is in contact while W + k_t (z_r - z_w) > 0 and W + F_t > 0 (checked each sub-step).
// With the inputs u = [z_rf, dz_rf, z_rr, dz_rr, M_x, 1] linear over a sub-step, each of the four
// contact modes is integrated exactly by the matrix exponential of the augmented system.
#pragma once

#include <Eigen/Dense>
#include <array>

#include "core/params.hpp"

namespace roadprofile::plant {

using State = Eigen::Matrix<double, 8, 1>;
using Input = Eigen::Matrix<double, 6, 1>;  // z_rf, dz_rf, z_rr, dz_rr, M_x, 1

struct ContactMode {
  bool front_in_contact = true;
  bool rear_in_contact = true;
  int index() const { return (front_in_contact ? 0 : 1) + (rear_in_contact ? 0 : 2); }
};

class HalfCarDynamics {
 public:
  HalfCarDynamics(const VehicleParams& vehicle, double substep_s, bool tyre_lift_off);

  // Continuous-time model of one contact mode: dx/dt = A x + B u.
  const Eigen::Matrix<double, 8, 8>& A(ContactMode m) const { return a_[m.index()]; }
  const Eigen::Matrix<double, 8, 6>& B(ContactMode m) const { return b_[m.index()]; }

  // The mode the tyres are in for state x and road input u.
  ContactMode contact_mode(const State& x, const Input& u) const;
  // Exact step over one sub-step with u varying linearly from u0 to u1.
  State step(const State& x, const Input& u0, const Input& u1, ContactMode m) const;
  State derivative(const State& x, const Input& u, ContactMode m) const {
    return A(m) * x + B(m) * u;
  }
  double substep_s() const { return h_; }
  double front_static_load_n() const { return w_f_; }
  double rear_static_load_n() const { return w_r_; }

 private:
  double h_;
  bool lift_off_;
  double k_t_, c_t_, w_f_, w_r_;
  std::array<Eigen::Matrix<double, 8, 8>, 4> a_;
  std::array<Eigen::Matrix<double, 8, 6>, 4> b_;
  // Discrete maps: x1 = phi x0 + gam0 u0 + gam1 (u1 - u0) / h.
  std::array<Eigen::Matrix<double, 8, 8>, 4> phi_;
  std::array<Eigen::Matrix<double, 8, 6>, 4> gam0_, gam1_;
};

}  // namespace roadprofile::plant
