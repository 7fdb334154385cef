// The estimator process's logic without its I/O: routes each raw message of a channel to the core,
// counts per channel what was received, dropped, invalid and rejected, and hands the outputs
// (ROAD_PROFILE, ROAD_PREVIEW, ESTIMATOR_STATUS) to a publish callback. Live mode and replay both
// drive this same class, so they give the same numbers.
#pragma once

#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/estimator.hpp"
#include "core/roughness/segment_iri.hpp"
#include "estimator/message_codec.hpp"

namespace roadprofile {

class EstimatorNode {
 public:
  using Publish = std::function<void(const std::string& channel, const std::vector<uint8_t>& data)>;
  EstimatorNode(const SystemConfig& config, Publish publish);

  // One message as received. Never throws; bad bytes are counted as rejected.
  void on_message(const std::string& channel, const void* data, int size);
  // Called with the arrival clock (wall clock live, log timestamps in replay): publishes the
  // status when due.
  void on_clock(int64_t arrival_utime);
  // The input has ended (end of a replayed log): publishes what still waits for other channels.
  void finish();
  // The input channels to subscribe to.
  std::vector<std::string> input_channels() const;
  const std::vector<ChannelCounts>& counts() const { return counts_; }
  int64_t profiles_published() const { return profiles_published_; }
  // Laser messages that decoded: each is owed a ROAD_PROFILE point.
  int64_t lasers_decoded() const { return lasers_decoded_; }
  // The newest status in one line (state, faults by name, input rates, points published): what
  // the live process logs every few seconds.
  const std::string& health() const { return health_; }
  // The core, for offline use (Estimator::record_travel / use_travel).
  Estimator& estimator() { return est_; }

 private:
  enum class Kind { kImu, kCorner, kSpeed, kLaser };
  struct Route { Kind kind; size_t counts_index; int laser_index; int64_t period_us; };
  void count(const Route& r, InputResult result, int64_t utime);
  void publish_status(int64_t arrival_utime);
  void publish_ready_points();
  // A point on ROAD_PROFILE: its laser's IRI segments, and ROAD_ROUGHNESS for those it completes.
  void published(const ProfilePoint& p);
  void flush_quiet();

  Estimator est_;
  Publish publish_;
  std::unordered_map<std::string, Route> routes_;
  std::vector<ChannelCounts> counts_;
  std::vector<int64_t> counts_at_last_status_;
  std::vector<uint8_t> buf_;
  ProfilePoint point_;
  int64_t next_preview_utime_ = INT64_MIN;
  int64_t preview_period_us_;
  int64_t next_status_utime_ = INT64_MIN;
  int64_t last_status_utime_ = INT64_MIN;
  int64_t status_period_us_;
  int64_t gap_us_;  // a longer gap in a channel's samples is an outage or a clock jump, not drops
  int64_t profiles_published_ = 0, lasers_decoded_ = 0;
  std::vector<SegmentIri> roughness_;  // per laser
  std::string health_ = "STARTING, no status yet";
  // Arrival time of the newest message, and whether one came since the last clock tick: a
  // stream quiet for the reorder window is flushed.
  int64_t last_message_arrival_ = INT64_MIN;
  // Per input channel: its message count at the last clock tick and when it last grew (arrival
  // clock): a channel silent on that clock is reported, whatever its data time says.
  std::vector<int64_t> count_at_clock_, channel_arrival_;
  bool message_since_clock_ = false, flushed_ = true;
};

}  // namespace roadprofile
