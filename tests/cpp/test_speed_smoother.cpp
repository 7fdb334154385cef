// The offline speed smoother against analytic motion: constant speed and constant acceleration
// with noisy GPS, a biased accelerometer, a standing car, and segments.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "core/innovation_monitor.hpp"
#include "core/speed_estimator.hpp"
#include "core/speed_smoother.hpp"
#include "constant_speed_drive.hpp"

using namespace roadprofile;

namespace {

constexpr double kGpsSigma = 0.05;
constexpr double kGravityMpS2ForTest = 9.80665;
const SpeedNoise kNoise{kGpsSigma, 0.005, 0.05, 0.001};

// 200 Hz accelerometer (true acceleration + bias), 5 Hz GPS (true speed + noise), for `seconds`.
// Feeds the smoother and the causal filter the same samples; returns the true speed/distance.
struct Drive {
  double v0, accel, bias;
  double speed(double t) const { return v0 + accel * t; }
  double distance(double t) const { return v0 * t + 0.5 * accel * t * t; }
};

void feed(const Drive& d, double seconds, unsigned seed, SpeedSmoother* sm, SpeedEstimator* causal) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, kGpsSigma);
  const int64_t t0 = 1'000'000;
  for (int k = 0; k <= static_cast<int>(seconds * 200); ++k) {
    const int64_t t = t0 + k * 5000;
    const double ts = k * 0.005;
    sm->add_accel(t, d.accel + d.bias);
    if (causal) causal->propagate(t, d.accel + d.bias);
    if (k % 40 == 0) {
      const double z = d.speed(ts) + n(rng);
      sm->add_gps(t, z);
      if (causal) causal->add_gps(t, z);
    }
  }
}

}  // namespace

TEST(SpeedSmoother, ConstantSpeedIsAveragedOverTheWholeDrive) {
  const Drive d{2.78, 0.0, 0.03};  // 10 km/h, accelerometer bias 0.03 m/s^2
  double worst_smoothed = 0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SpeedSmoother sm(kNoise, 0.3);
    feed(d, 20.0, seed, &sm, nullptr);
    const TravelTrack track = sm.smooth();
    ASSERT_EQ(track.segments.size(), 1u);
    size_t cursor = 0;
    double v, s;
    // 100 GPS samples: the smoothed speed is good to about sigma / sqrt(100) everywhere,
    // including the start, where a causal filter has averaged only a few.
    for (double t : {0.0, 0.5, 10.0, 19.5}) {
      ASSERT_TRUE(track.at(0, 1'000'000 + static_cast<int64_t>(t * 1e6), &cursor, &v, &s));
      worst_smoothed = std::max(worst_smoothed, std::abs(v - d.speed(t)));
    }
  }
  EXPECT_LT(worst_smoothed, 3.0 * kGpsSigma / std::sqrt(100.0) + 0.005);
}

TEST(SpeedSmoother, DistanceOverTenMetresAtTenKphWithinFiveCentimetres) {
  const Drive d{2.78, 0.0, -0.04};
  SpeedSmoother sm(kNoise, 0.3);
  feed(d, 20.0, 7, &sm, nullptr);
  const TravelTrack track = sm.smooth();
  size_t cursor = 0;
  double v, s0, s1;
  // 10 m takes 3.6 s. The speed is the mean of ~100 GPS samples, less where the bias may drift:
  // sigma ~ 5 mm/s, 1.8 cm over 3.6 s; 5 cm is within 3 sigma (the causal filter: ~9 cm).
  for (double t = 0.0; t + 3.6 <= 20.0; t += 0.4) {
    ASSERT_TRUE(track.at(0, 1'000'000 + static_cast<int64_t>(t * 1e6), &cursor, &v, &s0));
    ASSERT_TRUE(track.at(0, 1'000'000 + static_cast<int64_t>((t + 3.6) * 1e6), &cursor, &v, &s1));
    EXPECT_NEAR(s1 - s0, d.distance(t + 3.6) - d.distance(t), 0.05) << "at " << t << " s";
  }
}

TEST(SpeedSmoother, BrakingFollowsTheAccelerometerBetweenGpsSamples) {
  const Drive d{11.1, -3.0, 0.02};  // 40 km/h, braking at 3 m/s^2 for 3 s
  SpeedSmoother sm(kNoise, 0.3);
  feed(d, 3.0, 3, &sm, nullptr);
  const TravelTrack track = sm.smooth();
  size_t cursor = 0;
  double v, s;
  for (double t = 0.0; t <= 3.0; t += 0.05) {
    ASSERT_TRUE(track.at(0, 1'000'000 + static_cast<int64_t>(t * 1e6), &cursor, &v, &s));
    EXPECT_NEAR(v, d.speed(t), 0.04) << "at " << t << " s";
  }
  // 16 GPS samples: the mean speed to 0.05 / 4 m/s, 3.75 cm over 3 s; within 3 sigma.
  EXPECT_NEAR(s, d.distance(3.0), 0.11);
}

