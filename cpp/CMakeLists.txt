# Pure estimator core: plain C++ on Eigen. No LCM, no I/O.
add_library(rp_core STATIC
  core/params.cpp
  core/model/half_car_model.cpp
  core/signal_filters.cpp
  core/beam_geometry.cpp
  core/innovation_monitor.cpp
  core/speed_estimator.cpp
  core/speed_mixture.cpp
  core/speed_smoother.cpp
  core/grade_model.cpp
  core/suspension_model.cpp
  core/body_motion.cpp
  core/pitch_filters.cpp
  core/braking_gain.cpp
  core/body_history.cpp
  core/corner_resampler.cpp
  core/preview_map.cpp
  core/filter/half_car_filter.cpp
  core/filter/rts_smoother.cpp
  core/kalman_estimator.cpp
  core/roughness/iri.cpp
  core/roughness/segment_iri.cpp
  core/estimator.cpp
)
target_include_directories(rp_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rp_core PUBLIC Eigen3::Eigen)

# YAML configuration loader (strict keys).
add_library(rp_config STATIC config/config_loader.cpp config/yaml_edit.cpp)
target_link_libraries(rp_config PUBLIC rp_core PRIVATE yaml-cpp)
target_compile_definitions(rp_config PRIVATE RP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(rp-bus-floor tools/bus_floor.cpp)
target_link_libraries(rp-bus-floor PRIVATE rp_estimator_node rp_config lcm)
add_executable(rp-lcm-echo tools/lcm_echo.cpp)
target_link_libraries(rp-lcm-echo PRIVATE roadprofile_lcmtypes lcm)
add_executable(rp-log-copy tools/log_copy.cpp)  # the replay benchmark's floor
target_link_libraries(rp-log-copy PRIVATE lcm)

# Python bindings of the core, written into the roadprofile package.
pybind11_add_module(_core python/bindings.cpp python/estimator_bindings.cpp)
target_link_libraries(_core PRIVATE rp_config rp_core yaml-cpp)
set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_SOURCE_DIR}/python/roadprofile)

# Simulated plant dynamics (used by the Python simulator and by the calibration's identification of
# the car, never by the estimator).
add_library(rp_plant STATIC plant/half_car_dynamics.cpp plant/half_car_simulator.cpp)
target_include_directories(rp_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rp_plant PUBLIC rp_core Eigen3::Eigen)


pybind11_add_module(_plant python/plant_bindings.cpp)
target_link_libraries(_plant PRIVATE rp_plant)
set_target_properties(_plant PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_SOURCE_DIR}/python/roadprofile)

# The in-car estimator process (LCM I/O around the core).
add_library(rp_estimator_node STATIC estimator/message_codec.cpp estimator/estimator_node.cpp estimator/offline_travel.cpp
            estimator/measured_order.cpp
            estimator/channel_socket_filter.cpp estimator/log_file_check.cpp estimator/output_file.cpp)
target_link_libraries(rp_estimator_node PUBLIC rp_core roadprofile_lcmtypes lcm)
add_executable(roadprofile-estimator estimator/main.cpp)
target_link_libraries(roadprofile-estimator PRIVATE rp_estimator_node rp_config lcm CLI11::CLI11 PkgConfig::SYSTEMD)

# The in-car recorder: every message on the bus into log files (lcm-logger's format).
add_executable(roadprofile-recorder recorder/main.cpp)
target_include_directories(roadprofile-recorder PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(roadprofile-recorder PRIVATE lcm CLI11::CLI11)

# Calibration of laser geometry (Ceres, OpenCV for the coarse alignment).
add_library(rp_calibrate STATIC calibrate/calibration_data.cpp calibrate/calibrator.cpp calibrate/imu_mount.cpp
            calibrate/vehicle_fit.cpp)
target_link_libraries(rp_calibrate PUBLIC rp_core rp_config rp_estimator_node rp_plant Ceres::ceres OpenCV::core_imgproc lcm)
add_executable(roadprofile-calibrate calibrate/main.cpp)
target_link_libraries(roadprofile-calibrate PRIVATE rp_calibrate rp_config CLI11::CLI11 nlohmann_json::nlohmann_json)

# Benchmarks (separate from the tests).
add_executable(rp-soak bench/soak.cpp)
target_link_libraries(rp-soak PRIVATE rp_estimator_node)
