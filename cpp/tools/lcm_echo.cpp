// rp-lcm-echo: the C++ side of the cross-language round-trip tests of the message contract.
//   rp-lcm-echo --bus URL --count N      receive N messages on channels ending in "_TO_CPP",
//                                        decode them as the type their fingerprint names,
//                                        re-encode and publish them on "<base>_FROM_CPP"
//   rp-lcm-echo --log-in A --log-out B   the same from log A to log B
// Undecodable messages are reported on stderr with the channel and are not echoed.
#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "roadprofile/corner_accel_t.hpp"
#include "roadprofile/estimator_status_t.hpp"
#include "roadprofile/imu_t.hpp"
#include "roadprofile/laser_height_t.hpp"
#include "roadprofile/road_preview_t.hpp"
#include "roadprofile/road_profile_t.hpp"
#include "roadprofile/road_roughness_t.hpp"
#include "roadprofile/sim_truth_t.hpp"
#include "roadprofile/vehicle_speed_t.hpp"

namespace {

template <typename T>
std::optional<std::vector<uint8_t>> reencode_as(const void* data, int size) {
  T msg;
  try {
    if (msg.decode(data, 0, size) != size) return std::nullopt;
  } catch (const std::exception&) {  // a corrupt string length makes lcm-gen's decoder throw
    return std::nullopt;
  }
  std::vector<uint8_t> out(msg.getEncodedSize());
  if (msg.encode(out.data(), 0, static_cast<int>(out.size())) < 0) return std::nullopt;
  return out;
}

template <typename... Ts>
std::optional<std::vector<uint8_t>> reencode(const void* data, int size) {
  if (size < 8) return std::nullopt;
  int64_t fp = 0;
  // LCM fingerprints are big-endian on the wire.
  for (int i = 0; i < 8; ++i) fp = (fp << 8) | static_cast<const uint8_t*>(data)[i];
  std::optional<std::vector<uint8_t>> out;
  ((!out && fp == Ts::getHash() ? (out = reencode_as<Ts>(data, size), true) : false), ...);
  return out;
}

std::optional<std::vector<uint8_t>> reencode_any(const void* data, int size) {
  using namespace roadprofile;
  return reencode<laser_height_t, imu_t, corner_accel_t, vehicle_speed_t, road_profile_t,
                  road_preview_t, estimator_status_t, sim_truth_t, road_roughness_t>(data, size);
}

std::string out_channel(const std::string& in) {
  const std::string suffix = "_TO_CPP";
  if (in.size() > suffix.size() && in.compare(in.size() - suffix.size(), suffix.size(), suffix) == 0)
    return in.substr(0, in.size() - suffix.size()) + "_FROM_CPP";
  return in + "_FROM_CPP";
}

int usage() {
  std::cerr << "usage: rp-lcm-echo --bus URL --count N | --log-in IN.lcmlog --log-out OUT.lcmlog\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string bus, log_in, log_out;
  int count = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--bus") bus = argv[i + 1];
    else if (a == "--count") count = std::stoi(argv[i + 1]);
    else if (a == "--log-in") log_in = argv[i + 1];
    else if (a == "--log-out") log_out = argv[i + 1];
    else return usage();
  }
  if (!log_in.empty() && !log_out.empty()) {
    lcm::LogFile in(log_in, "r"), out(log_out, "w");
    if (!in.good() || !out.good()) { std::cerr << "rp-lcm-echo: cannot open logs\n"; return 1; }
    int n = 0;
    while (const lcm::LogEvent* ev = in.readNextEvent()) {
      auto bytes = reencode_any(ev->data, ev->datalen);
      if (!bytes) { std::cerr << "rp-lcm-echo: cannot decode message on " << ev->channel << "\n"; continue; }
      lcm::LogEvent o = *ev;
      o.channel = out_channel(ev->channel);
      o.data = bytes->data();
      o.datalen = static_cast<int32_t>(bytes->size());
      out.writeEvent(&o);
      ++n;
    }
    std::printf("echoed %d events\n", n);
    return 0;
  }
  if (bus.empty() || count <= 0) return usage();
  lcm::LCM lc(bus);
  if (!lc.good()) { std::cerr << "rp-lcm-echo: cannot open LCM at " << bus << "\n"; return 1; }
  int n = 0;
  struct Handler {
    lcm::LCM* lc;
    int* n;
    void on(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
      auto bytes = reencode_any(rbuf->data, rbuf->data_size);
      if (!bytes) { std::cerr << "rp-lcm-echo: cannot decode message on " << channel << "\n"; ++*n; return; }
      lc->publish(out_channel(channel), bytes->data(), static_cast<unsigned>(bytes->size()));
      ++*n;
    }
  } h{&lc, &n};
  lc.subscribe(".*_TO_CPP", &Handler::on, &h)->setQueueCapacity(1000);
  std::printf("ready\n");
  std::fflush(stdout);
  while (n < count) {
    if (lc.handleTimeout(10000) <= 0) { std::cerr << "rp-lcm-echo: timed out\n"; return 1; }
  }
  return 0;
}
