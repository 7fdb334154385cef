// The car's own half-car model from ordinary drives (roadprofile-calibrate --vehicle).
//
// Output error: the half-car of core/model (integrated exactly, as the plant does, tyres that
// lift off included) is driven by the road under each wheel, which is laser 1's profile at the
// axle's position, and by the pitch moment of the longitudinal acceleration; its body and wheel
// accelerations and its pitch rate are compared with the IMU's, the corner accelerometers' and
// the gyro's. Ceres fits the parameters' relative changes (log scale) against the config's values
// as priors.
//
// What the data can determine: accelerations fix every stiffness, damping and inertia relative
// to the body's mass (scaling them all together leaves every acceleration the same), so the mass
// stays at the config's and the others are found against it. The CG height acts through the
// pitch moment of braking or accelerating only; the tyre's stiffness needs the wheel
// accelerometers. A parameter whose sigma after the fit is still most of its prior's is named as
// not determined and left at the config's value.
#pragma once

#include <string>
#include <vector>

#include "calibrate/calibration_data.hpp"
#include "core/params.hpp"

namespace roadprofile::calib {

struct VehicleFitResult {
  bool ok = false;
  std::string refusal;                         // one line when !ok
  std::vector<std::string> keys;               // vehicle.* keys, in this order below
  std::vector<double> nominal, solved, sigma;  // in the keys' units
  std::vector<double> prior_sigma;             // relative (1 sigma)
  std::vector<bool> determined;                // false: left at the config's value
  std::vector<std::vector<double>> correlation;
  std::vector<std::string> channels;           // the outputs compared
  std::vector<double> rms_before, rms_after;   // per channel, in its units (m/s^2, rad/s)
  std::vector<double> noise;                   // per channel and sample, from the datasheet
  std::vector<double> correlation_time_s;      // per channel: the residuals' integrated autocorrelation time
  size_t samples = 0;                          // instants compared
  double compared_s = 0.0;
  int iterations = 0;
  double solve_s = 0.0;
  // The first log's outputs over its first 10 s compared, for the plot: measured, with the
  // config's model and with the fitted one (means removed).
  struct Trace { double t_s; std::vector<double> measured, before, after; };
  std::vector<Trace> trace;
  std::vector<std::string> not_determined_why;  // parameters fixed from the start, and why
};

VehicleFitResult fit_vehicle(const SystemConfig& config, const std::vector<VehicleData>& logs);

// The config with the identified vehicle.* values (comments and other keys kept), checked by
// loading it back.
std::string vehicle_calibrated_config_text(const std::string& source, const VehicleFitResult& r);
std::string vehicle_summary(const VehicleFitResult& r);

}  // namespace roadprofile::calib
