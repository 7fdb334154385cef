# roadprofile example configuration for a car other than the paper's: a compact SUV (about
# 1650 kg, 2.64 m wheelbase) with the lasers on a bracket under the front bumper. Copy it, and
# replace each value with your car's, measured as the comment says; then check it with
#   roadprofile-estimator --check-config mycar.yaml
# and calibrate the lasers (docs/calibration.md). Every key carries its unit in its name; an
# unknown or missing key is an error naming the key and this file. The model is a pitch-plane
# half-car: masses, springs and dampers are per side (half of the car's two wheels of an axle).

vehicle:
  # Masses: weigh the car on four corner scales with the driver and the test equipment aboard.
  # Sprung (body) mass per side = (total - 4 unsprung corners) / 2.
  body_mass_kg: 720.0
  # Unsprung mass of one corner: wheel, tyre, hub, brake, upright, half of the links, spring and
  # damper (weigh a corner's parts, or take the manufacturer's figure).
  front_unsprung_mass_kg: 48.0
  rear_unsprung_mass_kg: 42.0
  # Wheel rates (at the wheel, not the spring's rate): load the body over an axle in steps and
  # measure the body-to-hub travel, or spring rate times the motion ratio squared.
  front_suspension_stiffness_npm: 30000.0
  rear_suspension_stiffness_npm: 27000.0
  # Damping at the wheel: the damper's force-velocity slope around 0.1 m/s times the motion ratio
  # squared (the damper's datasheet or a damper dyno).
  front_suspension_damping_nspm: 2600.0
  rear_suspension_damping_nspm: 2300.0
  # Tyre radial stiffness at the test pressure: load a wheel in steps and measure the deflection
  # (about 200-260 kN/m for passenger tyres); tyre damping is small and rarely measured.
  tyre_stiffness_npm: 220000.0
  tyre_damping_nspm: 250.0
  wheelbase_m: 2.64                       # tape, hub centre to hub centre
  cg_to_front_axle_m: 1.16                # wheelbase x rear axle load / total load (the scales)
  # Pitch inertia of the body per side: a pitch swing test, or about M k^2 with the radius of
  # gyration k about 0.4-0.5 times the wheelbase for passenger cars.
  pitch_inertia_kgm2: 1000.0
  cg_height_m: 0.64                       # axle-load change with one axle lifted (tilt method)
  cg_height_sigma_m: 0.05                 # how well that is known, 1 sigma (load and fuel move it)
  model_sigma_fraction: 0.2               # how well the rest is known, 1 sigma relative (calibrate --vehicle)

lasers:
  # Positions: tape along the floor from the front axle's centre line to the point under the
  # laser's window; heights: window to the road at static ride height (driver aboard) on a flat
  # floor; beam angle: an inclinometer on the sensor's reference face against the body's floor
  # (0 = perpendicular to the body, positive = pointing forward). roadprofile-calibrate refines
  # laser 2's three values within the sigmas given here.
  - sensor_id: LASER_1
    channel: LASER_1
    ahead_of_front_axle_m: 0.85
    mount_height_m: 0.40
    beam_angle_from_vertical_deg: 0.0
    range_min_m: 0.15                     # the sensor's measuring range (datasheet)
    range_max_m: 0.85
    ahead_of_front_axle_sigma_m: 0.01     # 1 sigma of the tape and inclinometer readings
    mount_height_sigma_m: 0.005
    beam_angle_sigma_deg: 1.0
  - sensor_id: LASER_2
    channel: LASER_2
    ahead_of_front_axle_m: 0.50
    mount_height_m: 0.40
    beam_angle_from_vertical_deg: 20.0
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
  # Datasheet figures of your sensors (noise density, offset at switch-on, bias instability):
  # the Kalman filter's noise model. These are the paper's sensors (ADXL327, YRS3, HF-500C).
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

# The simulated plant (roadprofile sim --config this file drives this car). Sources of each
# default: python/roadprofile/sim/sim_params.py.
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
