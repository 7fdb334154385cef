#include "core/estimator.hpp"

#include "core/input_checks.hpp"

#include <algorithm>
#include <cmath>

namespace roadprofile {

namespace {
using namespace input_checks;
constexpr double kSettleAfterGapS = 2.0;




// How far back the speed filters' and the body states' histories reach: twice the reorder
// window, at least 1 s (a late sample is weighed against the state at its own instant).
double history_s(const EstimatorParams& e) { return std::max(1.0, 2.0 * e.reorder_window_s); }

// Room for what may wait: twice the reorder window of `channels` channels at rate_hz.
size_t waiting_capacity(const SystemConfig& c, double rate_hz, size_t channels) {
  return static_cast<size_t>(std::ceil(2.0 * c.estimator.reorder_window_s * rate_hz) + 8) *
         std::max<size_t>(1, channels);
}

bool finite(const BodyMotion& m) {
  return std::isfinite(m.heave_m) && std::isfinite(m.pitch_rad) && std::isfinite(m.low_freq_pitch_rad) &&
         std::isfinite(m.speed_pitch_rad) && std::isfinite(m.grade_speed_pitch_rad);
}
}  // namespace

Estimator::Estimator(const SystemConfig& c)
    : config_(c),
      paper_(c.estimator.mode == EstimatorMode::kPaper),
      period_us_(static_cast<int64_t>(std::llround(1e6 / c.sensors.rate_hz))),
      speed_(!paper_, speed_noise(c.estimator), c.estimator.min_speed_mps, history_s(c.estimator)),
      grade_model_(speed_noise(c.estimator), c.estimator.min_speed_mps, history_s(c.estimator)),
      paper_motion_(c.estimator),
      complementary_(c.estimator, c.vehicle, 1.0 / c.sensors.rate_hz),
      history_(static_cast<size_t>(std::ceil(history_s(c.estimator) * c.sensors.rate_hz)) + 8),
      map_(c.estimator.preview_spacing_m, max_footprint_ahead_m(c) + kPreviewBehindAxleM + 5.0,
           static_cast<int>(c.lasers.size())),
      window_us_(static_cast<int64_t>(c.estimator.reorder_window_s * 1e6)),
      laser_offset_us_(static_cast<int64_t>(std::llround(c.sensors.laser_time_offset_s * 1e6))),
      imu_wait_(waiting_capacity(c, c.sensors.rate_hz, 1)),
      laser_wait_(waiting_capacity(c, c.sensors.rate_hz, c.lasers.size())),
      speed_wait_(waiting_capacity(c, c.sensors.speed_rate_hz, 1)),
      ready_(waiting_capacity(c, c.sensors.rate_hz, c.lasers.size())),
      corners_(2 * period_us_, waiting_capacity(c, c.sensors.rate_hz, 1)),
      before_provisional_(c.estimator, c.vehicle, 1.0 / c.sensors.rate_hz),
      last_laser_utime_(c.lasers.size(), INT64_MIN),
      laser_backwards_(c.lasers.size(), 0) {
  for (const LaserParams& l : c.lasers) mounts_.push_back(LaserMount::from_params(l, c.vehicle));
  if (c.estimator.mode == EstimatorMode::kKalman) kalman_ = std::make_unique<KalmanEstimator>(c);
  imu_cos_ = std::cos(c.sensors.imu_pitch_deg * M_PI / 180.0);
  imu_sin_ = std::sin(c.sensors.imu_pitch_deg * M_PI / 180.0);
  // Corners: (l_r f_front + l_f f_rear) / wb is the CG's specific force (the pitch acceleration
  // cancels); with equal sensors its variance is (l_r^2 + l_f^2) / wb^2 / 2 of one sensor's.
  const double lf = c.vehicle.cg_to_front_axle_m, lr = c.vehicle.cg_to_rear_axle_m(), wb = c.vehicle.wheelbase_m;
  const double var_corner = (lf * lf + lr * lr) / (wb * wb) / 2.0;
  corner_weight_ = 1.0 / (1.0 + var_corner);  // inverse-variance weight against the IMU (var 1)
  const size_t n = static_cast<size_t>(std::floor(max_footprint_ahead_m(c) / c.estimator.preview_spacing_m)) + 1;
  preview_.spacing_m = c.estimator.preview_spacing_m;
  preview_.height_m.assign(n, 0.0);
  preview_.valid.assign(n, 0);
}

bool Estimator::monotonic(int64_t utime, int64_t* last, int* backwards_run) {
  // Not a stray sample when it goes on: this sensor's clock went back for good. Start over on
  // the new clock.
  return input_checks::monotonic(utime, last, backwards_run, [this](int64_t t) { restart(t); });
}

void Estimator::restart(int64_t utime) {
  // What waits belongs to the old clock: it goes on with what there is, before everything starts
  // over.
  release(true);
  speed_ = SpeedMixture(!paper_, speed_noise(config_.estimator), config_.estimator.min_speed_mps,
                        history_s(config_.estimator));
  paper_motion_ = PaperBodyMotion(config_.estimator);
  complementary_ = ComplementaryBodyMotion(config_.estimator, config_.vehicle, 1.0 / config_.sensors.rate_hz);
  history_.clear();
  map_.clear();
  corners_.clear();
  provisional_.active = false;
  last_imu_utime_ = last_corner_utime_ = last_speed_utime_ = INT64_MIN;
  std::fill(last_laser_utime_.begin(), last_laser_utime_.end(), INT64_MIN);
  imu_backwards_ = corner_backwards_ = speed_backwards_ = 0;
  std::fill(laser_backwards_.begin(), laser_backwards_.end(), 0);
  last_inertial_utime_ = INT64_MIN;
  settle_until_utime_ = utime + static_cast<int64_t>(kSettleAfterGapS * 1e6);
  newest_utime_ = utime;
  clock_reset_utime_ = utime;
  speed_pitch_rad_ = grade_speed_pitch_rad_ = 0.0;
  grade_model_ = GradeModelSelector(speed_noise(config_.estimator), config_.estimator.min_speed_mps,
                                    history_s(config_.estimator));
  road_front_known_ = road_rear_known_ = false;
  if (recorder_) recorder_->begin_segment();
  ++track_segment_;
  track_cursor_ = 0;
}

InputResult Estimator::add_imu(const ImuSample& in_imu_axes) {
  // A case pitched nose down by m reads f_x cos m - f_z sin m along its x axis and
  // f_x sin m + f_z cos m along its z axis: turned back, every mode sees the body's axes.
  ImuSample s = in_imu_axes;
  s.accel_mps2[0] = imu_cos_ * in_imu_axes.accel_mps2[0] + imu_sin_ * in_imu_axes.accel_mps2[2];
  s.accel_mps2[2] = -imu_sin_ * in_imu_axes.accel_mps2[0] + imu_cos_ * in_imu_axes.accel_mps2[2];
  if (kalman_) return kalman_->add_imu(s);
  if (!within(s.accel_mps2, kMaxAccelMps2) || !within(s.gyro_radps, kMaxRateRadps) || !sane_utime(s.utime))
    return InputResult::kInvalid;
  if (!monotonic(s.utime, &last_imu_utime_, &imu_backwards_)) return InputResult::kRejected;
  newest_utime_ = std::max(newest_utime_, s.utime);
  if (imu_wait_.full()) release(true);  // cannot happen within the window; never drop one
  imu_wait_.push_back(s);
  release(false);
  return InputResult::kAccepted;
}

InputResult Estimator::add_corner_accel(const CornerAccelSample& s) {
  if (kalman_) return kalman_->add_corner_accel(s);
  if (!within(s.body_mps2, kMaxAccelMps2) || !within(s.wheel_mps2, kMaxWheelAccelMps2) || !sane_utime(s.utime))
    return InputResult::kInvalid;
  if (!monotonic(s.utime, &last_corner_utime_, &corner_backwards_)) return InputResult::kRejected;
  newest_utime_ = std::max(newest_utime_, s.utime);
  corners_.push(s);
  CornerAccelSample c;
  if (provisional_.active && corners_.at(provisional_.state.utime, &c)) retake_with_corners(c);
  release(false);
  return InputResult::kAccepted;
}

bool Estimator::body_state_may_come(int64_t t) const {
  if (!history_.empty() && history_.newest().utime >= t) return false;  // it is here
  return !imu_wait_.empty() || (live(last_imu_utime_) && last_imu_utime_ < t);
}

void Estimator::release(bool all) {
  // IMU samples in their order, each with the corner sample of its instant; without it once the
  // corners have gone past that instant (it was lost), are silent, or it has waited the window.
  while (!imu_wait_.empty()) {
    const ImuSample s = imu_wait_.front();
    CornerAccelSample c;
    const bool have = corners_.at(s.utime, &c);
    if (!have && !all && live(last_corner_utime_) && last_corner_utime_ < s.utime && !waited_out(s.utime)) break;
    imu_wait_.pop_front();
    process_inertial(s, have ? &c : nullptr);
  }
  while (!speed_wait_.empty()) {
    const WaitingSpeed w = speed_wait_.front();
    const int64_t t = std::max(w.s.utime, w.after_utime);
    if (!all && body_state_may_come(t) && !waited_out(w.s.utime)) break;
    speed_wait_.pop_front();
    take_speed(w.s);
  }
  while (!laser_wait_.empty()) {
    const LaserSample s = laser_wait_.front();
    const int64_t t = s.utime + laser_offset_us_;
    if (!all && body_state_may_come(t) && !waited_out(t)) break;
    laser_wait_.pop_front();
    if (ready_.full()) ready_.pop_front();  // a caller that never takes its points
    make_point(s, &ready_.push_back());
  }
}

bool Estimator::next_point(ProfilePoint* out) {
  if (kalman_) return kalman_->next_point(out);
  if (ready_.empty()) return false;
  *out = ready_.front();
  ready_.pop_front();
  return true;
}

void Estimator::flush() {
  if (kalman_) kalman_->flush();
  else release(true);
}

void Estimator::finish() {
  if (kalman_) kalman_->finish();
  else release(true);
}

double corner_cg_accel_z_mps2(const VehicleParams& v, const CornerAccelSample& corner) {
  const double f_front = 0.5 * (corner.body_mps2[0] + corner.body_mps2[1]);
  const double f_rear = 0.5 * (corner.body_mps2[2] + corner.body_mps2[3]);
  return (v.cg_to_rear_axle_m() * f_front + v.cg_to_front_axle_m * f_rear) / v.wheelbase_m;
}

double Estimator::fused_accel_z_mps2(double imu_accel_z_mps2, const CornerAccelSample& corner) const {
  return corner_weight_ * corner_cg_accel_z_mps2(config_.vehicle, corner) + (1.0 - corner_weight_) * imu_accel_z_mps2;
}

void Estimator::retake_with_corners(const CornerAccelSample& corner) {
  // The same step from the same state, with the corners fused in. Nothing else of the step
  // depends on them: the speed filter's input, the road under the wheels and the validity are
  // the provisional step's. Laser samples already given out used the provisional body state,
  // one step of a few micrometres' difference at most.
  provisional_.active = false;
  InertialInput in = provisional_.in;
  in.accel_z_mps2 = fused_accel_z_mps2(in.accel_z_imu_mps2, corner);
  ComplementaryBodyMotion retaken = before_provisional_;
  const BodyMotion m = retaken.step(in);
  if (!finite(m)) return;  // keep the provisional step
  complementary_ = retaken;
  speed_pitch_rad_ = m.speed_pitch_rad;
  grade_speed_pitch_rad_ = m.grade_speed_pitch_rad;
  BodyState b = provisional_.state;
  b.heave_m = m.heave_m;
  b.pitch_rad = low_freq_pitch_profile_ ? m.low_freq_pitch_rad : m.pitch_rad;
  history_.replace_newest(b);
  last_corner_used_utime_ = b.utime;
}

void Estimator::process_inertial(const ImuSample& imu, const CornerAccelSample* corner) {
  const int64_t gap_us = static_cast<int64_t>(config_.estimator.sensor_timeout_s * 1e6);
  double dt = 1.0 / config_.sensors.rate_hz;
  if (last_inertial_utime_ != INT64_MIN) {
    const int64_t d = imu.utime - last_inertial_utime_;
    if (d > gap_us) {
      // An inertial gap: the body moved unseen. Restart the body filters (keeping what they know
      // of the sensors' offsets) and let them settle.
      paper_motion_ = PaperBodyMotion(config_.estimator);
      complementary_.restart_after_gap();
      grade_model_.forget_evidence();
      // The road measured before the gap is on the old heave's reference: the wheels would roll
      // from it onto the new one, a step the model would answer with a transient.
      map_.clear();
      road_front_known_ = road_rear_known_ = false;
      settle_until_utime_ = imu.utime + static_cast<int64_t>(kSettleAfterGapS * 1e6);
    } else {
      dt = d * 1e-6;
    }
  }
  last_inertial_utime_ = imu.utime;
  // Longitudinal acceleration from the specific forces in body axes, f_x = a_x cos(theta) -
  // (g + a_z) sin(theta) and f_z = a_x sin(theta) + (g + a_z) cos(theta): a_x = f_x cos + f_z sin.
  const double accel_x_meas = imu.accel_mps2[0] * std::cos(speed_pitch_rad_) + imu.accel_mps2[2] * std::sin(speed_pitch_rad_);
  speed_.propagate(imu.utime, accel_x_meas);
  if (!paper_) {
    const double accel_x_grade = imu.accel_mps2[0] * std::cos(grade_speed_pitch_rad_) +
                                 imu.accel_mps2[2] * std::sin(grade_speed_pitch_rad_);
    grade_model_.propagate(imu.utime, accel_x_meas, accel_x_grade, speed_.distance_m());
  }
  if (recorder_) recorder_->add_accel(imu.utime, accel_x_meas);
  const double speed_mps = speed_.speed_mps();
  const double distance_m = paper_ ? speed_.distance_m() : grade_model_.distance_m();
  const bool stopped = speed_.stopped();
  double output_distance_m = distance_m, smoothed_speed_mps = 0.0;
  if (track_ && !track_->at(track_segment_, imu.utime, &track_cursor_, &smoothed_speed_mps, &output_distance_m))
    output_distance_m = distance_m;

  InertialInput in;
  in.dt_s = dt;
  in.accel_x_mps2 = imu.accel_mps2[0];
  in.accel_z_imu_mps2 = imu.accel_mps2[2];
  in.accel_z_mps2 = imu.accel_mps2[2];
  if (corner) {
    in.accel_z_mps2 = fused_accel_z_mps2(imu.accel_mps2[2], *corner);
    last_corner_used_utime_ = imu.utime;
  }
  in.pitch_rate_radps = imu.gyro_radps[1];
  in.speed_mps = speed_mps;
  in.long_accel_mps2 = paper_ ? 0.0 : speed_.accel_mps2();
  if (!paper_) {
    // The road under each wheel, as the lasers measured it a moment before. Where a cell is
    // missing (start-up, dropouts) the last value is held.
    double h = 0.0;
    if (map_.height_at(distance_m, &h)) { road_front_m_ = h; road_front_known_ = true; }
    if (map_.height_at(distance_m - config_.vehicle.wheelbase_m, &h)) { road_rear_m_ = h; road_rear_known_ = true; }
    in.road_front_m = road_front_m_;
    in.road_rear_m = road_rear_m_;
    in.road_front_known = road_front_known_;
    in.road_rear_known = road_rear_known_;
  }

  // Without corners in complementary mode the step is provisional: it is taken again if the
  // corner sample of its instant comes before the next step.
  provisional_.active = !paper_ && !corner;
  if (provisional_.active) {
    before_provisional_ = complementary_;
    provisional_.in = in;
  }
  BodyMotion m = paper_ ? paper_motion_.step(in) : complementary_.step(in);
  if (!finite(m)) {
    // Cannot happen with finite inputs; if it ever does, restart rather than publish NaN.
    paper_motion_ = PaperBodyMotion(config_.estimator);
    complementary_ = ComplementaryBodyMotion(config_.estimator, config_.vehicle, dt);
    settle_until_utime_ = imu.utime + static_cast<int64_t>(kSettleAfterGapS * 1e6);
    m = {0.0, 0.0, 0.0, 0.0};
    provisional_.active = false;
  }
  speed_pitch_rad_ = m.speed_pitch_rad;
  grade_speed_pitch_rad_ = m.grade_speed_pitch_rad;

  BodyState b;
  b.utime = imu.utime;
  b.heave_m = m.heave_m;
  b.pitch_rad = low_freq_pitch_profile_ ? m.low_freq_pitch_rad : m.pitch_rad;
  b.distance_m = distance_m;
  b.output_distance_m = output_distance_m;
  b.speed_mps = speed_mps;
  b.stopped = stopped;
  // Valid once the speed (and so the position along the path) is known well enough, and the
  // filters have settled after a restart.
  b.valid = speed_.initialised() && imu.utime >= settle_until_utime_ &&
            (paper_ || speed_.speed_sigma_mps() < config_.estimator.max_speed_sigma_mps);
  history_.push(b);
  if (provisional_.active) provisional_.state = b;
}

InputResult Estimator::add_speed(const SpeedSample& s) {
  if (kalman_) return kalman_->add_speed(s);
  if (!s.valid || !std::isfinite(s.speed_mps) || s.speed_mps < 0.0 || s.speed_mps > 120.0 || !sane_utime(s.utime))
    return InputResult::kInvalid;
  if (!monotonic(s.utime, &last_speed_utime_, &speed_backwards_)) return InputResult::kRejected;
  if (newest_utime_ != INT64_MIN &&
      s.utime < newest_utime_ - window_us_)
    return InputResult::kLate;
  if (speed_wait_.full()) release(true);
  speed_wait_.push_back({s, last_imu_utime_});
  release(false);
  return InputResult::kAccepted;
}

void Estimator::take_speed(const SpeedSample& s) {
  if (!speed_.add_gps(s.utime, s.speed_mps)) return;  // older than the speed filters' history
  if (!paper_) grade_model_.add_gps(s.utime, s.speed_mps);
  if (recorder_) recorder_->add_gps(s.utime, speed_.measured_mps());
  last_gps_utime_ = s.utime;
}

InputResult Estimator::add_laser(const LaserSample& s) {
  if (kalman_) return kalman_->add_laser(s);
  if (s.laser_index < 0 || s.laser_index >= static_cast<int>(mounts_.size())) return InputResult::kInvalid;
  const size_t li = static_cast<size_t>(s.laser_index);
  if (!sane_utime(s.utime)) return InputResult::kInvalid;
  if (!monotonic(s.utime, &last_laser_utime_[li], &laser_backwards_[li])) return InputResult::kRejected;
  newest_utime_ = std::max(newest_utime_, s.utime);
  const LaserParams& lp = config_.lasers[li];
  InputResult result = InputResult::kAccepted;
  if (!s.valid || !std::isfinite(s.distance_m) || s.distance_m < lp.range_min_m || s.distance_m > lp.range_max_m)
    result = InputResult::kInvalid;
  else if (s.utime < newest_utime_ - window_us_)
    result = InputResult::kLate;
  // Each sample waits its turn, an invalid or late one too: its point (invalid) and the break it
  // makes in the laser's line on the map keep their place in the laser's order.
  if (laser_wait_.full()) release(true);
  LaserSample& w = laser_wait_.push_back();
  w = s;
  if (result != InputResult::kAccepted) w.valid = false;
  release(false);
  return result;
}

void Estimator::make_point(const LaserSample& s, ProfilePoint* out) {
  *out = ProfilePoint{};
  out->utime = s.utime;
  out->laser_index = s.laser_index;
  const LaserMount& m = mounts_[static_cast<size_t>(s.laser_index)];
  if (!s.valid) {
    map_.break_line(s.laser_index);
    return;
  }
  out->raw_height_m = raw_height_m(m, s.distance_m);
  const int64_t t = s.utime + laser_offset_us_;
  BodyState b;
  if (!history_.interpolate(t, 2 * period_us_, &b)) {
    map_.break_line(s.laser_index);
    return;  // no body state for it: the point is invalid
  }
  const RoadPoint p = paper_ ? road_point_paper(m, s.distance_m, b.heave_m, b.pitch_rad)
                             : road_point_exact(m, config_.vehicle.cg_height_m, config_.vehicle.cg_to_front_axle_m,
                                                s.distance_m, b.heave_m, b.pitch_rad);
  out->body_heave_m = b.heave_m;
  out->body_pitch_rad = b.pitch_rad;
  out->height_m = p.height_m;
  out->distance_m = b.output_distance_m + p.footprint_ahead_of_axle_m;
  const double map_distance_m = b.distance_m + p.footprint_ahead_of_axle_m;
  out->valid = b.valid && !b.stopped && std::isfinite(p.height_m) && std::isfinite(out->distance_m) &&
               std::isfinite(map_distance_m);
  if (out->valid) {
    map_.add(s.laser_index, map_distance_m, out->height_m);
    last_laser_ok_utime_ = s.utime;
  } else {
    map_.break_line(s.laser_index);
  }
}

const Preview& Estimator::preview() {
  if (kalman_) {
    kalman_->fill_preview(&preview_);
    return preview_;
  }
  const bool have = !history_.empty();
  const BodyState& b = have ? history_.newest() : BodyState{};
  preview_.utime = b.utime;
  preview_.front_axle_distance_m = b.output_distance_m;
  preview_.speed_mps = b.speed_mps;
  for (size_t i = 0; i < preview_.height_m.size(); ++i) {
    double h = 0.0;
    const bool ok = have && b.valid && map_.height_at(b.distance_m + static_cast<double>(i) * preview_.spacing_m, &h);
    preview_.height_m[i] = ok ? h : 0.0;
    preview_.valid[i] = ok ? 1 : 0;
  }
  return preview_;
}

bool Estimator::accel_x_offset_mps2(double* out) const {
  if (kalman_) {
    if (!kalman_->speed_known()) return false;
    *out = kalman_->accel_x_offset_mps2();
    return true;
  }
  if (!speed_.initialised()) return false;
  *out = speed_.accel_bias_mps2();
  return true;
}

bool Estimator::body_state_at(int64_t utime, BodyState* out) const {
  if (kalman_) return kalman_->body_state_at(utime, out);
  return history_.interpolate(utime, 2 * period_us_, out);
}

int32_t Estimator::fault_flags(int64_t now) const {
  if (kalman_) return kalman_->fault_flags(now);
  const int64_t timeout = static_cast<int64_t>(config_.estimator.sensor_timeout_s * 1e6);
  int32_t f = 0;
  if (last_inertial_utime_ == INT64_MIN || now - last_inertial_utime_ > timeout) f |= faults::kNoImu;
  // GPS comes at 5 Hz with latency: allow two periods plus the latency.
  const int64_t gps_timeout = static_cast<int64_t>((2.0 / config_.sensors.speed_rate_hz + config_.sensors.speed_latency_s) * 1e6) + timeout;
  if (last_gps_utime_ == INT64_MIN || now - last_gps_utime_ > gps_timeout) f |= faults::kNoSpeed;
  if (last_laser_ok_utime_ == INT64_MIN || now - last_laser_ok_utime_ > timeout) f |= faults::kNoLaser;
  if (!paper_ && (last_corner_used_utime_ == INT64_MIN || now - last_corner_used_utime_ > timeout)) f |= faults::kNoCornerAccel;
  if (now < settle_until_utime_) f |= faults::kInertialGap;
  if (clock_reset_utime_ != INT64_MIN && now - clock_reset_utime_ < 5'000'000) f |= faults::kClockReset;
  if (speed_.stopped() && speed_.initialised()) f |= faults::kStopped;
  if (!paper_ && complementary_.warming_up()) f |= faults::kWarmingUp;
  return f;
}

}  // namespace roadprofile
