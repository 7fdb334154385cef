#include "calibrate/calibration_data.hpp"
#include "estimator/log_file_check.hpp"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <stdexcept>

#include "core/corner_resampler.hpp"
#include "core/estimator.hpp"
#include "estimator/message_codec.hpp"
#include "estimator/offline_travel.hpp"

namespace roadprofile::calib {

namespace {

// The inertial and speed channels of a log event into the estimator; false for another channel.
// A sensor message of a log, with the instant it was measured.
struct Message {
  std::string channel;
  std::vector<uint8_t> bytes;
  int64_t utime = 0;
  const uint8_t* data() const { return bytes.data(); }
  int size() const { return static_cast<int>(bytes.size()); }
};

// A log's sensor messages in the order they were measured, not in the order they arrived: each
// node delays its messages by its own latency, and a calibration, which has the whole log, need
// not lose what a live estimator's core would to that order. Other channels' messages and those
// that do not decode are left out. *good_end: the byte up to which the log reads well.
std::vector<Message> in_time_order(const SystemConfig& c, lcm::LogFile* log, long* good_end) {
  std::vector<Message> out;
  *good_end = 0;
  while (const lcm::LogEvent* ev = log->readNextEvent()) {
    *good_end = std::ftell(log->getFilePtr());
    Message m;
    const bool ok = sensor_utime(c, ev->channel, ev->data, ev->datalen, &m.utime);
    if (!ok) continue;
    m.channel = ev->channel;
    const auto* b = static_cast<const uint8_t*>(ev->data);
    m.bytes.assign(b, b + ev->datalen);
    out.push_back(std::move(m));
  }
  std::stable_sort(out.begin(), out.end(), [](const Message& a, const Message& b) { return a.utime < b.utime; });
  return out;
}

bool feed_inertial(const SystemConfig& c, const Message& ev, Estimator* est) {
  if (ev.channel == c.sensors.imu_channel) {
    ImuSample s;
    if (decode_imu(ev.data(), ev.size(), &s)) est->add_imu(s);
  } else if (ev.channel == c.sensors.corner_accel_channel) {
    CornerAccelSample s;
    if (decode_corner_accel(ev.data(), ev.size(), &s)) est->add_corner_accel(s);
  } else if (ev.channel == c.sensors.speed_channel) {
    SpeedSample s;
    if (decode_speed(ev.data(), ev.size(), &s)) est->add_speed(s);
  } else {
    return false;
  }
  return true;
}

// Mode complementary on laser 1 alone, whatever mode the config runs the car with, so that the
// body estimate does not depend on another laser's unknown geometry, and with its low-frequency
// pitch. Calibration is offline: the position along the path comes from the speed smoothed over
// the whole log. A speed error e scales every distance by (1 + e/v), which shifts laser 2's
// footprints against laser 1's profile by (e/v) times the lasers' spacing, as a mount-position
// error would.
struct Laser1Run {
  SystemConfig config;
  TravelTrack track;
  Estimator est;

