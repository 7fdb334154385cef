// The estimator core end to end on synthetic streams: a car at constant speed on a flat road with
// biased sensors, and every kind of bad input, one by one.
#include <gtest/gtest.h>

#include <cmath>

#include "core/estimator.hpp"

using namespace roadprofile;

namespace {

constexpr int64_t kT0 = 1'000'000'000;
constexpr int64_t kPeriod = 5000;  // 200 Hz

// A car at `speed` on a flat road, body at rest; sensors with the given biases.
struct FlatDrive {
  SystemConfig cfg;
  double speed = 10.0;
  double accel_bias = 0.0, gyro_bias = 0.0;
  int64_t k = 0;  // sample index
  int64_t utime() const { return kT0 + k * kPeriod; }

  ImuSample imu() const {
    ImuSample s;
    s.utime = utime();
    s.accel_mps2 = {accel_bias, 0.0, kGravityMps2 + accel_bias};
    s.gyro_radps = {0.0, gyro_bias, 0.0};
    return s;
  }
  CornerAccelSample corner() const {
    CornerAccelSample s;
    s.utime = utime();
    s.body_mps2.fill(kGravityMps2 + accel_bias);
    s.wheel_mps2.fill(kGravityMps2);
    return s;
  }
  LaserSample laser(int i) const {
    const LaserParams& l = cfg.lasers[static_cast<size_t>(i)];
    LaserSample s;
    s.utime = utime();
    s.laser_index = i;
    s.distance_m = l.mount_height_m / std::cos(l.beam_angle_from_vertical_deg * M_PI / 180.0);
    return s;
  }
  SpeedSample gps() const { return {utime(), speed, true}; }

  // One 200 Hz instant through the estimator; GPS every 40th sample (5 Hz). Returns laser 0's point.
  ProfilePoint step(Estimator& e, bool with_gps = true) {
    e.add_imu(imu());
    e.add_corner_accel(corner());
    if (with_gps && k % 40 == 0) e.add_speed(gps());
    e.add_laser(laser(0));
    e.add_laser(laser(1));
    ++k;
    return newest_point(e, 0);
  }
  // The newest point of laser i that came from next_point (an invalid one when none came).
  static ProfilePoint newest_point(Estimator& e, int i) {
    ProfilePoint p, q;
    while (e.next_point(&q))
      if (q.laser_index == i) p = q;
    return p;
  }
};

void expect_finite(const ProfilePoint& p) {
  EXPECT_TRUE(std::isfinite(p.height_m));
  EXPECT_TRUE(std::isfinite(p.distance_m));
  EXPECT_TRUE(std::isfinite(p.body_heave_m));
  EXPECT_TRUE(std::isfinite(p.body_pitch_rad));
}

}  // namespace

TEST(Estimator, ConstantAccelerometerAndGyroBiasesDoNotDriftTheProfile) {
  FlatDrive d;
  d.accel_bias = 0.05;    // 5 mg
  d.gyro_bias = 0.0017;   // 0.1 deg/s
  Estimator e(d.cfg);
  double worst = 0, transient = 0;
  for (int i = 0; i < 200 * 120; ++i) {
    const ProfilePoint p = d.step(e);
    if (p.valid) transient = std::max(transient, std::abs(p.height_m));
    if (i > 200 * 60) worst = std::max(worst, std::abs(p.height_m));
  }
  // THEN: while the biases are learnt the profile moves by millimetres at most, afterwards the
  // flat road stays flat within a millimetre (no drift), and the gyro bias is known. (The
  // transient is 7.6 mm since the heave's integrators and the road-level high-pass warm up in
  // 0.3 s instead of 0.5, 3.9 mm before: the faster road-level corner lets more of the road map's
  // early pitch error into the model. That is the price of the body-mode waves at the start, see
  // kWarmupTimeConstantS.)
  EXPECT_LT(transient, 1e-2);
  EXPECT_LT(worst, 1e-3);
  EXPECT_NEAR(e.gyro_bias_radps(), 0.0017, 0.0002);
}

TEST(Estimator, DistanceCountsFromTheStartEvenThoughTheFirstSpeedArrivesLate) {
  FlatDrive d;
  Estimator e(d.cfg);
  // The first GPS sample (for the first instant) arrives 0.1 s late.
  for (int i = 0; i < 20; ++i) d.step(e, false);
  SpeedSample late{kT0, d.speed, true};
  EXPECT_EQ(e.add_speed(late), InputResult::kAccepted);
  ProfilePoint p;
  for (int i = 0; i < 200; ++i) p = d.step(e);
  const double travelled = d.speed * (p.utime - kT0) * 1e-6;
  EXPECT_NEAR(p.distance_m, travelled + 1.0, 0.01);  // laser 1 is 1.0 m ahead of the front axle
}

