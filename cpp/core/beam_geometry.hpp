// Where a laser's beam meets the road and how high the road is there, from the body's heave and
// pitch. Frames: path frame X forward, Z up; body pitch theta positive nose-down (ISO 8855).
#pragma once

#include <cmath>

#include "core/params.hpp"

namespace roadprofile {

// A laser's mount relative to the body's CG and its beam direction.
struct LaserMount {
  double ahead_of_cg_m = 0.0;       // bx: forward of the CG along body x
  double above_cg_m = 0.0;          // bz: above the CG along body z (negative: below)
  double ahead_of_front_axle_m = 0.0;
  double mount_height_m = 0.45;     // above the road at static equilibrium
  double beam_angle_rad = 0.0;      // alpha: beam tilted forward from the body's -z axis

  static LaserMount from_params(const LaserParams& laser, const VehicleParams& vehicle);
};

struct RoadPoint {
  double height_m = 0.0;                  // road height at the footprint
  double footprint_ahead_of_axle_m = 0.0; // footprint position relative to the front axle
};

// Exact geometry: the mount is at (bx cos(theta) + bz sin(theta), h_cg + z - bx sin(theta) +
// bz cos(theta)) relative to the CG's static position; the beam points along
// (sin(alpha - theta), -cos(alpha - theta)) so the footprint is d sin(alpha - theta) ahead of the
// mount and d cos(alpha - theta) below it. On a flat road this gives zero height at any pitch.
// Written once for any scalar: double in the estimator, Ceres' Jet where calibration solves for
// the mount (bx, bz, alpha) and the clock offset (z, theta at the laser's instant).
template <typename T, typename M>
void beam_footprint(const M& bx, const M& bz, const M& alpha, double cg_height_m, double cg_to_front_axle_m,
                    double distance_m, const T& z, const T& theta, T* height_m, T* footprint_ahead_of_axle_m) {
  using std::cos;
  using std::sin;
  const T c = cos(theta), s = sin(theta);
  const T mount_x = -cg_to_front_axle_m + bx * c + bz * s;
  const T mount_z = cg_height_m + z - bx * s + bz * c;
  const T beam = alpha - theta;
  *height_m = mount_z - distance_m * cos(beam);
  *footprint_ahead_of_axle_m = mount_x + distance_m * sin(beam);
}

RoadPoint road_point_exact(const LaserMount& m, double cg_height_m, double cg_to_front_axle_m,
                           double distance_m, double heave_m, double pitch_rad);

// The paper's compensation: road = h0 + z - l tan(phi) - d cos(alpha) (eqs. 1, 2 and 6 with
// phi nose-down positive), footprint fixed where the beam hits a flat road at rest.
RoadPoint road_point_paper(const LaserMount& m, double distance_m, double heave_m, double pitch_rad);

// Uncompensated height: h0 - d cos(alpha) (what the raw signal says with the body at rest).
double raw_height_m(const LaserMount& m, double distance_m);

}  // namespace roadprofile
