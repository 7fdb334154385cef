#include "core/kalman_estimator.hpp"

#include <algorithm>
#include <cmath>

#include "core/estimator.hpp"
#include "core/input_checks.hpp"

namespace roadprofile {

namespace {
using namespace input_checks;
using F = HalfCarFilter;
// How long the filter's history reaches back, at least (a GPS sample 1 s late is still fused).
constexpr double kMinHistoryS = 2.0;
// The longest road wavelength a profile is used for: ISO 8608's 0.011 cycles/m and the
// profilers' 300 ft band. Corrections of the published distance are spread over it.
constexpr double kDistanceCorrectionTravelM = 91.44;

size_t samples_in(double seconds, double rate_hz) { return static_cast<size_t>(std::ceil(seconds * rate_hz)) + 16; }
}  // namespace

KalmanEstimator::KalmanEstimator(const SystemConfig& c)
    : config_(c),
      filter_(c),
      period_us_(static_cast<int64_t>(std::llround(1e6 / c.sensors.rate_hz))),
      window_us_(static_cast<int64_t>(c.estimator.reorder_window_s * 1e6)),
      timeout_us_(static_cast<int64_t>(c.estimator.sensor_timeout_s * 1e6)),
      imu_(samples_in(2.0 * c.estimator.reorder_window_s, c.sensors.rate_hz)),
      corners_(samples_in(2.0 * c.estimator.reorder_window_s, c.sensors.rate_hz)),
      speeds_(samples_in(2.0 * c.estimator.reorder_window_s + kMinHistoryS, c.sensors.speed_rate_hz)),
      out_(samples_in(2.0 * c.estimator.reorder_window_s, c.sensors.rate_hz) * c.lasers.size()),
      history_(samples_in(std::max(kMinHistoryS, 2.0 * c.estimator.reorder_window_s), c.sensors.rate_hz)),
      map_(c.estimator.preview_spacing_m, max_footprint_ahead_m(c) + kPreviewBehindAxleM + 5.0,
           static_cast<int>(c.lasers.size())),
      last_laser_utime_(c.lasers.size(), INT64_MIN),
      laser_backwards_(c.lasers.size(), 0) {
  for (const LaserParams& l : c.lasers) {
    mounts_.push_back(LaserMount::from_params(l, c.vehicle));
    lasers_.emplace_back(samples_in(2.0 * c.estimator.reorder_window_s, c.sensors.rate_hz));
  }
  // A laser whose footprint is behind the front-most one's by more than a map cell sees road
  // that one has mapped already.
  const double front = max_footprint_ahead_m(c);
  for (const LaserMount& m : mounts_) {
    const double ahead = m.ahead_of_front_axle_m + m.mount_height_m * std::tan(m.beam_angle_rad);
    remeasures_.push_back(ahead < front - 2.0 * c.estimator.preview_spacing_m ? 1 : 0);
  }
  observe_only_.assign(mounts_.size(), 0);
  for (size_t i = 0; i < mounts_.size(); ++i)
    if (!remeasures_[i]) { front_laser_ = static_cast<int>(i); break; }
  const LaserMount& fm = mounts_[static_cast<size_t>(front_laser_)];
  front_range_m_ = fm.mount_height_m / std::cos(fm.beam_angle_rad);
  unmapped_search_m_ = front + c.vehicle.wheelbase_m + 1.0;
}

void KalmanEstimator::observe_only(int laser) { observe_only_.at(static_cast<size_t>(laser)) = 1; }

bool KalmanEstimator::monotonic(int64_t utime, int64_t* last, int* backwards_run) {
  // Not a stray sample when it goes on: this sensor's clock went back for good. Start over on
  // the new clock.
  return input_checks::monotonic(utime, last, backwards_run, [this](int64_t t) { restart(t); });
}

void KalmanEstimator::restart(int64_t utime) {
  // The clock went back for good: start over on the new clock, keeping what the filter knows of
  // the speed, the distance and the sensors (the car did not stop because its clock did).
  while (!out_.empty() && out_.back().utime > utime) out_.pop_back();
  if (pending_)
    while (!pending_->empty() && pending_->back().point.utime > utime) pending_->pop_back();
  drop_history();
  imu_.clear();
  corners_.clear();
  speeds_.clear();
  for (auto& l : lasers_) l.clear();
  forget_road();
  filter_.restart_body(0.0);
  last_imu_utime_ = last_corner_utime_ = last_speed_utime_ = INT64_MIN;
  std::fill(last_laser_utime_.begin(), last_laser_utime_.end(), INT64_MIN);
  imu_backwards_ = corner_backwards_ = speed_backwards_ = 0;
  last_gps_standing_ = false;
  output_published_utime_ = INT64_MIN;  // the new clock's steps are all new
  std::fill(laser_backwards_.begin(), laser_backwards_.end(), 0);
  last_step_utime_ = INT64_MIN;
  newest_utime_ = utime;
  clock_reset_utime_ = utime;
  gap_utime_ = utime;
}

InputResult KalmanEstimator::add_imu(const ImuSample& s) {
  if (!within(s.accel_mps2, kMaxAccelMps2) || !within(s.gyro_radps, kMaxRateRadps) || !sane_utime(s.utime))
    return InputResult::kInvalid;
  if (!monotonic(s.utime, &last_imu_utime_, &imu_backwards_)) return InputResult::kRejected;
  if (last_step_utime_ != INT64_MIN && s.utime <= last_step_utime_) return InputResult::kLate;
  newest_utime_ = std::max(newest_utime_, s.utime);
  imu_.push_back(s);
  advance();
  return InputResult::kAccepted;
}

InputResult KalmanEstimator::add_corner_accel(const CornerAccelSample& s) {
  if (!within(s.body_mps2, kMaxAccelMps2) || !within(s.wheel_mps2, kMaxWheelAccelMps2) || !sane_utime(s.utime))
    return InputResult::kInvalid;
  if (!monotonic(s.utime, &last_corner_utime_, &corner_backwards_)) return InputResult::kRejected;
  newest_utime_ = std::max(newest_utime_, s.utime);
  corners_.push_back(s);
  advance();
  return InputResult::kAccepted;
}

InputResult KalmanEstimator::add_speed(const SpeedSample& s) {
  if (!s.valid || !std::isfinite(s.speed_mps) || s.speed_mps < 0.0 || s.speed_mps > 120.0 || !sane_utime(s.utime))
    return InputResult::kInvalid;
  if (!monotonic(s.utime, &last_speed_utime_, &speed_backwards_)) return InputResult::kRejected;
  if (!history_.empty() && s.utime < history_.front().utime) return InputResult::kLate;
  speeds_.push_back(s);
  advance();
  return InputResult::kAccepted;
}

InputResult KalmanEstimator::add_laser(const LaserSample& s) {
  if (s.laser_index < 0 || s.laser_index >= static_cast<int>(mounts_.size()) || !sane_utime(s.utime))
    return InputResult::kInvalid;
  const size_t li = static_cast<size_t>(s.laser_index);
  if (!monotonic(s.utime, &last_laser_utime_[li], &laser_backwards_[li])) return InputResult::kRejected;
  newest_utime_ = std::max(newest_utime_, s.utime);
  const LaserParams& lp = config_.lasers[li];
  const bool in_range = s.valid && std::isfinite(s.distance_m) && s.distance_m >= lp.range_min_m && s.distance_m <= lp.range_max_m;
  if (!history_.empty() && s.utime < history_.front().utime) {
    emit(s, true);
    return in_range ? InputResult::kLate : InputResult::kInvalid;
  }
  lasers_[li].push_back(s);
  advance();
  return in_range ? InputResult::kAccepted : InputResult::kInvalid;
}

bool KalmanEstimator::corners_at(int64_t t, CornerAccelSample* out) const {
  // The corner readings at t: the sample of that instant, or the two around it interpolated.
  for (size_t k = corners_.size(); k-- > 0;) {
    const CornerAccelSample& b = corners_[k];
    if (b.utime == t) { *out = b; return true; }
    if (b.utime < t) {
      if (k + 1 >= corners_.size()) return false;
      const CornerAccelSample& a = corners_[k + 1];
      if (a.utime - b.utime > 2 * period_us_) return false;
      const double f = static_cast<double>(t - b.utime) / static_cast<double>(a.utime - b.utime);
      out->utime = t;
      for (int i = 0; i < 4; ++i) {
        out->body_mps2[i] = b.body_mps2[i] + f * (a.body_mps2[i] - b.body_mps2[i]);
        out->wheel_mps2[i] = b.wheel_mps2[i] + f * (a.wheel_mps2[i] - b.wheel_mps2[i]);
      }
      return true;
    }
  }
  return false;
}

bool KalmanEstimator::lasers_cover(int64_t t) const {
  // A laser channel that has delivered within the reorder window is waited for, until the
  // window has passed for this instant; a silent one is not.
  if (newest_utime_ - t >= window_us_) return true;
  for (int64_t last : last_laser_utime_) {
    const bool live = last != INT64_MIN && newest_utime_ - last < window_us_;
    if (live && last < t) return false;
  }
  return true;
}

void KalmanEstimator::fuse_lasers_at(int64_t t) {
  // The lasers that see mapped road, in their order, at the step of their instant: the same
  // measurements at the same steps whatever order their messages came in.
  for (size_t i = 0; i < lasers_.size(); ++i) {
    if (!remeasures_[i] || observe_only_[i]) continue;
    const RingBuffer<LaserSample>& q = lasers_[i];
    for (size_t k = q.size(); k-- > 0;) {
      const LaserSample& s = q[k];
      const int64_t ts = s.utime + static_cast<int64_t>(std::llround(config_.sensors.laser_time_offset_s * 1e6));
      if (ts < t) break;
      if (ts != t) continue;
      const LaserParams& lp = config_.lasers[i];
      if (s.valid && std::isfinite(s.distance_m) && s.distance_m >= lp.range_min_m && s.distance_m <= lp.range_max_m)
        fuse_road(s);
      break;
    }
  }
}

void KalmanEstimator::advance() {
  // Step through the IMU samples whose corner readings and laser samples have come (or will
  // not come).
  while (!imu_.empty()) {
    const ImuSample imu = imu_.front();
    CornerAccelSample c;
    const bool have = corners_at(imu.utime, &c);
    if (!have) {
      const bool may_come = last_corner_utime_ != INT64_MIN ? last_corner_utime_ < imu.utime : true;
      if (may_come && newest_utime_ - imu.utime < window_us_ && !flushing_) break;  // wait for them
    }
    if (!lasers_cover(imu.utime) && !flushing_) break;
    imu_.pop_front();
    step(imu, have ? &c : nullptr);
    fuse_lasers_at(imu.utime);
    while (!corners_.empty() && corners_.size() > 2 && corners_[1].utime <= imu.utime) corners_.pop_front();
    emit_lasers();
  }
  // GPS samples the history covers, in their order.
  while (!speeds_.empty() && !history_.empty() && speeds_.front().utime <= history_.back().utime) {
    fuse_speed(speeds_.front());
    speeds_.pop_front();
  }
  // Nothing waits longer than the reorder window: a GPS sample that the inertial data never
  // reached is dropped.
  while (!speeds_.empty() && newest_utime_ - speeds_.front().utime > window_us_ + 1'000'000) speeds_.pop_front();
  emit_lasers();
}

void KalmanEstimator::forget_road() {
  map_.clear();
  for (KnownRoad& k : known_road_) k.have = false;
}

bool KalmanEstimator::map_shape(double x, double speed, double* height, double* slope, double* join) const {
  // Over one laser sample spacing (a step of travel) either side: the map is straight lines
  // between laser samples, so its shape is only known at that scale. The join error of a
  // chord of length L on a curvature k is k L^2 / 8.
  const double l = std::max(2.0 * map_.spacing_m(), speed / config_.sensors.rate_hz);
  double hm, hp;
  if (!map_.interpolated_at(x, height) || !map_.interpolated_at(x - l, &hm) || !map_.interpolated_at(x + l, &hp))
    return false;
  *slope = (hp - hm) / (2.0 * l);
  *join = std::abs(hp - 2.0 * *height + hm) / 8.0;
  return true;
}

double KalmanEstimator::sample_spacing_m(double speed) const {
  return std::max(map_.spacing_m(), std::abs(speed) / config_.sensors.rate_hz);
}

double KalmanEstimator::map_own_variance() const {
  return filter_.road_height_variance(mounts_[static_cast<size_t>(front_laser_)], front_range_m_);
}

F::Input KalmanEstimator::input_at(double s, double v, double accel_x) {
  F::Input u;
  const double x[2] = {s, s - config_.vehicle.wheelbase_m};
  double hm[2], slope[2], join[2];
  bool mapped[2];
  for (int w = 0; w < 2; ++w) mapped[w] = map_shape(x[w], std::abs(v), &hm[w], &slope[w], &join[w]);
  // The map's error between laser samples (its join): the same road passes under both wheels,
  // and each is given the larger of the two.
  double j = 0.0;
  for (int w = 0; w < 2; ++w)
    if (mapped[w]) j = std::max(j, join[w]);
  const double spacing = sample_spacing_m(v);
  const double sl = config_.sensors.laser_noise_m, r = roughness_m2pm_;
  // The road between laser samples, unknown to the map: a road of roughness r (an ISO 8608 road
  // with w = 2 is a random walk in distance, r m^2 per metre) strays from the straight join by a
  // Brownian bridge of variance r spacing / 6, its slope by r / spacing. What it does to the
  // wheels the model cannot predict: the wheel accelerometers see it.
  const double between_sigma = std::sqrt(r * spacing / 6.0);
  const double between_rate_sigma = std::sqrt(r / spacing) * std::abs(v);
  const double typical_rate_sigma = std::sqrt(typical_roughness_m2pm_ / spacing) * std::abs(v);
  double* height[2] = {&u.road_front_m, &u.road_rear_m};
  double* rate[2] = {&u.road_front_rate_mps, &u.road_rear_rate_mps};
  for (int w = 0; w < 2; ++w) {
    KnownRoad& known = known_road_[static_cast<size_t>(w)];
    if (!known.have) known = KnownRoad{x[w], 0.0, true, false};  // on the road the heights count from
    u.unmapped_road_rate_sigma_mps[w] = between_rate_sigma;
    if (mapped[w]) {
      *height[w] = hm[w];
      *rate[w] = slope[w] * v;
      known = KnownRoad{x[w], hm[w], true, true};
      // How well the map knows the road there: the lasers' noise and the join. The slope's
      // error: the noise of two samples a spacing apart, the join's (4 join / spacing), and
      // the road's own slope between the samples, which drives the wheel through the tyre's
      // damping over each step (a new stretch of road per step: white in the step). That one
      // at the typical roughness, as the lasers' road measurement has it: a sharp feature is
      // the join's, and a spike taken out of the map is no roughness of the road.
      u.road_sigma_m[w] = std::sqrt(sl * sl + j * j);
      const double map_rate_sigma = std::sqrt(2.0 * sl * sl + 16.0 * j * j) / spacing * std::abs(v);
      u.road_rate_sigma_mps[w] = std::hypot(map_rate_sigma, typical_rate_sigma);
      u.unmapped_road_sigma_m[w] = between_sigma;
      continue;
    }
    // Not mapped (start-up, before the lasers' road reaches the wheel; a laser's dropout): the
    // road goes from the last known road under this wheel to where the map begins ahead of it,
    // a Brownian bridge of the road's roughness; with no map ahead, the last known road holds,
    // its error growing with the distance. From the road the heights count from (a start, a
    // restart) to the map, the map's own error counts too: the map is the filter's heave and
    // pitch of a moment ago, and the wheel goes from one reference to the other.
    const double map_var = known.mapped ? 0.0 : map_own_variance();
    // Where the map begins ahead: probed a cell apart, within the span written since the road
    // was last forgotten (nothing outside it is mapped: standing at the start, none is).
    double ahead_x = 0.0, ahead_h = 0.0, from_m, to_m;
    bool ahead = false;
    if (map_.written_span(&from_m, &to_m)) {
      const double c = map_.spacing_m();
      const double first = c * std::max(1.0, std::floor((from_m - c - x[w]) / c));
      const double last = std::min(unmapped_search_m_, to_m + c - x[w]);
      for (double d = first; d <= last && !ahead; d += c)
        if (map_.interpolated_at(x[w] + d, &ahead_h)) { ahead = true; ahead_x = x[w] + d; }
    }
    const double behind = std::max(0.0, x[w] - known.x_m);
    double var;
    if (ahead && ahead_x > known.x_m) {
      const double span = ahead_x - known.x_m, f = std::min(1.0, behind / span);
      *height[w] = known.h_m + f * (ahead_h - known.h_m);
      *rate[w] = (ahead_h - known.h_m) / span * v;
      var = f * f * map_var + r * behind * (1.0 - f);
    } else {
      *height[w] = known.h_m;
      *rate[w] = 0.0;
      var = map_var + r * behind;
    }
    u.road_sigma_m[w] = std::sqrt(sl * sl + var);
    u.road_rate_sigma_mps[w] = between_rate_sigma;
    u.unmapped_road_sigma_m[w] = std::sqrt(var + between_sigma * between_sigma);
  }
  u.accel_x_mps2 = accel_x;
  return u;
}

void KalmanEstimator::step(const ImuSample& imu, const CornerAccelSample* corner) {
  double dt = 1.0 / config_.sensors.rate_hz;
  const bool first = last_step_utime_ == INT64_MIN;
  if (!first) {
    const int64_t d = imu.utime - last_step_utime_;
    if (d > timeout_us_) {
      // An inertial gap: the body moved unseen. Its states start over; the distance goes on
      // from where it was, the speed less certain; the road measured before is on the old
      // heave's reference.
      filter_.restart_body(std::min(d * 1e-6, 10.0));
      forget_road();
      drop_history();
      gap_utime_ = imu.utime;
    } else {
      dt = d * 1e-6;
    }
  }
  last_step_utime_ = imu.utime;
  const F::Vec& x = filter_.x();
  // The x accelerometer reads f_x = a_x cos(theta) - (g + z'') sin(theta). The model's row of
  // the speed has g theta; the heave's part, z'' theta, is here, with z'' from the z
  // accelerometer at the filter's pitch. Over a bump both are large together, and the mean of
  // their product would go into the speed.
  const double heave_accel = imu.accel_mps2[2] - x(F::kBz) - kGravityMps2;
  const double accel_x = imu.accel_mps2[0] + heave_accel * x(F::kTheta);
  // The front axle at this instant, predicted, on the published distance, where the road map
  // is (see advance_output_distance); the inputs at the previous instant were this function's
  // result then.
  const double axle_m = history_.empty() ? x(F::kS) : history_.back().output_distance_m;
  const F::Input u = input_at(axle_m + (first ? 0.0 : x(F::kV) * dt), x(F::kV), accel_x);
  const F::Input u0 = first ? u : last_input_;
  F::Inertial m;
  m.gyro_pitch_radps = imu.gyro_radps[1];
  m.accel_z_mps2 = imu.accel_mps2[2];
  if (corner) {
    m.have_corners = true;
    m.body_front_mps2 = 0.5 * (corner->body_mps2[0] + corner->body_mps2[1]);
    m.body_rear_mps2 = 0.5 * (corner->body_mps2[2] + corner->body_mps2[3]);
    m.wheel_front_mps2 = 0.5 * (corner->wheel_mps2[0] + corner->wheel_mps2[1]);
    m.wheel_rear_mps2 = 0.5 * (corner->wheel_mps2[2] + corner->wheel_mps2[3]);
    last_corner_used_utime_ = imu.utime;
  }
  const F::Vec x_before = filter_.x();
  const F::Mat P_before = filter_.P();
  if (smoother_ && history_.full()) retire(history_.front());
  Step& st = history_.push_back();
  // The first step is the filter's starting instant: nothing to predict over.
  st.chain_start = first || history_.size() == 1;
  if (!first) filter_.predict(dt, u0, u);
  record_prior(&st);
  filter_.update_inertial(u, m);
  if (!filter_.x().allFinite() || !filter_.P().allFinite()) {
    // Cannot happen with finite inputs; if it ever does, start the body over rather than
    // publish NaN.
    filter_.set(x_before, P_before);
    filter_.restart_body(0.0);
    forget_road();
    gap_utime_ = imu.utime;
    st.chain_start = true;
  }
  st.utime = imu.utime;
  st.dt_s = dt;
  st.u0 = u0;
  st.u = u;
  st.m = m;
  last_input_ = u;
  st.have_speed = false;
  st.standing = false;  // until the GPS samples on both sides of it say so
  st.num_roads = 0;
  st.x = filter_.x();
  st.P = filter_.P();
  advance_output_distance(history_.size() - 1);
}

void KalmanEstimator::advance_output_distance(size_t k) {
  // The published distance: the filter's speed integrated, drawn to the filter's distance over
  // kDistanceCorrectionTravelM of travel. Each GPS sample corrects the filter's distance through
  // its correlation with the speed, by up to a few centimetres at once; a profile that took
  // those steps would have its spacing wrong by them. Spread over the longest road wavelength a
  // profile is used for, they move the profile as a whole and distort none of its waves. A
  // step a point has been published from keeps its distance when a late GPS sample revises the
  // speeds: the revision goes into the steps after it.
  // The road map is on this distance too, and the wheels read it there: what matters to them
  // is how far the car went since a laser saw the road they meet, the speed integrated over
  // those 0.1-1.3 s, and not the corrections of errors from long before that s takes in
  // between (at 10 km/h, up to 3 cm of them between the front laser and the rear wheel, on a
  // bump's flank 10 mm of road). It is the odometry frame of ROS's REP 105: continuous, for
  // local sensing, where the corrected one jumps.
  Step& st = history_[k];
  if (st.utime <= output_published_utime_) return;
  if (st.chain_start || k == 0) {
    st.output_distance_m = st.x(F::kS);  // a start or a restart: nothing to be continuous with
    return;
  }
  const Step& prev = history_[k - 1];
  const double travel = 0.5 * (prev.x(F::kV) + st.x(F::kV)) * st.dt_s;
  const double predicted = prev.output_distance_m + travel;
  st.output_distance_m =
      predicted + (st.x(F::kS) - predicted) * std::min(1.0, std::abs(travel) / kDistanceCorrectionTravelM);
}

size_t KalmanEstimator::step_at_or_before(int64_t utime) const {
  size_t k = history_.size();
  while (k-- > 0 && history_[k].utime > utime) {}
  return k < history_.size() ? k : history_.size();
}

bool KalmanEstimator::fuse_speed(const SpeedSample& s) {
  // The step of the sample's instant.
  const size_t j = step_at_or_before(s.utime);
  if (j == history_.size()) return false;  // older than the history
  Step& at = history_[j];
  at.have_speed = true;
  // A receiver's speed is a magnitude, max(0, v + noise): near zero its error is not zero-mean
  // (standing, it reads 0.8 sigma on average). A reading within its noise of zero is the car
  // standing.
  at.speed_mps = s.speed_mps < config_.estimator.gps_speed_sigma_mps ? 0.0 : s.speed_mps;
  at.speed_dt_s = (s.utime - at.utime) * 1e-6;
  auto update = [&] {
    if (filter_.update_speed(at.speed_mps, at.speed_dt_s, at.u) || last_speed_fused_utime_ == INT64_MIN) {
      last_speed_fused_utime_ = s.utime;
    } else if (s.utime - last_speed_fused_utime_ > kSpeedResetUs) {
      // A 5-sigma gate rejects a good GPS sample by chance once in 1.7 million: a second of
      // them rejected means the filter's speed has gone wrong (a model the car is not, an
      // offset it took for an acceleration), not the receiver. As PX4's EKF2 does, the speed
      // is reset to the GPS.
      filter_.reset_speed(at.speed_mps);
      last_speed_fused_utime_ = s.utime;
    }
  };
  // The zero-velocity update: a car that read standing at this sample and at the one before
  // stood in between (from a standstill it cannot pass the receiver's noise and come back to
  // rest within one GPS period). The steps between are taken again with it.
  size_t from = j;
  const bool standing = at.speed_mps == 0.0;
  if (standing && last_gps_standing_ && last_gps_utime_ != INT64_MIN) {
    const size_t i = step_at_or_before(last_gps_utime_);
    if (i < j) {
      for (size_t k = i + 1; k <= j; ++k) history_[k].standing = true;
      from = i;
    }
  }
  last_gps_standing_ = standing;
  filter_.set(history_[from].x, history_[from].P);
  if (from == j) {
    update();
    at.x = filter_.x();
    at.P = filter_.P();
    advance_output_distance(j);
  }
  // Forward again through the stored inputs.
  for (size_t k = from + 1; k < history_.size(); ++k) {
    Step& st = history_[k];
    filter_.predict(st.dt_s, st.u0, st.u);
    record_prior(&st);
    filter_.update_inertial(st.u, st.m);
    if (st.standing) filter_.update_standstill();
    if (k == j) update();
    else if (st.have_speed) filter_.update_speed(st.speed_mps, st.speed_dt_s, st.u);
    for (int r = 0; r < st.num_roads; ++r) {
      const Step::Road& rd = st.roads[static_cast<size_t>(r)];
      filter_.update_road(mounts_[static_cast<size_t>(rd.laser)], rd.distance_m, rd.map_m, rd.slope, rd.variance);
    }
    st.x = filter_.x();
    st.P = filter_.P();
    advance_output_distance(k);
  }
  have_speed_ = true;
  last_gps_utime_ = std::max(last_gps_utime_, s.utime);
  return true;
}

bool KalmanEstimator::state_at(int64_t t, StateAt* out) const {
  for (size_t k = history_.size(); k-- > 0;) {
    const Step& b = history_[k];
    if (b.utime == t || (b.utime < t && k + 1 < history_.size())) {
      if (b.utime == t) {
        out->x = b.x;
        out->output_distance_m = b.output_distance_m;
        out->newest_step_utime = b.utime;
      } else {
        const Step& a = history_[k + 1];
        const double f = static_cast<double>(t - b.utime) / static_cast<double>(a.utime - b.utime);
        out->x = b.x + f * (a.x - b.x);
        out->output_distance_m = b.output_distance_m + f * (a.output_distance_m - b.output_distance_m);
        out->newest_step_utime = a.utime;
      }
      out->speed_var = b.P(F::kV, F::kV);
      return true;
    }
    if (b.utime < t) return false;
  }
  return false;
}

bool KalmanEstimator::valid_state(double speed_var, double speed_mps) const {
  // The body's heave and pitch need no gate: their level is a random walk by nature (counted
  // from where the estimator started), and what the profile needs of them the filter has from
  // its first step. The position needs the speed.
  const EstimatorParams& e = config_.estimator;
  return have_speed_ && speed_var < e.max_speed_sigma_mps * e.max_speed_sigma_mps && speed_mps >= e.min_speed_mps;
}

void KalmanEstimator::point_from_state(const LaserMount& m, double range_m, const F::Vec& x, double axle_distance_m,
                                       double speed_var, ProfilePoint* p) const {
  // The laser's reading on the body's state at its instant (the filter's, or offline the
  // smoother's): the road's height at the footprint and where the footprint is, ahead of the
  // front axle at axle_distance_m.
  const RoadPoint r = road_point_exact(m, config_.vehicle.cg_height_m, config_.vehicle.cg_to_front_axle_m, range_m,
                                       x(F::kZ), x(F::kTheta));
  p->body_heave_m = x(F::kZ);
  p->body_pitch_rad = x(F::kTheta);
  p->axle_distance_m = axle_distance_m;
  p->heave_rate_mps = x(F::kDz);
  p->pitch_rate_radps = x(F::kDtheta);
  p->speed_mps = x(F::kV);
  p->height_m = r.height_m;
  p->distance_m = axle_distance_m + r.footprint_ahead_of_axle_m;
  p->valid = valid_state(speed_var, x(F::kV)) && std::isfinite(p->height_m) && std::isfinite(p->distance_m);
}

void KalmanEstimator::emit(const LaserSample& s, bool inertial_missing) {
  // Offline, the point waits for the smoother; the causal one still makes the road map.
  Pending* q = nullptr;
  if (pending_) {
    q = &pending_->push_back();
    q->smoothable = false;
    q->range_m = s.distance_m;
    q->t = s.utime + static_cast<int64_t>(std::llround(config_.sensors.laser_time_offset_s * 1e6));
  }
  ProfilePoint& p = q ? q->point : out_.push_back();
  p = ProfilePoint{};
  p.utime = s.utime;
  p.laser_index = s.laser_index;
  const size_t li = static_cast<size_t>(s.laser_index);
  const LaserParams& lp = config_.lasers[li];
  const LaserMount& m = mounts_[li];
  const bool in_range = s.valid && std::isfinite(s.distance_m) && s.distance_m >= lp.range_min_m && s.distance_m <= lp.range_max_m;
  // A laser that lost track: its next point is not joined to the last (an observed-only laser
  // maps nothing).
  auto break_line = [&] { if (!observe_only_[li]) map_.break_line(s.laser_index); };
  if (!in_range) { break_line(); return; }
  p.raw_height_m = raw_height_m(m, s.distance_m);
  const int64_t t = s.utime + static_cast<int64_t>(std::llround(config_.sensors.laser_time_offset_s * 1e6));
  StateAt a;
  if (inertial_missing || !state_at(t, &a)) { break_line(); return; }
  point_from_state(m, s.distance_m, a.x, a.output_distance_m, a.speed_var, &p);
  output_published_utime_ = std::max(output_published_utime_, a.newest_step_utime);
  if (q) q->smoothable = true;
  if (observe_only_[li]) return;  // its geometry is being calibrated: it makes no road
  if (p.valid) {
    if (!remeasures_[li]) learn_roughness(p.distance_m, p.height_m);
    map_.add(s.laser_index, p.distance_m, p.height_m);
    if (remeasures_[li]) {
      // This laser and the front one see the same road: a one-sample spike of either, which the
      // other does not see, is taken out of the map before the wheels get there.
      const double sl = config_.sensors.laser_noise_m, r = typical_roughness_m2pm_, gate = filter_.gate_sigma();
      map_.take_out_spikes(s.laser_index, front_laser_, sl, r, gate);
      map_.take_out_spikes(front_laser_, s.laser_index, sl, r, gate);
    }
    last_laser_ok_utime_ = s.utime;
  } else {
    break_line();
  }
}

void KalmanEstimator::fuse_road(const LaserSample& s) {
  // The laser's instant is the newest step's: the filter's state is the state of its instant.
  Step& st = history_.back();
  if (st.num_roads >= static_cast<int>(st.roads.size())) return;
  const LaserMount& m = mounts_[static_cast<size_t>(s.laser_index)];
  const F::Vec& x = filter_.x();
  const RoadPoint r = road_point_exact(m, config_.vehicle.cg_height_m, config_.vehicle.cg_to_front_axle_m,
                                       s.distance_m, x(F::kZ), x(F::kTheta));
  const double at = st.output_distance_m + r.footprint_ahead_of_axle_m;  // on the map's distance
  double h0, slope, join;
  if (!map_shape(at, std::abs(x(F::kV)), &h0, &slope, &join)) return;
  // Both lasers' noise, and the map's error between laser samples.
  const double sl = config_.sensors.laser_noise_m;
  // And the road between the front laser's samples, unknown to the map: a random walk of
  // roughness r strays from the straight join by a Brownian bridge of variance r spacing / 6 on
  // average. The typical roughness, not the mean: a sharp feature, which the join's curvature
  // term already covers, does not weaken the measurement around it.
  const double spacing = sample_spacing_m(x(F::kV));
  // And the map's own error, counted as if independent of the state now, which it is not (see
  // docs/kalman.md, open work 1).
  const double variance = 2.0 * sl * sl + join * join + typical_roughness_m2pm_ * spacing / 6.0 + map_own_variance();
  if (!filter_.update_road(m, s.distance_m, h0, slope, variance)) return;
  st.roads[static_cast<size_t>(st.num_roads++)] = {s.laser_index, s.distance_m, h0, slope, variance};
  st.x = filter_.x();
  st.P = filter_.P();
}

void KalmanEstimator::learn_roughness(double x, double h) {
  // The road's roughness from the front-most laser's consecutive samples. An ISO 8608 road with
  // w = 2 is a random walk in distance: its slope over a step d has variance r / d about the
  // local grade, and the grade itself (a hill) is no roughness. So each change of slope between
  // consecutive steps, less the part the laser's noise makes, gives r; averaged over the last
  // kRoughnessLengthM of road.
  constexpr double kRoughnessLengthM = 5.0;
  const double d = x - rough_last_x_m_;
  if (rough_have_last_ && d > 1e-4 && d < 0.5) {
    const double slope = (h - rough_last_h_m_) / d;
    if (rough_have_slope_) {
      const double d0 = rough_last_d_m_, sl = config_.sensors.laser_noise_m;
      const double ds = slope - rough_last_slope_;
      // Var(ds) = r (1/d + 1/d0) + noise^2 (1/d^2 + (1/d + 1/d0)^2 + 1/d0^2).
      const double k = 1.0 / d + 1.0 / d0;
      const double noise = sl * sl * (1.0 / (d * d) + k * k + 1.0 / (d0 * d0));
      const double sample = std::max(0.0, (ds * ds - noise) / k);
      const double w = std::min(1.0, d / kRoughnessLengthM);
      roughness_m2pm_ += w * (sample - roughness_m2pm_);
      rough_steps_[rough_step_count_++ % rough_steps_.size()] = sample;
      // The typical roughness: the median of the last steps. Each is a square of a normal step
      // (chi-square with one degree of freedom, median 0.455 times its mean), so a spike's two
      // steps among them do not count.
      const size_t n = std::min(rough_step_count_, rough_steps_.size());
      std::array<double, 32> v = rough_steps_;
      std::nth_element(v.begin(), v.begin() + static_cast<long>(n / 2), v.begin() + static_cast<long>(n));
      typical_roughness_m2pm_ = v[n / 2] / 0.455;
    }
    rough_have_slope_ = true;
    rough_last_slope_ = slope;
    rough_last_d_m_ = d;
  } else {
    rough_have_slope_ = false;
  }
  rough_have_last_ = true;
  rough_last_x_m_ = x;
  rough_last_h_m_ = h;
}

void KalmanEstimator::emit_lasers() {
  const int64_t covered = history_.empty() ? INT64_MIN : history_.back().utime;
  for (auto& q : lasers_) {
    while (!q.empty()) {
      const LaserSample& s = q.front();
      const int64_t t = s.utime + static_cast<int64_t>(std::llround(config_.sensors.laser_time_offset_s * 1e6));
      // The first samples wait for the first GPS sample too (their position needs the speed).
      const bool ready = covered != INT64_MIN && t <= covered && (have_speed_ || newest_utime_ - t > window_us_ || flushing_);
      const bool waited_out = newest_utime_ - t > window_us_ + timeout_us_ || flushing_;
      if (!ready && !waited_out) break;
      emit(s, !ready);
      q.pop_front();
    }
  }
}

void KalmanEstimator::flush() {
  // No more input is coming for now (the stream ended or went quiet): what waits for other
  // channels is processed with what there is.
  flushing_ = true;
  advance();
  flushing_ = false;
}

void KalmanEstimator::finish() {
  flush();
  if (!smoother_) return;
  drop_history();
  release_smoothed(true);
}

void KalmanEstimator::smooth_offline(double lag_s) {
  const double rate = config_.sensors.rate_hz;
  const size_t lag_steps = samples_in(lag_s, rate);
  smoother_ = std::make_unique<RtsSmoother>(2 * lag_steps);
  // A point waits for the history to let its step go, then for up to two lags; a batch
  // releases up to one lag's points at once. Twice that, for lasers faster than the IMU.
  const size_t points = 2 * samples_in(2.0 * lag_s + kMinHistoryS + 4.0 * config_.estimator.reorder_window_s, rate) *
                        config_.lasers.size();
  pending_ = std::make_unique<RingBuffer<Pending>>(points);
  out_ = RingBuffer<ProfilePoint>(points);
}

void KalmanEstimator::record_prior(Step* st) const {
  if (!smoother_) return;
  st->x_prior = filter_.x();
  st->P_prior = filter_.P();
  st->transition = filter_.transition();
}

void KalmanEstimator::retire(const Step& st) {
  // A step leaves the history: no GPS sample can change it any more. It is final for the
  // smoother.
  if (smoother_->full()) release_smoothed(false);
  RtsSmoother::Step& r = smoother_->push();
  r.utime = st.utime;
  r.chain_start = st.chain_start;
  r.x_prior = st.x_prior;
  r.P_prior = st.P_prior;
  r.transition = st.transition;
  r.x_post = st.x;
  r.P_post = st.P;
}

void KalmanEstimator::drop_history() {
  // Offline, every step still in the history is final now: the smoother takes them.
  if (smoother_)
    for (size_t k = 0; k < history_.size(); ++k) retire(history_[k]);
  history_.clear();
}

bool KalmanEstimator::smoothed_state_at(int64_t t, F::Vec* x, double* speed_var) const {
  const RtsSmoother& sm = *smoother_;
  if (sm.empty() || t < sm[0].utime || t > sm[sm.size() - 1].utime) return false;
  size_t lo = 0, hi = sm.size() - 1;  // sm[lo].utime <= t <= sm[hi].utime
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    (sm[mid].utime <= t ? lo : hi) = mid;
  }
  const RtsSmoother::Step& a = sm[lo];
  if (a.utime == t || lo == hi) {
    *x = a.xs;
    *speed_var = a.speed_var;
    return true;
  }
  const RtsSmoother::Step& b = sm[hi];
  if (b.chain_start) return false;  // a restart in between: the causal point stands
  const double f = static_cast<double>(t - a.utime) / static_cast<double>(b.utime - a.utime);
  *x = a.xs + f * (b.xs - a.xs);
  *speed_var = std::max(a.speed_var, b.speed_var);
  return true;
}

