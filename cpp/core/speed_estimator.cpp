#include "core/speed_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace roadprofile {

namespace {
constexpr double kGateSigmas = 5.0;  // innovation gate of the GPS update
// An accelerometer silent longer than this is a gap (the estimator's own gap is its
// sensor_timeout_s, 0.1 s by default): one sample's reading does not stand for the whole gap.
// Integrated over a 5 s gap, a 0.3 m/s^2 noise spike put 1.5 m/s into the speed and 3.75 m into
// the distance. So the speed is held over a gap (the GPS samples that came during it correct it,
// as a speed-only measurement: without the acceleration in between they say nothing of the
// offset) and becomes uncertain by an unseen acceleration of kGapAccelSigmaMps2.
constexpr double kMaxAccelGapS = 0.1;
constexpr double kGapAccelSigmaMps2 = 0.5;

// log N(innovation; 0, variance): what a GPS sample says of the model (grade_model.hpp weighs
// two filters by it).
double gaussian_log_likelihood(double innovation, double variance) {
  return -0.5 * (innovation * innovation / variance + std::log(2.0 * M_PI * variance));
}
}

SpeedNoise speed_noise(const EstimatorParams& e) {
  return {e.gps_speed_sigma_mps,           e.accel_noise_density_mps2_per_rthz, e.accel_bias_sigma_mps2,
          e.accel_bias_drift_mps2_per_rts, e.accel_bias_outlier_sigma_mps2,     e.accel_bias_outlier_probability,
          e.accel_x_offset_mps2};
}

SpeedEstimator::SpeedEstimator(bool fused, const SpeedNoise& noise, double min_speed, double history_s)
    : fused_(fused), noise_(noise), min_speed_(min_speed) {
  hist_.resize(static_cast<size_t>(std::max(16.0, history_s * 400.0)));
}

double SpeedEstimator::speed_sigma_mps() const { return std::sqrt(std::max(0.0, pvv_)); }

void SpeedEstimator::push(const Entry& e) {
  hist_[head_] = e;
  head_ = (head_ + 1) % hist_.size();
  count_ = std::min(count_ + 1, hist_.size());
}

void SpeedEstimator::propagate(int64_t utime, double accel_x) {
  if (!started_) { t_ = t_start_ = utime; started_ = true; }
  const double dt = (utime - t_) * 1e-6;
  if (dt < 0) return;
  t_ = utime;
  if (!have_gps_) {
    // No speed yet: the distance stays where it is, but the history keeps the accelerometer's
    // integral (its offset's prior mean removed), so that the first GPS sample, whose instant is
    // a latency before its arrival, can be carried to its arrival as every later one is. The
    // acceleration is known all the same: the braking model's pitch reference needs it from the
    // first sample (a braking that starts before the first GPS sample arrives is otherwise seen
    // late, and learnt as a weak one).
    if (fused_) {
      a_ = accel_x - noise_.accel_bias_mean_mps2;
      pre_gps_integral_mps_ += a_ * dt;
      push({t_, pre_gps_integral_mps_, 0.0, 0.0, 0.0});
    }
    return;
  }
  const double v_prev = v_;
  if (fused_ && dt > kMaxAccelGapS) {
    a_ = accel_x - b_;
    pvv_ += (kGapAccelSigmaMps2 * dt) * (kGapAccelSigmaMps2 * dt);
  } else if (fused_) {
    a_ = accel_x - b_;
    v_ += a_ * dt;
    // P = F P F^T + Q with F = [[1, -dt], [0, 1]].
    const double qa = noise_.accel_noise_density_mps2_per_rthz * noise_.accel_noise_density_mps2_per_rthz;
    const double qb = bias_walk_variance_rate(noise_, innovations_);
    pvv_ += -2.0 * dt * pvb_ + dt * dt * pbb_ + qa * dt;
    pvb_ += -dt * pbb_;
    pbb_ += qb * dt;
  } else {
    v_ = gps_hold_;
    a_ = 0.0;
  }
  stopped_ = std::max(v_, gps_hold_) < min_speed_;
  // Standing (for the distance and the zero-velocity updates): entered well below min_speed, so
  // that the distance of the last metres of a stop and the first of a start is not lost (from
  // 0.5 m/s at 3 m/s^2: 4 cm), left as soon as the accelerometer or the GPS says it moves.
  const double enter = kStandingEnterFraction * min_speed_, leave = kStandingLeaveFraction * min_speed_;
  if (!standing_ && fused_ && v_ < enter && gps_hold_ < min_speed_) standing_ = true;
  else if (standing_ && (!fused_ || v_ > leave || gps_hold_ > leave)) standing_ = false;
  if (!(fused_ ? standing_ : stopped_)) s_ += 0.5 * (std::max(v_prev, 0.0) + std::max(v_, 0.0)) * dt;
  push();
}

bool SpeedEstimator::entry_at(int64_t utime, Entry* out) const {
  if (count_ == 0) return false;
  size_t i = (head_ + hist_.size() - 1) % hist_.size();
  const Entry* newer = &hist_[i];
  if (utime >= newer->utime) { *out = *newer; return true; }
  for (size_t n = 1; n < count_; ++n) {
    i = (i + hist_.size() - 1) % hist_.size();
    const Entry& older = hist_[i];
    if (older.utime <= utime) {
      const double f = double(utime - older.utime) / double(std::max<int64_t>(1, newer->utime - older.utime));
      *out = older;
      out->v = older.v + f * (newer->v - older.v);
      return true;
    }
    newer = &older;
  }
  return false;
}

