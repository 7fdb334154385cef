#include "estimator/offline_travel.hpp"

#include <lcm/lcm-cpp.hpp>

#include <stdexcept>

#include "estimator/estimator_node.hpp"
#include "estimator/measured_order.hpp"

namespace roadprofile {

TravelTrack smoothed_travel(const SystemConfig& config, const std::string& log_path) {
  lcm::LogFile in(log_path, "r");
  if (!in.good()) throw std::runtime_error(log_path + ": cannot read as an LCM log");
  SpeedSmoother recorder(config.estimator);
  // The same node as the replay, fed in the same (measured) order, so that the recorded samples
  // are exactly the ones the second pass will see (same rejections, same restarts).
  EstimatorNode node(config, [](const std::string&, const std::vector<uint8_t>&) {});
  node.estimator().record_travel(&recorder);
  MeasuredOrder measured(config, [&](const std::string& ch, const void* data, int size) { node.on_message(ch, data, size); });
  while (const lcm::LogEvent* ev = in.readNextEvent()) {
    measured.add(ev->channel, ev->data, ev->datalen, ev->timestamp);
    node.on_clock(ev->timestamp);
  }
  measured.flush();
  return recorder.smooth();
}

}  // namespace roadprofile
