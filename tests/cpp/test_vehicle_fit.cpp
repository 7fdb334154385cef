// The car's identification on exact data: the plant's half-car with another car's parameters,
// its sensors read from its true motion and its road known exactly. The fit must find that car.
#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <random>

#include "calibrate/vehicle_fit.hpp"
#include "half_car_drive.hpp"

namespace roadprofile {
namespace {

// A road with waves from 12 m to 0.5 m (1 to 24 Hz at 12 m/s), level at the start.
test::Road wavy_road() {
  const double a[4] = {0.006, 0.003, 0.0012, 0.0004}, l[4] = {12.0, 4.1, 1.3, 0.5};
  auto h = [=](double x) {
    double z = 0.0;
    for (int i = 0; i < 4; ++i) z += x < 0.0 ? 0.0 : a[i] * (1.0 - std::cos(2.0 * M_PI * x / l[i]));
    return z;
  };
  auto s = [=](double x) {
    double z = 0.0;
    for (int i = 0; i < 4; ++i) z += x < 0.0 ? 0.0 : a[i] * 2.0 * M_PI / l[i] * std::sin(2.0 * M_PI * x / l[i]);
    return z;
  };
  return {h, s};
}

// What the fit takes from a log, from an exact drive of `car` (road sampled at 1 cm).
calib::VehicleData exact_data(const SystemConfig& car, const test::Braking& brake, double seconds) {
  const test::Road road = wavy_road();
  const std::vector<test::DriveSample> d = test::drive(car, road, 12.0, seconds, {}, 0.0, 1, brake);
  calib::VehicleData out;
  out.log_path = "exact";
  for (double x = -5.0; x < 12.0 * seconds + 5.0; x += 0.01) {
    out.road_x_m.push_back(x);
    out.road_h_m.push_back(road.height(x));
  }
  for (size_t k = 0; k < d.size(); ++k) {
    const test::DriveSample& s = d[k];
    out.t_s.push_back(static_cast<double>(s.imu.utime) * 1e-6);
    out.axle_m.push_back(s.distance_m);
    const double dt = k + 1 < d.size() ? (d[k + 1].distance_m - s.distance_m) : (s.distance_m - d[k - 1].distance_m);
    out.speed_mps.push_back(dt * car.sensors.rate_hz);
    out.pitch_rad.push_back(s.pitch_rad);
    out.imu_x.push_back(s.imu.accel_mps2[0]);
    out.imu_z.push_back(s.imu.accel_mps2[2]);
    out.gyro.push_back(s.imu.gyro_radps[1]);
    out.body_f.push_back(s.corner.body_mps2[0]);
    out.body_r.push_back(s.corner.body_mps2[2]);
    out.wheel_f.push_back(s.corner.wheel_mps2[0]);
    out.wheel_r.push_back(s.corner.wheel_mps2[2]);
  }
  return out;
}

// The config's car with every identifiable parameter 10-20 % off.
SystemConfig other_car(const SystemConfig& c) {
  SystemConfig o = c;
  VehicleParams& v = o.vehicle;
  v.pitch_inertia_kgm2 *= 1.15;
  v.cg_to_front_axle_m *= 0.9;
  v.front_suspension_stiffness_npm *= 1.15;
  v.rear_suspension_stiffness_npm *= 0.85;
  v.front_suspension_damping_nspm *= 1.2;
  v.rear_suspension_damping_nspm *= 0.85;
  v.cg_height_m *= 1.15;
  v.tyre_stiffness_npm *= 1.12;
  return o;
}

double value(const calib::VehicleFitResult& r, const std::string& key) {
  for (size_t i = 0; i < r.keys.size(); ++i)
    if (r.keys[i] == key) return r.solved[i];
  ADD_FAILURE() << key;
  return 0.0;
}

TEST(VehicleFit, FindsAnotherCarFromItsExactDriveAndBraking) {
  const SystemConfig nominal;
  const SystemConfig car = other_car(nominal);
  test::Braking brake;
  brake.from_s = 20.0;
  brake.decel_mps2 = 3.0;
  const calib::VehicleFitResult r = calib::fit_vehicle(nominal, {exact_data(car, brake, 30.0)});
  ASSERT_TRUE(r.ok) << r.refusal;
  const VehicleParams& t = car.vehicle;
  const std::pair<const char*, double> truth[] = {
      {"pitch_inertia_kgm2", t.pitch_inertia_kgm2}, {"cg_to_front_axle_m", t.cg_to_front_axle_m},
      {"front_suspension_stiffness_npm", t.front_suspension_stiffness_npm},
      {"rear_suspension_stiffness_npm", t.rear_suspension_stiffness_npm},
      {"front_suspension_damping_nspm", t.front_suspension_damping_nspm},
      {"rear_suspension_damping_nspm", t.rear_suspension_damping_nspm}, {"cg_height_m", t.cg_height_m},
      {"tyre_stiffness_npm", t.tyre_stiffness_npm}};
  // Within 1.5 %: the braking starts as a step inside a sample, which the fit, knowing the
  // acceleration only at the samples, takes as a ramp over it (a smooth drive is found to 0.5 %).
  for (const auto& [key, want] : truth) EXPECT_NEAR(value(r, key) / want, 1.0, 0.015) << key;
  for (bool d : r.determined) EXPECT_TRUE(d);
  // Exact data: the fitted model leaves almost nothing of what the config's left (the gyro keeps
  // the braking's onset, above).
  for (size_t k = 0; k < r.channels.size(); ++k) {
    if (r.channels[k] != "gyro_radps") {
      EXPECT_LT(r.rms_after[k], 0.05 * r.rms_before[k]) << r.channels[k];
    }
  }
}

TEST(VehicleFit, WithoutABrakingTheCgHeightIsNamedAndKept) {
  const SystemConfig nominal;
  const calib::VehicleFitResult r = calib::fit_vehicle(nominal, {exact_data(other_car(nominal), {}, 20.0)});
  ASSERT_TRUE(r.ok) << r.refusal;
  EXPECT_EQ(value(r, "cg_height_m"), nominal.vehicle.cg_height_m);
  bool named = false;
  for (const std::string& w : r.not_determined_why)
    named |= w.rfind("cg_height_m: these drives say little about it", 0) == 0 && w.find("braking") != std::string::npos;
  EXPECT_TRUE(named);
  // The rest is still found, and the model then leaves almost nothing.
  EXPECT_NEAR(value(r, "pitch_inertia_kgm2") / (1.15 * nominal.vehicle.pitch_inertia_kgm2), 1.0, 0.005);
  EXPECT_NEAR(value(r, "tyre_stiffness_npm") / (1.12 * nominal.vehicle.tyre_stiffness_npm), 1.0, 0.005);
  for (size_t k = 0; k < r.channels.size(); ++k) EXPECT_LT(r.rms_after[k], 0.05 * r.rms_before[k]) << r.channels[k];
}

TEST(VehicleFit, SamplesAtJitteredInstantsAndALostOneAreTakenAsTheyCame) {
  // The same exact drive read at instants jittered by up to a fifth of a period (each value
  // the exact series at its own instant), with one sample in every 500 lost.
  const SystemConfig nominal;
  const SystemConfig car = other_car(nominal);
  const calib::VehicleData exact = exact_data(car, {}, 20.0);
  calib::VehicleData jittered = exact;
  std::vector<double>* series[] = {&jittered.axle_m, &jittered.speed_mps, &jittered.pitch_rad, &jittered.imu_x,
                                   &jittered.imu_z, &jittered.gyro, &jittered.body_f, &jittered.body_r,
                                   &jittered.wheel_f, &jittered.wheel_r};
  const std::vector<double>* from[] = {&exact.axle_m, &exact.speed_mps, &exact.pitch_rad, &exact.imu_x,
                                       &exact.imu_z, &exact.gyro, &exact.body_f, &exact.body_r,
                                       &exact.wheel_f, &exact.wheel_r};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-0.001, 0.001);
  for (auto* v : series) v->clear();
  jittered.t_s.clear();
  for (size_t i = 1; i + 1 < exact.t_s.size(); ++i) {
    if (i % 500 == 0) continue;
    const double t = exact.t_s[i] + jitter(rng);
    const size_t j = t < exact.t_s[i] ? i - 1 : i;
    const double w = (t - exact.t_s[j]) / (exact.t_s[j + 1] - exact.t_s[j]);
    jittered.t_s.push_back(t);
    for (size_t c = 0; c < std::size(series); ++c)
      series[c]->push_back((*from[c])[j] + w * ((*from[c])[j + 1] - (*from[c])[j]));
  }
  const calib::VehicleFitResult r = calib::fit_vehicle(nominal, {jittered});
  ASSERT_TRUE(r.ok) << r.refusal;
  EXPECT_NEAR(value(r, "pitch_inertia_kgm2") / car.vehicle.pitch_inertia_kgm2, 1.0, 0.01);
  EXPECT_NEAR(value(r, "front_suspension_stiffness_npm") / car.vehicle.front_suspension_stiffness_npm, 1.0, 0.01);
  EXPECT_NEAR(value(r, "rear_suspension_damping_nspm") / car.vehicle.rear_suspension_damping_nspm, 1.0, 0.01);
  EXPECT_NEAR(value(r, "tyre_stiffness_npm") / car.vehicle.tyre_stiffness_npm, 1.0, 0.01);
}

TEST(VehicleFit, ADriveTooShortIsRefusedWithItsLength) {
  const SystemConfig nominal;
  const calib::VehicleFitResult r = calib::fit_vehicle(nominal, {exact_data(nominal, {}, 8.0)});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.refusal.find("s of driving with both wheels on laser 1's road"), std::string::npos) << r.refusal;
}


}  // namespace
}  // namespace roadprofile
