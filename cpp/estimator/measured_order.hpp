// A log's sensor messages in the order they were measured, as far as the reorder window reaches,
// not in the order the sensors' network delivered them (what the log holds). For replays that
// have the whole log (--offline); live, the estimator cannot wait.
//
// Each sensor message waits until the log's clock is a reorder window past its arrival: by then
// whatever was measured before it and came within the window is here too. What waits goes on in
// utime order (a channel's own order where utimes are equal). Other messages go on at once.
#pragma once

#include <cstdint>
#include <functional>
#include <queue>
#include <set>
#include <string>
#include <vector>

#include "core/params.hpp"

namespace roadprofile {

class MeasuredOrder {
 public:
  using Sink = std::function<void(const std::string& channel, const void* data, int size)>;
  MeasuredOrder(const SystemConfig& config, Sink sink);
  // One event of the log, received at log_time_us.
  void add(const std::string& channel, const void* data, int size, int64_t log_time_us);
  // Everything that waits (the end of the log).
  void flush() { release(INT64_MIN); }

 private:
  struct Held {
    int64_t utime, arrived;
    uint64_t seq;
    std::string channel;
    std::vector<uint8_t> data;
  };
  struct Later {
    bool operator()(const Held& a, const Held& b) const { return a.utime != b.utime ? a.utime > b.utime : a.seq > b.seq; }
  };
  // Hands on what waits, earliest measured first, while the earliest to arrive has waited a
  // window at `now` (all of it for INT64_MIN).
  void release(int64_t now);

  const SystemConfig& config_;
  Sink sink_;
  int64_t window_us_;
  std::priority_queue<Held, std::vector<Held>, Later> held_;
  std::multiset<int64_t> arrivals_;  // of what is held
  uint64_t seq_ = 0;
};

}  // namespace roadprofile