  Laser1Run(const SystemConfig& c, const std::string& path, int laser1)
      : config(laser1_only(c, laser1)), track(smoothed_travel(config, path)), est(config) {
    est.use_travel(&track);
    est.use_low_freq_pitch_for_profile(true);
  }
  static SystemConfig laser1_only(const SystemConfig& c, int laser1) {
    SystemConfig one = c;
    one.lasers = {c.lasers[static_cast<size_t>(laser1)]};
    one.estimator.mode = EstimatorMode::kComplementary;
    return one;
  }
  // Laser 1's sample into the estimator; its point comes from take_points.
  void add_laser1(const Message& ev) {
    LaserSample s;
    if (decode_laser(ev.data(), ev.size(), 0, &s)) est.add_laser(s);
  }
  // Laser 1's valid profile points made since the last call (after any message, and after
  // est.finish()): where each was and its height.
  void take_points(std::vector<double>* x_m, std::vector<double>* h_m) {
    ProfilePoint p;
    while (est.next_point(&p)) {
      if (!p.valid) continue;
      x_m->push_back(p.distance_m);
      h_m->push_back(p.height_m);
    }
  }
};

// Mode kalman: the filter's own smoother (--offline) with laser 2 observed only, so that the
// body's state does not depend on laser 2's unknown geometry. Each laser-2 sample gets the
// smoothed state at its instant, laser 1 its smoothed road points.
PassData extract_pass_kalman(const SystemConfig& config, const std::string& path, long size, int laser1, int laser2) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error(path + ": not an LCM log");
  SystemConfig two = config;
  two.lasers = {config.lasers[static_cast<size_t>(laser1)], config.lasers[static_cast<size_t>(laser2)]};
  Estimator est(two);
  est.smooth_offline(20.0);
  est.observe_only(1);
  const std::string& ch1 = two.lasers[0].channel;
  const std::string& ch2 = two.lasers[1].channel;
  const LaserParams& l2 = two.lasers[1];
  PassData out;
  out.log_path = path;
  std::deque<std::pair<int64_t, double>> ranges2;  // laser-2 readings waiting for their state
  double speed_sum = 0.0;
  ProfilePoint p;
  auto drain = [&] {
    while (est.next_point(&p)) {
      if (p.laser_index == 0) {
        if (p.valid) { out.laser1_x_m.push_back(p.distance_m); out.laser1_h_m.push_back(p.height_m); }
        continue;
      }
      // Points of one laser come in its order: the reading is the oldest waiting one.
      while (!ranges2.empty() && ranges2.front().first < p.utime) { ranges2.pop_front(); ++out.laser2_invalid; }
      if (ranges2.empty() || ranges2.front().first != p.utime) { ++out.laser2_invalid; continue; }
      const double d = ranges2.front().second;
      ranges2.pop_front();
      if (!p.valid || std::abs(p.speed_mps) < two.estimator.min_speed_mps) { ++out.laser2_invalid; continue; }
      out.laser2.push_back({d, p.body_heave_m, p.body_pitch_rad, p.axle_distance_m, p.heave_rate_mps,
                            p.pitch_rate_radps, p.speed_mps});
      speed_sum += p.speed_mps;
    }
  };
  long good_end = 0;
  for (const Message& msg : in_time_order(two, &log, &good_end)) {
    const Message* ev = &msg;
    const std::string& ch = ev->channel;
    if (feed_inertial(two, *ev, &est)) {
    } else if (ch == ch1) {
      LaserSample s;
      if (decode_laser(ev->data(), ev->size(), 0, &s)) est.add_laser(s);
    } else if (ch == ch2) {
      LaserSample s;
      if (decode_laser(ev->data(), ev->size(), 1, &s)) {
        if (s.valid && s.distance_m >= l2.range_min_m && s.distance_m <= l2.range_max_m) {
          ranges2.emplace_back(s.utime, s.distance_m);
          est.add_laser(s);
        } else {
          ++out.laser2_invalid;
        }
      }
    }
    drain();
  }
  est.finish();
  drain();
  out.laser2_invalid += ranges2.size();
  if (good_end < size) out.damaged_at_byte = good_end;
  out.mean_speed_mps = out.laser2.empty() ? 0.0 : speed_sum / static_cast<double>(out.laser2.size());
  // The filter's x accelerometer offset over the whole pass: the zero-g bias plus g times the
  // IMU's mounting pitch.
  double bx = 0.0;
  if (est.accel_x_offset_mps2(&bx)) out.accel_x_offset_mps2 = bx;
  return out;
}

}  // namespace

VehicleData extract_vehicle_pass(const SystemConfig& config, const std::string& path) {
  long size = 0;
  if (const std::string problem = log_file_problem(path, &size); !problem.empty()) throw std::runtime_error(problem);
  if (config.lasers.empty()) throw std::runtime_error("the config has no laser: the car's model is fitted on laser 1's road");
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error(path + ": not an LCM log");
  Laser1Run run(config, path, 0);  // laser 1's road, as the laser calibration takes it
  const SystemConfig& one = run.config;
  Estimator& est = run.est;
  VehicleData out;
  out.log_path = path;
  const double cos_m = std::cos(config.sensors.imu_pitch_deg * M_PI / 180.0);
  const double sin_m = std::sin(config.sensors.imu_pitch_deg * M_PI / 180.0);
  std::vector<ImuSample> imu;  // waiting for their corner readings and body state
  CornerResampler resampler(2 * static_cast<int64_t>(std::llround(1e6 / config.sensors.rate_hz)));
  std::deque<CornerAccelSample> corners;
  int64_t newest_corner = INT64_MIN;
  auto resolve = [&](bool all) {
    size_t used = 0;
    for (const ImuSample& s : imu) {
      if (!all && s.utime > est.newest_utime()) break;
      // The corner samples up to the first at or after this instant (they may sample between
      // the IMU's instants: the resampler interpolates), which may still be on its way.
      while (!corners.empty() && newest_corner < s.utime) {
        resampler.push(corners.front());
        newest_corner = corners.front().utime;
        corners.pop_front();
      }
      if (!all && newest_corner < s.utime) break;
      ++used;
      CornerAccelSample at;
      BodyState b;
      if (!resampler.at(s.utime, &at) || !est.body_state_at(s.utime, &b) || !b.valid || b.stopped) continue;
      out.t_s.push_back(static_cast<double>(s.utime) * 1e-6);
      out.axle_m.push_back(b.output_distance_m);
      out.speed_mps.push_back(b.speed_mps);
      out.pitch_rad.push_back(b.pitch_rad);
      // In the body's axes: the IMU's case is pitched by sensors.imu_pitch_deg on its mount.
      out.imu_x.push_back(s.accel_mps2[0] * cos_m + s.accel_mps2[2] * sin_m);
      out.imu_z.push_back(-s.accel_mps2[0] * sin_m + s.accel_mps2[2] * cos_m);
      out.gyro.push_back(s.gyro_radps[1]);
      out.body_f.push_back(0.5 * (at.body_mps2[0] + at.body_mps2[1]));
      out.body_r.push_back(0.5 * (at.body_mps2[2] + at.body_mps2[3]));
      out.wheel_f.push_back(0.5 * (at.wheel_mps2[0] + at.wheel_mps2[1]));
      out.wheel_r.push_back(0.5 * (at.wheel_mps2[2] + at.wheel_mps2[3]));
    }
    imu.erase(imu.begin(), imu.begin() + static_cast<long>(used));
  };
  const std::string& ch1 = one.lasers[0].channel;
  long good_end = 0;
  for (const Message& msg : in_time_order(config, &log, &good_end)) {
    const Message* ev = &msg;
    const std::string& ch = ev->channel;
    if (ch == config.sensors.imu_channel) {
      ImuSample s;
      if (decode_imu(ev->data(), ev->size(), &s)) {
        est.add_imu(s);
        if (imu.empty() || s.utime > imu.back().utime) imu.push_back(s);
      }
    } else if (ch == config.sensors.corner_accel_channel) {
      CornerAccelSample s;
      if (decode_corner_accel(ev->data(), ev->size(), &s)) {
        est.add_corner_accel(s);
        if (corners.empty() || s.utime > corners.back().utime) corners.push_back(s);
      }
    } else if (feed_inertial(one, *ev, &est)) {
    } else if (ch == ch1) {
      run.add_laser1(*ev);
    }
    run.take_points(&out.road_x_m, &out.road_h_m);
    resolve(false);
  }
  est.finish();
  run.take_points(&out.road_x_m, &out.road_h_m);
  resolve(true);
  if (good_end < size) out.damaged_at_byte = good_end;
  return out;
}

