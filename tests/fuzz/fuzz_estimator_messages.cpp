// libFuzzer target: a sequence of messages [channel byte][length byte][bytes...] decoded and
// handled by the estimator process's logic, exactly as they would arrive on the bus.
#include <cstddef>
#include <cstdint>

#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  for (roadprofile::EstimatorMode mode : fuzz::kModes) {
    roadprofile::EstimatorNode node = fuzz::make_node(mode);
    size_t i = 0;
    int64_t clock = 0;
    while (i + 2 <= size) {
      const char* ch = fuzz::channel_for(data[i]);
      const size_t len = std::min<size_t>(data[i + 1], size - i - 2);
      node.on_message(ch, data + i + 2, static_cast<int>(len));
      clock += 5000;
      node.on_clock(clock);
      i += 2 + len;
    }
  }
  return 0;
}
