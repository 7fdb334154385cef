// Plain sample structs fed to the estimator core (the process turns LCM messages into these).
// Times are sensor sample instants in microseconds (utime); units are in the names.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace roadprofile {

struct ImuSample {
  int64_t utime = 0;
  std::array<double, 3> accel_mps2{};  // specific force, body x, y, z
  std::array<double, 3> gyro_radps{};  // rates about body x, y (pitch, nose-down +), z
};

struct CornerAccelSample {
  int64_t utime = 0;
  std::array<double, 4> body_mps2{};   // FL FR RL RR, specific force along body z
  std::array<double, 4> wheel_mps2{};
};

struct SpeedSample {
  int64_t utime = 0;
  double speed_mps = 0.0;
  bool valid = true;
};

struct LaserSample {
  int64_t utime = 0;
  int laser_index = 0;  // index into the config's lasers
  double distance_m = 0.0;
  bool valid = true;
};

// One estimated road point (ROAD_PROFILE).
struct ProfilePoint {
  int64_t utime = 0;
  int laser_index = 0;
  double distance_m = 0.0;      // along the path from the front axle's start position
  double height_m = 0.0;        // compensated road height
  double raw_height_m = 0.0;    // mount height minus the vertical component of the distance
  double body_heave_m = 0.0;
  double body_pitch_rad = 0.0;
  // The body's motion at the laser's instant (mode kalman; calibration uses them): the front
  // axle's position along the path, the heave and pitch rates, the speed.
  double axle_distance_m = 0.0;
  double heave_rate_mps = 0.0;
  double pitch_rate_radps = 0.0;
  double speed_mps = 0.0;
  bool valid = false;
};

}  // namespace roadprofile
