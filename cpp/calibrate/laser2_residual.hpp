// One laser-2 sample as a Ceres residual: the road height its beam measured, against laser 1's
// profile at the same footprint.
//
// Parameters p = [alpha (rad), a (m), h (m), tau (s)]: beam angle from the body's -z axis, mount
// position ahead of the front axle, mount height at static equilibrium, laser-minus-IMU clock
// offset. With the body state moved to the laser's instant (z + dz tau, theta + dtheta tau,
// s + v tau) and the exact beam geometry (cpp/core/beam_geometry.hpp):
//   bx = l_f + a,  bz = h - h_cg
//   mount_z = h_cg + z - bx sin(theta) + bz cos(theta)
//   foot_x  = s - l_f + bx cos(theta) + bz sin(theta) + d sin(alpha - theta)
//   road    = mount_z - d cos(alpha - theta)
//   r       = (road - h1(foot_x)) / sigma,   h1: laser 1's profile, cubic-interpolated.
#pragma once

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include "calibrate/calibration_data.hpp"

namespace roadprofile::calib {

struct Laser1Profile {
  double x0_m = 0.0, spacing_m = 0.005;
  std::vector<double> h_m;
  std::unique_ptr<ceres::Grid1D<double>> grid;
  std::unique_ptr<ceres::CubicInterpolator<ceres::Grid1D<double>>> interp;
  double x_end_m() const { return x0_m + spacing_m * static_cast<double>(h_m.size() - 1); }
};

struct Laser2Residual {
  Laser2Residual(const Laser2Sample& s, const Laser1Profile& p, double cg_to_front_axle_m, double cg_height_m,
                 double sigma_m)
      : s_(s), p_(p), lf_(cg_to_front_axle_m), hcg_(cg_height_m), sigma_(sigma_m) {}

  template <typename T>
  bool operator()(const T* const q, T* residual) const {
    using std::cos;
    using std::sin;
    const T& alpha = q[0];
    const T& a = q[1];
    const T& h = q[2];
    const T& tau = q[3];
    const T z = s_.heave_m + s_.heave_rate_mps * tau;
    const T th = s_.pitch_rad + s_.pitch_rate_radps * tau;
    const T x_axle = s_.axle_m + s_.speed_mps * tau;
    const T bx = lf_ + a;
    const T bz = h - hcg_;
    const T mount_z = hcg_ + z - bx * sin(th) + bz * cos(th);
    const T foot_x = x_axle - lf_ + bx * cos(th) + bz * sin(th) + s_.distance_m * sin(alpha - th);
    const T road = mount_z - s_.distance_m * cos(alpha - th);
    T h1;
    p_.interp->Evaluate((foot_x - p_.x0_m) / p_.spacing_m, &h1);
    residual[0] = (road - h1) / sigma_;
    return true;
  }

  static ceres::CostFunction* Create(const Laser2Sample& s, const Laser1Profile& p, double lf, double hcg,
                                     double sigma_m) {
    return new ceres::AutoDiffCostFunction<Laser2Residual, 1, 4>(new Laser2Residual(s, p, lf, hcg, sigma_m));
  }

  Laser2Sample s_;
  const Laser1Profile& p_;
  double lf_, hcg_, sigma_;
};

// The config's value of each parameter as a prior with its stated uncertainty: r = (q - q0) / s.
struct PriorResidual {
  PriorResidual(const double* q0, const double* sigma) {
    for (int i = 0; i < 4; ++i) { q0_[i] = q0[i]; s_[i] = sigma[i]; }
  }
  template <typename T>
  bool operator()(const T* const q, T* r) const {
    for (int i = 0; i < 4; ++i) r[i] = (q[i] - q0_[i]) / s_[i];
    return true;
  }
  static ceres::CostFunction* Create(const double* q0, const double* sigma) {
    return new ceres::AutoDiffCostFunction<PriorResidual, 4, 4>(new PriorResidual(q0, sigma));
  }
  double q0_[4], s_[4];
};

}  // namespace roadprofile::calib
