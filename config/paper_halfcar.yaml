# roadprofile default configuration: the reference paper's vehicle and sensor set-up.
# Vehicle: Table 1 of Surblys, Slaski, Pikosz, "The usage of laser height sensors for estimating
# road unevenness profile" (4-DOF pitch-plane half-car). Sensors: its experiment (two lasers,
# 200 Hz sensors, 5 Hz GPS speed). Every key carries its unit in its name; an unknown or missing
# key is an error naming the key and this file.

vehicle:
  body_mass_kg: 765.0                     # M, half of the vehicle body mass
  front_unsprung_mass_kg: 45.0            # m_f
  rear_unsprung_mass_kg: 35.0             # m_r
  front_suspension_stiffness_npm: 22000.0 # k_Mf
  rear_suspension_stiffness_npm: 18000.0  # k_Mr
  front_suspension_damping_nspm: 2000.0   # c_Mf
  rear_suspension_damping_nspm: 1600.0    # c_Mr
  tyre_stiffness_npm: 182000.0            # k_m
  tyre_damping_nspm: 200.0                # c_m
  wheelbase_m: 2.703                      # wb
  cg_to_front_axle_m: 1.021               # l_f
  pitch_inertia_kgm2: 900.0               # I_y
  cg_height_m: 0.55                       # height of the CG above the road (pitch moment lever)
  cg_height_sigma_m: 0.05                 # how well that is known, 1 sigma (load and fuel move it)
  model_sigma_fraction: 0.2               # how well the rest is known, 1 sigma relative (calibrate --vehicle)

lasers:
  - sensor_id: LASER_1
    channel: LASER_1
    ahead_of_front_axle_m: 1.0            # mount position ahead of the front axle
    mount_height_m: 0.45                  # mount above the road at static equilibrium
    beam_angle_from_vertical_deg: 0.0     # beam perpendicular to the body
    range_min_m: 0.15                     # valid measuring range (HF-500C class)
    range_max_m: 0.85
    # 1-sigma of the values above as measured with tape and inclinometer (calibration priors)
    ahead_of_front_axle_sigma_m: 0.01
    mount_height_sigma_m: 0.005
    beam_angle_sigma_deg: 1.0
  - sensor_id: LASER_2
    channel: LASER_2
    ahead_of_front_axle_m: 0.61
    mount_height_m: 0.45
    beam_angle_from_vertical_deg: 19.6    # 70.4 deg to the road, pointing forward-down
    range_min_m: 0.15
    range_max_m: 0.85
    ahead_of_front_axle_sigma_m: 0.01
    mount_height_sigma_m: 0.005
    beam_angle_sigma_deg: 1.0

sensors:
  rate_hz: 200.0                          # lasers, IMU and corner accelerometers
  imu_channel: IMU
  corner_accel_channel: CORNER_ACCEL
  speed_channel: VEHICLE_SPEED
  speed_rate_hz: 5.0
  speed_latency_s: 0.1                    # GPS speed arrives this long after its sample instant
  laser_time_offset_s: 0.0                # laser clock minus IMU clock (calibration output)
  imu_pitch_deg: 0.0                      # IMU case pitched against the body, nose down + (calibration output)
  # Datasheet figures of the sensors: the Kalman filter's noise model (mode kalman).
  accel_noise_density_mps2_per_rthz: 0.00245  # every accelerometer: ADXL327, 250 ug/rtHz
  accel_bias_sigma_mps2: 0.05             # zero-g offset at switch-on, 1 sigma (ADXL327: +-50 mg)
  accel_bias_drift_mps2_per_rts: 0.0005   # offset random walk (bias instability)
  gyro_noise_density_radps_per_rthz: 0.0002   # pitch gyro (YRS3 class)
  gyro_bias_sigma_radps: 0.0017           # zero-rate offset at switch-on, 1 sigma (0.1 deg/s)
  gyro_bias_drift_radps_per_rts: 0.00002  # its random walk
  laser_noise_m: 0.0001                   # laser distance noise, 1 sigma per sample (HF-500C)

