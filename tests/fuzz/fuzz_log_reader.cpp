// libFuzzer target: the bytes as an LCM log file, read with lcm::LogFile up to wherever it breaks
// and replayed through the estimator process's logic, as roadprofile-estimator --replay does.
#include <lcm/lcm-cpp.hpp>
#include <unistd.h>

#include <cstdio>

#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  char path[] = "/tmp/rp_fuzz_log_XXXXXX";
  const int fd = mkstemp(path);
  if (fd < 0) return 0;
  if (write(fd, data, size) != static_cast<ssize_t>(size)) { close(fd); unlink(path); return 0; }
  close(fd);
  for (roadprofile::EstimatorMode mode : fuzz::kModes) {
    lcm::LogFile log(path, "r");
    if (log.good()) {
      roadprofile::EstimatorNode node = fuzz::make_node(mode);
      while (const lcm::LogEvent* ev = log.readNextEvent()) {
        node.on_message(ev->channel, ev->data, ev->datalen);
        node.on_clock(ev->timestamp);
      }
    }
  }
  unlink(path);
  return 0;
}
