// Shared by the fuzz targets: an EstimatorNode whose every published output is checked: it must
// decode as its type and carry no NaN or Inf. A violation aborts (the fuzzer reports it).
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "estimator/estimator_node.hpp"
#include "roadprofile/estimator_status_t.hpp"
#include "roadprofile/road_preview_t.hpp"
#include "roadprofile/road_profile_t.hpp"

namespace fuzz {

inline void check_output(const std::string& ch, const std::vector<uint8_t>& d) {
  const int n = static_cast<int>(d.size());
  if (ch == "ROAD_PROFILE") {
    roadprofile::road_profile_t m;
    if (m.decode(d.data(), 0, n) != n) std::abort();
    if (!std::isfinite(m.height_m) || !std::isfinite(m.distance_m) || !std::isfinite(m.raw_height_m) ||
        !std::isfinite(m.body_heave_m) || !std::isfinite(m.body_pitch_rad)) {
      std::fprintf(stderr, "non-finite ROAD_PROFILE published\n");
      std::abort();
    }
  } else if (ch == "ROAD_PREVIEW") {
    roadprofile::road_preview_t m;
    if (m.decode(d.data(), 0, n) != n) std::abort();
    if (!std::isfinite(m.front_axle_distance_m) || !std::isfinite(m.speed_mps)) std::abort();
    for (double h : m.height_m) if (!std::isfinite(h)) { std::fprintf(stderr, "non-finite preview\n"); std::abort(); }
  } else if (ch == "ESTIMATOR_STATUS") {
    roadprofile::estimator_status_t m;
    if (m.decode(d.data(), 0, n) != n) std::abort();
  }
}

// The default config's estimator in the given mode (every target runs each input through the
// default mode and through mode kalman).
inline roadprofile::EstimatorNode make_node(roadprofile::EstimatorMode mode = roadprofile::EstimatorMode::kComplementary) {
  roadprofile::SystemConfig c;
  c.estimator.mode = mode;
  return roadprofile::EstimatorNode(c, check_output);
}
constexpr roadprofile::EstimatorMode kModes[] = {roadprofile::EstimatorMode::kComplementary,
                                                 roadprofile::EstimatorMode::kKalman};

inline const char* channel_for(uint8_t b) {
  static const char* channels[] = {"IMU", "CORNER_ACCEL", "VEHICLE_SPEED", "LASER_1", "LASER_2", "ROAD_PROFILE"};
  return channels[b % 6];
}

}  // namespace fuzz
