#include "core/model/half_car_model.hpp"

namespace roadprofile {

HalfCarModel::HalfCarModel(const VehicleParams& v) : v_(v) {
  const double lf = v.cg_to_front_axle_m, lr = v.cg_to_rear_axle_m(), wb = v.wheelbase_m;
  mass_inv_ = Eigen::Vector4d(v.body_mass_kg, v.pitch_inertia_kgm2, v.front_unsprung_mass_kg,
                              v.rear_unsprung_mass_kg).cwiseInverse().asDiagonal();
  w_f_ = v.body_mass_kg * kGravityMps2 * lr / wb + v.front_unsprung_mass_kg * kGravityMps2;
  w_r_ = v.body_mass_kg * kGravityMps2 * lf / wb + v.rear_unsprung_mass_kg * kGravityMps2;
}

void HalfCarModel::generalised(bool front, bool rear, Eigen::Matrix4d* K, Eigen::Matrix4d* C,
                               Eigen::Matrix<double, 4, 6>* F) const {
  const double lf = v_.cg_to_front_axle_m, lr = v_.cg_to_rear_axle_m();
  // Suspension deflection front: z_bf - z_wf = [1, -lf, -1, 0] q, rear: [1, lr, 0, -1] q. A force
  // pushing the body up at the front axle and the wheel down is df^T F in generalised forces.
  const Eigen::RowVector4d df(1, -lf, -1, 0), dr(1, lr, 0, -1);
  *K = v_.front_suspension_stiffness_npm * df.transpose() * df + v_.rear_suspension_stiffness_npm * dr.transpose() * dr;
  *C = v_.front_suspension_damping_nspm * df.transpose() * df + v_.rear_suspension_damping_nspm * dr.transpose() * dr;
  F->setZero();
  (*F)(1, kPitchMoment) = 1.0;
  const double kt = v_.tyre_stiffness_npm, ct = v_.tyre_damping_nspm;
  if (front) {
    (*K)(2, 2) += kt; (*C)(2, 2) += ct;
    (*F)(2, kRoadFront) = kt; (*F)(2, kRoadFrontRate) = ct;
  } else {
    (*F)(2, kConstant) = -w_f_;
  }
  if (rear) {
    (*K)(3, 3) += kt; (*C)(3, 3) += ct;
    (*F)(3, kRoadRear) = kt; (*F)(3, kRoadRearRate) = ct;
  } else {
    (*F)(3, kConstant) = -w_r_;
  }
}

HalfCarModel::StateMatrix HalfCarModel::A(bool front, bool rear) const {
  Eigen::Matrix4d K, C;
  Eigen::Matrix<double, 4, 6> F;
  generalised(front, rear, &K, &C, &F);
  StateMatrix a = StateMatrix::Zero();
  a.block<4, 4>(0, 4).setIdentity();
  a.block<4, 4>(4, 0) = -mass_inv_ * K;
  a.block<4, 4>(4, 4) = -mass_inv_ * C;
  return a;
}

HalfCarModel::InputMatrix HalfCarModel::B(bool front, bool rear) const {
  Eigen::Matrix4d K, C;
  Eigen::Matrix<double, 4, 6> F;
  generalised(front, rear, &K, &C, &F);
  InputMatrix b = InputMatrix::Zero();
  b.block<4, 6>(4, 0) = mass_inv_ * F;
  return b;
}

}  // namespace roadprofile
