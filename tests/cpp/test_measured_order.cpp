// --offline's measured order (estimator/measured_order.hpp): a log's sensor messages handed on by
// the instant they were measured, each channel's own order kept, nothing lost or held past the
// reorder window of the log's clock.
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "estimator/measured_order.hpp"
#include "roadprofile/imu_t.hpp"
#include "roadprofile/vehicle_speed_t.hpp"

namespace roadprofile {
namespace {

template <class T>
std::vector<uint8_t> encoded(T m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

std::vector<uint8_t> imu(int64_t utime) {
  imu_t m{};
  m.utime = utime;
  return encoded(m);
}

std::vector<uint8_t> speed(int64_t utime) {
  vehicle_speed_t m{};
  m.utime = utime;
  return encoded(m);
}

TEST(MeasuredOrder, LateChannelsGoInWhereTheyWereMeasured) {
  SystemConfig c;
  const int64_t w = static_cast<int64_t>(c.estimator.reorder_window_s * 1e6);
  std::vector<std::pair<std::string, std::vector<uint8_t>>> out;
  int64_t now = 0;
  std::vector<int64_t> handed_at;
  MeasuredOrder order(c, [&](const std::string& ch, const void* d, int n) {
    const auto* b = static_cast<const uint8_t*>(d);
    out.emplace_back(ch, std::vector<uint8_t>(b, b + n));
    handed_at.push_back(now);
  });
  // 200 Hz IMU on time; a 5 Hz speed 100 ms late; an unknown channel, which goes on at once.
  const int64_t t0 = 1'700'000'000'000'000, p = 5000;
  for (int i = 0; i < 400; ++i) {
    const int64_t t = t0 + i * p;
    now = t;
    order.add(c.sensors.imu_channel, imu(t).data(), static_cast<int>(imu(t).size()), now);
    if (i % 40 == 20) {
      const int64_t measured_at = t - 100'000;
      order.add(c.sensors.speed_channel, speed(measured_at).data(), static_cast<int>(speed(measured_at).size()), now);
    }
    if (i == 10) {
      const std::vector<uint8_t> other = {1, 2, 3};
      order.add("SOMETHING_ELSE", other.data(), 3, now);
      ASSERT_EQ(out.back().first, "SOMETHING_ELSE");  // not held
    }
  }
  order.flush();
  // Every message, once: 400 IMU, 10 speed, 1 other.
  ASSERT_EQ(out.size(), 411u);
  // The sensor messages in utime order (the IMU's own order kept), none waiting more than the
  // window after its arrival (the IMU arrives when measured, the speed 100 ms after).
  int64_t last = INT64_MIN;
  int speeds = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    const auto& [ch, b] = out[i];
    if (ch == "SOMETHING_ELSE") continue;
    int64_t u, arrived;
    if (ch == c.sensors.speed_channel) {
      vehicle_speed_t m{};
      ASSERT_GT(m.decode(b.data(), 0, static_cast<int>(b.size())), 0);
      u = m.utime;
      arrived = u + 100'000;
      ++speeds;
    } else {
      imu_t m{};
      ASSERT_GT(m.decode(b.data(), 0, static_cast<int>(b.size())), 0);
      u = arrived = m.utime;
    }
    EXPECT_GE(u, last) << ch;
    EXPECT_LE(handed_at[i] - arrived, w + p) << ch;
    last = u;
  }
  EXPECT_EQ(speeds, 10);
}

TEST(MeasuredOrder, ALoggerRestartHandsOnWhatWaits) {
  SystemConfig c;
  int handed = 0;
  MeasuredOrder order(c, [&](const std::string&, const void*, int) { ++handed; });
  const int64_t t0 = 1'700'000'000'000'000;
  order.add(c.sensors.imu_channel, imu(t0).data(), static_cast<int>(imu(t0).size()), t0);
  order.add(c.sensors.imu_channel, imu(t0 + 5000).data(), static_cast<int>(imu(t0).size()), t0 + 5000);
  EXPECT_EQ(handed, 0);  // within the window: they wait
  // The log's clock goes back an hour: the two are older than anything that can come now.
  order.add(c.sensors.imu_channel, imu(t0).data(), static_cast<int>(imu(t0).size()), t0 - 3'600'000'000);
  EXPECT_EQ(handed, 2);
  order.flush();
  EXPECT_EQ(handed, 3);
}

}  // namespace
}  // namespace roadprofile
