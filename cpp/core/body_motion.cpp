#include "core/body_motion.hpp"

#include <algorithm>
#include <cmath>

namespace roadprofile {

PaperBodyMotion::PaperBodyMotion(const EstimatorParams& p) {
  const double beta = 2.0 * M_PI * p.paper_integrator_cutoff_hz;
  vel_.set_beta(beta);
  pos_.set_beta(beta);
  pitch_.set_beta(beta);
}

BodyMotion PaperBodyMotion::step(const InertialInput& in) {
  const double a = in.accel_z_imu_mps2 - kGravityMps2;
  if (!started_) { a_prev_ = a; q_prev_ = in.pitch_rate_radps; started_ = true; }
  const double v = vel_.step(a_prev_, a, in.dt_s);
  const double z = pos_.step(v_prev_, v, in.dt_s);
  const double phi = pitch_.step(q_prev_, in.pitch_rate_radps, in.dt_s);
  a_prev_ = a; v_prev_ = v; q_prev_ = in.pitch_rate_radps;
  return {z, phi};
}

ComplementaryBodyMotion::ComplementaryBodyMotion(const EstimatorParams& p, const VehicleParams& v,
                                                 double nominal_dt_s)
    : p_(p), load_(v, nominal_dt_s) {}

BodyMotion ComplementaryBodyMotion::step(const InertialInput& in) {
  load_.step(in.long_accel_mps2, in.dt_s);
  const double ref = load_.pitch_rad();
  if (!started_) { pitch_ = ref; q_prev_ = in.pitch_rate_radps; started_ = true; }
  elapsed_s_ += in.dt_s;
  const double warm = std::exp(-elapsed_s_ / kWarmupTimeConstantS);  // 1 at start -> 0
  const double w = 1.0 / p_.pitch_reference_time_constant_s;
  const double w_now = w + (kWarmupPitchRateRadps - w) * warm;
  const double k1 = 2.0 * 0.7 * w_now, k2 = w_now * w_now;
  const double e = ref - pitch_;
  bias_ -= k2 * e * in.dt_s;
  // Trapezoidal integration of the rate: no half-sample lag at the body modes.
  pitch_ += (0.5 * (q_prev_ + in.pitch_rate_radps) - bias_ + k1 * e) * in.dt_s;
  q_prev_ = in.pitch_rate_radps;

  const double fc_nominal = std::clamp(std::max(in.speed_mps, 0.0) / p_.heave_highpass_wavelength_m,
                                       p_.heave_highpass_min_hz, p_.heave_highpass_max_hz);
  const double fc = fc_nominal + (kWarmupHeaveCornerHz - fc_nominal) * warm;
  heave_.set_corner_radps(2.0 * M_PI * fc);
  const double c = std::cos(pitch_), s = std::sin(pitch_);
  const double a_z = c * in.accel_z_mps2 - s * in.accel_x_mps2 - kGravityMps2;
  const double z = heave_.step(a_z, in.dt_s);
  return {z, pitch_};
}

}  // namespace roadprofile
