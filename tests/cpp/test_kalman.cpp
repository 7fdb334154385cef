// Mode kalman against exact drives of the plant's half-car (half_car_drive.hpp): what the filter
// must get right for the physics, with numbers that follow from it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/estimator.hpp"
#include "core/filter/half_car_filter.hpp"
#include "half_car_drive.hpp"

namespace roadprofile {
namespace {

SystemConfig kalman_config() {
  SystemConfig c;
  LaserParams l2;
  l2.sensor_id = l2.channel = "LASER_2";
  l2.ahead_of_front_axle_m = 0.61;
  l2.beam_angle_from_vertical_deg = 19.6;
  c.lasers.push_back(l2);
  c.estimator.mode = EstimatorMode::kKalman;
  return c;
}

struct Point { ProfilePoint p; double road_m, footprint_m, heave_m, pitch_rad; };

// Feeds a drive to the estimator, each channel's messages delayed by latency(channel) (a channel
// keeps its own order; GPS also by its configured latency), in order of arrival. Returns every
// road point with its truth.
template <class Latency>
std::vector<Point> run(Estimator* est, const std::vector<test::DriveSample>& d, double gps_latency_s, Latency latency) {
  struct Event { int64_t arrival; int channel; size_t k; };
  std::vector<Event> ev;
  const int kChannels = 5;  // IMU, corners, GPS, laser 1, laser 2
  std::vector<int64_t> last(kChannels, 0);
  for (size_t k = 0; k < d.size(); ++k) {
    for (int ch = 0; ch < kChannels; ++ch) {
      if (ch == 2 && !d[k].gps) continue;
      int64_t a = d[k].imu.utime + latency(ch) + (ch == 2 ? static_cast<int64_t>(gps_latency_s * 1e6) : 0);
      a = std::max(a, last[static_cast<size_t>(ch)]);  // a channel keeps its order
      last[static_cast<size_t>(ch)] = a;
      ev.push_back({a, ch, k});
    }
  }
  std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.arrival < b.arrival; });
  std::vector<Point> out;
  auto drain = [&] {
    ProfilePoint p;
    while (est->next_point(&p)) {
      const auto it = std::lower_bound(d.begin(), d.end(), p.utime,
                                       [](const test::DriveSample& s, int64_t t) { return s.imu.utime < t; });
      if (it == d.end() || it->imu.utime != p.utime) continue;
      const size_t li = static_cast<size_t>(p.laser_index);
      out.push_back({p, it->laser_road_m[li], it->laser_footprint_m[li], it->heave_m, it->pitch_rad});
    }
  };
  for (const Event& e : ev) {
    const test::DriveSample& s = d[e.k];
    if (e.channel == 0) est->add_imu(s.imu);
    else if (e.channel == 1) est->add_corner_accel(s.corner);
    else if (e.channel == 2) est->add_speed(s.speed);
    else est->add_laser(s.lasers[static_cast<size_t>(e.channel - 3)]);
    drain();
  }
  est->flush();  // the end of the input: what waits for other channels comes out
  drain();
  return out;
}
std::vector<Point> run_in_order(Estimator* est, const std::vector<test::DriveSample>& d) {
  return run(est, d, 0.1, [](int) { return int64_t{0}; });
}

double rms(const std::vector<double>& e) {
  double s = 0.0;
  for (double v : e) s += v * v;
  return e.empty() ? NAN : std::sqrt(s / static_cast<double>(e.size()));
}

// RMS of e(x) about its least-squares line. The road's level and grade are counted from where
// the estimator started and the lasers, the suspension and the gyro see a tilted road with a
// tilted body as they see a level one (gravity alone tells them apart, against the x
// accelerometer's unknown offset): a level and a grade are no profile error (a profiler's
// high-pass removes them too).
double detrended_rms(const std::vector<double>& x, const std::vector<double>& e) {
  const double n = static_cast<double>(x.size());
  double mx = 0.0, me = 0.0;
  for (size_t i = 0; i < x.size(); ++i) { mx += x[i] / n; me += e[i] / n; }
  double sxx = 0.0, sxe = 0.0;
  for (size_t i = 0; i < x.size(); ++i) { sxx += (x[i] - mx) * (x[i] - mx); sxe += (x[i] - mx) * (e[i] - me); }
  const double b = sxx > 0.0 ? sxe / sxx : 0.0;
  double r = 0.0;
  for (size_t i = 0; i < x.size(); ++i) { const double d = e[i] - me - b * (x[i] - mx); r += d * d / n; }
  return std::sqrt(r);
}