bool SpeedEstimator::add_gps(int64_t utime, double speed) {
  gps_hold_ = speed;
  // A standing car's GPS speed is a magnitude: its noise is folded to positive values (a mean of
  // 0.4 sigma, 0.02 m/s), which the filter would learn as accelerometer bias and carry into the
  // start. Standing, the measurement is zero velocity.
  if (fused_ && have_gps_ && standing_ && speed <= kStandingLeaveFraction * min_speed_) speed = 0.0;
  measured_mps_ = speed;
  log_likelihood_ = 0.0;
  const double r = noise_.gps_speed_sigma_mps * noise_.gps_speed_sigma_mps;
  if (!have_gps_) {
    have_gps_ = true;
    // The speed at the sample's instant, carried to now by the accelerometer's integral since
    // then (braking at 3 m/s^2, 0.1 s of latency is 0.3 m/s). The history before now becomes
    // speeds the same way, so that a sample for an instant before this arrival can be weighed.
    Entry then;
    const bool carried = fused_ && entry_at(utime, &then);
    const double at_sample = carried ? then.v : pre_gps_integral_mps_;
    v_ = speed + (pre_gps_integral_mps_ - at_sample);
    pvv_ = r;
    pvb_ = 0.0;
    b_ = noise_.accel_bias_mean_mps2;
    pbb_ = noise_.accel_bias_sigma_mps2 * noise_.accel_bias_sigma_mps2;
    for_entries_since(INT64_MIN, [&](Entry& e) { e = {e.utime, speed + (e.v - at_sample), r, 0.0, pbb_}; });
    // The first speed arrives late: assume it held since the estimator started, so distance
    // counts from the start and not from this arrival.
    s_ = started_ ? speed * std::max(0.0, (t_ - t_start_) * 1e-6) : 0.0;
    push();
    return true;
  }
  if (!fused_) return true;
  if (utime > t_ + static_cast<int64_t>(kMaxAccelGapS * 1e6)) {
    // The accelerometer is silent (kMaxAccelGapS): a speed-only update of the newest state.
    const double innovation = speed - v_, s = pvv_ + r, k = pvv_ / s;
    log_likelihood_ = gaussian_log_likelihood(innovation, s);
    v_ += k * innovation;
    pvv_ *= 1.0 - k;
    pvb_ *= 1.0 - k;
    newest_entry() = {t_, v_, pvv_, pvb_, pbb_};
    return true;
  }
  Entry then;
  if (!entry_at(utime, &then)) return false;
  // Kalman update at the sample's own instant.
  const double innovation = speed - then.v;
  const double s = then.pvv + r;
  const double lag = std::max(0.0, (t_ - utime) * 1e-6);
  log_likelihood_ = gaussian_log_likelihood(innovation, s);
  if (!standing_) innovations_.add(utime, innovation / std::sqrt(s));
  if (innovation * innovation > kGateSigmas * kGateSigmas * s) {
    // GPS and the integrated accelerometer disagree beyond belief (a wheel spin, a step in the
    // GPS, a fault): believe the GPS and start the speed afresh, keeping the bias.
    auto restart = [&](double* v, double* pvv, double* pvb) {
      *v += innovation;
      *pvv = r;
      *pvb = 0.0;
    };
    restart(&v_, &pvv_, &pvb_);
    if (!standing_) s_ += innovation * lag;
    for_entries_since(utime, [&](Entry& e) { restart(&e.v, &e.pvv, &e.pvb); });
    return true;
  }
  const double dv = then.pvv / s * innovation, db = then.pvb / s * innovation;
  // The correction at `lag` after the sample instant, carried there through F: the speed by
  // dv - db lag, and the covariance P -= F (P_then h h^T P_then / s) F^T, h = [1, 0].
  const double cb = then.pvb;
  auto correct = [&](double lag_s, double* v, double* pvv, double* pvb, double* pbb) {
    const double cv = then.pvv - lag_s * then.pvb;  // F P_then h
    *v += dv - db * lag_s;
    *pvv -= cv * cv / s;
    *pvb -= cv * cb / s;
    *pbb -= cb * cb / s;
  };
  correct(lag, &v_, &pvv_, &pvb_, &pbb_);
  b_ += db;
  if (!standing_) s_ += dv * lag - 0.5 * db * lag * lag;
  // The history after the GPS instant gets the same correction, estimate and covariance, so the
  // next late sample is weighed against what is known then. Why the covariance too: a GPS that
  // arrives a period or more late (0.2 s at 5 Hz, 0.1 s at 10 Hz) is weighed against an entry
  // recorded before the previous sample's update; with that entry's stale covariance the filter
  // counted the same information twice and diverged (its bias reached -2 m/s^2 within 10 s).
  for_entries_since(utime, [&](Entry& e) { correct((e.utime - utime) * 1e-6, &e.v, &e.pvv, &e.pvb, &e.pbb); });
  return true;
}

}  // namespace roadprofile