TEST(SpeedSmoother, AStandingCarDoesNotMove) {
  const Drive d{0.0, 0.0, 0.05};
  SpeedSmoother sm(kNoise, 0.3);
  feed(d, 10.0, 5, &sm, nullptr);
  const TravelTrack track = sm.smooth();
  size_t cursor = 0;
  double v, s;
  ASSERT_TRUE(track.at(0, 1'000'000 + 10'000'000, &cursor, &v, &s));
  EXPECT_EQ(s, 0.0);
}

TEST(SpeedSmoother, SegmentsAreSmoothedApartAndCountFromZero) {
  SpeedSmoother sm(kNoise, 0.3);
  feed({5.0, 0.0, 0.0}, 5.0, 1, &sm, nullptr);
  sm.begin_segment();
  feed({10.0, 0.0, 0.0}, 5.0, 2, &sm, nullptr);  // a new clock (the same utimes again)
  const TravelTrack track = sm.smooth();
  ASSERT_EQ(track.segments.size(), 2u);
  size_t cursor = 0;
  double v, s;
  ASSERT_TRUE(track.at(1, 1'000'000 + 2'000'000, &cursor, &v, &s));
  EXPECT_NEAR(v, 10.0, 0.03);
  EXPECT_NEAR(s, 20.0, 0.1);
  EXPECT_FALSE(track.at(2, 1'000'000, &cursor, &v, &s));
}

TEST(SpeedSmoother, NoGpsGivesNoTrack) {
  SpeedSmoother sm(kNoise, 0.3);
  sm.add_accel(1'000'000, 0.0);
  sm.add_accel(1'005'000, 0.0);
  const TravelTrack track = sm.smooth();
  size_t cursor = 0;
  double v, s;
  EXPECT_FALSE(track.at(0, 1'000'000, &cursor, &v, &s));
}

TEST(SpeedEstimator, AStopAndGoLosesNoDistanceAndAStandingGpsDoesNotBiasTheStart) {
  // GIVEN: 30 km/h, braking at 3 m/s^2 to a stop, 10 s standing, 2 m/s^2 back to 30 km/h and
  // 5 s of cruise; an exact accelerometer; a GPS whose speed is a magnitude (standing, its
  // noise folds to positive values, 0.02 m/s on average).
  const double v0 = 30 / 3.6, t_stop = 2.0 + v0 / 3.0, t_go = t_stop + 10.0, t_cruise = t_go + v0 / 2.0;
  auto accel = [&](double t) { return t < 2.0 ? 0.0 : (t < t_stop ? -3.0 : (t < t_go ? 0.0 : (t < t_cruise ? 2.0 : 0.0))); };
  SpeedEstimator est(true, kNoise, 0.5, 1.0);
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, kGpsSigma);
  double v = v0, s = 0.0, worst_standing_creep = 0.0, s_at_stop = -1.0, err_before = 0.0, err_after = 0.0;
  const int64_t t0 = 1'000'000;
  const double seconds = t_cruise + 5.0;
  for (int k = 0; k <= static_cast<int>(seconds * 200); ++k) {
    const double t = k * 0.005;
    if (k > 0) {
      const double a = accel(t - 0.005);
      const double v_next = std::max(0.0, v + a * 0.005);
      s += 0.5 * (v + v_next) * 0.005;
      v = v_next;
    }
    est.propagate(t0 + k * 5000, accel(t - 0.005));  // the acceleration over the step just ended
    if (k % 40 == 0) est.add_gps(t0 + k * 5000, std::abs(v + n(rng)));
    if (k == static_cast<int>((t_stop - 1.0) * 200)) err_before = est.distance_m() - s;
    if (k == static_cast<int>((t_go + 1.0) * 200)) err_after = est.distance_m() - s;
    if (t > t_stop + 1.0 && t < t_go) {
      if (s_at_stop < 0) s_at_stop = est.distance_m();
      worst_standing_creep = std::max(worst_standing_creep, std::abs(est.distance_m() - s_at_stop));
    }
  }
  // THEN: standing, the distance does not creep, and the stop and the start (from 1 s before the
  // car stands to 1 s after it goes) add less than 2 cm to the distance's error. A dead band
  // below 0.5 m/s would lose 4 cm at the stop and 6 cm at the start.
  EXPECT_LT(worst_standing_creep, 0.005);
  EXPECT_NEAR(err_after, err_before, 0.02);
  EXPECT_NEAR(est.speed_mps(), v0, 0.05);
}