// Height error of the valid points whose footprint is past x0, about its line.
double height_error_rms(const std::vector<Point>& pts, double x0, int* valid = nullptr) {
  std::vector<double> x, e;
  for (const Point& p : pts)
    if (p.p.valid && p.footprint_m > x0) { x.push_back(p.footprint_m); e.push_back(p.p.height_m - p.road_m); }
  if (valid) *valid = static_cast<int>(e.size());
  return detrended_rms(x, e);
}

TEST(KalmanEstimator, FollowsTheBodyOverAKnownRoad) {
  // A 10 mm (peak to peak) sine road of 5 m wavelength at 15 m/s drives the body at 3 Hz, between
  // its body and wheel modes; with exact sensors the filter's body and road are the plant's.
  // One laser: the process model and the inertial measurements alone (the second laser's road
  // measurement is not yet consistent on such a road: docs/kalman.md).
  SystemConfig c = kalman_config();
  c.lasers.pop_back();
  const auto d = test::drive(c, test::sine_road(0.005, 5.0, 10.0), 15.0, 8.0);
  Estimator est(c);
  const auto pts = run_in_order(&est, d);
  std::vector<double> x, heave, pitch, body_heave, body_pitch;
  for (const Point& p : pts)
    if (p.p.valid && p.footprint_m > 15.0) {
      x.push_back(p.footprint_m);
      heave.push_back(p.p.body_heave_m - p.heave_m);
      pitch.push_back(p.p.body_pitch_rad - p.pitch_rad);
      body_heave.push_back(p.heave_m);
      body_pitch.push_back(p.pitch_rad);
    }
  ASSERT_GT(heave.size(), 1000u);
  std::printf("body heave %.3f mm, pitch %.3f mrad; errors %.4f mm, %.4f mrad, height %.4f mm\n",
              detrended_rms(x, body_heave) * 1e3, detrended_rms(x, body_pitch) * 1e3, detrended_rms(x, heave) * 1e3,
              rms(pitch) * 1e3, height_error_rms(pts, 15.0) * 1e3);
  EXPECT_LT(detrended_rms(x, heave), 0.05 * detrended_rms(x, body_heave));
  EXPECT_LT(rms(pitch), 0.05 * detrended_rms(x, body_pitch));
  EXPECT_LT(height_error_rms(pts, 15.0), 0.1e-3);
}

TEST(KalmanEstimator, LearnsConstantOffsets) {
  // Offsets within the config's priors: the IMU's z accelerometer +0.04 m/s^2, its x
  // accelerometer +0.03 m/s^2 and the gyro +2 mrad/s. On a flat road at 20 m/s they are learnt:
  // the z offset against the corners and the suspension model, the gyro's from the suspension
  // model and the lasers, the x offset from the GPS.
  const SystemConfig c = kalman_config();
  test::Offsets off;
  off.accel_z_mps2 = 0.04;
  off.accel_x_mps2 = 0.03;
  off.gyro_radps = 0.002;
  const auto d = test::drive(c, test::flat_road(), 20.0, 30.0, off);
  Estimator est(c);
  const auto pts = run_in_order(&est, d);
  const HalfCarFilter::Vec& x = est.kalman()->filter().x();
  EXPECT_NEAR(x(HalfCarFilter::kBz), 0.04, 0.002);
  EXPECT_NEAR(est.gyro_bias_radps(), 0.002, 0.05e-3);
  // The x offset is known up to g times the tilt of the road the filter believes in (see
  // detrended_rms): the offset minus g theta is the accelerometer's.
  double ax = 0.0;
  ASSERT_TRUE(est.accel_x_offset_mps2(&ax));
  EXPECT_NEAR(ax - kGravityMps2 * x(HalfCarFilter::kTheta), 0.03, 0.005);
}

