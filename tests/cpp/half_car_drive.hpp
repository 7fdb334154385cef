// An exact test drive for the Kalman mode: the plant's half-car (the same model as the filter's,
// integrated by exact discretisation with tyres that may lift off) at constant speed over a road
// given as a function, with the sensors read from its true motion (optionally with constant
// offsets), and the lasers' exact beam geometry. No noise unless asked for.
#pragma once

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "core/estimator.hpp"
#include "plant/half_car_dynamics.hpp"

namespace roadprofile::test {

struct Offsets {
  double accel_x_mps2 = 0.0, accel_z_mps2 = 0.0, gyro_radps = 0.0;
};

struct DriveSample {
  ImuSample imu;
  CornerAccelSample corner;
  std::vector<LaserSample> lasers;
  std::vector<double> laser_road_m, laser_footprint_m;  // truth
  double heave_m = 0.0, pitch_rad = 0.0, distance_m = 0.0;
  bool gps = false;
  SpeedSample speed;
};

struct Road {
  std::function<double(double)> height, slope;
};

inline Road flat_road() { return {[](double) { return 0.0; }, [](double) { return 0.0; }}; }
// A sine of amplitude a and wavelength l from x0 on (raised so that it starts level).
inline Road sine_road(double a, double l, double x0) {
  const double k = 2.0 * M_PI / l;
  return {[=](double x) { return x < x0 ? 0.0 : a * (1.0 - std::cos(k * (x - x0))); },
          [=](double x) { return x < x0 ? 0.0 : a * k * std::sin(k * (x - x0)); }};
}

// A constant deceleration from an instant on, to a standstill.
struct Braking {
  double from_s = 1e9, decel_mps2 = 0.0;
};

inline std::vector<DriveSample> drive(const SystemConfig& c, const Road& road, double speed_mps, double seconds,
                                      const Offsets& off = {}, double gps_sigma_mps = 0.0, unsigned seed = 1,
                                      const Braking& brake = {}) {
  const VehicleParams& v = c.vehicle;
  const int decimation = 10;
  const double period = 1.0 / c.sensors.rate_hz, h = period / decimation;
  plant::HalfCarDynamics dyn(v, h, true);
  plant::State x = plant::State::Zero();
  const double lf = v.cg_to_front_axle_m, lr = v.cg_to_rear_axle_m(), wb = v.wheelbase_m, g = kGravityMps2;
  std::mt19937 rng(seed);
  std::normal_distribution<double> gps_noise(0.0, gps_sigma_mps);
  const int64_t t0 = 1'000'000;
  const int64_t gps_every = static_cast<int64_t>(std::llround(c.sensors.rate_hz / c.sensors.speed_rate_hz));
  const double stop_s = brake.decel_mps2 > 0.0 ? speed_mps / brake.decel_mps2 : 1e18;
  auto braking_s = [&](double t) { return std::min(std::max(0.0, t - brake.from_s), stop_s); };
  auto speed_at = [&](double t) { return speed_mps - brake.decel_mps2 * braking_s(t); };
  auto accel_at = [&](double t) { return t > brake.from_s && braking_s(t) < stop_s ? -brake.decel_mps2 : 0.0; };
  auto distance_at = [&](double t) {
    const double tb = braking_s(t);
    return speed_mps * std::min(t, brake.from_s) + speed_mps * tb - 0.5 * brake.decel_mps2 * tb * tb;
  };
  auto input = [&](double t) {
    const double s = distance_at(t), sv = speed_at(t);
    plant::Input u;
    // The pitch moment of the deceleration: braking pitches the nose down.
    u << road.height(s), road.slope(s) * sv, road.height(s - wb), road.slope(s - wb) * sv,
        -v.body_mass_kg * v.cg_height_m * accel_at(t), 1.0;
    return u;
  };
  std::vector<DriveSample> out;
  const int n = static_cast<int>(seconds * c.sensors.rate_hz);
  plant::Input u0 = input(0.0);
  for (int k = 0; k < n; ++k) {
    const double t = k * period, s = distance_at(t);
    const plant::ContactMode mode = dyn.contact_mode(x, u0);
    const plant::State dx = dyn.derivative(x, u0, mode);
    DriveSample d;
    const double th = x(1), ct = std::cos(th), st = std::sin(th);
    const double fx = accel_at(t) * ct - (dx(4) + g) * st, fz = (dx(4) + g) * ct + accel_at(t) * st;
    d.imu.utime = t0 + static_cast<int64_t>(k) * static_cast<int64_t>(std::llround(period * 1e6));
    d.imu.accel_mps2 = {fx + off.accel_x_mps2, 0.0, fz + off.accel_z_mps2};
    d.imu.gyro_radps = {0.0, x(5) + off.gyro_radps, 0.0};
    d.corner.utime = d.imu.utime;
    const double ffront = fz - dx(5) * lf, frear = fz + dx(5) * lr;
    d.corner.body_mps2 = {ffront, ffront, frear, frear};
    d.corner.wheel_mps2 = {dx(6) + g, dx(6) + g, dx(7) + g, dx(7) + g};
    d.heave_m = x(0);
    d.pitch_rad = th;
    d.distance_m = s;
    const double x_cg = s - lf, z_cg = v.cg_height_m + x(0);
    for (size_t i = 0; i < c.lasers.size(); ++i) {
      const LaserMount m = LaserMount::from_params(c.lasers[i], v);
      const double mx = x_cg + m.ahead_of_cg_m * ct + m.above_cg_m * st;
      const double mz = z_cg - m.ahead_of_cg_m * st + m.above_cg_m * ct;
      const double b = m.beam_angle_rad - th, cb = std::cos(b), sb = std::sin(b);
      double r = (mz - road.height(mx)) / cb;
      for (int it = 0; it < 20; ++it) {
        const double fx_r = mx + r * sb;
        r -= (mz - r * cb - road.height(fx_r)) / (-cb - road.slope(fx_r) * sb);
      }
      d.lasers.push_back({d.imu.utime, static_cast<int>(i), r, true});
      d.laser_footprint_m.push_back(mx + r * sb);
      d.laser_road_m.push_back(road.height(mx + r * sb));
    }
    if (k % gps_every == 0) {
      d.gps = true;
      d.speed = {d.imu.utime, std::max(0.0, speed_at(t) + gps_noise(rng)), true};
    }
    out.push_back(d);
    for (int j = 0; j < decimation; ++j) {
      const plant::Input u1 = input(t + (j + 1) * h);
      x = dyn.step(x, u0, u1, dyn.contact_mode(x, u0));
      u0 = u1;
    }
  }
  return out;
}

}  // namespace roadprofile::test
