// Laser geometry against closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "core/beam_geometry.hpp"

using namespace roadprofile;

namespace {
LaserMount laser2() {
  LaserParams l;
  l.ahead_of_front_axle_m = 0.61;
  l.mount_height_m = 0.45;
  l.beam_angle_from_vertical_deg = 19.6;
  return LaserMount::from_params(l, VehicleParams{});
}
// The distance a tilted beam measures to a flat road for a body at heave z and pitch theta.
double flat_road_distance(const LaserMount& m, const VehicleParams& v, double z, double theta) {
  const double mount_z = v.cg_height_m + z - m.ahead_of_cg_m * std::sin(theta) + m.above_cg_m * std::cos(theta);
  return mount_z / std::cos(m.beam_angle_rad - theta);
}
}  // namespace

TEST(BeamGeometry, TiltedBeamOnAFlatRoadGivesZeroHeightAtAnyPitchAndHeave) {
  const VehicleParams v;
  const LaserMount m = laser2();
  for (double theta : {-0.03, -0.01, 0.0, 0.005, 0.02, 0.04}) {
    for (double z : {-0.03, 0.0, 0.02}) {
      const double d = flat_road_distance(m, v, z, theta);
      const RoadPoint p = road_point_exact(m, v.cg_height_m, v.cg_to_front_axle_m, d, z, theta);
      EXPECT_NEAR(p.height_m, 0.0, 1e-12) << theta << " " << z;
    }
  }
}

TEST(BeamGeometry, FootprintLiesDistanceTimesSineOfTheBeamAngleAheadOfTheMount) {
  const VehicleParams v;
  const LaserMount m = laser2();
  // At rest: d = h / cos(alpha), footprint h tan(alpha) ahead of the mount.
  const double d = 0.45 / std::cos(m.beam_angle_rad);
  const RoadPoint p = road_point_exact(m, v.cg_height_m, v.cg_to_front_axle_m, d, 0.0, 0.0);
  EXPECT_NEAR(p.footprint_ahead_of_axle_m, 0.61 + 0.45 * std::tan(m.beam_angle_rad), 1e-12);
  EXPECT_NEAR(p.height_m, 0.0, 1e-12);
  // Nose-down pitch turns a forward-down beam towards the vertical: the footprint comes back.
  const double theta = 0.02;
  const double d2 = flat_road_distance(m, v, 0.0, theta);
  const RoadPoint q = road_point_exact(m, v.cg_height_m, v.cg_to_front_axle_m, d2, 0.0, theta);
  const double mount_x = -v.cg_to_front_axle_m + m.ahead_of_cg_m * std::cos(theta) + m.above_cg_m * std::sin(theta);
  EXPECT_NEAR(q.footprint_ahead_of_axle_m, mount_x + d2 * std::sin(m.beam_angle_rad - theta), 1e-12);
  EXPECT_LT(q.footprint_ahead_of_axle_m, p.footprint_ahead_of_axle_m);
}

TEST(BeamGeometry, PaperFormulaGivesTheLeverArmTermForAKnownPitch) {
  // GIVEN: laser 1 (vertical beam) on a flat road, body pitched nose-down by theta at zero heave
  LaserParams l;  // 1.0 m ahead of the front axle, vertical
  const VehicleParams v;
  const LaserMount m = LaserMount::from_params(l, v);
  const double theta = 0.01, lever = v.cg_to_front_axle_m + 1.0;
  // The mount comes down by l tan(theta) (eq. 1): a paper-style sensor reads h - l tan(theta).
  const double d = 0.45 - lever * std::tan(theta);
  const RoadPoint p = road_point_paper(m, d, 0.0, theta);
  EXPECT_NEAR(p.height_m, 0.0, 1e-12);
  EXPECT_NEAR(raw_height_m(m, d), lever * std::tan(theta), 1e-12);  // the raw signal sees it as road
}

TEST(BeamGeometry, PaperFormulaIgnoresThePitchOfATiltedBeamWhichTheExactOneDoesNot) {
  const VehicleParams v;
  const LaserMount m = laser2();
  const double theta = 0.02;
  const double d = flat_road_distance(m, v, 0.0, theta);
  const double paper = road_point_paper(m, d, 0.0, theta).height_m;
  const double exact = road_point_exact(m, v.cg_height_m, v.cg_to_front_axle_m, d, 0.0, theta).height_m;
  EXPECT_NEAR(exact, 0.0, 1e-12);
  EXPECT_GT(std::abs(paper), 2e-3);  // the 0.45 m beam at 19.6 deg: millimetres of error at 20 mrad
}
