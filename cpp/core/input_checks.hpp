// What every estimator mode checks of its inputs, and the road map's reach.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "core/params.hpp"

namespace roadprofile::input_checks {

// Physical limits of the inputs: anything beyond is a fault, not a measurement (and finite but
// absurd values, e.g. 1e200, would overflow the distance and the grid indices downstream).
constexpr double kMaxAccelMps2 = 200.0;        // 20 g on the body and the IMU
constexpr double kMaxWheelAccelMps2 = 1000.0;  // 100 g on an unsprung mass over a kerb
constexpr double kMaxRateRadps = 35.0;         // 2000 deg/s
constexpr int64_t kMaxUtime = int64_t{1} << 62;
constexpr int kBackwardsRunForRestart = 20;    // consecutive backwards samples = the clock was reset
constexpr double kPreviewBehindAxleM = 3.5;    // map kept behind the front axle (rear wheel + margin)

template <size_t N>
bool within(const std::array<double, N>& a, double limit) {
  for (double v : a)
    if (!(std::abs(v) <= limit)) return false;  // also false for NaN
  return true;
}
inline bool sane_utime(int64_t t) { return t > 0 && t < kMaxUtime; }

// How far ahead of the front axle the farthest footprint is on a flat road at rest.
inline double max_footprint_ahead_m(const SystemConfig& c) {
  double m = 0.0;
  for (const LaserParams& l : c.lasers)
    m = std::max(m, l.ahead_of_front_axle_m + l.mount_height_m * std::tan(std::abs(l.beam_angle_from_vertical_deg) * M_PI / 180.0));
  return m;
}

// A channel's time in order: true for a newer sample. A sample older than the newest is
// rejected, unless kBackwardsRunForRestart come in a row: then the clock went back for good,
// restart() is called and the sample taken.
template <class Restart>
bool monotonic(int64_t utime, int64_t* last, int* backwards_run, Restart restart) {
  if (utime > *last) { *last = utime; *backwards_run = 0; return true; }
  if (utime < *last) ++*backwards_run;
  if (*backwards_run >= kBackwardsRunForRestart) {
    restart(utime);
    *last = utime;
    return true;
  }
  return false;
}

}  // namespace roadprofile::input_checks
