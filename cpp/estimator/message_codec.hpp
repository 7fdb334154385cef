// LCM bytes <-> the core's sample structs. Decoding checks the fingerprint (a message of another
// type on a channel is rejected, not misread) and that the whole buffer was consumed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/estimator.hpp"
#include "core/roughness/segment_iri.hpp"
#include "core/samples.hpp"

namespace roadprofile {

bool decode_imu(const void* data, int size, ImuSample* out);
bool decode_corner_accel(const void* data, int size, CornerAccelSample* out);
bool decode_speed(const void* data, int size, SpeedSample* out);
bool decode_laser(const void* data, int size, int laser_index, LaserSample* out);
// The instant a message of one of the config's sensor channels (IMU, corners, speed, a laser)
// was measured; false for another channel or a message that does not decode.
bool sensor_utime(const SystemConfig& c, const std::string& channel, const void* data, int size, int64_t* utime);

// Encoders write into `buf` (resized as needed; reused between calls, so no allocation once warm).
void encode_profile(const ProfilePoint& p, const std::string& sensor_id, std::vector<uint8_t>* buf);
void encode_preview(const Preview& p, std::vector<uint8_t>* buf);
void encode_roughness(const RoughnessSegment& s, int64_t utime, const std::string& sensor_id, std::vector<uint8_t>* buf);

struct ChannelCounts {
  std::string channel;
  int64_t message_count = 0;
  double rate_hz = 0.0;
  int64_t dropped_count = 0;
  int64_t invalid_count = 0;
  int64_t rejected_count = 0;
  int64_t last_utime = 0;
  int64_t gap_count = 0;
  // Messages since the last accepted one that were counted elsewhere (invalid, rejected): the
  // samples of a gap they account for are not dropped.
  int64_t counted_since_accepted = 0;
};
// The sensors' offsets the filters have learnt (estimator_status_t); non-finite values go out as 0.
struct LearntOffsets {
  double accel_x_offset_mps2 = 0.0;
  double gyro_bias_radps = 0.0;
};
void encode_status(int64_t utime, int8_t state, const std::string& mode, int32_t fault_flags,
                   const LearntOffsets& offsets, const std::vector<ChannelCounts>& channels,
                   std::vector<uint8_t>* buf);

}  // namespace roadprofile
