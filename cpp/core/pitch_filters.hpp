// Body pitch from the pitch-rate gyro and a low-frequency reference (the suspension model's pitch,
// which holds the steady pitch of braking). Two complementary filters, for two uses:
//
// - PiPitchFilter, theta' = q - b + k1 (ref - theta), b' = -k2 (ref - theta), k1 = 1.4 w,
//   k2 = w^2: the reference enters through LP2 = (k1 s + k2) / (s^2 + k1 s + k2), which follows a
//   step of the reference without overshoot-ringing. It also estimates the gyro bias b. Its
//   estimate is right at low frequencies, so it projects gravity and braking out of the
//   accelerometers (an error there is integrated twice into heave).
// - ThirdOrderPitchFilter, theta = q / s + C(s) (ref - theta), C = (3 w^2 s + w^3) / (s^2 (s + 3 w)):
//   the reference enters through LP3 = (3 w^2 s + w^3) / (s + w)^3, the gyro through
//   HP3 = s^2 (s + 3 w) / (s + w)^3. LP3 falls as 3 w^2 / s^2 where LP2 falls as 1.4 w / s, so at
//   the body's pitch mode (1.5 Hz, w = 1/3 rad/s) the model's error leaks in at 0.4 % instead of
//   5 %: this is the pitch the profile uses (lever arm, beam angle). HP3's double zero at DC
//   rejects a constant gyro bias completely.
#pragma once

namespace roadprofile {

// How far a robust pitch filter trusts its reference (step_robust). Why: the flat-road reference
// agrees with the gyro to 1-2 mrad, and a larger disagreement is a grade, which the reference
// cannot know (a 1 % grade is 10 mrad), not a gyro error. Within trust_rad of the estimate the
// filter is the plain one; beyond, the reference's weight falls, to 0 at twice trust_rad, and
// the bias (learnt from the reference) moves at most bias_rate_limit_radps2. After
// recover_after_s of distrust the filter is the plain one for recovery_hold_s: a grade held that
// long is taken as level (the plain filter's behaviour), and a diverged estimate (say after a
// gyro bias jump) comes back and relearns its bias.
// bias_band_rad (at most trust_rad): the bias is learnt freely only while the reference is
// within this band of the estimate, and rate-limited beyond it even where the reference is still
// trusted. Why: a gyro bias drifts by micro-rad/s per second, so a disagreement that grows past
// the flat road's 1-2 mrad is a grade's rate, not a bias; learnt as bias, a slow grade (a long
// hill's 1-3 mrad/s) never leaves the trust band, because the bias keeps up with it.
struct RobustReference {
  double trust_rad = 0.005;
  double bias_rate_limit_radps2 = 1e-5;
  double recover_after_s = 60.0;
  double recovery_hold_s = 30.0;
  double bias_band_rad = 0.005;
};
struct RobustState {
  double distrusted_s = 0.0, plain_left_s = 0.0;
};

class PiPitchFilter {
 public:
  void reset(double pitch_rad) { pitch_ = pitch_rad; robust_ = {}; }
  // w_state_radps sets k1, w_bias_radps sets k2 (they differ during a warm restart, when the
  // bias is known but the state is not).
  double step(double q_prev_radps, double q_radps, double ref_rad, double w_state_radps,
              double w_bias_radps, double dt_s);
  // The same, robust to a wrong reference (RobustReference).
  double step_robust(double q_prev_radps, double q_radps, double ref_rad, double w_state_radps,
                     double w_bias_radps, const RobustReference& lim, double dt_s);
  double pitch_rad() const { return pitch_; }
  double bias_radps() const { return bias_; }

 private:
  double pitch_ = 0.0, bias_ = 0.0;
  RobustState robust_;
  // One step with the reference error e weighted by `weight` (1: the plain filter), the bias's
  // rate limited if limit_bias.
  double update(double q_prev, double q, double e, double weight, bool limit_bias, double bias_rate_limit,
                double w_state, double w_bias, double dt);
};

class ThirdOrderPitchFilter {
 public:
  void reset(double pitch_rad) { pitch_ = pitch_rad; robust_ = {}; }
  // Restart after a gap: a new state, the bias estimate (in the integral) kept.
  void restart_state(double pitch_rad) { pitch_ = pitch_rad; lag_ = 0.0; robust_ = {}; }
  // w_state_radps: the lag's and the proportional path's corner; w_bias_radps: the integral's.
  double step(double q_prev_radps, double q_radps, double ref_rad, double w_state_radps,
              double w_bias_radps, double dt_s);
  // Robust to a wrong reference (RobustReference; the integral, minus the bias, moves at most
  // bias_rate_limit_radps2).
  double step_robust(double q_prev_radps, double q_radps, double ref_rad, double w_state_radps,
                     double w_bias_radps, const RobustReference& lim, double dt_s);
  double pitch_rad() const { return pitch_; }
  // The correction's integral: minus the gyro bias once settled.
  double bias_radps() const { return -integral_; }

 private:
  double pitch_ = 0.0, lag_ = 0.0, integral_ = 0.0;
  RobustState robust_;
  // One step with the reference error e weighted by `weight` (1: the plain filter), the bias's
  // rate limited if limit_bias.
  double update(double q_prev, double q, double e, double weight, bool limit_bias, double bias_rate_limit,
                double w_state, double w_bias, double dt);
};

}  // namespace roadprofile
