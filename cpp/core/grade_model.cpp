#include "core/grade_model.hpp"

#include <algorithm>
#include <cmath>

namespace roadprofile {

GradeModelSelector::GradeModelSelector(const SpeedNoise& noise, double min_speed_mps, double history_s)
    : level_(true, noise, min_speed_mps, history_s), grade_(true, noise, min_speed_mps, history_s) {}

void GradeModelSelector::propagate(int64_t utime, double accel_level, double accel_grade, double main_distance_m) {
  level_.propagate(utime, accel_level);
  grade_.propagate(utime, accel_grade);
  if (!started_) {
    s_ = last_main_m_ = main_distance_m;
    started_ = true;
  } else {
    const double grade_step = (grade_.distance_m() - last_grade_m_) - (level_.distance_m() - last_level_m_);
    // (A side filter that has lost its numbers must not take the distance with it.)
    s_ += (main_distance_m - last_main_m_) + (std::isfinite(grade_step) ? w_ * grade_step : 0.0);
  }
  last_main_m_ = main_distance_m;
  last_level_m_ = level_.distance_m();
  last_grade_m_ = grade_.distance_m();
}

void GradeModelSelector::add_gps(int64_t utime, double speed_mps) {
  const bool level_used = level_.add_gps(utime, speed_mps), grade_used = grade_.add_gps(utime, speed_mps);
  // The first sample initialises both filters and carries no likelihood (0).
  if (!level_used || !grade_used || level_.last_log_likelihood() == 0.0 || grade_.last_log_likelihood() == 0.0) return;
  // Bayes on the odds; the log-likelihood ratio clamped so that one wild sample cannot overflow.
  // A sample both models find impossible (after an inertial gap both likelihoods can be -inf)
  // says nothing.
  const double ratio = grade_.last_log_likelihood() - level_.last_log_likelihood();
  if (!std::isfinite(ratio)) return;
  const double log_ratio = std::clamp(ratio, -30.0, 30.0);
  const double odds = w_ / (1.0 - w_) * std::exp(log_ratio);
  w_ = std::clamp(odds / (1.0 + odds), kMinWeight, 1.0 - kMinWeight);
}

}  // namespace roadprofile
