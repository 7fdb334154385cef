#include "core/pitch_load_model.hpp"

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

namespace roadprofile {

PitchLoadModel::PitchLoadModel(const VehicleParams& v, double nominal_dt_s) : nominal_dt_(nominal_dt_s) {
  const double lf = v.cg_to_front_axle_m, lr = v.cg_to_rear_axle_m();
  // q = [z, theta, z_wf, z_wr]; suspension deflections (body minus wheel) front [1,-lf,-1,0],
  // rear [1,lr,0,-1]; tyres on a flat road: stiffness k_t and damping c_t on each wheel.
  Eigen::RowVector4d df(1, -lf, -1, 0), dr(1, lr, 0, -1);
  Eigen::Matrix4d K = v.front_suspension_stiffness_npm * df.transpose() * df +
                      v.rear_suspension_stiffness_npm * dr.transpose() * dr;
  Eigen::Matrix4d C = v.front_suspension_damping_nspm * df.transpose() * df +
                      v.rear_suspension_damping_nspm * dr.transpose() * dr;
  K(2, 2) += v.tyre_stiffness_npm; K(3, 3) += v.tyre_stiffness_npm;
  C(2, 2) += v.tyre_damping_nspm;  C(3, 3) += v.tyre_damping_nspm;
  const Eigen::Vector4d mass(v.body_mass_kg, v.pitch_inertia_kgm2, v.front_unsprung_mass_kg, v.rear_unsprung_mass_kg);
  const Eigen::Matrix4d Minv = mass.cwiseInverse().asDiagonal();
  a_.setZero();
  a_.block<4, 4>(0, 4).setIdentity();
  a_.block<4, 4>(4, 0) = -Minv * K;
  a_.block<4, 4>(4, 4) = -Minv * C;
  b_.setZero();
  b_(5) = 1.0 / v.pitch_inertia_kgm2;  // input: pitch moment (N m)
  moment_per_accel_ = -v.body_mass_kg * v.cg_height_m;
  static_gain_ = K.ldlt().solve(Eigen::Vector4d(0, 1, 0, 0))(1) * moment_per_accel_;
  // Zero-order-hold discretisation at the nominal sample interval.
  Eigen::Matrix<double, 9, 9> aug = Eigen::Matrix<double, 9, 9>::Zero();
  aug.block<8, 8>(0, 0) = a_ * nominal_dt_;
  aug.block<8, 1>(0, 8) = b_ * nominal_dt_;
  const Eigen::Matrix<double, 9, 9> e = aug.exp();
  phi_ = e.block<8, 8>(0, 0);
  gam_ = e.block<8, 1>(0, 8);
}

void PitchLoadModel::step(double accel_x, double dt_s) {
  const double u = moment_per_accel_ * accel_x;
  if (std::abs(dt_s - nominal_dt_) < 1e-3 * nominal_dt_) {
    x_ = phi_ * x_ + gam_ * u;
    return;
  }
  // Irregular interval (a dropout): sub-steps of semi-implicit Euler, stable for this model.
  const int n = std::max(1, static_cast<int>(std::ceil(dt_s / 0.0005)));
  const double h = dt_s / n;
  for (int i = 0; i < n; ++i) {
    x_.tail<4>() += h * (a_.block<4, 8>(4, 0) * x_ + b_.tail<4>() * u);
    x_.head<4>() += h * x_.tail<4>();
  }
}

}  // namespace roadprofile
