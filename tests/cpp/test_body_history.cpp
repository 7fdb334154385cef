// The body-state history: interpolation between stored states, and extrapolation ahead of the
// newest one (a laser sample that arrives before the IMU sample of its instant).
#include <gtest/gtest.h>

#include "core/body_history.hpp"

using namespace roadprofile;

namespace {
// Heave and pitch on parabolas of time (a constant acceleration), sampled every 5 ms.
BodyHistory parabola(int64_t from_us, int n, int64_t step_us = 5000) {
  BodyHistory h(16);
  for (int k = 0; k < n; ++k) {
    BodyState s;
    s.utime = from_us + k * step_us;
    const double t = s.utime * 1e-6;
    s.heave_m = 0.5 * 3.0 * t * t;   // 3 m/s^2
    s.pitch_rad = 0.5 * 0.2 * t * t;  // 0.2 rad/s^2
    s.distance_m = 10.0 * t;
    s.valid = true;
    h.push(s);
  }
  return h;
}
}  // namespace

TEST(BodyHistory, InterpolatesLinearlyBetweenStates) {
  const BodyHistory h = parabola(0, 4);
  BodyState s;
  ASSERT_TRUE(h.interpolate(7500, 10000, &s));
  EXPECT_DOUBLE_EQ(s.distance_m, 0.075);
  EXPECT_DOUBLE_EQ(s.heave_m, 0.5 * (1.5 * 0.005 * 0.005 + 1.5 * 0.010 * 0.010));
}

TEST(BodyHistory, ExtrapolatesAConstantAccelerationExactly) {
  // GIVEN: a body accelerating at 3 m/s^2 (heave) and 0.2 rad/s^2 (pitch), states up to 15 ms
  const BodyHistory h = parabola(0, 4);
  BodyState s;
  for (int64_t ahead : {2500, 5000, 10000}) {
    ASSERT_TRUE(h.interpolate(15000 + ahead, 10000, &s));
    const double t = (15000 + ahead) * 1e-6;
    // THEN: ahead of the newest state by up to two periods the parabola is exact (a straight
    // line through the newest two would be off by a/2 (t - t1)(t - t2): 28 um at 2.5 ms ahead)
    EXPECT_NEAR(s.heave_m, 1.5 * t * t, 1e-12) << ahead;
    EXPECT_NEAR(s.pitch_rad, 0.1 * t * t, 1e-12) << ahead;
    EXPECT_NEAR(s.distance_m, 10.0 * t, 1e-12) << ahead;
  }
  EXPECT_FALSE(h.interpolate(15000 + 10001, 10000, &s)) << "beyond the allowed extrapolation";
}

TEST(BodyHistory, DoesNotFitAParabolaAcrossAGap) {
  // GIVEN: a state, a 100 ms gap, then two states 5 ms apart
  BodyHistory h(16);
  for (int64_t u : {0, 100000, 105000}) {
    BodyState s;
    s.utime = u;
    s.heave_m = u == 0 ? 1.0 : 0.0;  // the old state is far off: a parabola through it would swing
    h.push(s);
  }
  BodyState s;
  ASSERT_TRUE(h.interpolate(110000, 10000, &s));
  EXPECT_DOUBLE_EQ(s.heave_m, 0.0) << "the line through the two newest states";
}