estimator:
  mode: complementary                     # complementary (default), paper, or kalman (experimental)
  reorder_window_s: 0.3                   # inputs older than newest-minus-this are dropped
  paper_integrator_cutoff_hz: 1.0         # beta of the paper's Int(s) = 1/(s + beta), eq. 7
  heave_highpass_wavelength_m: 500.0      # complementary mode: heave high-pass corner as a road
                                          # wavelength (corner in Hz = speed / wavelength)
  heave_highpass_min_hz: 0.02             # clamp of that corner at low and high speed
  heave_highpass_max_hz: 0.03
  pitch_reference_time_constant_s: 3.0    # complementary pitch: blend to the static pitch from
                                          # longitudinal acceleration with this time constant
  gps_speed_sigma_mps: 0.05               # speed Kalman filter: GPS speed noise (1 sigma)
  accel_noise_density_mps2_per_rthz: 0.005 # x accelerometer noise incl. pitch errors (2x ADXL327)
  accel_x_offset_mps2: 0.0                 # x accelerometer offset at start (roadprofile-calibrate measures it)
  accel_bias_sigma_mps2: 0.05              # its uncertainty: the bias at start (1 sigma)
  accel_bias_outlier_sigma_mps2: 0.3       # ... unless the IMU is mounted off in pitch (1 deg: 0.17)
  accel_bias_outlier_probability: 0.1      # how often that is so (0: trust the 1 sigma above)
  accel_bias_drift_mps2_per_rts: 0.001    # its random walk
  max_speed_sigma_mps: 0.06               # profile points valid once speed is known this well
  min_speed_mps: 0.5                      # below this the car counts as standing: no new road
  model_accel_noise_mps2_per_rthz: 0.01   # kalman: accelerations the half-car model does not
                                          # explain (parameter errors, nonlinearity)
  sensor_timeout_s: 0.1                   # an input silent this long marks outputs invalid
  preview_spacing_m: 0.01
  preview_rate_hz: 50.0
  status_rate_hz: 1.0
  profile_channel: ROAD_PROFILE
  preview_channel: ROAD_PREVIEW
  status_channel: ESTIMATOR_STATUS
  roughness_short_segment_m: 10.0         # ROAD_ROUGHNESS: the IRI of each laser per completed
  roughness_long_segment_m: 100.0         # segment of these two lengths (at least 1 m)
  roughness_channel: ROAD_ROUGHNESS
  lcm_url: "udpm://239.255.76.67:7667?ttl=0"  # ttl=0 keeps packets on this host

# The simulated plant (roadprofile sim). Sources of each default: python/roadprofile/sim/sim_params.py.
simulation:
  substep_s: 0.0001                           # exact discretisation, inputs linear per sub-step
  tyre_lift_off: true                         # tyres cannot pull the road: wheels leave and land
  laser_noise_std_m: 0.0001                   # HF-500C class (assumed)
  laser_quantisation_m: 0.00001
  laser_dropout_probability: 0.001
  laser_dropout_mean_samples: 3.0
  accel_noise_density_mps2_per_rthz: 0.00245  # ADXL327 datasheet: 250 ug/rtHz
  accel_bias_std_mps2: 0.05
  accel_bias_drift_mps2_per_rts: 0.0005
  accel_quantisation_mps2: 0.007              # 16-bit ADC over +-10 V at 420 mV/g
  imu_pitch_misalignment_deg: 0.0             # IMU case pitched against the body (nose down +)
  gyro_noise_density_radps_per_rthz: 0.0002   # YRS3 class (assumed)
  gyro_bias_std_radps: 0.0017
  gyro_bias_drift_radps_per_rts: 0.00002
  gyro_quantisation_radps: 0.0001
  speed_noise_std_mps: 0.05                   # 5 Hz Garmin-class GPS
  speed_dropout_probability: 0.01
