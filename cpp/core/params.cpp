#include "core/params.hpp"

#include <cmath>
#include <set>
#include <sstream>

namespace roadprofile {

std::string to_string(EstimatorMode mode) {
  switch (mode) {
    case EstimatorMode::kPaper: return "paper";
    case EstimatorMode::kComplementary: return "complementary";
    case EstimatorMode::kKalman: return "kalman";
  }
  return "unknown";
}

bool parse_estimator_mode(const std::string& name, EstimatorMode* mode) {
  if (name == "paper") { *mode = EstimatorMode::kPaper; return true; }
  if (name == "complementary") { *mode = EstimatorMode::kComplementary; return true; }
  if (name == "kalman") { *mode = EstimatorMode::kKalman; return true; }
  return false;
}

namespace {
std::string positive(const char* key, double v) {
  if (!(std::isfinite(v) && v > 0.0)) {
    std::ostringstream s;
    s << key << " must be a positive number, got " << v;
    return s.str();
  }
  return {};
}
}  // namespace

std::string validate(const SystemConfig& c) {
  const VehicleParams& v = c.vehicle;
  const std::pair<const char*, double> positives[] = {
      {"vehicle.body_mass_kg", v.body_mass_kg},
      {"vehicle.front_unsprung_mass_kg", v.front_unsprung_mass_kg},
      {"vehicle.rear_unsprung_mass_kg", v.rear_unsprung_mass_kg},
      {"vehicle.front_suspension_stiffness_npm", v.front_suspension_stiffness_npm},
      {"vehicle.rear_suspension_stiffness_npm", v.rear_suspension_stiffness_npm},
      {"vehicle.front_suspension_damping_nspm", v.front_suspension_damping_nspm},
      {"vehicle.rear_suspension_damping_nspm", v.rear_suspension_damping_nspm},
      {"vehicle.tyre_stiffness_npm", v.tyre_stiffness_npm},
      {"vehicle.wheelbase_m", v.wheelbase_m},
      {"vehicle.cg_to_front_axle_m", v.cg_to_front_axle_m},
      {"vehicle.pitch_inertia_kgm2", v.pitch_inertia_kgm2},
      {"vehicle.cg_height_m", v.cg_height_m},
      {"sensors.rate_hz", c.sensors.rate_hz},
      {"sensors.speed_rate_hz", c.sensors.speed_rate_hz},
      {"sensors.accel_noise_density_mps2_per_rthz", c.sensors.accel_noise_density_mps2_per_rthz},
      {"sensors.accel_bias_sigma_mps2", c.sensors.accel_bias_sigma_mps2},
      {"sensors.accel_bias_drift_mps2_per_rts", c.sensors.accel_bias_drift_mps2_per_rts},
      {"sensors.gyro_noise_density_radps_per_rthz", c.sensors.gyro_noise_density_radps_per_rthz},
      {"sensors.gyro_bias_sigma_radps", c.sensors.gyro_bias_sigma_radps},
      {"sensors.gyro_bias_drift_radps_per_rts", c.sensors.gyro_bias_drift_radps_per_rts},
      {"sensors.laser_noise_m", c.sensors.laser_noise_m},
      {"estimator.model_accel_noise_mps2_per_rthz", c.estimator.model_accel_noise_mps2_per_rthz},
      {"estimator.reorder_window_s", c.estimator.reorder_window_s},
      {"estimator.paper_integrator_cutoff_hz", c.estimator.paper_integrator_cutoff_hz},
      {"estimator.heave_highpass_wavelength_m", c.estimator.heave_highpass_wavelength_m},
      {"estimator.heave_highpass_min_hz", c.estimator.heave_highpass_min_hz},
      {"estimator.heave_highpass_max_hz", c.estimator.heave_highpass_max_hz},
      {"estimator.pitch_reference_time_constant_s", c.estimator.pitch_reference_time_constant_s},
      {"estimator.gps_speed_sigma_mps", c.estimator.gps_speed_sigma_mps},
      {"estimator.accel_noise_density_mps2_per_rthz", c.estimator.accel_noise_density_mps2_per_rthz},
      {"estimator.accel_bias_sigma_mps2", c.estimator.accel_bias_sigma_mps2},
      {"estimator.accel_bias_outlier_sigma_mps2", c.estimator.accel_bias_outlier_sigma_mps2},
      {"estimator.accel_bias_drift_mps2_per_rts", c.estimator.accel_bias_drift_mps2_per_rts},
      {"estimator.max_speed_sigma_mps", c.estimator.max_speed_sigma_mps},
      {"estimator.min_speed_mps", c.estimator.min_speed_mps},
      {"estimator.sensor_timeout_s", c.estimator.sensor_timeout_s},
      {"estimator.preview_spacing_m", c.estimator.preview_spacing_m},
      {"estimator.preview_rate_hz", c.estimator.preview_rate_hz},
      {"estimator.status_rate_hz", c.estimator.status_rate_hz},
  };
  for (const auto& [key, value] : positives) {
    std::string e = positive(key, value);
    if (!e.empty()) return e;
  }
  if (v.cg_to_front_axle_m >= v.wheelbase_m)
    return "vehicle.cg_to_front_axle_m must be smaller than vehicle.wheelbase_m";
  if (!(v.tyre_damping_nspm >= 0.0)) return "vehicle.tyre_damping_nspm must be >= 0";
  if (!(v.cg_height_sigma_m >= 0.0)) return "vehicle.cg_height_sigma_m must be >= 0 (0: the CG height is known exactly)";
  if (!(v.model_sigma_fraction > 0.0 && v.model_sigma_fraction <= 1.0))
    return "vehicle.model_sigma_fraction must be in (0, 1] (how well the car's parameters are known, 1 sigma relative)";
  if (c.sensors.speed_latency_s < 0.0) return "sensors.speed_latency_s must be >= 0";
  if (!(std::abs(c.sensors.imu_pitch_deg) <= 45.0))
    return "sensors.imu_pitch_deg must be within +-45 deg (the IMU's z axis up, its x axis forward)";
  if (!(c.estimator.accel_bias_outlier_probability >= 0.0 && c.estimator.accel_bias_outlier_probability < 1.0))
    return "estimator.accel_bias_outlier_probability must be in [0, 1) (0: no wide component)";
  if (c.estimator.reorder_window_s < 0.25)
    return "estimator.reorder_window_s must be at least 0.25 s (GPS speed arrives ~0.1 s late)";
  if (c.estimator.heave_highpass_min_hz > c.estimator.heave_highpass_max_hz)
    return "estimator.heave_highpass_min_hz must not exceed estimator.heave_highpass_max_hz";
  if (c.lasers.empty()) return "lasers: at least one laser is needed";
  std::set<std::string> ids, channels;
  for (size_t i = 0; i < c.lasers.size(); ++i) {
    const LaserParams& l = c.lasers[i];
    const std::string at = "lasers[" + std::to_string(i) + "].";
    if (l.sensor_id.empty()) return at + "sensor_id must not be empty";
    if (!ids.insert(l.sensor_id).second) return at + "sensor_id '" + l.sensor_id + "' is used twice";
    if (!channels.insert(l.channel).second) return at + "channel '" + l.channel + "' is used twice";
    if (!(l.mount_height_m > 0.0)) return at + "mount_height_m must be positive";
    if (!(std::abs(l.beam_angle_from_vertical_deg) < 60.0))
      return at + "beam_angle_from_vertical_deg must be within +-60 degrees";
    if (!(l.range_min_m >= 0.0 && l.range_max_m > l.range_min_m))
      return at + "range_min_m/range_max_m must satisfy 0 <= min < max";
    if (!(l.ahead_of_front_axle_sigma_m > 0 && l.mount_height_sigma_m > 0 && l.beam_angle_sigma_deg > 0))
      return at + "the *_sigma_* values must be positive";
  }
  return {};
}

}  // namespace roadprofile
