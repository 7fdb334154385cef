// The complementary body-motion block: which reference each of its pitch estimates takes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/body_motion.hpp"

using namespace roadprofile;

namespace {
constexpr double kDt = 0.005;

InertialInput level_body(double speed_mps) {
  InertialInput in;
  in.dt_s = kDt;
  in.accel_z_mps2 = in.accel_z_imu_mps2 = kGravityMps2;
  in.speed_mps = speed_mps;
  in.road_front_known = in.road_rear_known = true;
  return in;
}
}  // namespace

TEST(ComplementaryBodyMotion, TheSpeedPitchIgnoresTheRoadModelsPitchButTheOthersTakeIt) {
  // GIVEN: a body the gyro sees level, and a 50 mm x 0.35 m bump in the road under the wheels
  // at 10 km/h (front, then rear one wheelbase later): the road model pitches.
  const EstimatorParams p;
  const VehicleParams v;
  ComplementaryBodyMotion body(p, v, kDt);
  const double speed = 10 / 3.6;
  double max_low = 0.0, max_speed = 0.0;
  for (int k = 0; k < static_cast<int>(20.0 / kDt); ++k) {
    const double x = k * kDt * speed;
    auto bump = [](double xb) { return (xb > 15.0 && xb < 15.35) ? 0.025 * (1 - std::cos(2 * M_PI * (xb - 15.0) / 0.35)) : 0.0; };
    InertialInput in = level_body(speed);
    in.road_front_m = bump(x);
    in.road_rear_m = bump(x - v.wheelbase_m);
    const BodyMotion m = body.step(in);
    max_low = std::max(max_low, std::abs(m.low_freq_pitch_rad));
    max_speed = std::max(max_speed, std::abs(m.speed_pitch_rad));
  }
  // THEN: the gravity projection of the vertical accelerometer follows the model a little (its
  // low-pass), the speed's projection not at all.
  EXPECT_GT(max_low, 1e-5);
  EXPECT_LT(max_speed, 1e-12);
}

TEST(ComplementaryBodyMotion, EveryPitchTakesTheSteadyPitchOfBraking) {
  // GIVEN: 3 m/s^2 of steady braking for 30 s, and a gyro that saw the body settle long ago
  // (zero rate): each estimate must end at the model's static braking pitch.
  const EstimatorParams p;
  const VehicleParams v;
  ComplementaryBodyMotion body(p, v, kDt);
  BodyMotion m;
  for (int k = 0; k < static_cast<int>(30.0 / kDt); ++k) {
    InertialInput in = level_body(10.0);
    in.long_accel_mps2 = -3.0;
    m = body.step(in);
  }
  const double stat = body.model_pitch_rad();
  ASSERT_GT(std::abs(stat), 1e-3) << "3 m/s^2 pitches the Table 1 car by milliradians";
  EXPECT_NEAR(m.speed_pitch_rad, stat, 0.02 * std::abs(stat));
  EXPECT_NEAR(m.low_freq_pitch_rad, stat, 0.02 * std::abs(stat));
  EXPECT_NEAR(m.pitch_rad, stat, 0.02 * std::abs(stat));
}

namespace {
// Body motion at 30 km/h over 100 m of flat road (the gyro bias is learnt) and then a
// raised-cosine hill of `height` over `length`, for `seconds`: the body pitches with the grade,
// the gyro sees it exactly, and the braking reference knows nothing of it. on_step(m, theta)
// with the true pitch (nose down positive: a rising road is negative).
template <class OnStep>
void drive_over_hill(double height, double length, double seconds, OnStep on_step) {
  const EstimatorParams p;
  const VehicleParams v;
  ComplementaryBodyMotion body(p, v, kDt);
  const double speed = 30 / 3.6, start = 100.0;
  auto grade = [&](double x) {
    return (x > start && x < start + length) ? M_PI * height / length * std::sin(2 * M_PI * (x - start) / length) : 0.0;
  };
  double theta_prev = 0.0;
  for (int k = 0; k < static_cast<int>(seconds / kDt); ++k) {
    const double theta = -std::atan(grade(k * kDt * speed));
    InertialInput in = level_body(speed);
    in.pitch_rate_radps = (theta - theta_prev) / kDt;
    theta_prev = theta;
    on_step(body.step(in), theta);
  }
}
}  // namespace

TEST(ComplementaryBodyMotion, TheSpeedAndProfilePitchFollowTheGyroUpAHillTheReferenceCannotSee) {
  // GIVEN: a 2 m x 100 m hill (grade up to 63 mrad)
  double worst = 0.0, worst_profile = 0.0, peak = 0.0;
  drive_over_hill(2.0, 100.0, 30.0, [&](const BodyMotion& m, double theta) {
    worst = std::max(worst, std::abs(m.speed_pitch_rad - theta));
    worst_profile = std::max(worst_profile, std::abs(m.pitch_rad - theta));
    peak = std::max(peak, std::abs(theta));
  });
  // THEN: the speed's pitch (which projects gravity out of the x accelerometer: 1 mrad is
  // 0.01 m/s^2 of false acceleration) stays within 2 mrad of the true pitch over the hill, and
  // so does the profile's (its lever arm of 2 m: 4 mm).
  ASSERT_GT(peak, 0.06);
  EXPECT_LT(worst, 0.002);
  EXPECT_LT(worst_profile, 0.002);
}

TEST(ComplementaryBodyMotion, TheGradeModelsPitchFollowsALongHillThatTheSpeedsPitchTakesForLevel) {
  // GIVEN: the bench's long hill, 20 m over 1500 m (grade up to 42 mrad, changing at most
  // 1.5 mrad/s), up to and over its top
  double worst_grade_model = 0.0, worst_speed = 0.0;
  drive_over_hill(20.0, 1500.0, 100.0, [&](const BodyMotion& m, double theta) {
    worst_grade_model = std::max(worst_grade_model, std::abs(m.grade_speed_pitch_rad - theta));
    worst_speed = std::max(worst_speed, std::abs(m.speed_pitch_rad - theta));
  });
  // THEN: the speed's pitch takes most of the grade for level (the flat-road filter's reference
  // wins over a grade this slow), the grade model's follows it to a few mrad (grade_model.hpp)
  EXPECT_GT(worst_speed, 0.03);
  EXPECT_LT(worst_grade_model, 0.005);
}