TEST(KalmanEstimator, StartingInMotionTheRoadBeforeTheMapKicksNothing) {
  // At 60 km/h from the first sample, with an x accelerometer offset of 0.1 m/s^2 (twice its
  // prior's sigma) that the filter first reads as an acceleration: its pitch moment pitches the
  // model by about a milliradian, so the lasers' first road is off by a millimetre or two. The
  // wheels roll onto that map from the road under them at the start, which is where the heights
  // count from and which no laser saw. Taken as known exactly, that road stepped into the map's
  // under each wheel: the wheel accelerometers' innovations were 20-30 sigmas (outliers, so
  // the filter crossed the step open loop), and it wound up the gyro's offset. The road there
  // is unknown to within the map's own error: on this exact drive no inertial innovation is an
  // outlier, and the pitch stays within the tilt the x offset allows (a tilted world is a null
  // mode against it: detrended_rms).
  const SystemConfig c = kalman_config();
  test::Offsets off;
  off.accel_x_mps2 = 0.1;
  off.gyro_radps = -0.0008;
  const auto d = test::drive(c, test::flat_road(), 16.7, 15.0, off);
  Estimator est(c);
  double worst_innovation = 0.0;  // in predicted sigmas
  ProfilePoint p;
  int valid = 0;
  double worst_pitch = 0.0;
  for (size_t k = 0; k < d.size(); ++k) {
    est.add_imu(d[k].imu);
    est.add_corner_accel(d[k].corner);
    if (d[k].gps) est.add_speed(d[k].speed);
    for (const LaserSample& l : d[k].lasers) est.add_laser(l);
    const HalfCarFilter& f = est.kalman()->filter();
    for (size_t i = 0; i < f.innovations().size(); ++i)
      if (f.innovation_sigmas()[i] > 0.0)
        worst_innovation = std::max(worst_innovation, std::abs(f.innovations()[i]) / f.innovation_sigmas()[i]);
    while (est.next_point(&p))
      if (p.valid) {
        ++valid;
        const auto it = std::lower_bound(d.begin(), d.end(), p.utime,
                                         [](const test::DriveSample& s, int64_t t) { return s.imu.utime < t; });
        if (it != d.end()) worst_pitch = std::max(worst_pitch, std::abs(p.body_pitch_rad - it->pitch_rad));
      }
  }
  ASSERT_GT(valid, 5000);
  std::printf("worst innovation %.1f sigma, worst pitch error %.2f mrad (the x offset allows %.2f)\n",
              worst_innovation, worst_pitch * 1e3, off.accel_x_mps2 / kGravityMps2 * 1e3);
  EXPECT_LT(worst_innovation, est.kalman()->filter().gate_sigma());
  EXPECT_LT(worst_pitch, off.accel_x_mps2 / kGravityMps2);
}

TEST(KalmanEstimator, LearnsThePitchMomentOfACarHeavierOnItsNose) {
  // The plant's CG is 10 % higher than the config's: braking at 3 m/s^2 from 15 m/s pitches it
  // 10 % more than the filter's model (1.6 mrad more nose-down, on a flat road with exact
  // sensors). The pitch moment's relative error k is learnt while braking (truth: 0.1), and
  // with it the pitch; at a steady speed it is held (its Jacobian is then the offsets' errors).
  const SystemConfig c = kalman_config();
  SystemConfig plant = c;
  plant.vehicle.cg_height_m *= 1.1;
  test::Braking brake;
  brake.from_s = 3.0;
  brake.decel_mps2 = 3.0;
  const auto d = test::drive(plant, test::flat_road(), 15.0, 7.0, {}, 0.0, 1, brake);
  Estimator est(c);
  const auto pts = run_in_order(&est, d);
  const HalfCarFilter& f = est.kalman()->filter();
  double worst = 0.0, extra = 0.0;
  int n = 0;
  for (const Point& p : pts)
    if (p.p.valid && p.p.utime > d.front().imu.utime + 4'000'000) {
      ++n;
      worst = std::max(worst, std::abs(p.p.body_pitch_rad - p.pitch_rad));
      extra = std::max(extra, std::abs(p.pitch_rad) * 0.1 / 1.1);
    }
  ASSERT_GT(n, 200);
  std::printf("k %.4f +- %.4f; worst pitch error while braking %.3f mrad (the model's error %.2f)\n",
              f.x()(HalfCarFilter::kKm), f.sigma(HalfCarFilter::kKm), worst * 1e3, extra * 1e3);
  EXPECT_NEAR(f.x()(HalfCarFilter::kKm), 0.1, 0.01);
  EXPECT_LT(worst, 0.1 * extra);
}

