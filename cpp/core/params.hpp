// Parameter structs of the whole system, with the reference paper's values as defaults.
// Plain data, no I/O: the YAML loader (cpp/config) fills them, the core and the tools read them.
#pragma once

#include <string>
#include <vector>

namespace roadprofile {

// Table 1 of the reference paper: 4-DOF pitch-plane half-car.
struct VehicleParams {
  double body_mass_kg = 765.0;
  double front_unsprung_mass_kg = 45.0;
  double rear_unsprung_mass_kg = 35.0;
  double front_suspension_stiffness_npm = 22000.0;
  double rear_suspension_stiffness_npm = 18000.0;
  double front_suspension_damping_nspm = 2000.0;
  double rear_suspension_damping_nspm = 1600.0;
  double tyre_stiffness_npm = 182000.0;
  double tyre_damping_nspm = 200.0;
  double wheelbase_m = 2.703;
  double cg_to_front_axle_m = 1.021;
  double pitch_inertia_kgm2 = 900.0;
  double cg_height_m = 0.55;
  // How well that height is known, 1 sigma (load and fuel move it): the Kalman filter learns the
  // pitch moment of braking within it.
  double cg_height_sigma_m = 0.05;
  // How well the other masses, springs, dampers, the inertia and the CG's position are known,
  // 1 sigma relative: the priors of the car's identification (roadprofile-calibrate --vehicle).
  double model_sigma_fraction = 0.2;

  double cg_to_rear_axle_m() const { return wheelbase_m - cg_to_front_axle_m; }
  // Quasi-static pitch stiffness of the suspension springs about the CG (N m/rad).
  double pitch_stiffness_nmprad() const {
    const double l_r = cg_to_rear_axle_m();
    return front_suspension_stiffness_npm * cg_to_front_axle_m * cg_to_front_axle_m +
           rear_suspension_stiffness_npm * l_r * l_r;
  }
};

struct LaserParams {
  std::string sensor_id = "LASER_1";
  std::string channel = "LASER_1";
  double ahead_of_front_axle_m = 1.0;
  double mount_height_m = 0.45;
  double beam_angle_from_vertical_deg = 0.0;  // positive: beam points forward-down
  double range_min_m = 0.15;
  double range_max_m = 0.85;
  double ahead_of_front_axle_sigma_m = 0.01;
  double mount_height_sigma_m = 0.005;
  double beam_angle_sigma_deg = 1.0;
};

struct SensorParams {
  double rate_hz = 200.0;
  std::string imu_channel = "IMU";
  std::string corner_accel_channel = "CORNER_ACCEL";
  std::string speed_channel = "VEHICLE_SPEED";
  double speed_rate_hz = 5.0;
  double speed_latency_s = 0.1;
  double laser_time_offset_s = 0.0;
  // The IMU's case pitched against the body (nose down positive, deg): its accelerations are
  // turned into the body's axes by this before anything uses them (roadprofile-calibrate --imu).
  double imu_pitch_deg = 0.0;
  // What the sensors' datasheets say (the Kalman filter's noise model; no tuning constants).
  double accel_noise_density_mps2_per_rthz = 0.00245;  // every accelerometer (one-sided density)
  double accel_bias_sigma_mps2 = 0.05;                 // zero-g offset at switch-on (1 sigma)
  double accel_bias_drift_mps2_per_rts = 0.0005;       // its random walk (bias instability)
  double gyro_noise_density_radps_per_rthz = 0.0002;
  double gyro_bias_sigma_radps = 0.0017;
  double gyro_bias_drift_radps_per_rts = 0.00002;
  double laser_noise_m = 0.0001;                       // 1 sigma per sample
};

enum class EstimatorMode { kPaper, kComplementary, kKalman };

struct EstimatorParams {
  EstimatorMode mode = EstimatorMode::kComplementary;
  double reorder_window_s = 0.3;
  double paper_integrator_cutoff_hz = 1.0;
  double heave_highpass_wavelength_m = 500.0;
  double heave_highpass_min_hz = 0.02;
  double heave_highpass_max_hz = 0.03;
  double pitch_reference_time_constant_s = 3.0;
  // Speed Kalman filter: what the estimator assumes of its sensors.
  double gps_speed_sigma_mps = 0.05;
  double accel_noise_density_mps2_per_rthz = 0.005;
  double accel_x_offset_mps2 = 0.0;  // the offset's prior mean (roadprofile-calibrate measures it)
  double accel_bias_sigma_mps2 = 0.05;
  double accel_bias_outlier_sigma_mps2 = 0.3;
  double accel_bias_outlier_probability = 0.1;
  double accel_bias_drift_mps2_per_rts = 0.001;
  // Profile points are valid once the speed is known this well (1 sigma): before that their
  // position along the path is not trustworthy.
  double max_speed_sigma_mps = 0.06;
  double min_speed_mps = 0.5;
  // Kalman mode: accelerations the half-car model does not explain (parameter errors,
  // nonlinearity), as a white-noise density on the body's and the wheels' accelerations.
  double model_accel_noise_mps2_per_rthz = 0.01;
  double sensor_timeout_s = 0.1;
  double preview_spacing_m = 0.01;
  double preview_rate_hz = 50.0;
  double status_rate_hz = 1.0;
  std::string profile_channel = "ROAD_PROFILE";
  std::string preview_channel = "ROAD_PREVIEW";
  std::string status_channel = "ESTIMATOR_STATUS";
  // ROAD_ROUGHNESS: the IRI of each laser's profile per completed segment of these lengths.
  double roughness_short_segment_m = 10.0;
  double roughness_long_segment_m = 100.0;
  std::string roughness_channel = "ROAD_ROUGHNESS";
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
};

struct SystemConfig {
  VehicleParams vehicle;
  std::vector<LaserParams> lasers{LaserParams{}};
  SensorParams sensors;
  EstimatorParams estimator;
  std::string source_path;  // file it was loaded from, for messages
};

std::string to_string(EstimatorMode mode);
// Returns false (and leaves *mode alone) for an unknown name.
bool parse_estimator_mode(const std::string& name, EstimatorMode* mode);

// Checks physical sanity (positive masses, rates, ranges...). Returns an empty string when valid,
// else one message naming the offending key.
std::string validate(const SystemConfig& config);

}  // namespace roadprofile
