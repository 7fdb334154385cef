// The IMU's mounting pitch against the body, from any drive with some longitudinal acceleration.
//
// The corner accelerometers are the body's own vertical axis. An IMU whose case is pitched by m
// (nose down positive) reads along its z axis f_x sin m + f_z cos m, so its z reading less the
// corners' (their pair means weighted to the CG, where the pitch acceleration cancels) is
//   y = f_x sin m - f_z (1 - cos m) + (b_z - b_c) = m x + D(t) + O(m^2 a_x),
// with x the IMU's own x reading (f_x cos m - f_z sin m) and D(t) the two offsets' difference
// plus g m^2 / 2, which drifts at their bias instability. The heave, the road and the body's
// pitch are in both readings and cancel. So m is the slope of y against x, and the data
// determine it when x varies: accelerating, braking (x goes with a_x), not at a steady speed.
// With a standstill in the log (on level ground), the x accelerometer's offset in body axes
// comes with it: its reading there turned by m.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/params.hpp"

namespace roadprofile::calib {

struct ImuMountData {
  std::string log_path;
  // Per IMU sample that has its corner sample: time (s), the IMU's x and z readings, and the
  // corners' vertical specific force at the CG.
  std::vector<double> t_s, imu_x, imu_z, corner_z;
  std::vector<double> speed_t_s, speed_mps;  // valid GPS speed samples
  long damaged_at_byte = -1;
};

struct ImuMountResult {
  bool ok = false;
  std::string refusal;                // one-line reason when !ok
  double pitch_rad = 0.0, sigma_rad = 0.0;
  double excitation_mps2 = 0.0;       // RMS of the IMU's x reading about its drift-free part
  bool have_standstill = false;       // a standstill of kMinStandstillS or more was found
  double standstill_s = 0.0;
  double accel_x_offset_mps2 = 0.0;   // the x offset in body axes, from the standstill
  double accel_x_offset_sigma_mps2 = 0.0;
  double residual_rms_mps2 = 0.0, residual_ratio = 0.0;  // against the noise the datasheet gives
  size_t samples = 0;
  // What the fit saw, per reading (a mean over 0.1 s): which log, its time from the log's
  // first sample, the IMU's x axis, its z axis less the corners, and the fitted offsets'
  // difference D (the fit is pitch_rad x + D).
  struct Reading { size_t log; double t_s, x_mps2, y_mps2, d_mps2; };
  std::vector<Reading> readings;
};

// Reads the IMU, corner and speed channels of one log. Throws std::runtime_error with a one-line
// reason for a file that cannot be read.
ImuMountData read_imu_mount_data(const SystemConfig& config, const std::string& log_path);

ImuMountResult solve_imu_mount(const SystemConfig& config, const std::vector<ImuMountData>& logs);

// The input config's YAML text with sensors.imu_pitch_deg (and, with a standstill,
// estimator.accel_x_offset_mps2) set to the result; checked by loading it back.
std::string imu_calibrated_config_text(const std::string& source, const ImuMountResult& r);
std::string imu_summary(const ImuMountResult& r, double nominal_pitch_deg);

}  // namespace roadprofile::calib