void KalmanEstimator::release_smoothed(bool all) {
  // The backward pass over the buffer; the points up to its final steps are done.
  RtsSmoother& sm = *smoother_;
  sm.smooth();
  const size_t lag_steps = sm.capacity() / 2;
  const size_t final_steps = all ? sm.size() : (sm.size() > lag_steps ? sm.size() - lag_steps : 0);
  const int64_t horizon = final_steps > 0 ? sm[final_steps - 1].utime : INT64_MIN;
  while (!pending_->empty()) {
    Pending& q = pending_->front();
    if (!all && q.t > horizon) break;
    ProfilePoint& p = out_.push_back();
    p = q.point;
    F::Vec x;
    double speed_var = 0.0;
    if (q.smoothable && smoothed_state_at(q.t, &x, &speed_var))
      point_from_state(mounts_[static_cast<size_t>(p.laser_index)], q.range_m, x, x(F::kS), speed_var, &p);
    pending_->pop_front();
  }
  // Keep the newest final step: the points between it and the next are interpolated next time.
  const size_t drop = all ? sm.size() : (final_steps > 0 ? final_steps - 1 : 0);
  for (size_t k = 0; k < drop; ++k) sm.pop_front();
}

bool KalmanEstimator::next_point(ProfilePoint* out) {
  if (out_.empty()) return false;
  *out = out_.front();
  out_.pop_front();
  return true;
}

