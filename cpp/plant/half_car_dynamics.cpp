#include "plant/half_car_dynamics.hpp"

#include <unsupported/Eigen/MatrixFunctions>

namespace roadprofile::plant {

HalfCarDynamics::HalfCarDynamics(const VehicleParams& v, double substep_s, bool tyre_lift_off)
    : h_(substep_s), lift_off_(tyre_lift_off), k_t_(v.tyre_stiffness_npm), c_t_(v.tyre_damping_nspm) {
  constexpr double g = 9.80665;
  const double M = v.body_mass_kg, I = v.pitch_inertia_kgm2;
  const double mf = v.front_unsprung_mass_kg, mr = v.rear_unsprung_mass_kg;
  const double kf = v.front_suspension_stiffness_npm, kr = v.rear_suspension_stiffness_npm;
  const double cf = v.front_suspension_damping_nspm, cr = v.rear_suspension_damping_nspm;
  const double lf = v.cg_to_front_axle_m, lr = v.cg_to_rear_axle_m(), wb = v.wheelbase_m;
  w_f_ = M * g * lr / wb + mf * g;
  w_r_ = M * g * lf / wb + mr * g;

  for (int mode = 0; mode < 4; ++mode) {
    const bool front = (mode & 1) == 0, rear = (mode & 2) == 0;
    // Generalised coordinates q = [z, theta, z_wf, z_wr]; M q'' + C q' + K q = F u.
    Eigen::Matrix4d Mm = Eigen::Vector4d(M, I, mf, mr).asDiagonal();
    // Suspension deflection front: z_bf - z_wf = [1, -lf, -1, 0] q, rear: [1, lr, 0, -1] q.
    Eigen::RowVector4d df(1, -lf, -1, 0), dr(1, lr, 0, -1);
    // Generalised force of a force F pushing the body up at the front axle and the wheel down:
    // body: +F, pitch: -lf F, wheel: -F  = df^T F.  So suspension: K += kf df^T df.
    Eigen::Matrix4d K = kf * df.transpose() * df + kr * dr.transpose() * dr;
    Eigen::Matrix4d C = cf * df.transpose() * df + cr * dr.transpose() * dr;
    Eigen::Matrix<double, 4, 6> F = Eigen::Matrix<double, 4, 6>::Zero();
    F(1, 4) = 1.0;  // pitch moment
    if (front) {
      K(2, 2) += k_t_; C(2, 2) += c_t_;
      F(2, 0) = k_t_; F(2, 1) = c_t_;
    } else {
      F(2, 5) = -w_f_;
    }
    if (rear) {
      K(3, 3) += k_t_; C(3, 3) += c_t_;
      F(3, 2) = k_t_; F(3, 3) = c_t_;
    } else {
      F(3, 5) = -w_r_;
    }
    const Eigen::Matrix4d Minv = Mm.inverse();
    Eigen::Matrix<double, 8, 8> A = Eigen::Matrix<double, 8, 8>::Zero();
    A.block<4, 4>(0, 4).setIdentity();
    A.block<4, 4>(4, 0) = -Minv * K;
    A.block<4, 4>(4, 4) = -Minv * C;
    Eigen::Matrix<double, 8, 6> B = Eigen::Matrix<double, 8, 6>::Zero();
    B.block<4, 6>(4, 0) = Minv * F;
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
