// rp-soak: hours of simulated data through the estimator process's logic (EstimatorNode: decode,
// estimate, encode), as fast as possible, without a log on disk. Prints resident memory and time
// per message near the start and at the end, the range of the heave and pitch estimates, and any
// non-finite output. A simple flat-ish road (sines) and noisy sensors at the paper's rates.
// With --output PATH it writes the same data as an LCM log to PATH instead (6.2 GB for 24 h), for
// roadprofile-estimator --replay: the same soak through the real binary and its log I/O.
//   rp-soak [--hours 24] [--output PATH]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include "estimator/estimator_node.hpp"
#include "roadprofile/corner_accel_t.hpp"
#include "roadprofile/imu_t.hpp"
#include "roadprofile/laser_height_t.hpp"
#include "roadprofile/road_profile_t.hpp"
#include "roadprofile/vehicle_speed_t.hpp"

using namespace roadprofile;

namespace {
long rss_kb() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return resident * sysconf(_SC_PAGESIZE) / 1024;
}
template <typename T>
std::vector<uint8_t> enc(const T& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}
}  // namespace

int main(int argc, char** argv) {
  double hours = 24.0;
  std::string log_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--hours" || a == "--output" || a == "-o") && i + 1 >= argc) {
      std::fprintf(stderr, "rp-soak: %s needs a value\n", a.c_str());
      return 2;
    }
    if (a == "--hours") hours = std::atof(argv[++i]);
    else if (a == "--output" || a == "-o") log_path = argv[++i];
    else {
      std::fprintf(stderr, "usage: rp-soak [--hours 24] [-o|--output PATH]\n");
      return a == "--help" || a == "-h" ? 0 : 2;
    }
  }
  std::unique_ptr<lcm::LogFile> log;
  if (!log_path.empty()) {
    log = std::make_unique<lcm::LogFile>(log_path, "w");
    if (!log->good()) { std::fprintf(stderr, "rp-soak: cannot write %s\n", log_path.c_str()); return 2; }
  }
  SystemConfig cfg;  // the paper's defaults
  double heave_min = 1e9, heave_max = -1e9, pitch_min = 1e9, pitch_max = -1e9;
  long nonfinite = 0, profiles = 0;
  EstimatorNode node(cfg, [&](const std::string& ch, const std::vector<uint8_t>& data) {
    if (ch != cfg.estimator.profile_channel) return;
    road_profile_t p;
    p.decode(data.data(), 0, static_cast<int>(data.size()));
    ++profiles;
    if (!std::isfinite(p.height_m) || !std::isfinite(p.distance_m) || !std::isfinite(p.body_heave_m) ||
        !std::isfinite(p.body_pitch_rad)) ++nonfinite;
    if (!p.valid) return;
    heave_min = std::min(heave_min, p.body_heave_m); heave_max = std::max(heave_max, p.body_heave_m);
    pitch_min = std::min(pitch_min, p.body_pitch_rad); pitch_max = std::max(pitch_max, p.body_pitch_rad);
  });
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0.0, 1.0);
  const int64_t t0 = 1'700'000'000'000'000;
  const int64_t steps = static_cast<int64_t>(hours * 3600 * 200);
  const double v = 15.0;
  imu_t imu; corner_accel_t corner; laser_height_t l1, l2; vehicle_speed_t sp;
  l1.sensor_id = "LASER_1"; l2.sensor_id = "LASER_2";
  long rss_start = 0;
  double us_start = 0;
  auto clock = std::chrono::steady_clock::now();
  int64_t msgs = 0, msgs_window = 0;
  const int64_t report_every = 200 * 600;  // 10 minutes of data
  std::printf("soak: %.1f h of data (%lld sensor instants, ~%lld messages)\n", hours, (long long)steps, (long long)(steps * 4 + steps / 40));
  for (int64_t k = 0; k < steps; ++k) {
    const int64_t t = t0 + k * 5000;
    const double ts = k * 0.005;
    // Body gently bouncing over a gently rolling road: heave and pitch at the body modes.
    const double z = 0.003 * std::sin(2 * M_PI * 1.1 * ts), th = 0.002 * std::sin(2 * M_PI * 1.3 * ts);
    const double zdd = -std::pow(2 * M_PI * 1.1, 2) * z, thd = 0.002 * 2 * M_PI * 1.3 * std::cos(2 * M_PI * 1.3 * ts);
    const double thdd = -std::pow(2 * M_PI * 1.3, 2) * th;
    imu.utime = t;
    imu.accel_mps2[0] = -9.80665 * std::sin(th) + 0.01 * n(rng);
    imu.accel_mps2[1] = 0;
    imu.accel_mps2[2] = (9.80665 + zdd) * std::cos(th) + 0.02 * n(rng) + 0.03;
    imu.gyro_radps[0] = imu.gyro_radps[2] = 0;
    imu.gyro_radps[1] = thd + 0.003 * n(rng) + 0.001;
    corner.utime = t;
    for (int i = 0; i < 4; ++i) {
      const double bx = i < 2 ? 1.021 : -1.682;
      corner.body_mps2[i] = imu.accel_mps2[2] - thdd * bx + 0.02 * n(rng);
      corner.wheel_mps2[i] = 9.80665 + 0.5 * n(rng);
    }
    const double h1 = 0.45 + z - 2.021 * std::sin(th), h2 = (0.45 + z - 1.631 * std::sin(th)) / std::cos(0.342 - th);
    l1.utime = t; l1.distance_m = h1 + 0.0001 * n(rng); l1.valid = true;
    l2.utime = t; l2.distance_m = h2 + 0.0001 * n(rng); l2.valid = true;
    auto send = [&](const char* channel, const std::vector<uint8_t>& data) {
      if (log) {
        lcm::LogEvent ev;
        ev.eventnum = msgs;
        ev.timestamp = t;
        ev.channel = channel;
        ev.datalen = static_cast<int32_t>(data.size());
        ev.data = const_cast<uint8_t*>(data.data());
        log->writeEvent(&ev);
      } else {
        node.on_message(channel, data.data(), static_cast<int>(data.size()));
      }
      ++msgs;
    };
    send("IMU", enc(imu));
    send("CORNER_ACCEL", enc(corner));
    send("LASER_1", enc(l1));
    send("LASER_2", enc(l2));
    if (k % 40 == 20) {  // the GPS sample of 0.1 s ago
      sp.utime = t - 100000; sp.speed_mps = v + 0.05 * n(rng); sp.valid = true;
      send("VEHICLE_SPEED", enc(sp));
    }
    if (!log) node.on_clock(t);
    if ((k + 1) % report_every == 0) {
      const auto now = std::chrono::steady_clock::now();
      const double us = std::chrono::duration<double, std::micro>(now - clock).count() / double(msgs - msgs_window);
      clock = now;
      msgs_window = msgs;
      if ((k + 1) == report_every) { rss_start = rss_kb(); us_start = us; }
      if ((k + 1) % (report_every * 6) == 0 || k + 1 == steps)
        std::printf("  %6.1f h: resident %ld kB, %.3f us/message\n", (k + 1) * 0.005 / 3600, rss_kb(), us);
    }
  }
  if (log) {
    std::printf("soak: wrote %lld messages (%.1f h of data) to %s\n", (long long)msgs, hours, log_path.c_str());
    return 0;
  }
  const double us_end = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - clock).count() /
                        double(std::max<int64_t>(1, msgs - msgs_window));
  std::printf("soak result: resident %ld kB after 10 min of data, %ld kB at the end; %.3f us/message at the start, "
              "%.3f at the end;\n  heave estimate in [%.1f, %.1f] mm, pitch in [%.2f, %.2f] mrad; %ld profile points, "
              "%ld non-finite\n",
              rss_start, rss_kb(), us_start, msgs > msgs_window ? us_end : us_start, 1e3 * heave_min, 1e3 * heave_max,
              1e3 * pitch_min, 1e3 * pitch_max, profiles, nonfinite);
  return nonfinite == 0 ? 0 : 1;
}
