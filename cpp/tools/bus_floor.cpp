// rp-bus-floor: the live benchmark's floor (python -m roadprofile.bench.latency). The estimator's
// LCM I/O without the estimation: the same subscriptions, queue and kernel channel filter on the
// config's input channels, every message decoded, and for each laser message a ROAD_PROFILE with
// the laser's utime and id published at once. What the estimator's latency and CPU cost beyond
// this is the estimation's.
//   rp-bus-floor --lcm-url URL [--config FILE]
#include <lcm/lcm-cpp.hpp>

#include <sched.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include "config/config_loader.hpp"
#include "estimator/channel_socket_filter.hpp"
#include "roadprofile/corner_accel_t.hpp"
#include "roadprofile/imu_t.hpp"
#include "roadprofile/laser_height_t.hpp"
#include "roadprofile/road_profile_t.hpp"
#include "roadprofile/vehicle_speed_t.hpp"

using namespace roadprofile;

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

struct Floor {
  lcm::LCM* lc;
  std::string profile_channel;
  std::vector<uint8_t> buf;
  long published = 0;
  void laser(const lcm::ReceiveBuffer* rb, const std::string&, const laser_height_t* m) {
    road_profile_t p{};
    p.utime = m->utime;
    p.sensor_id = m->sensor_id;
    p.valid = m->valid;
    buf.resize(static_cast<size_t>(p.getEncodedSize()));
    p.encode(buf.data(), 0, static_cast<int>(buf.size()));
    lc->publish(profile_channel, buf.data(), static_cast<unsigned>(buf.size()));
    ++published;
    (void)rb;
  }
  void imu(const lcm::ReceiveBuffer*, const std::string&, const imu_t*) {}
  void corner(const lcm::ReceiveBuffer*, const std::string&, const corner_accel_t*) {}
  void speed(const lcm::ReceiveBuffer*, const std::string&, const vehicle_speed_t*) {}
};
}  // namespace

int main(int argc, char** argv) {
  std::string url, config_path = default_config_path();
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--lcm-url") url = argv[i + 1];
    else if (a == "--config") config_path = argv[i + 1];
    else { std::fprintf(stderr, "usage: rp-bus-floor --lcm-url URL [--config FILE]\n"); return 2; }
  }
  if (url.empty()) { std::fprintf(stderr, "usage: rp-bus-floor --lcm-url URL [--config FILE]\n"); return 2; }
  SystemConfig c;
  try {
    c = load_config(config_path);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "rp-bus-floor: %s\n", e.what());
    return 2;
  }
  // As the estimator by default: this thread and LCM's receive thread on the start core.
  cpu_set_t set;
  CPU_ZERO(&set);
  const int core = sched_getcpu();
  if (core >= 0) {
    CPU_SET(core, &set);
    sched_setaffinity(0, sizeof(set), &set);
  }
  lcm::LCM lc(url);
  if (!lc.good()) { std::fprintf(stderr, "rp-bus-floor: cannot open LCM at %s\n", url.c_str()); return 1; }
  Floor f{&lc, c.estimator.profile_channel, {}, 0};
  std::vector<std::string> inputs = {c.sensors.imu_channel, c.sensors.corner_accel_channel, c.sensors.speed_channel};
  lc.subscribe(c.sensors.imu_channel, &Floor::imu, &f)->setQueueCapacity(2000);
  lc.subscribe(c.sensors.corner_accel_channel, &Floor::corner, &f)->setQueueCapacity(2000);
  lc.subscribe(c.sensors.speed_channel, &Floor::speed, &f)->setQueueCapacity(2000);
  for (const LaserParams& l : c.lasers) {
    lc.subscribe(l.channel, &Floor::laser, &f)->setQueueCapacity(2000);
    inputs.push_back(l.channel);
  }
  for (int fd : multicast_receive_sockets()) attach_lcm_channel_filter(fd, inputs);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  while (!g_stop) lc.handleTimeout(50);
  return 0;
}