TEST(SpeedEstimator, AGpsAPeriodOrMoreLateIsUsedAsWellAsAPromptOne) {
  // GIVEN: 20 s at 30 km/h, an exact accelerometer, a 5 Hz GPS delivered at once, 0.2 s late (one
  // period: each sample arrives with the next one's instant) or 0.25 s late; 10 seeds each.
  auto run = [](int64_t latency_us, double* worst_bias) {
    double sum_err = 0.0;
    *worst_bias = 0.0;
    for (unsigned seed = 1; seed <= 10; ++seed) {
      SpeedEstimator est(true, kNoise, 0.5, 1.0);
      drive_at_constant_speed(
          &est, 30 / 3.6, 20.0, latency_us, seed, kGpsSigma, [](double) { return 0.0; },
          [&](int k, const SpeedEstimator& e) {
            if (k > 200 * 5) *worst_bias = std::max(*worst_bias, std::abs(e.accel_bias_mps2()));
          },
          [&](int64_t utime, bool used) {
            // (Samples from before the first one arrived cannot be: the filter starts then.)
            if (utime >= 1'000'000 + latency_us) { EXPECT_TRUE(used); }
          });
      sum_err += std::abs(est.distance_m() - 30 / 3.6 * 20.0);
    }
    return sum_err / 10;
  };
  double b0, b1, b2;
  const double prompt = run(0, &b0), one_period = run(200000, &b1), later = run(250000, &b2);
  // THEN: the late filters are as good as the prompt one (the same information, later), and
  // their bias estimate stays near the true zero (a filter that counts a sample twice diverges).
  EXPECT_LT(b0, 0.02);
  EXPECT_LT(b1, 0.02);
  EXPECT_LT(b2, 0.02);
  EXPECT_NEAR(one_period, prompt, 0.3 * prompt);
  EXPECT_NEAR(later, prompt, 0.3 * prompt);
}

TEST(InnovationMonitor, WhiteInnovationsRarelyFlagAndAPersistentOffsetDoes) {
  // GIVEN: 10 min of unit white innovations at 5 Hz, then the same plus an offset of 1.5 sigma.
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  InnovationMonitor m(kInnovationTimeConstantS, kInnovationThreshold);
  int flagged = 0, samples = 0;
  int64_t t = 0;
  for (; t < 600'000'000; t += 200'000, ++samples) {
    m.add(t, n(rng));
    flagged += m.biased();
  }
  int flagged_offset = 0, samples_offset = 0;
  for (const int64_t end = t + 60'000'000; t < end; t += 200'000) {
    m.add(t, 1.5 + n(rng));
    if (t > end - 57'000'000) { flagged_offset += m.biased(); ++samples_offset; }
  }
  // THEN: the 2 s mean of white unit innovations has a standard deviation of 0.23, so it is
  // beyond 0.7 (3 sigma) 0.3 % of the time; with the offset, almost always after 3 s.
  EXPECT_LT(double(flagged) / samples, 0.01);
  EXPECT_GT(double(flagged_offset) / samples_offset, 0.95);
}

TEST(SpeedEstimator, AnOffsetThatMovesLikeALongHillsGradeIsFollowed) {
  // GIVEN: 150 s at 30 km/h with an exact accelerometer but for g times a grade the pitch filters
  // cannot see: 0 -> 4 % -> 0 as a raised cosine over the drive (as the bench's long hill), and a
  // 5 Hz GPS 0.1 s late; 5 seeds.
  const double v0 = 30 / 3.6, duration = 150.0;
  auto offset = [&](double ts) { return kGravityMpS2ForTest * 0.02 * (1 - std::cos(2 * M_PI * ts / duration)); };
  double worst = 0.0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SpeedEstimator est(true, kNoise, 0.5, 1.0);
    std::vector<double> err;
    drive_at_constant_speed(
        &est, v0, duration, 100000, seed, kGpsSigma, offset,
        [&](int k, const SpeedEstimator& e) { if (k % 20 == 0) err.push_back(e.distance_m() - v0 * k * 0.005); },
        [](int64_t, bool) {});
    // The change of the distance error over 10 m (1.2 s: 12 samples at 10 Hz) after the start.
    for (size_t i = 50; i + 12 < err.size(); ++i) worst = std::max(worst, std::abs(err[i + 12] - err[i]));
  }
  // THEN: the distance drifts less than 15 cm over any 10 m (12 cm). A bias that walks only as
  // the accelerometer's drift allows (kBiasDriftBoost = 1) lags the offset and drifts 30 cm.
  EXPECT_LT(worst, 0.15);
}