TEST(Estimator, NoSpeedYetMarksPointsInvalid) {
  FlatDrive d;
  Estimator e(d.cfg);
  ProfilePoint p;
  for (int i = 0; i < 100; ++i) p = d.step(e, false);
  EXPECT_FALSE(p.valid);
  EXPECT_TRUE(e.fault_flags(d.utime()) & faults::kNoSpeed);
  for (int i = 0; i < 600; ++i) p = d.step(e);
  EXPECT_TRUE(p.valid);
}

TEST(Estimator, NanOrInfInputsAreInvalidAndNeverReachTheOutput) {
  FlatDrive d;
  Estimator e(d.cfg);
  for (int i = 0; i < 400; ++i) d.step(e);
  ImuSample bad = d.imu();
  bad.accel_mps2[2] = std::nan("");
  EXPECT_EQ(e.add_imu(bad), InputResult::kInvalid);
  bad = d.imu();
  bad.gyro_radps[1] = INFINITY;
  EXPECT_EQ(e.add_imu(bad), InputResult::kInvalid);
  CornerAccelSample c = d.corner();
  c.body_mps2[2] = std::nan("");
  EXPECT_EQ(e.add_corner_accel(c), InputResult::kInvalid);
  LaserSample l = d.laser(0);
  l.distance_m = std::nan("");
  EXPECT_EQ(e.add_laser(l), InputResult::kInvalid);
  e.flush();
  ProfilePoint p = FlatDrive::newest_point(e, 0);
  EXPECT_FALSE(p.valid);
  expect_finite(p);
  EXPECT_EQ(e.add_speed({d.utime(), std::nan(""), true}), InputResult::kInvalid);
  for (int i = 0; i < 400; ++i) { p = d.step(e); expect_finite(p); }
  EXPECT_TRUE(p.valid);
}

TEST(Estimator, OutOfRangeAndFlaggedLaserSamplesAreInvalid) {
  FlatDrive d;
  Estimator e(d.cfg);
  for (int i = 0; i < 400; ++i) d.step(e);
  d.step(e);
  LaserSample l = d.laser(0);
  l.utime += 1000;
  l.distance_m = 2.0;  // beyond range_max_m
  EXPECT_EQ(e.add_laser(l), InputResult::kInvalid);
  e.flush();
  ProfilePoint p = FlatDrive::newest_point(e, 0);
  EXPECT_EQ(p.utime, l.utime);
  EXPECT_FALSE(p.valid);
  l.utime += 1000;
  l.distance_m = 0.45;
  l.valid = false;
  EXPECT_EQ(e.add_laser(l), InputResult::kInvalid);
  e.flush();
  p = FlatDrive::newest_point(e, 0);
  EXPECT_EQ(p.utime, l.utime);
  EXPECT_FALSE(p.valid);
}

TEST(Estimator, TimeGoingBackwardsAndDuplicatesAreRejected) {
  FlatDrive d;
  Estimator e(d.cfg);
  for (int i = 0; i < 400; ++i) d.step(e);
  ImuSample dup = d.imu();
  dup.utime -= kPeriod;  // the last instant again
  EXPECT_EQ(e.add_imu(dup), InputResult::kRejected);
  dup.utime -= 10 * kPeriod;
  EXPECT_EQ(e.add_imu(dup), InputResult::kRejected);
  ProfilePoint p;
  LaserSample l = d.laser(0);
  l.utime -= kPeriod;
  EXPECT_EQ(e.add_laser(l), InputResult::kRejected);
  for (int i = 0; i < 10; ++i) p = d.step(e);
  EXPECT_TRUE(p.valid);
}

TEST(Estimator, AClockThatJumpsBackForGoodRestartsTheEstimatorWhichRecovers) {
  FlatDrive d;
  Estimator e(d.cfg);
  for (int i = 0; i < 600; ++i) d.step(e);
  d.k -= 200;  // every sensor's clock goes back by one second and stays there
  ProfilePoint p;
  for (int i = 0; i < 100; ++i) { p = d.step(e); expect_finite(p); }
  EXPECT_TRUE(e.fault_flags(d.utime()) & faults::kClockReset);
  for (int i = 0; i < 200 * 5; ++i) { p = d.step(e); expect_finite(p); }
  EXPECT_TRUE(p.valid);
  EXPECT_NEAR(p.height_m, 0.0, 1e-3);
}

TEST(Estimator, TheStartUpWarmUpIsFlaggedWhileItLastsButLeavesOutputsValid) {
  FlatDrive d;
  Estimator e(d.cfg);
  ProfilePoint p;
  for (int i = 0; i < 200; ++i) p = d.step(e);  // 1 s
  EXPECT_TRUE(p.valid);
  EXPECT_TRUE(e.fault_flags(d.utime()) & faults::kWarmingUp);
  for (int i = 0; i < 800; ++i) p = d.step(e);  // 5 s: past 5 of the offset's time constants (4.5 s)
  EXPECT_FALSE(e.fault_flags(d.utime()) & faults::kWarmingUp);
  // A warm restart after a gap keeps the offsets: it is flagged as settling, not as warming up.
  d.k += 200;
  d.step(e);
  EXPECT_TRUE(e.fault_flags(d.utime()) & faults::kInertialGap);
  EXPECT_FALSE(e.fault_flags(d.utime()) & faults::kWarmingUp);
}

