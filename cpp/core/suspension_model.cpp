#include "core/suspension_model.hpp"

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

namespace roadprofile {

SuspensionModel::SuspensionModel(const VehicleParams& v, double nominal_dt_s) : nominal_dt_(nominal_dt_s) {
  const double lf = v.cg_to_front_axle_m, lr = v.cg_to_rear_axle_m();
  const double kt = v.tyre_stiffness_npm, ct = v.tyre_damping_nspm;
  Eigen::RowVector4d df(1, -lf, -1, 0), dr(1, lr, 0, -1);
  Eigen::Matrix4d K = v.front_suspension_stiffness_npm * df.transpose() * df +
                      v.rear_suspension_stiffness_npm * dr.transpose() * dr;
  Eigen::Matrix4d C = v.front_suspension_damping_nspm * df.transpose() * df +
                      v.rear_suspension_damping_nspm * dr.transpose() * dr;
  K(2, 2) += kt; K(3, 3) += kt;
  C(2, 2) += ct; C(3, 3) += ct;
  Eigen::Matrix<double, 4, 5> F = Eigen::Matrix<double, 4, 5>::Zero();
  F(2, 0) = kt; F(2, 1) = ct; F(3, 2) = kt; F(3, 3) = ct; F(1, 4) = 1.0;
  const Eigen::Vector4d mass(v.body_mass_kg, v.pitch_inertia_kgm2, v.front_unsprung_mass_kg, v.rear_unsprung_mass_kg);
  const Eigen::Matrix4d Minv = mass.cwiseInverse().asDiagonal();
  a_.setZero();
  a_.block<4, 4>(0, 4).setIdentity();
  a_.block<4, 4>(4, 0) = -Minv * K;
  a_.block<4, 4>(4, 4) = -Minv * C;
  b_.setZero();
  b_.block<4, 5>(4, 0) = Minv * F;
  moment_per_accel_ = -v.body_mass_kg * v.cg_height_m;
  static_gain_ = K.ldlt().solve(Eigen::Vector4d(0, 1, 0, 0))(1) * moment_per_accel_;
  // Augmented [x; u; du/dt]: its exponential is the exact first-order-hold discretisation.
  Eigen::Matrix<double, 18, 18> aug = Eigen::Matrix<double, 18, 18>::Zero();
  aug.block<8, 8>(0, 0) = a_ * nominal_dt_;
  aug.block<8, 5>(0, 8) = b_ * nominal_dt_;
  aug.block<5, 5>(8, 13) = Eigen::Matrix<double, 5, 5>::Identity() * nominal_dt_;
  const Eigen::Matrix<double, 18, 18> e = aug.exp();
  phi_ = e.block<8, 8>(0, 0);
  gam0_ = e.block<8, 5>(0, 8);
  gam1_ = e.block<8, 5>(0, 13) / nominal_dt_;
}

void SuspensionModel::step(const Input& u, double dt_s) {
  if (!have_u_) { u_prev_ = u; have_u_ = true; }
  if (std::abs(dt_s - nominal_dt_) < 1e-3 * nominal_dt_) {
    x_ = phi_ * x_ + gam0_ * u_prev_ + gam1_ * (u - u_prev_);
  } else {
    // An irregular interval (a dropout): semi-implicit Euler sub-steps, stable for this model.
    const int n = std::max(1, static_cast<int>(std::ceil(dt_s / 0.0005)));
    const double h = dt_s / n;
    for (int i = 0; i < n; ++i) {
      const Input ui = u_prev_ + (u - u_prev_) * ((i + 0.5) / n);
      x_.tail<4>() += h * (a_.block<4, 8>(4, 0) * x_ + b_.block<4, 5>(4, 0) * ui);
      x_.head<4>() += h * x_.tail<4>();
    }
  }
  u_prev_ = u;
}

}  // namespace roadprofile
