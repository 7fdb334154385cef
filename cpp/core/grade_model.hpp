// Speed on a grade that the pitch filters cannot tell from their flat-road reference (a long hill).
//
// Why: the speed filter's x accelerometer needs the body's pitch against gravity. The speed's
// pitch filter pulls the gyro's pitch towards the level (braking) reference at 1/3 rad/s. That is
// right on a flat road, where it keeps the gyro's angle random walk and bias error out of the
// speed. It is wrong on a grade that changes over tens of seconds: the bench's long hill (20 m
// over 1500 m) reaches 42 mrad, 0.4 m/s^2 of gravity that the speed filter's offset learns only
// slowly. A second pitch filter, with a 0.03 rad/s reference (body_motion.hpp), follows such a
// grade, at the flat road's expense.
//
// Which pitch is right is for the GPS to say. Two speed filters (SpeedEstimator, the narrow
// offset prior) run side by side, one per pitch, and the grade model's weight w is its posterior
// probability from their GPS likelihoods. There is no switching prior: without evidence (the two
// pitches agree) w stays where it is, between kMinWeight and 1 - kMinWeight so that either model
// can win back. (A switching prior would let w drift towards 0.5 on a flat road, where the two
// pitches agree and nothing pulls it back.) The distance moves by the main
// filter's step (SpeedMixture, with its two-component prior) plus w times the grade model's step
// minus the level model's, so that where w is small it is the main filter's.
#pragma once

#include <cstdint>

#include "core/speed_estimator.hpp"

namespace roadprofile {

class GradeModelSelector {
 public:
  static constexpr double kMinWeight = 0.01;

  GradeModelSelector(const SpeedNoise& noise, double min_speed_mps, double history_s);

  // One inertial step: the x acceleration through the level pitch and through the grade pitch,
  // and the main filter's distance after the same step.
  void propagate(int64_t utime, double accel_level_mps2, double accel_grade_mps2, double main_distance_m);
  // A GPS sample (as the main filter's add_gps): both models' likelihoods update the weight.
  void add_gps(int64_t utime, double speed_mps);

  // After an inertial gap the pitch filters start again from their reference: what the GPS said of
  // the two models before is void.
  void forget_evidence() { w_ = kMinWeight; }

  double distance_m() const { return s_; }
  double grade_weight() const { return w_; }

 private:
  SpeedEstimator level_, grade_;
  double w_ = kMinWeight;
  double s_ = 0.0, last_main_m_ = 0.0, last_level_m_ = 0.0, last_grade_m_ = 0.0;
  bool started_ = false;
};

}  // namespace roadprofile
