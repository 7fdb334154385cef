#include "estimator/estimator_node.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>

#include "roadprofile/estimator_status_t.hpp"

namespace roadprofile {

EstimatorNode::EstimatorNode(const SystemConfig& c, Publish publish)
    : est_(c), publish_(std::move(publish)),
      preview_period_us_(static_cast<int64_t>(std::llround(1e6 / c.estimator.preview_rate_hz))),
      status_period_us_(static_cast<int64_t>(std::llround(1e6 / c.estimator.status_rate_hz))),
      gap_us_(static_cast<int64_t>(c.estimator.sensor_timeout_s * 1e6)) {
  const int64_t sensor_period = static_cast<int64_t>(std::llround(1e6 / c.sensors.rate_hz));
  auto add = [&](const std::string& ch, Kind k, int laser, int64_t period) {
    routes_[ch] = Route{k, counts_.size(), laser, period};
    ChannelCounts cc;
    cc.channel = ch;
    counts_.push_back(cc);
  };
  add(c.sensors.imu_channel, Kind::kImu, -1, sensor_period);
  add(c.sensors.corner_accel_channel, Kind::kCorner, -1, sensor_period);
  add(c.sensors.speed_channel, Kind::kSpeed, -1, static_cast<int64_t>(std::llround(1e6 / c.sensors.speed_rate_hz)));
  for (size_t i = 0; i < c.lasers.size(); ++i) add(c.lasers[i].channel, Kind::kLaser, static_cast<int>(i), sensor_period);
  counts_at_last_status_.assign(counts_.size(), 0);
  count_at_clock_.assign(counts_.size(), 0);
  channel_arrival_.assign(counts_.size(), INT64_MIN);
  for (size_t i = 0; i < c.lasers.size(); ++i)
    roughness_.emplace_back(c.estimator.roughness_short_segment_m, c.estimator.roughness_long_segment_m);
  buf_.reserve(4096);
}

std::vector<std::string> EstimatorNode::input_channels() const {
  std::vector<std::string> out;
  for (const ChannelCounts& c : counts_) out.push_back(c.channel);
  return out;
}

void EstimatorNode::count(const Route& r, InputResult result, int64_t utime) {
  // Each message in at most one counter. A gap between two accepted samples is samples lost on
  // the way (bus, receive queue), less those that came and were counted as invalid or rejected;
  // a gap longer than the sensor timeout (the sensor was off, its clock jumped) is one event.
  ChannelCounts& c = counts_[r.counts_index];
  switch (result) {
    case InputResult::kAccepted:
      if (c.last_utime > 0 && utime - c.last_utime > r.period_us * 3 / 2) {
        if (utime - c.last_utime > gap_us_) {
          ++c.gap_count;
        } else {
          const int64_t missing = (utime - c.last_utime + r.period_us / 2) / r.period_us - 1;
          c.dropped_count += std::max<int64_t>(0, missing - c.counted_since_accepted);
        }
      }
      c.last_utime = utime;
      c.counted_since_accepted = 0;
      break;
    case InputResult::kInvalid:
      ++c.invalid_count;
      ++c.counted_since_accepted;
      c.last_utime = std::max(c.last_utime, utime);
      break;
    case InputResult::kRejected: ++c.rejected_count; ++c.counted_since_accepted; break;
    case InputResult::kLate: ++c.dropped_count; break;
  }
}

void EstimatorNode::on_message(const std::string& channel, const void* data, int size) {
  const auto it = routes_.find(channel);
  if (it == routes_.end()) return;
  const Route& r = it->second;
  ChannelCounts& c = counts_[r.counts_index];
  ++c.message_count;
  switch (r.kind) {
    case Kind::kImu: {
      ImuSample s;
      if (!decode_imu(data, size, &s)) { ++c.rejected_count; ++c.counted_since_accepted; return; }
      count(r, est_.add_imu(s), s.utime);
      break;
    }
    case Kind::kCorner: {
      CornerAccelSample s;
      if (!decode_corner_accel(data, size, &s)) { ++c.rejected_count; ++c.counted_since_accepted; return; }
      count(r, est_.add_corner_accel(s), s.utime);
      break;
    }
    case Kind::kSpeed: {
      SpeedSample s;
      if (!decode_speed(data, size, &s)) { ++c.rejected_count; ++c.counted_since_accepted; return; }
      count(r, est_.add_speed(s), s.utime);
      break;
    }
    case Kind::kLaser: {
      LaserSample s;
      if (!decode_laser(data, size, r.laser_index, &s)) { ++c.rejected_count; ++c.counted_since_accepted; return; }
      ++lasers_decoded_;
      count(r, est_.add_laser(s), s.utime);
      break;
    }
  }
  // The road points the message made ready (any channel's message may).
  publish_ready_points();
  message_since_clock_ = true;
  flushed_ = false;
  // The preview runs on data time: every preview period of newest utime.
  const int64_t now = est_.newest_utime();
  if (now == INT64_MIN) return;
  if (next_preview_utime_ == INT64_MIN || now - next_preview_utime_ > 10 * preview_period_us_ ||
      now < next_preview_utime_ - 10 * preview_period_us_)
    next_preview_utime_ = now;  // start, or the clock jumped
  if (now >= next_preview_utime_) {
    const Preview& pv = est_.preview();
    if (pv.utime == 0) return;  // no body state yet: nothing to preview
    encode_preview(pv, &buf_);
    publish_(est_.config().estimator.preview_channel, buf_);
    next_preview_utime_ += preview_period_us_;
  }
}

void EstimatorNode::publish_ready_points() {
  while (est_.next_point(&point_)) {
    encode_profile(point_, est_.config().lasers[static_cast<size_t>(point_.laser_index)].sensor_id, &buf_);
    publish_(est_.config().estimator.profile_channel, buf_);
    ++profiles_published_;
    published(point_);
  }
}

void EstimatorNode::published(const ProfilePoint& p) {
  const size_t li = static_cast<size_t>(p.laser_index);
  if (li >= roughness_.size()) return;
  RoughnessSegment done[4];
  const int n = roughness_[li].add(p.distance_m, p.height_m, p.valid, done);
  for (int i = 0; i < n; ++i) {
    encode_roughness(done[i], p.utime, est_.config().lasers[li].sensor_id, &buf_);
    publish_(est_.config().estimator.roughness_channel, buf_);
  }
}

void EstimatorNode::finish() {
  est_.finish();
  publish_ready_points();
  flushed_ = true;
}

void EstimatorNode::flush_quiet() {
  est_.flush();
  publish_ready_points();
  flushed_ = true;
}

void EstimatorNode::on_clock(int64_t arrival_utime) {
  for (size_t i = 0; i < counts_.size(); ++i) {
    if (counts_[i].message_count != count_at_clock_[i]) {
      count_at_clock_[i] = counts_[i].message_count;
      channel_arrival_[i] = arrival_utime;
    }
  }
  if (message_since_clock_) {
    last_message_arrival_ = arrival_utime;
    message_since_clock_ = false;
  } else if (!flushed_ && last_message_arrival_ != INT64_MIN &&
             arrival_utime - last_message_arrival_ > static_cast<int64_t>(est_.config().estimator.reorder_window_s * 1e6)) {
    flush_quiet();  // quiet for the reorder window: nothing will complete what waits
  }
  // A log's timestamps are data too: an absurd one (found by fuzzing: -9.2e18) must not overflow
  // the status arithmetic. Such clock values are ignored.
  if (arrival_utime <= 0 || arrival_utime > (int64_t{1} << 62)) return;
  if (next_status_utime_ == INT64_MIN || arrival_utime < last_status_utime_) {
    next_status_utime_ = arrival_utime + status_period_us_;
    last_status_utime_ = arrival_utime;
    return;
  }
  if (arrival_utime >= next_status_utime_) {
    publish_status(arrival_utime);
    next_status_utime_ = std::max(next_status_utime_ + status_period_us_, arrival_utime);
  }
}

void EstimatorNode::publish_status(int64_t arrival_utime) {
  const double period_s = std::max(1e-3, (arrival_utime - last_status_utime_) * 1e-6);
  int64_t received = 0;
  for (size_t i = 0; i < counts_.size(); ++i) {
    received += counts_[i].message_count - counts_at_last_status_[i];
    counts_[i].rate_hz = (counts_[i].message_count - counts_at_last_status_[i]) / period_s;
    counts_at_last_status_[i] = counts_[i].message_count;
  }
  last_status_utime_ = arrival_utime;
  const int64_t data_now = est_.newest_utime() == INT64_MIN ? arrival_utime : est_.newest_utime();
  int32_t f = est_.fault_flags(data_now);
  // Nothing arrived for a whole status period: the data clock stands still, so say it here.
  if (received == 0) f |= faults::kNoImu | faults::kNoSpeed | faults::kNoLaser;
  // A channel that has been silent on the arrival clock for longer than it may be (its period,
  // its latency, the sensor timeout) is missing, whatever its data time says.
  const EstimatorParams& e = est_.config().estimator;
  const SensorParams& sp = est_.config().sensors;
  const int64_t timeout = static_cast<int64_t>(e.sensor_timeout_s * 1e6);
  for (const auto& [ch, r] : routes_) {
    const int64_t last = channel_arrival_[r.counts_index];
    const int64_t allowed = timeout + r.period_us + (r.kind == Kind::kSpeed ? static_cast<int64_t>(
                                                         (sp.speed_latency_s + 1.0 / sp.speed_rate_hz) * 1e6) : 0);
    if (last == INT64_MIN || arrival_utime - last <= allowed) continue;
    switch (r.kind) {
      case Kind::kImu: f |= faults::kNoImu; break;
      case Kind::kCorner: f |= faults::kNoCornerAccel; break;
      case Kind::kSpeed: f |= faults::kNoSpeed; break;
      case Kind::kLaser: f |= faults::kNoLaser; break;
    }
  }
  int8_t state = estimator_status_t::STATE_OK;
  if (counts_[0].last_utime == 0) state = estimator_status_t::STATE_STARTING;
  // Informational bits (standing, the start-up warm-up with its outputs valid) do not degrade.
  else if (f & ~(faults::kStopped | faults::kWarmingUp)) state = estimator_status_t::STATE_DEGRADED;
  else if (f & faults::kStopped) state = estimator_status_t::STATE_STOPPED;
  LearntOffsets offsets;
  double ax = 0.0;
  if (est_.accel_x_offset_mps2(&ax)) offsets.accel_x_offset_mps2 = ax;
  offsets.gyro_bias_radps = est_.gyro_bias_radps();
  encode_status(data_now, state, to_string(est_.config().estimator.mode), f, offsets, counts_, &buf_);
  // The same, in one line for a log (journalctl): state, faults by name, each input's rate.
  static const char* kStates[] = {"STARTING", "OK", "DEGRADED", "STOPPED"};
  static const std::pair<int32_t, const char*> kFaults[] = {
      {faults::kNoImu, "no IMU"}, {faults::kNoSpeed, "no speed"}, {faults::kNoLaser, "no laser"},
      {faults::kNoCornerAccel, "no corner accel"}, {faults::kInertialGap, "inertial gap"},
      {faults::kClockReset, "clock reset"}, {faults::kStopped, "stopped"}, {faults::kWarmingUp, "warming up"}};
  std::string line = std::string(kStates[state]) + ", faults: ";
  std::string names;
  for (const auto& [bit, name] : kFaults)
    if (f & bit) names += (names.empty() ? "" : ", ") + std::string(name);
  line += names.empty() ? "none" : names;
  line += "; inputs";
  for (const ChannelCounts& c : counts_) {
    char b[96];
    std::snprintf(b, sizeof b, " %s %.0f Hz", c.channel.c_str(), c.rate_hz);
    line += b;
  }
  line += "; " + std::to_string(profiles_published_) + " points";
  health_ = line;
  publish_(est_.config().estimator.status_channel, buf_);
}

}  // namespace roadprofile
