// The kernel channel filter on real sockets: which LCM packets it lets through.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>
#include <vector>

#include "estimator/channel_socket_filter.hpp"

using namespace roadprofile;

namespace {

// LCM's short-message framing: "LC02", sequence number, channel, NUL, payload.
std::vector<uint8_t> short_message(const std::string& channel, size_t payload_bytes = 40, uint32_t seq = 7) {
  std::vector<uint8_t> p = {'L', 'C', '0', '2', static_cast<uint8_t>(seq >> 24), static_cast<uint8_t>(seq >> 16),
                            static_cast<uint8_t>(seq >> 8), static_cast<uint8_t>(seq)};
  p.insert(p.end(), channel.begin(), channel.end());
  p.push_back(0);
  p.insert(p.end(), payload_bytes, 0xAB);
  return p;
}

struct LoopbackPair {
  int rx = -1, tx = -1;
  sockaddr_in addr{};
  LoopbackPair() {
    rx = socket(AF_INET, SOCK_DGRAM, 0);
    tx = socket(AF_INET, SOCK_DGRAM, 0);
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    bind(rx, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    socklen_t len = sizeof(addr);
    getsockname(rx, reinterpret_cast<sockaddr*>(&addr), &len);
    fcntl(rx, F_SETFL, O_NONBLOCK);
  }
  ~LoopbackPair() { close(rx); close(tx); }
  void send(const std::vector<uint8_t>& p) {
    sendto(tx, p.data(), p.size(), 0, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr));
  }
  // Every packet waiting, each as the first byte after the 8-byte header (the channel's first
  // letter) or its whole text when it is not a short message.
  std::vector<std::vector<uint8_t>> drain() {
    std::vector<std::vector<uint8_t>> out;
    uint8_t buf[2048];
    for (;;) {
      const ssize_t n = recv(rx, buf, sizeof(buf), 0);
      if (n < 0) break;
      out.emplace_back(buf, buf + n);
    }
    return out;
  }
};

std::string channel_of(const std::vector<uint8_t>& p) {
  if (p.size() < 9) return "<short>";
  return std::string(reinterpret_cast<const char*>(p.data()) + 8);
}

}  // namespace

TEST(ChannelSocketFilter, PassesOnlyTheChosenChannelsExactly) {
  LoopbackPair s;
  ASSERT_TRUE(attach_lcm_channel_filter(s.rx, {"LASER_1", "IMU", "VEHICLE_SPEED", "CORNER_ACCEL"}));
  for (const char* ch : {"LASER_1", "ROAD_PROFILE", "IMU", "LASER_10", "LASER_", "IM", "IMU2", "SIM_TRUTH",
                         "VEHICLE_SPEED", "CORNER_ACCEL", "ROAD_PREVIEW"})
    s.send(short_message(ch));
  std::vector<std::string> got;
  for (const auto& p : s.drain()) got.push_back(channel_of(p));
  EXPECT_EQ(got, (std::vector<std::string>{"LASER_1", "IMU", "VEHICLE_SPEED", "CORNER_ACCEL"}));
}

TEST(ChannelSocketFilter, AMessageWithNoPayloadOnAShortChannelStillPasses) {
  // "IMU_" is a prefix of the longer name, whose loads would run past the end of this packet
  // (a load out of bounds ends a filter with "drop"): the shorter name must be tested first.
  LoopbackPair s;
  ASSERT_TRUE(attach_lcm_channel_filter(s.rx, {"IMU_FRONT_AXLE_SENSOR", "IMU_"}));
  s.send(short_message("IMU_", 0));
  s.send(short_message("IMU_FRONT_AXLE_SENSOR", 0));
  std::vector<std::string> got;
  for (const auto& p : s.drain()) got.push_back(channel_of(p));
  EXPECT_EQ(got, (std::vector<std::string>{"IMU_", "IMU_FRONT_AXLE_SENSOR"}));
}

TEST(ChannelSocketFilter, FragmentsAndForeignPacketsPassForLcmToJudge) {
  LoopbackPair s;
  ASSERT_TRUE(attach_lcm_channel_filter(s.rx, {"IMU"}));
  std::vector<uint8_t> fragment = short_message("ROAD_PROFILE");
  fragment[3] = '3';  // "LC03": a fragment of a long message; only its first one names the channel
  s.send(fragment);
  const std::vector<uint8_t> foreign(32, 0x11);
  s.send(foreign);
  const auto got = s.drain();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], fragment);
  EXPECT_EQ(got[1], foreign);
}

TEST(ChannelSocketFilter, TooManyNamesToJumpOverGiveNoProgramRatherThanAWrongOne) {
  std::vector<std::string> many;
  for (int i = 0; i < 40; ++i) many.push_back("CHANNEL_NUMBER_" + std::to_string(i));
  EXPECT_TRUE(lcm_channel_filter_program(many).empty());
  EXPECT_FALSE(lcm_channel_filter_program({"IMU"}).empty());
}

TEST(ChannelSocketFilter, FindsLcmsReceiveSocketAndLcmStillReceivesThroughTheFilter) {
  // Real LCM on loopback (ttl=0), on a port of its own.
  const int port = 20000 + static_cast<int>(getpid() % 20000);
  const std::string url = "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0";
  lcm::LCM rx(url), tx(url);
  ASSERT_TRUE(rx.good() && tx.good()) << "LCM multicast on loopback: ip route add 224.0.0.0/4 dev lo";
  std::multiset<std::string> got;
  struct H {
    std::multiset<std::string>* got;
    void on(const lcm::ReceiveBuffer*, const std::string& ch) { got->insert(ch); }
  } h{&got};
  rx.subscribe("IMU", &H::on, &h);
  rx.subscribe("ROAD_PROFILE", &H::on, &h);  // subscribed in LCM, but the filter drops it
  const std::vector<int> fds = multicast_receive_sockets();
  ASSERT_EQ(fds.size(), 1u) << "one receive socket (tx has not subscribed)";
  ASSERT_TRUE(attach_lcm_channel_filter(fds[0], {"IMU"}));
  const uint8_t payload[4] = {1, 2, 3, 4};
  for (int i = 0; i < 5; ++i) {
    tx.publish("ROAD_PROFILE", payload, sizeof(payload));
    tx.publish("IMU", payload, sizeof(payload));
  }
  while (rx.handleTimeout(200) > 0) {}
  EXPECT_EQ(got.count("IMU"), 5u);
  EXPECT_EQ(got.count("ROAD_PROFILE"), 0u);
}
