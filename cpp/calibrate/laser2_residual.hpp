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
#include "core/beam_geometry.hpp"

namespace roadprofile::calib {

struct Laser1Profile {
  double x0_m = 0.0, spacing_m = 0.005;
  std::vector<double> h_m;
  std::unique_ptr<ceres::Grid1D<double>> grid;
  std::unique_ptr<ceres::CubicInterpolator<ceres::Grid1D<double>>> interp;
  double x_end_m() const { return x0_m + spacing_m * static_cast<double>(h_m.size() - 1); }
};

// Footprint position and road height of a laser-2 sample for parameters q (see the equations
// above): the estimator's beam geometry (beam_footprint), at the laser's instant.
template <typename T>
void laser2_point(const Laser2Sample& s, const T* q, double lf, double hcg, T* foot_x, T* road) {
  const T z = s.heave_m + s.heave_rate_mps * q[3];
  const T th = s.pitch_rad + s.pitch_rate_radps * q[3];
  const T x_axle = s.axle_m + s.speed_mps * q[3];
  const T bx = lf + q[1];
  const T bz = q[2] - hcg;
  T ahead;
  beam_footprint(bx, bz, q[0], hcg, lf, s.distance_m, z, th, road, &ahead);
  *foot_x = x_axle + ahead;
}

struct Laser2Residual {
  Laser2Residual(const Laser2Sample& s, const Laser1Profile& p, double cg_to_front_axle_m, double cg_height_m,
                 double sigma_m)
      : s_(s), p_(p), lf_(cg_to_front_axle_m), hcg_(cg_height_m), sigma_(sigma_m) {}

  // q: the geometry; offset: this pass's offset between the lasers' views (see PassOffsetPrior).
  template <typename T>
  bool operator()(const T* const q, const T* const offset, T* residual) const {
    T foot_x, road, h1;
    laser2_point(s_, q, lf_, hcg_, &foot_x, &road);
    p_.interp->Evaluate((foot_x - p_.x0_m) / p_.spacing_m, &h1);
    residual[0] = (road - h1 - offset[0]) / sigma_;
    return true;
  }

  static ceres::CostFunction* Create(const Laser2Sample& s, const Laser1Profile& p, double lf, double hcg,
                                     double sigma_m) {
    return new ceres::AutoDiffCostFunction<Laser2Residual, 1, 4, 1>(new Laser2Residual(s, p, lf, hcg, sigma_m));
  }

  Laser2Sample s_;
  const Laser1Profile& p_;
  double lf_, hcg_, sigma_;
};

// A pass's offset between laser 2's road and laser 1's: the body-motion estimate's error changes
// between the instants the two lasers see a point (a pitch error times the lasers' spacing, a heave
// rate error times the delay). It stays nearly constant through the short bump window, where it
// cannot be told from the mount height (and, through their -1 correlation, the beam angle), so
// it is a per-pass parameter with a prior: r = offset / sigma, sigma = how much the two lasers'
// views wander against each other, at low frequency, over the rest of the pass.
struct PassOffsetPrior {
  explicit PassOffsetPrior(double sigma_m) : sigma_(sigma_m) {}
  template <typename T>
  bool operator()(const T* const offset, T* r) const {
    r[0] = offset[0] / sigma_;
    return true;
  }
  static ceres::CostFunction* Create(double sigma_m) {
    return new ceres::AutoDiffCostFunction<PassOffsetPrior, 1, 1>(new PassOffsetPrior(sigma_m));
  }
  double sigma_;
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
