#include "estimator/message_codec.hpp"

#include <cmath>
#include <exception>

#include "roadprofile/corner_accel_t.hpp"
#include "roadprofile/estimator_status_t.hpp"
#include "roadprofile/imu_t.hpp"
#include "roadprofile/laser_height_t.hpp"
#include "roadprofile/road_preview_t.hpp"
#include "roadprofile/road_profile_t.hpp"
#include "roadprofile/road_roughness_t.hpp"
#include "roadprofile/vehicle_speed_t.hpp"

namespace roadprofile {

namespace {
template <typename T>
bool decode_exact(const void* data, int size, T* msg) {
  if (size < 8) return false;
  int64_t fp = 0;
  for (int i = 0; i < 8; ++i) fp = (fp << 8) | static_cast<const uint8_t*>(data)[i];
  if (fp != T::getHash()) return false;  // another type on this channel
  try {
    return msg->decode(data, 0, size) == size;
  } catch (const std::exception&) {
    // lcm-gen's decoders trust a string's length field: a corrupt (negative) one makes
    // std::string throw. Found by fuzzing; such bytes are undecodable, not fatal.
    return false;
  }
}

template <typename T>
void encode_into(const T& msg, std::vector<uint8_t>* buf) {
  buf->resize(static_cast<size_t>(msg.getEncodedSize()));
  msg.encode(buf->data(), 0, static_cast<int>(buf->size()));
}
}  // namespace

bool decode_imu(const void* data, int size, ImuSample* out) {
  imu_t m;
  if (!decode_exact(data, size, &m)) return false;
  out->utime = m.utime;
  for (int i = 0; i < 3; ++i) { out->accel_mps2[i] = m.accel_mps2[i]; out->gyro_radps[i] = m.gyro_radps[i]; }
  return true;
}

bool decode_corner_accel(const void* data, int size, CornerAccelSample* out) {
  corner_accel_t m;
  if (!decode_exact(data, size, &m)) return false;
  out->utime = m.utime;
  for (int i = 0; i < 4; ++i) { out->body_mps2[i] = m.body_mps2[i]; out->wheel_mps2[i] = m.wheel_mps2[i]; }
  return true;
}

bool decode_speed(const void* data, int size, SpeedSample* out) {
  vehicle_speed_t m;
  if (!decode_exact(data, size, &m)) return false;
  out->utime = m.utime;
  out->speed_mps = m.speed_mps;
  out->valid = m.valid;
  return true;
}

bool decode_laser(const void* data, int size, int laser_index, LaserSample* out) {
  // lcm-gen's decoder computes (length - 1) of the sensor_id string before checking it: an
  // INT_MIN length is signed overflow there (found by fuzzing). Check the field first: it is the
  // big-endian int32 after the 8-byte fingerprint and the 8-byte utime.
  if (size < 20) return false;
  const uint8_t* b = static_cast<const uint8_t*>(data);
  const int64_t len = static_cast<int32_t>((uint32_t(b[16]) << 24) | (uint32_t(b[17]) << 16) | (uint32_t(b[18]) << 8) | b[19]);
  if (len < 1 || len > size - 20) return false;
  laser_height_t m;
  if (!decode_exact(data, size, &m)) return false;
  out->utime = m.utime;
  out->laser_index = laser_index;
  out->distance_m = m.distance_m;
  out->valid = m.valid;
  return true;
}

bool sensor_utime(const SystemConfig& c, const std::string& channel, const void* data, int size, int64_t* utime) {
  if (channel == c.sensors.imu_channel) {
    ImuSample s;
    if (!decode_imu(data, size, &s)) return false;
    *utime = s.utime;
    return true;
  }
  if (channel == c.sensors.corner_accel_channel) {
    CornerAccelSample s;
    if (!decode_corner_accel(data, size, &s)) return false;
    *utime = s.utime;
    return true;
  }
  if (channel == c.sensors.speed_channel) {
    SpeedSample s;
    if (!decode_speed(data, size, &s)) return false;
    *utime = s.utime;
    return true;
  }
  for (const LaserParams& l : c.lasers) {
    LaserSample s;
    if (channel == l.channel && decode_laser(data, size, 0, &s)) {
      *utime = s.utime;
      return true;
    }
  }
  return false;
}

void encode_profile(const ProfilePoint& p, const std::string& sensor_id, std::vector<uint8_t>* buf) {
  road_profile_t m;
  m.utime = p.utime;
  m.sensor_id = sensor_id;
  m.distance_m = p.distance_m;
  m.height_m = p.height_m;
  m.raw_height_m = p.raw_height_m;
  m.body_heave_m = p.body_heave_m;
  m.body_pitch_rad = p.body_pitch_rad;
  m.valid = p.valid;
  encode_into(m, buf);
}

void encode_roughness(const RoughnessSegment& s, int64_t utime, const std::string& sensor_id, std::vector<uint8_t>* buf) {
  road_roughness_t m;
  m.utime = utime;
  m.sensor_id = sensor_id;
  m.start_m = s.start_m;
  m.end_m = s.end_m;
  m.iri_m_per_km = s.iri_m_per_km;
  m.valid_fraction = s.valid_fraction;
  m.valid = s.valid;
  encode_into(m, buf);
}

void encode_preview(const Preview& p, std::vector<uint8_t>* buf) {
  road_preview_t m;
  m.utime = p.utime;
  m.front_axle_distance_m = p.front_axle_distance_m;
  m.speed_mps = p.speed_mps;
  m.spacing_m = p.spacing_m;
  m.num_points = static_cast<int32_t>(p.height_m.size());
  m.height_m = p.height_m;
  m.valid.assign(p.valid.begin(), p.valid.end());
  encode_into(m, buf);
}

void encode_status(int64_t utime, int8_t state, const std::string& mode, int32_t fault_flags,
                   const LearntOffsets& offsets, const std::vector<ChannelCounts>& channels,
                   std::vector<uint8_t>* buf) {
  estimator_status_t m;
  m.utime = utime;
  m.state = state;
  m.mode = mode;
  m.fault_flags = fault_flags;
  m.accel_x_offset_mps2 = std::isfinite(offsets.accel_x_offset_mps2) ? offsets.accel_x_offset_mps2 : 0.0;
  m.gyro_bias_radps = std::isfinite(offsets.gyro_bias_radps) ? offsets.gyro_bias_radps : 0.0;
  m.num_channels = static_cast<int32_t>(channels.size());
  for (const ChannelCounts& c : channels) {
    channel_status_t s;
    s.channel = c.channel;
    s.message_count = c.message_count;
    s.rate_hz = c.rate_hz;
    s.dropped_count = c.dropped_count;
    s.invalid_count = c.invalid_count;
    s.rejected_count = c.rejected_count;
    s.last_utime = c.last_utime;
    s.gap_count = c.gap_count;
    m.channels.push_back(s);
  }
  encode_into(m, buf);
}

}  // namespace roadprofile
