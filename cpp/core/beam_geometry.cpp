#include "core/beam_geometry.hpp"

#include <cmath>

namespace roadprofile {

LaserMount LaserMount::from_params(const LaserParams& l, const VehicleParams& v) {
  LaserMount m;
  m.ahead_of_cg_m = v.cg_to_front_axle_m + l.ahead_of_front_axle_m;
  m.above_cg_m = l.mount_height_m - v.cg_height_m;
  m.ahead_of_front_axle_m = l.ahead_of_front_axle_m;
  m.mount_height_m = l.mount_height_m;
  m.beam_angle_rad = l.beam_angle_from_vertical_deg * M_PI / 180.0;
  return m;
}

RoadPoint road_point_exact(const LaserMount& m, double cg_height_m, double cg_to_front_axle_m,
                           double d, double z, double theta) {
  RoadPoint p;
  beam_footprint(m.ahead_of_cg_m, m.above_cg_m, m.beam_angle_rad, cg_height_m, cg_to_front_axle_m, d, z, theta,
                 &p.height_m, &p.footprint_ahead_of_axle_m);
  return p;
}

RoadPoint road_point_paper(const LaserMount& m, double d, double z, double phi) {
  RoadPoint p;
  p.height_m = m.mount_height_m + z - m.ahead_of_cg_m * std::tan(phi) - d * std::cos(m.beam_angle_rad);
  p.footprint_ahead_of_axle_m = m.ahead_of_front_axle_m + m.mount_height_m * std::tan(m.beam_angle_rad);
  return p;
}

double raw_height_m(const LaserMount& m, double d) {
  return m.mount_height_m - d * std::cos(m.beam_angle_rad);
}

}  // namespace roadprofile
