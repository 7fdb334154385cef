#include "estimator/offline_travel.hpp"

#include <lcm/lcm-cpp.hpp>

#include <stdexcept>

#include "estimator/estimator_node.hpp"

namespace roadprofile {

TravelTrack smoothed_travel(const SystemConfig& config, const std::string& log_path) {
  lcm::LogFile in(log_path, "r");
  if (!in.good()) throw std::runtime_error(log_path + ": cannot read as an LCM log");
  SpeedSmoother recorder(config.estimator);
  // The same node as the replay, so that the recorded samples are exactly the ones the second
  // pass will see (same rejections, same restarts).
  EstimatorNode node(config, [](const std::string&, const std::vector<uint8_t>&) {});
  node.estimator().record_travel(&recorder);
  while (const lcm::LogEvent* ev = in.readNextEvent()) {
    node.on_message(ev->channel, ev->data, ev->datalen);
    node.on_clock(ev->timestamp);
  }
  return recorder.smooth();
}

}  // namespace roadprofile