PassData extract_pass(const SystemConfig& config, const std::string& path, int laser1, int laser2, BodyEstimate body) {
  long size = 0;
  if (const std::string problem = log_file_problem(path, &size); !problem.empty()) throw std::runtime_error(problem);
  if (body == BodyEstimate::kKalman) {
    SystemConfig k = config;
    k.estimator.mode = EstimatorMode::kKalman;
    return extract_pass_kalman(k, path, size, laser1, laser2);
  }
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error(path + ": not an LCM log");

  Laser1Run run(config, path, laser1);
  Estimator& est = run.est;
  const std::string ch1 = config.lasers[static_cast<size_t>(laser1)].channel;
  const std::string ch2 = config.lasers[static_cast<size_t>(laser2)].channel;
  const LaserParams& l2 = config.lasers[static_cast<size_t>(laser2)];
  PassData out;
  out.log_path = path;
  double speed_sum = 0.0;
  long good_end = 0;
  struct Pending { int64_t utime; double d; };
  std::vector<Pending> pending2;  // laser-2 samples waiting for the body state after them
  auto resolve = [&](bool all) {
    size_t kept = 0;
    for (const Pending& p : pending2) {
      BodyState b, b1;
      // The body rates come from the states 10 ms either side, so wait until they exist.
      if (!all && p.utime + 10000 > est.newest_utime()) { pending2[kept++] = p; continue; }
      if (est.body_state_at(p.utime, &b) && est.body_state_at(p.utime + 10000, &b1) && b.valid && !b.stopped) {
        BodyState b0;
        if (!est.body_state_at(p.utime - 10000, &b0)) b0 = b;
        const double dt = (b1.utime - b0.utime) * 1e-6;
        out.laser2.push_back({p.d, b.heave_m, b.pitch_rad, b.output_distance_m, (b1.heave_m - b0.heave_m) / dt,
                              (b1.pitch_rad - b0.pitch_rad) / dt, b.speed_mps});
        speed_sum += b.speed_mps;
      } else {
        ++out.laser2_invalid;
      }
    }
    pending2.resize(kept);
  };
  for (const Message& msg : in_time_order(config, &log, &good_end)) {
    const Message* ev = &msg;
    const std::string& ch = ev->channel;
    if (feed_inertial(config, *ev, &est)) {
    } else if (ch == ch1) {
      run.add_laser1(*ev);
    } else if (ch == ch2) {
      LaserSample s;
      if (decode_laser(ev->data(), ev->size(), 1, &s)) {
        if (s.valid && s.distance_m >= l2.range_min_m && s.distance_m <= l2.range_max_m)
          pending2.push_back({s.utime, s.distance_m});
        else
          ++out.laser2_invalid;
      }
    }
    run.take_points(&out.laser1_x_m, &out.laser1_h_m);
    resolve(false);
  }
  est.finish();
  run.take_points(&out.laser1_x_m, &out.laser1_h_m);
  resolve(true);
  if (good_end < size) out.damaged_at_byte = good_end;
  out.mean_speed_mps = out.laser2.empty() ? 0.0 : speed_sum / static_cast<double>(out.laser2.size());
  // The speed filter's x accelerometer offset, learnt over the whole pass: the zero-g bias plus g
  // times the IMU's mounting pitch (on the level road a calibration drive needs).
  out.accel_x_offset_mps2 = est.speed_estimator().accel_bias_mps2();
  return out;
}

}  // namespace roadprofile::calib