TEST(Estimator, AnInertialGapMarksOutputsInvalidUntilTheFiltersSettle) {
  FlatDrive d;
  Estimator e(d.cfg);
  for (int i = 0; i < 600; ++i) d.step(e);
  d.k += 200;  // one second without any sample
  ProfilePoint p = d.step(e);
  EXPECT_FALSE(p.valid);
  EXPECT_TRUE(e.fault_flags(d.utime()) & faults::kInertialGap);
  for (int i = 0; i < 200 * 3; ++i) p = d.step(e);
  EXPECT_TRUE(p.valid);
  EXPECT_FALSE(e.fault_flags(d.utime()) & faults::kInertialGap);
}

TEST(Estimator, AStoppedCarMeasuresNoNewRoadAndItsDistanceDoesNotDrift) {
  FlatDrive d;
  d.accel_bias = 0.02;
  Estimator e(d.cfg);
  for (int i = 0; i < 600; ++i) d.step(e);
  d.speed = 0.0;
  ProfilePoint p = d.step(e);
  // The speed steps to zero with no deceleration on the accelerometer (worse than a real stop):
  // the fused speed follows the GPS down within a few seconds.
  for (int i = 0; i < 200 * 5; ++i) d.step(e);
  p = d.step(e);
  const double stopped_at = p.distance_m;
  for (int i = 0; i < 200 * 30; ++i) p = d.step(e);
  EXPECT_FALSE(p.valid);
  EXPECT_TRUE(e.fault_flags(d.utime()) & faults::kStopped);
  EXPECT_NEAR(p.distance_m, stopped_at, 1e-4);  // only the footprint moves, with pitch
  d.speed = 5.0;
  for (int i = 0; i < 200 * 2; ++i) p = d.step(e);
  EXPECT_TRUE(p.valid);
  EXPECT_GT(p.distance_m, stopped_at + 5.0);
}

TEST(Estimator, NegativeSpeedIsInvalid) {
  FlatDrive d;
  Estimator e(d.cfg);
  EXPECT_EQ(e.add_speed({kT0, -1.0, true}), InputResult::kInvalid);
  EXPECT_EQ(e.add_speed({kT0, 3.0, false}), InputResult::kInvalid);
}

TEST(Estimator, LateSpeedWithinTheWindowIsUsedAndBeyondItIsDropped) {
  FlatDrive d;
  Estimator e(d.cfg);
  for (int i = 0; i < 400; ++i) d.step(e, false);
  // 0.1 s late (typical GPS latency): used
  EXPECT_EQ(e.add_speed({d.utime() - 100000, d.speed, true}), InputResult::kAccepted);
  // 1 s late: beyond the reorder window
  EXPECT_EQ(e.add_speed({d.utime() - 1000000 + 5000, d.speed, true}), InputResult::kRejected);
  SpeedSample very_late{d.utime() - 900000, d.speed, true};
  Estimator e2(d.cfg);
  FlatDrive d2;
  for (int i = 0; i < 400; ++i) d2.step(e2, false);
  EXPECT_EQ(e2.add_speed({d2.utime() - 900000, d2.speed, true}), InputResult::kLate);
  (void)very_late;
}

TEST(Estimator, PreviewIsInvalidWhereNoLaserHasMeasuredAndValidWhereOneHas) {
  FlatDrive d;
  Estimator e(d.cfg);
  for (int i = 0; i < 200 * 3; ++i) d.step(e);
  const Preview& p = e.preview();
  ASSERT_EQ(p.height_m.size(), 101u);  // 0 .. 1.0 m at 10 mm
  // Both lasers' footprints (0.77 m and 1.0 m ahead) were passed by everything from the front
  // axle on after 3 s at 10 m/s: all valid and flat.
  for (size_t i = 0; i < p.height_m.size(); ++i) {
    EXPECT_TRUE(p.valid[i]) << i;
    EXPECT_NEAR(p.height_m[i], 0.0, 1e-3);
  }
  // A fresh estimator with speed but no laser yet: nothing valid.
  Estimator f(d.cfg);
  FlatDrive d2;
  for (int i = 0; i < 100; ++i) { f.add_imu(d2.imu()); if (i % 40 == 0) f.add_speed(d2.gps()); ++d2.k; }
  for (uint8_t v : f.preview().valid) EXPECT_FALSE(v);
}
