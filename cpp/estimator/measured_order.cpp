#include "estimator/measured_order.hpp"

#include "estimator/message_codec.hpp"

namespace roadprofile {

MeasuredOrder::MeasuredOrder(const SystemConfig& config, Sink sink)
    : config_(config), sink_(std::move(sink)),
      window_us_(static_cast<int64_t>(config.estimator.reorder_window_s * 1e6)) {}

void MeasuredOrder::add(const std::string& channel, const void* data, int size, int64_t log_time_us) {
  int64_t utime = 0;
  if (!sensor_utime(config_, channel, data, size, &utime)) {
    sink_(channel, data, size);
    return;
  }
  // The log's clock went back (a logger restarted into the same file): what waits is older.
  if (!held_.empty() && log_time_us < *arrivals_.rbegin()) release(INT64_MIN);
  const auto* b = static_cast<const uint8_t*>(data);
  held_.push({utime, log_time_us, seq_++, channel, std::vector<uint8_t>(b, b + size)});
  arrivals_.insert(log_time_us);
  release(log_time_us);
}

void MeasuredOrder::release(int64_t now) {
  while (!held_.empty() && (now == INT64_MIN || *arrivals_.begin() <= now - window_us_)) {
    const Held& h = held_.top();
    arrivals_.erase(arrivals_.find(h.arrived));
    sink_(h.channel, h.data.data(), static_cast<int>(h.data.size()));
    held_.pop();
  }
}

}  // namespace roadprofile
