// Solves laser 2's geometry from one or more passes over a bump (see laser2_residual.hpp).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "calibrate/calibration_data.hpp"
#include "core/params.hpp"

namespace roadprofile::calib {

struct CalibrationOptions {
  double profile_spacing_m = 0.005;
  double window_m = 1.0;            // laser-2 samples within this of the bump are used
  // Only samples taken before the front wheel reached the bump: until then the body has not
  // reacted to it, so errors of the body-motion estimate (largest just after the impact) do not
  // enter the fit.
  bool only_before_wheel_hits = true;
  double max_coarse_shift_m = 0.3;  // the coarse alignment searches this far either way
  double min_bump_height_m = 0.01;  // less than this on laser 1: no bump
  size_t min_samples = 30;
  double huber_scale = 3.0;         // in units of the residual sigma
  bool solve_time_offset = true;    // if the data can separate it (several speeds)
};

struct CalibrationResult {
  bool ok = false;
  std::string refusal;                       // one-line reason when !ok
  std::array<double, 4> nominal{}, solved{}, sigma{};  // alpha rad, a m, h m, tau s
  std::array<double, 16> correlation{};
  std::array<bool, 4> determined{};          // posterior sigma well below the prior's
  bool time_offset_solved = false;
  std::string time_offset_note;
  double coarse_shift_m = 0.0;
  std::vector<double> pass_offset_m, pass_offset_sigma_m;  // per pass: the lasers' views' offset, its prior
  double residual_correlation_inflation = 1.0;  // the largest pass's factor for correlated residuals
  double rms_before_mm = 0.0, rms_after_mm = 0.0;
  size_t samples_used = 0, samples_outside_profile = 0, samples_invalid = 0;
  int iterations = 0;
  std::string ceres_report;
};

CalibrationResult calibrate(const SystemConfig& config, const std::vector<PassData>& passes, int laser2,
                            const CalibrationOptions& options);

// The config with laser 2's solved geometry (and 1-sigma) and the time offset, if solved.
SystemConfig calibrated_config(const SystemConfig& config, int laser2, const CalibrationResult& r);
// The input config's YAML text with only the calibrated values changed: the laser's beam angle,
// position and height with their 1-sigma, the time offset when it was solved, and the x
// accelerometer's offset. Its comments, every other value and the sections the estimator skips
// (simulation) stay. Checked by
// loading the result back; throws ConfigError if it does not give the calibrated values.
std::string calibrated_config_text(const std::string& source, const SystemConfig& calibrated, int laser2,
                                   bool time_offset_solved);
std::string summary(const CalibrationResult& r, const std::string& laser2_id);

}  // namespace roadprofile::calib
