#include "plant/half_car_dynamics.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include "core/model/half_car_model.hpp"

namespace roadprofile::plant {

HalfCarDynamics::HalfCarDynamics(const VehicleParams& v, double substep_s, bool tyre_lift_off,
                                 bool grade_load_transfer)
    : h_(substep_s), lift_off_(tyre_lift_off), k_t_(v.tyre_stiffness_npm), c_t_(v.tyre_damping_nspm) {
  const HalfCarModel model(v);
  w_f_ = model.front_static_load_n();
  w_r_ = model.rear_static_load_n();

  for (int mode = 0; mode < 4; ++mode) {
    const bool front = (mode & 1) == 0, rear = (mode & 2) == 0;
    Eigen::Matrix<double, 8, 8> A = model.A(front, rear);
    if (grade_load_transfer) {
      const double m = v.body_mass_kg * kGravityMps2 * v.cg_height_m / (v.wheelbase_m * v.pitch_inertia_kgm2);
      A(5, 2) -= m;  // theta'' of the front wheel's height
      A(5, 3) += m;
    }
    const Eigen::Matrix<double, 8, 6> B = model.B(front, rear);
    a_[mode] = A;
    b_[mode] = B;
    // Augmented [x; u; w] with du/dt = w constant: exp over h gives the exact first-order hold.
    Eigen::Matrix<double, 20, 20> aug = Eigen::Matrix<double, 20, 20>::Zero();
    aug.block<8, 8>(0, 0) = A * h_;
    aug.block<8, 6>(0, 8) = B * h_;
    aug.block<6, 6>(8, 14) = Eigen::Matrix<double, 6, 6>::Identity() * h_;
    const Eigen::Matrix<double, 20, 20> e = aug.exp();
    phi_[mode] = e.block<8, 8>(0, 0);
    gam0_[mode] = e.block<8, 6>(0, 8);
    gam1_[mode] = e.block<8, 6>(0, 14);  // multiplies w = (u1 - u0) / h
  }
}

ContactMode HalfCarDynamics::contact_mode(const State& x, const Input& u) const {
  ContactMode m;
  if (!lift_off_) return m;
  const double df = u(0) - x(2), ddf = u(1) - x(6);
  const double dr = u(2) - x(3), ddr = u(3) - x(7);
  m.front_in_contact = (w_f_ + k_t_ * df > 0.0) && (w_f_ + k_t_ * df + c_t_ * ddf > 0.0);
  m.rear_in_contact = (w_r_ + k_t_ * dr > 0.0) && (w_r_ + k_t_ * dr + c_t_ * ddr > 0.0);
  return m;
}

State HalfCarDynamics::step(const State& x, const Input& u0, const Input& u1, ContactMode m) const {
  const int i = m.index();
  return phi_[i] * x + gam0_[i] * u0 + gam1_[i] * ((u1 - u0) / h_);
}

}  // namespace roadprofile::plant