TEST(KalmanEstimator, HoldsThePitchMomentAtASteadySpeed) {
  // At a steady speed the moment's error is not excited: k keeps its prior.
  const SystemConfig c = kalman_config();
  test::Offsets off;
  off.accel_x_mps2 = 0.03;
  off.gyro_radps = 0.001;
  const auto d = test::drive(c, test::flat_road(), 15.0, 10.0, off);
  Estimator est(c);
  run_in_order(&est, d);
  const HalfCarFilter& f = est.kalman()->filter();
  EXPECT_EQ(f.x()(HalfCarFilter::kKm), 0.0);
  EXPECT_NEAR(f.sigma(HalfCarFilter::kKm), c.vehicle.cg_height_sigma_m / c.vehicle.cg_height_m, 1e-12);
}

TEST(HalfCarFilter, ATiltedBeamOnAFlatRoadReadsZeroAtAnyPitch) {
  // The second laser's road measurement: on a flat map, with the body at its true heave and
  // pitch, the laser's reading is what the map says, whatever the pitch: no correction.
  const SystemConfig c = kalman_config();
  const LaserMount m = LaserMount::from_params(c.lasers[1], c.vehicle);
  for (double pitch : {-0.03, 0.0, 0.02}) {
    HalfCarFilter f(c);
    HalfCarFilter::Vec x = f.x();
    x(HalfCarFilter::kZ) = 0.004;
    x(HalfCarFilter::kTheta) = pitch;
    f.set(x, f.P());
    const double mount_z = c.vehicle.cg_height_m + 0.004 - m.ahead_of_cg_m * std::sin(pitch) + m.above_cg_m * std::cos(pitch);
    const double d = mount_z / std::cos(m.beam_angle_rad - pitch);
    ASSERT_TRUE(f.update_road(m, d, 0.0, 0.0, 1e-8));
    EXPECT_NEAR(f.x()(HalfCarFilter::kZ), 0.004, 1e-12) << "pitch " << pitch;
    EXPECT_NEAR(f.x()(HalfCarFilter::kTheta), pitch, 1e-12) << "pitch " << pitch;
  }
}

// The road map under the wheels (the preview's heights from x0_m to x1_m) when the front axle is
// at x_m: the drive fed in order (the GPS 0.1 s late), stopped there.
std::vector<double> map_when_axle_at(const SystemConfig& c, const std::vector<test::DriveSample>& d, double x_m,
                                     double x0_m, double x1_m) {
  Estimator est(c);
  ProfilePoint unused;
  const size_t gps_delay = static_cast<size_t>(std::llround(0.1 * c.sensors.rate_hz));
  for (size_t k = 0; k < d.size(); ++k) {
    est.add_imu(d[k].imu);
    est.add_corner_accel(d[k].corner);
    if (k >= gps_delay && d[k - gps_delay].gps) est.add_speed(d[k - gps_delay].speed);
    for (const LaserSample& l : d[k].lasers) est.add_laser(l);
    while (est.next_point(&unused)) {}
    const Preview& p = est.preview();
    if (p.front_axle_distance_m < x_m) continue;
    std::vector<double> h;
    for (size_t i = 0; i < p.height_m.size(); ++i) {
      const double x = p.front_axle_distance_m + static_cast<double>(i) * p.spacing_m;
      if (x >= x0_m && x <= x1_m) h.push_back(p.valid[i] ? p.height_m[i] : NAN);
    }
    return h;
  }
  return {};
}

