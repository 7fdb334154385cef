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
  return {z, phi, phi, phi};
}

ComplementaryBodyMotion::ComplementaryBodyMotion(const EstimatorParams& p, const VehicleParams& v,
                                                 double nominal_dt_s)
    : p_(p), model_(v, nominal_dt_s), brake_model_(v, nominal_dt_s) {}

void ComplementaryBodyMotion::restart_after_gap() {
  if (!started_) return;
  model_.reset();
  brake_model_.reset();
  braking_gain_.restart_signals();
  have_level_front_ = have_level_rear_ = false;
  road_front_prev_ = road_rear_prev_ = 0.0;
  heave_.restart_integrators();
  elapsed_s_ = 0.0;
  started_ = false;
  offsets_known_ = true;
}

bool ComplementaryBodyMotion::warming_up() const {
  return !offsets_known_ && elapsed_s_ < kWarmupReportTimeConstants * kWarmupOffsetTimeConstantS;
}

namespace {
// A warm-up: `start` at the start, relaxing to `nominal` with time constant tau_s.
double warmed_up(double nominal, double start, double elapsed_s, double tau_s) {
  return nominal + (start - nominal) * std::exp(-elapsed_s / tau_s);
}
}  // namespace

BodyMotion ComplementaryBodyMotion::step(const InertialInput& in) {
  elapsed_s_ += in.dt_s;
  const double fc_nominal = std::clamp(std::max(in.speed_mps, 0.0) / p_.heave_highpass_wavelength_m,
                                       p_.heave_highpass_min_hz, p_.heave_highpass_max_hz);
  const double fc = warmed_up(fc_nominal, kWarmupHeaveCornerHz, elapsed_s_, kWarmupTimeConstantS);
  const double wc = 2.0 * M_PI * fc;
  // Road under each wheel, its level removed by a first-order high-pass at kRoadLevelCornerRatio
  // times the heave corner, separately per wheel. Why: (1) the heave estimate takes the model's
  // low frequencies through 1 - s^3/(s+wc)^3, which peaks at 1.25 near wc, and the model follows
  // the road, which the lasers measured with that heave: cutting the road above wc keeps that
  // loop's gain below 0.63; (2) the profile's longest waves are unobservable (hills move the body
  // as much as the road), and their slope between the wheels would enter the model as pitch.
  // Each wheel's level starts where its road first becomes known, so that the model's input
  // starts at zero there (no step) whichever wheel is first.
  double rf = 0.0, rr = 0.0;
  const double k = std::min(1.0, kRoadLevelCornerRatio * wc * in.dt_s);
  if (in.road_front_known) {
    if (!have_level_front_) { road_level_m_ = in.road_front_m; have_level_front_ = true; }
    road_level_m_ += (in.road_front_m - road_level_m_) * k;
    rf = in.road_front_m - road_level_m_;
  }
  if (in.road_rear_known) {
    if (!have_level_rear_) { road_level_rear_m_ = in.road_rear_m; have_level_rear_ = true; }
    road_level_rear_m_ += (in.road_rear_m - road_level_rear_m_) * k;
    rr = in.road_rear_m - road_level_rear_m_;
  }
  SuspensionModel::Input u;
  const double drf = in.dt_s > 0 ? (rf - road_front_prev_) / in.dt_s : 0.0;
  const double drr = in.dt_s > 0 ? (rr - road_rear_prev_) / in.dt_s : 0.0;
  u << rf, started_ ? drf : 0.0, rr, started_ ? drr : 0.0, 0.0;
  road_front_prev_ = rf;
  road_rear_prev_ = rr;
  model_.step(u, in.dt_s);
  SuspensionModel::Input u_brake = SuspensionModel::Input::Zero();
  u_brake(4) = brake_model_.moment_per_accel() * in.long_accel_mps2;
  brake_model_.step(u_brake, in.dt_s);
  braking_gain_.step(in.pitch_rate_radps, model_.pitch_rate_radps(), brake_model_.pitch_rate_radps(), in.dt_s);
  const double ref = model_pitch_rad();
  const double brake_ref = with_braking(0.0, brake_model_.pitch_rad());
  if (!started_) {
    projection_pitch_.reset(ref);
    speed_pitch_.reset(brake_ref);
    grade_speed_pitch_.reset(brake_ref);
    if (offsets_known_) profile_pitch_.restart_state(ref); else profile_pitch_.reset(ref);
    q_prev_ = in.pitch_rate_radps;
    started_ = true;
  }
  const double w = 1.0 / p_.pitch_reference_time_constant_s;
  const double w_now = warmed_up(w, kWarmupPitchRateRadps, elapsed_s_, kWarmupPitchTimeConstantS);
  // Warm restart: the state's gains warm up, the bias's do not.
  const double w_bias = offsets_known_ ? w : w_now;
  const double q = in.pitch_rate_radps;
  const double theta = projection_pitch_.step(q_prev_, q, ref, w_now, w_bias, in.dt_s);
  // The speed's and the profile's pitch trust their flat-road reference only near the gyro's
  // pitch, once the gyro bias has been learnt: on a hill the reference is wrong by the grade,
  // and a pull towards it (or a bias learnt from it) puts g times the grade into the speed (a 6 %
  // hill: 0.6 m/s^2) and the grade times the lever arm into the profile. (The vertical
  // projection keeps the plain filter: its error enters heave only at second order in pitch.)
  const bool bias_learnt = offsets_known_ || elapsed_s_ > kGradeTrustAfterS;
  const double theta_speed =
      bias_learnt ? speed_pitch_.step_robust(q_prev_, q, brake_ref, w_now, w_bias, kSpeedGradeRobustness, in.dt_s)
                  : speed_pitch_.step(q_prev_, q, brake_ref, w_now, w_bias, in.dt_s);
  const double w_grade = warmed_up(kGradePitchRateRadps, kWarmupPitchRateRadps, elapsed_s_, kWarmupPitchTimeConstantS);
  const double theta_grade =
      bias_learnt ? grade_speed_pitch_.step_robust(q_prev_, q, brake_ref, w_grade, w_grade, kGradeModelRobustness, in.dt_s)
                  : grade_speed_pitch_.step(q_prev_, q, brake_ref, w_now, w_bias, in.dt_s);
  const double pitch =
      bias_learnt ? profile_pitch_.step_robust(q_prev_, q, ref, w_now, w_bias, kGradeRobustness, in.dt_s)
                  : profile_pitch_.step(q_prev_, q, ref, w_now, w_bias, in.dt_s);
  q_prev_ = q;

  // The offset tracker's corner: nominal after a warm restart (the offset is known), else its own,
  // slower warm-up (see kWarmupOffsetTimeConstantS).
  const double f_offset =
      offsets_known_ ? fc_nominal : warmed_up(fc_nominal, kWarmupHeaveCornerHz, elapsed_s_, kWarmupOffsetTimeConstantS);
  heave_.set_corners_radps(2.0 * M_PI * f_offset, wc);
  const double c = std::cos(theta), s = std::sin(theta);
  const double a_z = c * in.accel_z_mps2 - s * in.accel_x_mps2 - kGravityMps2;
  const double model_accel = with_braking(model_.heave_accel_mps2(), brake_model_.heave_accel_mps2());
  const double z = model_heave_m() + heave_.step(a_z - model_accel, in.dt_s);
  BodyMotion out{z, pitch, theta, theta_speed};
  out.grade_speed_pitch_rad = theta_grade;
  return out;
}

}  // namespace roadprofile