TEST(SpeedEstimator, TheFirstGpsSampleIsCarriedOverItsLatencyByTheAccelerometer) {
  // GIVEN: the estimator starts while the car brakes at 3 m/s^2 from 15 m/s; an exact
  // accelerometer; an exact 5 Hz GPS whose samples arrive 0.1 s after their instants (the
  // first one, for the first instant, after 0.1 s of accelerometer samples).
  SpeedEstimator est(true, kNoise, 0.5, 1.0);
  const int64_t t0 = 1'000'000;
  const double a = -3.0;
  double worst_after_first = 0.0;
  for (int k = 0; k <= 200; ++k) {
    const double t = k * 0.005;
    est.propagate(t0 + k * 5000, a);
    // The sample for instant 0.2 j s arrives at 0.2 j + 0.1 s.
    if (k >= 20 && (k - 20) % 40 == 0) est.add_gps(t0 + (k - 20) * 5000, 15.0 + a * (t - 0.1));
    if (k >= 20 && k < 60) worst_after_first = std::max(worst_after_first, std::abs(est.speed_mps() - (15.0 + a * t)));
  }
  // THEN: from the first sample's arrival on the speed is right (taking the sample as the speed
  // at its arrival was 0.3 m/s off until the next one), and so it stays.
  EXPECT_LT(worst_after_first, 1e-6);
  EXPECT_NEAR(est.speed_mps(), 15.0 + a * 1.0, 1e-6);
}

TEST(SpeedEstimator, TheAccelerationIsKnownBeforeTheFirstSpeed) {
  // GIVEN: braking at 3 m/s^2 from the first accelerometer sample, no GPS sample yet
  // THEN: the longitudinal acceleration (the braking model's input) is the accelerometer's, its
  // offset's prior mean removed, from the first sample on; the speed and distance wait for the GPS.
  SpeedNoise noise = kNoise;
  noise.accel_bias_mean_mps2 = 0.02;
  SpeedEstimator est(true, noise, 0.5, 1.0);
  for (int k = 0; k < 20; ++k) {
    est.propagate(1'000'000 + k * 5000, -3.0);
    EXPECT_DOUBLE_EQ(est.accel_mps2(), -3.0 - 0.02);
  }
  EXPECT_EQ(est.distance_m(), 0.0);
}

TEST(SpeedEstimator, AnAccelerometerGapLeavesTheOffsetAndTheSpeedAlone) {
  // GIVEN: 10 m/s, an x accelerometer reading its 0.03 m/s^2 offset, a 5 Hz GPS 0.1 s late; the
  // accelerometer silent from 8 to 13 s while the GPS goes on, and its first sample after the gap
  // a 0.3 m/s^2 spike of noise
  SpeedEstimator est(true, kNoise, 0.5, 1.0);
  std::mt19937 rng(3);
  std::normal_distribution<double> gps_noise(0.0, kGpsSigma);
  const int64_t t0 = 1'000'000;
  double worst_speed_after = 0.0;
  std::vector<std::pair<int64_t, double>> in_flight;
  for (int k = 0; k <= 200 * 25; ++k) {
    const double t = k * 0.005;
    const int64_t u = t0 + k * 5000;
    const bool silent = t > 8.0 && t < 13.0;
    if (!silent) est.propagate(u, 0.03 + (t >= 13.0 && t < 13.005 ? 0.3 : 0.0));
    if (k % 40 == 0) in_flight.push_back({u, 10.0 + gps_noise(rng)});
    while (!in_flight.empty() && in_flight.front().first + 100000 <= u) {
      est.add_gps(in_flight.front().first, in_flight.front().second);
      in_flight.erase(in_flight.begin());
    }
    if (t > 14.0 && !silent) worst_speed_after = std::max(worst_speed_after, std::abs(est.speed_mps() - 10.0));
  }
  // THEN: the offset is still the accelerometer's and the speed right within a second of the
  // gap's end (the GPS kept the speed during it; the gap is not one 5 s step of the spike)
  EXPECT_NEAR(est.accel_bias_mps2(), 0.03, 0.02);
  EXPECT_LT(worst_speed_after, 0.06);
  EXPECT_NEAR(est.distance_m(), 250.0, 0.5);
}