TEST(KalmanEstimator, AOneSampleLaserSpikeDoesNotDriveTheModel) {
  // A 30 mm spike in one sample of either laser (a wet spot, a reflection). The other laser does
  // not see it, and a tyre would envelop anything that short: it is taken out of the road map
  // before the wheels get there, so the map under the front wheel is the map without it. Every
  // other point moves by less than 1 % of the spike (before the rear laser has passed it, the
  // spike is in the map its measurements are held against).
  const SystemConfig c = kalman_config();
  const auto clean = test::drive(c, test::sine_road(0.004, 2.0, 3.0), 12.0, 5.0, {}, 0.02);
  const size_t k = 600;  // 3 s in
  for (size_t laser : {size_t{0}, size_t{1}}) {
    for (double spike_m : {-0.03, 0.03}) {
      auto spiked = clean;
      spiked[k].lasers[laser].distance_m += spike_m;
      const double x = clean[k].laser_footprint_m[laser];
      // The map where the spike was, with the front wheel 5 cm before it.
      const auto ma = map_when_axle_at(c, clean, x - 0.05, x - 0.1, x + 0.1);
      const auto mb = map_when_axle_at(c, spiked, x - 0.05, x - 0.1, x + 0.1);
      ASSERT_EQ(ma.size(), mb.size());
      ASSERT_GT(ma.size(), 10u);
      double map_worst = 0.0;
      for (size_t i = 0; i < ma.size(); ++i) map_worst = std::max(map_worst, std::abs(mb[i] - ma[i]));
      EXPECT_LT(map_worst, 0.05e-3) << "laser " << laser + 1 << ", spike " << spike_m * 1e3 << " mm";
      Estimator a(c), b(c);
      const auto pa = run_in_order(&a, clean), pb = run_in_order(&b, spiked);
      ASSERT_EQ(pa.size(), pb.size());
      double worst = 0.0;
      for (size_t i = 0; i < pa.size(); ++i) {
        if (pa[i].p.utime == clean[k].imu.utime && static_cast<size_t>(pa[i].p.laser_index) == laser) continue;
        worst = std::max(worst, std::abs(pb[i].p.height_m - pa[i].p.height_m));
      }
      EXPECT_LT(worst, 0.01 * std::abs(spike_m)) << "laser " << laser + 1 << ", spike " << spike_m * 1e3 << " mm";
    }
  }
}

TEST(KalmanEstimator, AGpsSampleOneSecondLateIsStillFused) {
  // GPS 1 s late although the config says 0.1 s: every sample is fused at its own instant, so
  // the points are valid once the first one comes, and the speed is the GPS's.
  const SystemConfig c = kalman_config();
  const auto d = test::drive(c, test::flat_road(), 10.0, 6.0, {}, 0.05);
  Estimator est(c);
  const auto pts = run(&est, d, 1.0, [](int) { return int64_t{0}; });
  // Until the x offset is learnt, a speed carried over 1 s with it is not known to the config's
  // max_speed_sigma_mps (the points say so); a few GPS samples later it is.
  int after = 0, valid = 0;
  for (const Point& p : pts)
    if (p.p.utime > d.front().imu.utime + 3'500'000) {
      ++after;
      valid += p.p.valid;
    }
  ASSERT_GT(after, 800);
  EXPECT_GE(valid, after * 98 / 100);
  EXPECT_NEAR(est.preview().speed_mps, 10.0, 0.1);
}

TEST(KalmanEstimator, ChannelsWithTheirOwnLatencyLoseNoSample) {
  // Each channel's messages delayed by an exponential latency of mean 20 ms (at most 150 ms),
  // each channel keeping its order: at least 98 % of the points valid in order are valid, and
  // the profile is as good.
  const SystemConfig c = kalman_config();
  const auto d = test::drive(c, test::sine_road(0.005, 5.0, 10.0), 15.0, 8.0);
  Estimator in_order(c), delayed(c);
  int valid_in_order = 0, valid_delayed = 0;
  const double rms_in_order = height_error_rms(run_in_order(&in_order, d), 15.0, &valid_in_order);
  std::mt19937 rng(7);
  std::exponential_distribution<double> lat(1.0 / 0.020);
  const auto pts = run(&delayed, d, 0.1, [&](int) {
    return static_cast<int64_t>(std::min(0.150, lat(rng)) * 1e6);
  });
  const double rms_delayed = height_error_rms(pts, 15.0, &valid_delayed);
  EXPECT_EQ(pts.size(), 2 * d.size());  // a point for every laser sample, the last ones too
  EXPECT_GE(valid_delayed, valid_in_order * 98 / 100);
  EXPECT_LT(rms_delayed, 1.2 * rms_in_order + 0.01e-3);
}

}  // namespace
}  // namespace roadprofile