void KalmanEstimator::fill_preview(Preview* pv) const {
  const bool have = !history_.empty();
  pv->utime = have ? history_.back().utime : 0;
  if (!have) return;
  const Step& b = history_.back();
  // Output predictor: the newest state carried to the newest input's instant.
  const double ahead_s = std::max(0.0, (newest_utime_ - b.utime) * 1e-6);
  const double v = b.x(F::kV), s = b.output_distance_m + v * ahead_s;
  pv->utime = std::max(b.utime, newest_utime_);
  pv->front_axle_distance_m = s;
  pv->speed_mps = v;
  const bool ok_state = valid_state(b.P(F::kV, F::kV), v);
  for (size_t i = 0; i < pv->height_m.size(); ++i) {
    double h = 0.0;
    const bool ok = ok_state && map_.height_at(s + static_cast<double>(i) * pv->spacing_m, &h);
    pv->height_m[i] = ok ? h : 0.0;
    pv->valid[i] = ok ? 1 : 0;
  }
}

bool KalmanEstimator::body_state_at(int64_t utime, BodyState* out) const {
  StateAt a;
  if (!state_at(utime, &a)) return false;
  const F::Vec& x = a.x;
  out->utime = utime;
  out->heave_m = x(F::kZ);
  out->pitch_rad = x(F::kTheta);
  out->distance_m = x(F::kS);
  out->output_distance_m = a.output_distance_m;  // the profile points'
  out->speed_mps = x(F::kV);
  out->stopped = x(F::kV) < config_.estimator.min_speed_mps;
  out->valid = valid_state(a.speed_var, x(F::kV));
  return true;
}

