// The grade model's choice between two speed pitches by their GPS likelihoods, on constant-speed
// drives whose x accelerometer is exact through one pitch and wrong by g times a slow grade
// through the other.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "core/grade_model.hpp"
#include "core/speed_mixture.hpp"

using namespace roadprofile;

namespace {
const SpeedNoise kNoise{0.05, 0.005, 0.05, 0.001};

struct Drive {
  double worst_error_m = 0.0;  // the selector's distance against the truth, over the drive
  double worst_main_error_m = 0.0;  // the main filter's alone
  double weight_at_end = 0.0;
};

// 200 s at 10 m/s, 5 Hz GPS (sigma 0.05 m/s, 0.1 s late). level_error(t) and grade_error(t): each
// pitch's error times g, in the x acceleration through it. The main filter gets the level one.
Drive drive(double (*level_error)(double), double (*grade_error)(double)) {
  SpeedMixture main(true, kNoise, 0.5, 1.0);
  GradeModelSelector selector(kNoise, 0.5, 1.0);
  std::mt19937 rng(7);
  std::normal_distribution<double> gps_noise(0.0, 0.05);
  const double v = 10.0;
  const int64_t t0 = 1'000'000;
  Drive d;
  std::vector<std::pair<int64_t, double>> in_flight;
  double offset_selector_m = 0.0, offset_main_m = 0.0;
  for (int k = 0; k <= 200 * 200; ++k) {
    const double t = k * 0.005;
    const int64_t u = t0 + k * 5000;
    main.propagate(u, level_error(t));
    selector.propagate(u, level_error(t), grade_error(t), main.distance_m());
    if (k % 40 == 0) in_flight.push_back({u, v + gps_noise(rng)});
    while (!in_flight.empty() && in_flight.front().first + 100000 <= u) {
      main.add_gps(in_flight.front().first, in_flight.front().second);
      selector.add_gps(in_flight.front().first, in_flight.front().second);
      in_flight.erase(in_flight.begin());
    }
    // Against the truth from the first second on (the start's own error is not under test).
    if (k == 200) {
      offset_selector_m = selector.distance_m() - v * t;
      offset_main_m = main.distance_m() - v * t;
    } else if (k > 200) {
      d.worst_error_m = std::max(d.worst_error_m, std::abs(selector.distance_m() - v * t - offset_selector_m));
      d.worst_main_error_m = std::max(d.worst_main_error_m, std::abs(main.distance_m() - v * t - offset_main_m));
    }
  }
  d.weight_at_end = selector.grade_weight();
  return d;
}

// A long hill's grade from 20 s on (raised cosine, 42 mrad at its steepest, over 150 s) times g.
double hill(double t) {
  const double x = t - 20.0;
  return (x > 0 && x < 150.0) ? 9.80665 * 0.042 * std::sin(M_PI * x / 150.0) : 0.0;
}
double exact(double) { return 0.0; }
// A pitch error of 3 mrad at 0.05 Hz (a flat road's reference disagreement the slow filter keeps).
double slow_wobble(double t) { return 9.80665 * 0.003 * std::sin(2 * M_PI * 0.05 * t); }
}  // namespace

TEST(GradeModelSelector, OnALongHillTakesTheGradePitchAndHoldsTheDistance) {
  // GIVEN: the level pitch takes the hill for level (g times its grade in the acceleration);
  // the grade pitch is right
  const Drive d = drive(hill, exact);
  // THEN: the distance keeps far closer to the truth than the main filter's alone, which learns
  // the grade as offset only slowly (1.6 m off over the drive), and the grade model has the weight
  EXPECT_GT(d.worst_main_error_m, 1.0);
  EXPECT_LT(d.worst_error_m, 0.3 * d.worst_main_error_m);
  EXPECT_GT(d.weight_at_end, 0.9);
}

TEST(GradeModelSelector, OnAFlatRoadKeepsTheMainFiltersDistance) {
  // GIVEN: the level pitch is right; the grade pitch wobbles 3 mrad slowly
  const Drive d = drive(exact, slow_wobble);
  // THEN: the weight stays at its floor and the distance is the main filter's to a centimetre
  EXPECT_LT(d.weight_at_end, 0.05);
  EXPECT_LT(std::abs(d.worst_error_m - d.worst_main_error_m), 0.01);
}
