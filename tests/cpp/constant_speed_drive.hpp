// A test drive for the causal speed filters: constant speed, a given accelerometer reading, and a
// noisy 5 Hz GPS that arrives late.
#pragma once

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

namespace roadprofile {

// A causal speed filter (SpeedEstimator or SpeedMixture) at constant speed v0 for `seconds`:
// 200 Hz accelerometer reading accel(t) (gravity removed), 5 Hz GPS (v0 + noise of sigma
// gps_sigma_mps) delivered latency_us after its instant. on_step(k, est) after each step;
// on_gps(utime, used) after each GPS sample is delivered.
template <class Estimator, class Accel, class OnStep, class OnGps>
void drive_at_constant_speed(Estimator* est, double v0, double seconds, int64_t latency_us, unsigned seed,
                             double gps_sigma_mps, Accel accel, OnStep on_step, OnGps on_gps) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, gps_sigma_mps);
  std::vector<std::pair<int64_t, double>> in_flight;
  const int64_t t0 = 1'000'000;
  for (int k = 0; k <= static_cast<int>(200 * seconds); ++k) {
    const int64_t t = t0 + k * 5000;
    est->propagate(t, accel(k * 0.005));
    if (k % 40 == 0) in_flight.push_back({t, v0 + n(rng)});
    while (!in_flight.empty() && in_flight.front().first + latency_us <= t) {
      on_gps(in_flight.front().first, est->add_gps(in_flight.front().first, in_flight.front().second));
      in_flight.erase(in_flight.begin());
    }
    on_step(k, *est);
  }
}

}  // namespace roadprofile
