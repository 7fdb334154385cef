// Simulated plant: the half-car of core/model/half_car_model.hpp (the estimator's own model), with
// tyres that lift off the road (no tension), integrated by exact discretisation: with the inputs
// u = [z_rf, dz_rf, z_rr, dz_rr, M_x, 1] linear over a sub-step, each of the four contact modes is
// integrated exactly by the matrix exponential of the augmented system. The tyre is in contact
// while W + k_t (z_r - z_w) > 0 and W + F_t > 0 (checked each sub-step).
//
// grade_load_transfer adds what the textbook half-car (and so the estimator's model) leaves out:
// on a grade the weight has a component along the road at the CG, h_cg above it, which the tyres
// hold at the road, so the car's load moves from the front tyres to the rear by
// M g h_cg sin(grade) / wheelbase (a climb squats the car as accelerating does). The grade is the
// line through the two wheels: the pitch moment -M g h_cg (z_wf - z_wr) / wheelbase (nose down
// positive). What the body's own pitch against the road adds depends on the suspension's geometry
// (its pitch centre), which this model does not have. docs/kalman.md, open work 5.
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
  HalfCarDynamics(const VehicleParams& vehicle, double substep_s, bool tyre_lift_off,
                  bool grade_load_transfer = false);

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
