#include "core/pitch_filters.hpp"

#include <algorithm>
#include <cmath>

namespace roadprofile {

namespace {
// The reference's weight: 1 within the trust band, fading to 0 at twice it. *limit_bias: the bias
// moves at most the rate limit (outside the bias band). After recover_after_s
// of distrust the filter is the plain one for recovery_hold_s (a diverged estimate comes back,
// and its bias is relearnt from the reference, before it may distrust the reference again).
double reference_weight(double e, const RobustReference& lim, double dt, RobustState* st, bool* limit_bias) {
  *limit_bias = false;
  if (st->plain_left_s > 0.0) {
    st->plain_left_s -= dt;
    return 1.0;
  }
  const double a = std::abs(e);
  if (a <= lim.trust_rad) {
    st->distrusted_s = 0.0;
    *limit_bias = a > lim.bias_band_rad;
    return 1.0;
  }
  st->distrusted_s += dt;
  if (st->distrusted_s > lim.recover_after_s) {
    st->distrusted_s = 0.0;
    st->plain_left_s = lim.recovery_hold_s;
    return 1.0;
  }
  *limit_bias = true;
  return std::clamp(2.0 - a / lim.trust_rad, 0.0, 1.0);
}

double limited(double rate, bool limit, double max_rate) {
  return limit ? std::clamp(rate, -max_rate, max_rate) : rate;
}
}  // namespace

double PiPitchFilter::update(double q_prev, double q, double e, double weight, bool limit_bias,
                             double bias_rate_limit, double w_state, double w_bias, double dt) {
  const double k1 = 2.0 * 0.7 * w_state, k2 = w_bias * w_bias;
  bias_ -= limited(k2 * e * weight, limit_bias, bias_rate_limit) * dt;
  // Trapezoidal integration of the rate: no half-sample lag at the body modes.
  pitch_ += (0.5 * (q_prev + q) - bias_ + k1 * e * weight) * dt;
  return pitch_;
}

double PiPitchFilter::step(double q_prev, double q, double ref, double w_state, double w_bias,
                           double dt) {
  return update(q_prev, q, ref - pitch_, 1.0, false, 0.0, w_state, w_bias, dt);
}

double PiPitchFilter::step_robust(double q_prev, double q, double ref, double w_state, double w_bias,
                                  const RobustReference& lim, double dt) {
  const double e = ref - pitch_;
  bool limit_bias = false;
  const double weight = reference_weight(e, lim, dt, &robust_, &limit_bias);
  return update(q_prev, q, e, weight, limit_bias, lim.bias_rate_limit_radps2, w_state, w_bias, dt);
}

double ThirdOrderPitchFilter::update(double q_prev, double q, double e, double weight, bool limit_bias,
                                     double bias_rate_limit, double w_state, double w_bias, double dt) {
  // C(s) e = (3 w^2 + w^3 / s) * lag, lag = e / (s + 3 w). Forward Euler for the slow states
  // (w dt < 0.01 at 200 Hz), trapezoidal for the rate.
  lag_ += (e * weight - 3.0 * w_state * lag_) * dt;
  integral_ += limited(w_bias * w_bias * w_bias * lag_, limit_bias, bias_rate_limit) * dt;
  pitch_ += (0.5 * (q_prev + q) + 3.0 * w_state * w_state * lag_ + integral_) * dt;
  return pitch_;
}

double ThirdOrderPitchFilter::step(double q_prev, double q, double ref, double w_state,
                                   double w_bias, double dt) {
  return update(q_prev, q, ref - pitch_, 1.0, false, 0.0, w_state, w_bias, dt);
}

double ThirdOrderPitchFilter::step_robust(double q_prev, double q, double ref, double w_state,
                                          double w_bias, const RobustReference& lim, double dt) {
  const double e = ref - pitch_;
  bool limit_bias = false;
  const double weight = reference_weight(e, lim, dt, &robust_, &limit_bias);
  return update(q_prev, q, e, weight, limit_bias, lim.bias_rate_limit_radps2, w_state, w_bias, dt);
}

}  // namespace roadprofile
