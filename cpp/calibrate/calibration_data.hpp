// What the calibration needs from one log: laser 1's compensated profile (from the estimator core
// run with laser 1 alone, so that the body estimate does not depend on laser 2's unknown
// geometry, and with the speed smoothed over the whole log) and, for every laser-2 sample, its raw distance with the body state at its instant.
#pragma once

#include <string>
#include <vector>

#include "core/params.hpp"

namespace roadprofile::calib {

struct Laser2Sample {
  double distance_m;           // raw distance along the beam
  double heave_m, pitch_rad;   // body state at the sample's instant
  double axle_m;               // front axle path position
  double heave_rate_mps, pitch_rate_radps, speed_mps;  // for the time-offset parameter
};

struct PassData {
  std::string log_path;
  std::vector<double> laser1_x_m, laser1_h_m;  // laser 1's valid profile points, path order
  std::vector<Laser2Sample> laser2;            // valid laser-2 samples with a body state
  size_t laser2_invalid = 0;                   // flagged invalid, out of range, or no body state
  double mean_speed_mps = 0.0;
  double accel_x_offset_mps2 = 0.0;            // the speed filter's x accelerometer offset at the end
  long damaged_at_byte = -1;                   // the log ended early here, if it did
};

// What the identification of the car's model needs from one log (calibrate/vehicle_fit.hpp):
// the road as laser 1 saw it (mode complementary on laser 1 alone, the speed smoothed over the
// log), and at each IMU instant that has its corner readings the raw body and wheel readings with
// the front axle's position and the speed.
struct VehicleData {
  std::string log_path;
  std::vector<double> road_x_m, road_h_m;  // laser 1's valid profile points, path order
  std::vector<double> t_s, axle_m, speed_mps, pitch_rad;  // per IMU sample; pitch: the estimator's
  std::vector<double> imu_x, imu_z, gyro;  // specific force along the body's x and z, pitch rate
  std::vector<double> body_f, body_r;      // corner body accelerometers, front and rear pair means
  std::vector<double> wheel_f, wheel_r;    // corner wheel accelerometers, NaN when not fitted
  long damaged_at_byte = -1;
};

VehicleData extract_vehicle_pass(const SystemConfig& config, const std::string& log_path);

// Where the body's motion at each laser-2 sample comes from.
enum class BodyEstimate {
  kComplementary,  // mode complementary with laser 1 alone, the speed smoothed over the log
  kKalman,         // mode kalman's smoother (--offline), laser 2 observed only
};

// Reads one log. `laser1` and `laser2` index config.lasers. Throws std::runtime_error with a
// one-line reason for a file that cannot be read.
PassData extract_pass(const SystemConfig& config, const std::string& log_path, int laser1, int laser2,
                      BodyEstimate body = BodyEstimate::kComplementary);

}  // namespace roadprofile::calib
