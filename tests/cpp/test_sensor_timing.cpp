// Sensors that are not synchronised: the corner accelerometers at the IMU's instants, whatever the
// order their messages come in and whatever their sampling phase (the resampler on its own, then
// the estimator fed one heaving drive in different message orders).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/corner_resampler.hpp"
#include "core/estimator.hpp"

using namespace roadprofile;

namespace {
CornerAccelSample corner_at(int64_t utime, double value) {
  CornerAccelSample s;
  s.utime = utime;
  s.body_mps2.fill(value);
  s.wheel_mps2.fill(2.0 * value);
  return s;
}
}  // namespace

TEST(CornerResampler, GivesTheSampleOfTheSameInstantAndInterpolatesBetweenTwoThatBracketIt) {
  CornerResampler r(10'000);
  CornerAccelSample out;
  EXPECT_FALSE(r.at(0, &out)) << "no sample yet";
  r.push(corner_at(1'000, 3.0));
  ASSERT_TRUE(r.at(1'000, &out));
  EXPECT_EQ(out.body_mps2[2], 3.0);
  EXPECT_FALSE(r.at(3'500, &out)) << "after the newest sample: not yet known";
  r.push(corner_at(6'000, 8.0));
  ASSERT_TRUE(r.at(3'500, &out));
  EXPECT_EQ(out.utime, 3'500);
  EXPECT_DOUBLE_EQ(out.body_mps2[0], 5.5);  // a linear signal, interpolated exactly
  EXPECT_DOUBLE_EQ(out.wheel_mps2[3], 11.0);
  EXPECT_FALSE(r.at(500, &out)) << "before the older sample";
  r.push(corner_at(30'000, 1.0));
  EXPECT_FALSE(r.at(20'000, &out)) << "a gap (a lost sample) is not bridged";
}

TEST(CornerResampler, KeepsEnoughSamplesForAnImuSampleThatComesLaterThanTheCorners) {
  CornerResampler r(10'000, 8);
  for (int k = 0; k < 12; ++k) r.push(corner_at(k * 5'000, k));
  CornerAccelSample out;
  ASSERT_TRUE(r.at(22'500, &out)) << "seven samples back";
  EXPECT_DOUBLE_EQ(out.body_mps2[1], 4.5);
  ASSERT_TRUE(r.at(20'000, &out));
  EXPECT_EQ(out.body_mps2[1], 4.0);
  EXPECT_FALSE(r.at(17'500, &out)) << "older than what is kept";
}

namespace {
constexpr int64_t kT0 = 1'000'000'000;
constexpr int64_t kPeriod = 5000;

// A car at 10 m/s on a flat road whose body, at rest for the estimator's start-up warm-up (5 s),
// then heaves up to 5 mm at 1.2 Hz and its harmonics. The corner accelerometers read
// the heave's acceleration exactly; the IMU's reads it with a 1.7 Hz error of 0.05 m/s^2, so a
// heave estimate that fused the corners is visibly different from one that did not.
struct HeavingDrive {
  SystemConfig cfg;
  static constexpr double kStartS = 5.0;
  // 5 mm sin^4(pi 1.2 Hz t): position, velocity and acceleration start from zero (an accelerometer
  // step would make the sampled integral depend on the sampling phase, which is not under test).
  static constexpr double kC = M_PI * 1.2;
  static double heave_m(double t) { return t < kStartS ? 0.0 : 0.005 * std::pow(std::sin(kC * (t - kStartS)), 4); }
  static double heave_accel_mps2(double t) {
    if (t < kStartS) return 0.0;
    const double s = std::sin(kC * (t - kStartS)), c = std::cos(kC * (t - kStartS));
    return 0.005 * kC * kC * (12.0 * s * s * c * c - 4.0 * s * s * s * s);
  }
  ImuSample imu(int64_t utime) const {
    const double t = (utime - kT0) * 1e-6;
    ImuSample s;
    s.utime = utime;
    // 0.05 m/s^2 at 1.7 Hz, faded in over 1 s
    const double tau = t - kStartS, fade = std::pow(std::sin(0.5 * M_PI * std::min(tau, 1.0)), 2);
    const double imu_error = t < kStartS ? 0.0 : 0.05 * fade * std::sin(2 * M_PI * 1.7 * tau);
    s.accel_mps2 = {0.0, 0.0, kGravityMps2 + heave_accel_mps2(t) + imu_error};
    return s;
  }
  CornerAccelSample corner(int64_t utime) const {
    const double t = (utime - kT0) * 1e-6;
    return corner_at(utime, kGravityMps2 + heave_accel_mps2(t));
  }
  LaserSample laser(int64_t utime) const {
    LaserSample s;
    s.utime = utime;
    s.laser_index = 0;
    s.distance_m = cfg.lasers[0].mount_height_m + heave_m((utime - kT0) * 1e-6);
    return s;
  }
};

// The body heave given with laser 0's points over 12 s, the messages of each instant in `order`
// (I: IMU, C: corners, L: laser, G: GPS every 40th instant); corners at `corner_phase_us` after
// the others' instants (then, like the others, sent at their own instant), or none if `order`
// has no C. Returns the heave at each point; *flags: the fault flags at the end.
std::vector<double> heave_after(const std::string& order, int64_t corner_phase_us, int32_t* flags) {
  HeavingDrive d;
  const int n = 2400;
  std::vector<double> heave(n, std::nan(""));
  Estimator e(d.cfg);
  // A point may wait for the inertial data of its instant: each goes to its own instant.
  auto take = [&] {
    ProfilePoint p;
    while (e.next_point(&p)) heave[static_cast<size_t>((p.utime - kT0) / kPeriod)] = p.body_heave_m;
  };
  for (int k = 0; k < n; ++k) {
    const int64_t t = kT0 + k * kPeriod;
    for (char c : order) {
      if (c == 'I') e.add_imu(d.imu(t));
      if (c == 'C') e.add_corner_accel(d.corner(t + corner_phase_us));
      if (c == 'L') e.add_laser(d.laser(t));
      if (c == 'G' && k % 40 == 0) e.add_speed({t, 10.0, true});
      take();
    }
  }
  *flags = e.fault_flags(kT0 + n * kPeriod);
  e.finish();
  take();
  for (double h : heave) EXPECT_TRUE(std::isfinite(h)) << "a laser sample without its point";
  return heave;
}

// The same drive over a sensor network: each channel's messages come `latency` periods after
// their instant (IMU, corners, laser, GPS), every channel in its own order.
std::vector<double> heave_with_latency(const std::array<int, 4>& latency, int32_t* flags) {
  HeavingDrive d;
  const int n = 2400;
  struct Event { int64_t arrival; int channel, k; };
  std::vector<Event> ev;
  for (int k = 0; k < n; ++k)
    for (int ch = 0; ch < 4; ++ch)
      if (ch != 3 || k % 40 == 0) ev.push_back({kT0 + (k + latency[static_cast<size_t>(ch)]) * kPeriod, ch, k});
  std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.arrival < b.arrival; });
  std::vector<double> heave(n, std::nan(""));
  Estimator e(d.cfg);
  ProfilePoint p;
  for (const Event& x : ev) {
    const int64_t t = kT0 + x.k * kPeriod;
    if (x.channel == 0) e.add_imu(d.imu(t));
    if (x.channel == 1) e.add_corner_accel(d.corner(t));
    if (x.channel == 2) e.add_laser(d.laser(t));
    if (x.channel == 3) e.add_speed({t, 10.0, true});
    while (e.next_point(&p)) heave[static_cast<size_t>((p.utime - kT0) / kPeriod)] = p.body_heave_m;
  }
  *flags = e.fault_flags(kT0 + n * kPeriod);
  e.finish();
  while (e.next_point(&p)) heave[static_cast<size_t>((p.utime - kT0) / kPeriod)] = p.body_heave_m;
  for (double h : heave) EXPECT_TRUE(std::isfinite(h)) << "a laser sample without its point";
  return heave;
}

double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}
}  // namespace

TEST(Estimator, UsesTheCornerAccelerometersWhateverOrderTheirMessagesComeIn) {
  int32_t flags = 0;
  const std::vector<double> imu_only = heave_after("IGL", 0, &flags);
  EXPECT_TRUE(flags & faults::kNoCornerAccel);
  const std::vector<double> fused = heave_after("ICGL", 0, &flags);
  EXPECT_FALSE(flags & faults::kNoCornerAccel);
  ASSERT_GT(max_difference(fused, imu_only), 5e-4) << "the drive must tell a fused heave from an IMU-only one";
  // The corners come after the lasers, or after the GPS sample, of their instant: the laser and
  // the GPS sample wait for the step, and the step for them.
  for (const char* order : {"IGLC", "IGCL", "CIGL", "GICL"}) {
    EXPECT_LT(max_difference(heave_after(order, 0, &flags), fused), 1e-6) << order;
    EXPECT_FALSE(flags & faults::kNoCornerAccel) << order;
  }
}

TEST(Estimator, InterpolatesCornerAccelerometersThatSampleBetweenTheImusInstants) {
  // GIVEN: corners sampling half a period after the IMU (and sent then), or 1.5 ms after it
  int32_t flags = 0;
  const std::vector<double> fused = heave_after("ICGL", 0, &flags);
  const double imu_error = max_difference(heave_after("IGL", 0, &flags), fused);
  for (int64_t phase : {2500, 1500, -1500}) {
    const std::vector<double> h = heave_after(phase > 0 ? "IGLC" : "CIGL", phase, &flags);
    // THEN: the heave is the synchronised corners' to a small part of the IMU's error (linear
    // interpolation of a 1.2 Hz signal across 5 ms), and the corners count as used
    EXPECT_LT(max_difference(h, fused), 0.05 * imu_error) << phase;
    EXPECT_FALSE(flags & faults::kNoCornerAccel) << phase;
  }
}

TEST(Estimator, AnInputThatComesBeforeTheInertialDataOfItsInstantWaitsForThem) {
  // GIVEN: the GPS 0.1 s late, as the plant's; the IMU, the corners and the laser each late by
  // their own node's latency (up to 60 ms), a laser sample coming up to 12 periods before the
  // inertial data of its instant
  int32_t flags = 0;
  const std::vector<double> in_order = heave_with_latency({0, 0, 0, 20}, &flags);
  const double imu_error = max_difference(heave_after("IGL", 0, &flags), heave_after("ICGL", 0, &flags));
  for (const std::array<int, 4>& latency : {std::array<int, 4>{8, 3, 0, 20}, std::array<int, 4>{0, 12, 2, 20},
                                             std::array<int, 4>{3, 0, 9, 0}, std::array<int, 4>{12, 12, 0, 2}}) {
    // THEN: every laser sample gets its point, with the corners fused: the heave of the drive in
    // order (the GPS taken in at another place of the stream moves it by micrometres at most)
    const std::vector<double> h = heave_with_latency(latency, &flags);
    EXPECT_LT(max_difference(h, in_order), 1e-3 * imu_error) << latency[0] << latency[1] << latency[2] << latency[3];
    EXPECT_FALSE(flags & faults::kNoCornerAccel);
  }
}
