// ESTIMATOR_STATUS counts what it says (issue #22): each message in at most one counter, a clock
// jump or an outage one event, and the start-up warm-up (outputs valid) not DEGRADED.
#include <gtest/gtest.h>

#include <vector>

#include "estimator/estimator_node.hpp"
#include "roadprofile/estimator_status_t.hpp"
#include "roadprofile/imu_t.hpp"

namespace roadprofile {
namespace {

struct Bus {
  std::vector<estimator_status_t> status;
};

std::vector<uint8_t> imu_message(int64_t utime) {
  imu_t m{};
  m.utime = utime;
  m.accel_mps2[2] = 9.81;
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

const ChannelCounts& imu_counts(const EstimatorNode& n) { return n.counts()[0]; }

TEST(EstimatorNode, EachMessageIsCountedOnceAndAClockJumpIsOneGap) {
  SystemConfig c;
  EstimatorNode node(c, [](const std::string&, const std::vector<uint8_t>&) {});
  const int64_t t0 = 1'700'000'000'000'000, p = 5000;
  int64_t t = t0;
  auto send = [&](int64_t utime) {
    const std::vector<uint8_t> b = imu_message(utime);
    node.on_message(c.sensors.imu_channel, b.data(), static_cast<int>(b.size()));
  };
  for (int i = 0; i < 100; ++i, t += p) send(t);
  // Three samples never come: three dropped.
  t += 3 * p;
  for (int i = 0; i < 10; ++i, t += p) send(t);
  EXPECT_EQ(imu_counts(node).dropped_count, 3);
  // A sample whose bytes were garbled on the way: rejected, and not also dropped.
  {
    std::vector<uint8_t> b = imu_message(t);
    b[0] ^= 0xff;  // the type's fingerprint
    node.on_message(c.sensors.imu_channel, b.data(), static_cast<int>(b.size()));
    t += p;
  }
  for (int i = 0; i < 10; ++i, t += p) send(t);
  EXPECT_EQ(imu_counts(node).rejected_count, 1);
  EXPECT_EQ(imu_counts(node).dropped_count, 3);
  // The clock jumps forward an hour: one gap, not 720,000 drops.
  t += 3'600'000'000;
  for (int i = 0; i < 10; ++i, t += p) send(t);
  EXPECT_EQ(imu_counts(node).gap_count, 1);
  EXPECT_EQ(imu_counts(node).dropped_count, 3);
  EXPECT_EQ(imu_counts(node).message_count, 131);
}

}  // namespace
}  // namespace roadprofile
