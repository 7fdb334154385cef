#include "core/pitch_filters.hpp"

#include <algorithm>
#include <cmath>

namespace roadprofile {

double PiPitchFilter::step(double q_prev, double q, double ref, double w_state, double w_bias,
                           double dt) {
  const double k1 = 2.0 * 0.7 * w_state, k2 = w_bias * w_bias;
  const double e = ref - pitch_;
  bias_ -= k2 * e * dt;
  // Trapezoidal integration of the rate: no half-sample lag at the body modes.
  pitch_ += (0.5 * (q_prev + q) - bias_ + k1 * e) * dt;
  return pitch_;
}

double PiPitchFilter::step_robust(double q_prev, double q, double ref, double w_state, double w_bias,
                                  double trust, double bias_rate_limit, double dt) {
  const double e = ref - pitch_;
  const double weight = std::clamp(2.0 - std::abs(e) / trust, 0.0, 1.0);
  const double k1 = 2.0 * 0.7 * w_state, k2 = w_bias * w_bias;
  bias_ -= std::clamp(k2 * e * weight, -bias_rate_limit, bias_rate_limit) * dt;
  pitch_ += (0.5 * (q_prev + q) - bias_ + k1 * e * weight) * dt;
  return pitch_;
}

double ThirdOrderPitchFilter::step(double q_prev, double q, double ref, double w_state,
                                   double w_bias, double dt) {
  // C(s) e = (3 w^2 + w^3 / s) * lag, lag = e / (s + 3 w). Forward Euler for the slow states
  // (w dt < 0.01 at 200 Hz), trapezoidal for the rate.
  const double e = ref - pitch_;
  lag_ += (e - 3.0 * w_state * lag_) * dt;
  integral_ += w_bias * w_bias * w_bias * lag_ * dt;
  pitch_ += (0.5 * (q_prev + q) + 3.0 * w_state * w_state * lag_ + integral_) * dt;
  return pitch_;
}

}  // namespace roadprofile