int32_t KalmanEstimator::fault_flags(int64_t now) const {
  int32_t f = 0;
  if (last_step_utime_ == INT64_MIN || now - last_step_utime_ > timeout_us_ + window_us_) f |= faults::kNoImu;
  const int64_t gps_timeout = static_cast<int64_t>((2.0 / config_.sensors.speed_rate_hz + config_.sensors.speed_latency_s) * 1e6) + timeout_us_;
  if (last_gps_utime_ == INT64_MIN || now - last_gps_utime_ > gps_timeout + window_us_) f |= faults::kNoSpeed;
  if (last_laser_ok_utime_ == INT64_MIN || now - last_laser_ok_utime_ > timeout_us_ + window_us_) f |= faults::kNoLaser;
  if (last_corner_used_utime_ == INT64_MIN || now - last_corner_used_utime_ > timeout_us_ + window_us_) f |= faults::kNoCornerAccel;
  // Status only (the outputs need no warm-up): the body's states restarted within 2 s.
  if (gap_utime_ != INT64_MIN && now - gap_utime_ < 2'000'000) f |= faults::kInertialGap;
  if (clock_reset_utime_ != INT64_MIN && now - clock_reset_utime_ < 5'000'000) f |= faults::kClockReset;
  if (have_speed_ && filter_.x()(F::kV) < config_.estimator.min_speed_mps) f |= faults::kStopped;
  return f;
}

}  // namespace roadprofile