namespace roadprofile {
namespace {

TEST(Estimator, AnImuPitchedOnItsMountIsTurnedIntoTheBodysAxesByTheConfig) {
  // The IMU's case pitched 2 deg nose down on its mount: its x axis reads f_x cos m - f_z sin m
  // and its z axis f_x sin m + f_z cos m. With sensors.imu_pitch_deg saying so, every mode sees
  // the body's axes: the same points as a level IMU, to rounding, through a braking (where the
  // x axis would take g sin m and the z axis a_x sin m).
  for (EstimatorMode mode : {EstimatorMode::kKalman, EstimatorMode::kComplementary}) {
    SystemConfig level = kalman_config();
    level.estimator.mode = mode;
    const auto d = test::drive(level, test::sine_road(0.005, 5.0, 10.0), 12.0, 8.0, {}, 0.02, 1, test::Braking{4.0, 3.0});
    const double m = 2.0 * M_PI / 180.0;
    auto pitched = d;
    for (test::DriveSample& k : pitched) {
      const double fx = k.imu.accel_mps2[0], fz = k.imu.accel_mps2[2];
      k.imu.accel_mps2[0] = fx * std::cos(m) - fz * std::sin(m);
      k.imu.accel_mps2[2] = fx * std::sin(m) + fz * std::cos(m);
    }
    SystemConfig told = level;
    told.sensors.imu_pitch_deg = 2.0;
    // In time order, each mode's points.
    auto points = [](const SystemConfig& cfg, const std::vector<test::DriveSample>& drive) {
      Estimator est(cfg);
      std::vector<ProfilePoint> out;
      ProfilePoint p;
      for (const test::DriveSample& k : drive) {
        est.add_imu(k.imu);
        est.add_corner_accel(k.corner);
        if (k.gps) est.add_speed(k.speed);
        for (const LaserSample& l : k.lasers)
          est.add_laser(l);
        while (est.next_point(&p)) out.push_back(p);
      }
      est.flush();
      while (est.next_point(&p)) out.push_back(p);
      return out;
    };
    const auto pa = points(level, d), pb = points(told, pitched), pc = points(level, pitched);
    ASSERT_EQ(pa.size(), pb.size());
    ASSERT_GT(pa.size(), 2000u);
    double worst = 0.0, worst_untold = 0.0;
    for (size_t i = 0; i < pa.size(); ++i) {
      ASSERT_EQ(pa[i].valid, pb[i].valid);
      if (!pa[i].valid) continue;
      worst = std::max(worst, std::abs(pb[i].height_m - pa[i].height_m));
      if (i < pc.size() && pc[i].valid) worst_untold = std::max(worst_untold, std::abs(pc[i].height_m - pa[i].height_m));
    }
    EXPECT_LT(worst, 1e-9) << to_string(mode);
    // Not told, the pitched IMU moves the profile: the test can fail.
    EXPECT_GT(worst_untold, 1e-4) << to_string(mode);
  }
}

TEST(KalmanEstimator, DistanceGoesOnAcrossAForwardClockJump) {
  // Every channel's clock jumps 1 h forward in mid-drive (the sensors' clock was reset, the
  // car drove on): the distance goes on from where it was, not 50 km on, and the points are
  // valid again within 2 s of the jump.
  const SystemConfig c = kalman_config();
  auto d = test::drive(c, test::flat_road(), 14.0, 12.0, {}, 0.05);
  const int64_t jump = int64_t{3600} * 1'000'000;
  const int64_t at = d.front().imu.utime + 6'000'000;
  for (test::DriveSample& s : d) {
    if (s.imu.utime < at) continue;
    s.imu.utime += jump;
    s.corner.utime += jump;
    s.speed.utime += jump;
    for (LaserSample& l : s.lasers) l.utime += jump;
  }
  Estimator est(c);
  const auto pts = run_in_order(&est, d);
  // The position error (estimated minus true footprint) of the last valid point before the jump
  // and of the first after it.
  double before = NAN, after = NAN;
  int late = 0, late_valid = 0;
  for (const Point& p : pts) {
    if (!p.p.valid || p.p.laser_index != 0) continue;
    if (p.p.utime < at) before = p.p.distance_m - p.footprint_m;
    else if (std::isnan(after)) after = p.p.distance_m - p.footprint_m;
  }
  for (const Point& p : pts)
    if (p.p.utime > at + jump + 2'000'000) { ++late; late_valid += p.p.valid; }
  ASSERT_FALSE(std::isnan(before));
  ASSERT_FALSE(std::isnan(after));
  std::printf("position error before the jump %.3f m, after %.3f m\n", before, after);
  // The distance the car drove is the distance counted (within the gap's 5 ms of travel and
  // the drift the speed's error leaves).
  EXPECT_NEAR(after, before, 0.3);
  EXPECT_GT(late, 1000);
  EXPECT_GE(late_valid, late * 98 / 100);
}

}  // namespace
}  // namespace roadprofile
