// roadprofile-estimator: the in-car process. Live on LCM, or replaying a log as fast as possible.
#include <lcm/lcm-cpp.hpp>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "config/config_loader.hpp"
#include "estimator/channel_socket_filter.hpp"
#include "estimator/log_file_check.hpp"
#include "estimator/measured_order.hpp"
#include "estimator/offline_travel.hpp"
#include "estimator/command_line.hpp"
#include "estimator/output_file.hpp"
#include "estimator/estimator_node.hpp"

using namespace roadprofile;

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

const char* kAbout = R"(Estimates the road profile from laser height sensors, IMU, corner accelerometers and GPS speed.

Live (default): subscribes to the sensor channels of the config on LCM and publishes ROAD_PROFILE
(every laser sample), ROAD_PREVIEW (estimator.preview_rate_hz) and ESTIMATOR_STATUS (1 Hz).
Replay: processes a log as fast as possible and writes a new log with the input channels copied
through and the outputs added.)";

const char* kFooter = R"(
Exit codes: 0 done; 1 an output could not be written or LCM could not be opened; 2 a bad
argument, config or input log (one line says which and why).)";

int64_t now_utime() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch()).count();
}

int replay(const SystemConfig& config, const std::string& in_path, const std::string& out_path, bool offline,
           double lag_s, bool quiet) {
  if (out_path.empty()) { std::cerr << "roadprofile-estimator: --replay needs --output OUT.lcmlog\n"; return 2; }
  if (in_path == out_path || same_file(in_path, out_path)) {
    std::cerr << "roadprofile-estimator: --output must not be the input log (it would be overwritten)\n";
    return 2;
  }
  long file_size = 0;
  if (const std::string problem = log_file_problem(in_path, &file_size); !problem.empty()) {
    std::cerr << "roadprofile-estimator: " << problem << "\n";
    return 2;
  }
  lcm::LogFile in(in_path, "r");
  if (!in.good()) { std::cerr << "roadprofile-estimator: cannot read " << in_path << " as an LCM log\n"; return 2; }
  // Written beside its final name and renamed over it at the end: a failed replay leaves no
  // partial output and an older OUT as it was.
  OutputFile target(out_path);
  if (!target.ok()) { std::cerr << "roadprofile-estimator: " << target.error() << "\n"; return 1; }
  lcm::LogFile out(target.temp_path(), "w");
  if (!out.good()) {
    target.fail(errno);
    std::cerr << "roadprofile-estimator: " << target.error() << "\n";
    return 1;
  }

  TravelTrack track;
  const bool kalman = config.estimator.mode == EstimatorMode::kKalman;
  if (offline && !kalman) {
    if (!quiet) std::fprintf(stderr, "roadprofile-estimator: offline pass 1 of 2: smoothing speed over %s\n", in_path.c_str());
    try {
      track = smoothed_travel(config, in_path);
    } catch (const std::exception& e) {
      std::cerr << "roadprofile-estimator: " << e.what() << "\n";
      return 2;
    }
    if (!quiet) std::fprintf(stderr, "roadprofile-estimator: offline pass 2 of 2: replay\n");
  }

  int64_t ts = 0;
  int64_t n_in = 0, n_out = 0;
  lcm::LogEvent oev;
  EstimatorNode node(config, [&](const std::string& ch, const std::vector<uint8_t>& data) {
    oev.timestamp = ts;
    oev.channel = ch;
    oev.datalen = static_cast<int32_t>(data.size());
    oev.data = const_cast<uint8_t*>(data.data());
    if (target.ok() && out.writeEvent(&oev) != 0) target.fail(errno);
    ++n_out;
  });
  if (offline && kalman) node.estimator().smooth_offline(lag_s);
  if (offline && !kalman) node.estimator().use_travel(&track);
  const auto t0 = std::chrono::steady_clock::now();
  long next_report = file_size / 10;
  long good_end = 0;  // where the last complete event ended
  // --offline has the whole log: the estimator gets its messages in the order they were measured.
  MeasuredOrder measured(config, [&](const std::string& ch, const void* data, int size) { node.on_message(ch, data, size); });
  while (const lcm::LogEvent* ev = in.readNextEvent()) {
    good_end = std::ftell(in.getFilePtr());
    ts = ev->timestamp;
    if (out.writeEvent(const_cast<lcm::LogEvent*>(ev)) != 0) target.fail(errno);  // inputs copied through
    if (!target.ok()) break;
    if (offline) measured.add(ev->channel, ev->data, ev->datalen, ts);
    else node.on_message(ev->channel, ev->data, ev->datalen);
    node.on_clock(ts);
    ++n_in;
    if (!quiet && file_size > 50'000'000 && std::ftell(in.getFilePtr()) > next_report) {
      std::fprintf(stderr, "  %3ld %%\n", 100 * std::ftell(in.getFilePtr()) / file_size);
      next_report += file_size / 10;
    }
  }
  measured.flush();
  node.finish();
  if (target.ok() && (std::fflush(out.getFilePtr()) != 0 || std::ferror(out.getFilePtr()))) target.fail(errno);
  if (!target.ok()) {
    std::cerr << "roadprofile-estimator: " << target.error() << "\n";
    return 1;
  }
  int64_t inputs = 0;
  for (const ChannelCounts& c : node.counts()) inputs += c.message_count;
  if (inputs == 0) {
    std::string names;
    for (const std::string& ch : node.input_channels()) names += (names.empty() ? "" : ", ") + ch;
    std::cerr << "roadprofile-estimator: " << in_path << " holds none of the input channels (" << names
              << "): a log of another car or project, or a config whose channel names differ (--config)\n";
    return 2;
  }
  if (!target.commit()) {
    std::cerr << "roadprofile-estimator: " << target.error() << "\n";
    return 1;
  }
  const long end = good_end;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (end < file_size) {
    std::fprintf(stderr, "roadprofile-estimator: warning: %s is damaged or truncated at byte %ld of %ld; "
                 "processed the %lld events before it\n", in_path.c_str(), end, file_size, static_cast<long long>(n_in));
  }
  if (!quiet)
    std::fprintf(stderr, "roadprofile-estimator: replayed %lld events in %.2f s (%.0f events/s), wrote %lld outputs to %s\n",
                 static_cast<long long>(n_in), secs, n_in / std::max(secs, 1e-9), static_cast<long long>(n_out),
                 out_path.c_str());
  return 0;
}

constexpr int kStartCore = -1, kNoPinning = -2;

bool pin_to_core(int core) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(core, &set);
  return sched_setaffinity(0, sizeof(set), &set) == 0;
}

// SCHED_FIFO at `priority` and all memory locked, before LCM starts its receive thread (which
// inherits the policy). False with a one-line reason naming what is missing.
bool go_realtime(int priority, std::string* why) {
  sched_param sp{};
  sp.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    rlimit rl{};
    getrlimit(RLIMIT_RTPRIO, &rl);
    *why = "SCHED_FIFO at priority " + std::to_string(priority) + " refused (" + std::strerror(errno) +
           "): it needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at least " + std::to_string(priority) + " (it is " +
           (rl.rlim_cur == RLIM_INFINITY ? std::string("unlimited") : std::to_string(rl.rlim_cur)) +
           "); the systemd unit grants it with AmbientCapabilities=CAP_SYS_NICE";
    return false;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    *why = std::string("locking memory refused (") + std::strerror(errno) +
           "): it needs CAP_IPC_LOCK or LimitMEMLOCK=infinity (ulimit -l unlimited)";
    return false;
  }
  return true;
}

// systemd's notify protocol (sd_notify; nothing happens when not started by systemd): READY once
// subscribed, a watchdog ping from the main loop while it keeps handling what arrives, STATUS with
// the health line.
class ServiceNotifier {
 public:
  ServiceNotifier() {
    uint64_t usec = 0;
    if (sd_watchdog_enabled(0, &usec) > 0) interval_us_ = static_cast<int64_t>(usec / 2);
  }
  void ready(const std::string& status) { sd_notifyf(0, "READY=1\nSTATUS=%s", status.c_str()); }
  void status(const std::string& status) { sd_notifyf(0, "STATUS=%s", status.c_str()); }
  void stopping() { sd_notify(0, "STOPPING=1"); }
  // Once per pass of the main loop. The ping says the loop runs and turns its input into output:
  // no laser message decoded since the last ping, or some profile point published since. A loop
  // stuck in a handler, or a fusion that stopped publishing while lasers come, gets no ping.
  // (Silent sensors are a fault on ESTIMATOR_STATUS, not a reason to restart.)
  void loop_pass(int64_t now_us, int64_t lasers_decoded, int64_t points_published) {
    if (interval_us_ <= 0 || now_us - last_ping_us_ < interval_us_) return;
    if (lasers_decoded != lasers_at_ping_ && points_published == points_at_ping_) return;
    sd_notify(0, "WATCHDOG=1");
    last_ping_us_ = now_us;
    lasers_at_ping_ = lasers_decoded;
    points_at_ping_ = points_published;
  }

 private:
  int64_t interval_us_ = 0, last_ping_us_ = 0, lasers_at_ping_ = 0, points_at_ping_ = 0;
};

int live(const SystemConfig& config, const std::string& url, int queue, int cpu, bool socket_filter, bool quiet,
         double health_s, int realtime_priority) {
  // LCM creates its receive thread at the first subscription, with this thread's affinity: both
  // stay on core N with --cpu N, and on the start core by default. Why by default: every sensor
  // message is handed from LCM's receive thread to this one, and a wake-up across cores costs
  // more. In every bench run so far both threads on one core used less CPU than the receive thread
  // alone pinned (1.70 % against 1.92 %, median of 6 interleaved runs).
  if (cpu == kStartCore) {
    // A default, not a request: if the start core cannot be had (no sched_getcpu, a cpuset that
    // refuses it), run unpinned rather than not at all.
    const int start_core = sched_getcpu();
    if (start_core < 0 || !pin_to_core(start_core))
      std::fprintf(stderr, "roadprofile-estimator: cannot stay on the start core (%s); running unpinned\n",
                   std::strerror(errno));
    cpu = kNoPinning;
  }
  if (cpu >= 0 && !pin_to_core(cpu)) {
    std::cerr << "roadprofile-estimator: cannot run on CPU " << cpu << ": " << std::strerror(errno)
              << " (see nproc for the cores there are)\n";
    return 2;
  }
  if (realtime_priority > 0) {
    std::string why;
    if (!go_realtime(realtime_priority, &why)) {
      std::cerr << "roadprofile-estimator: --realtime-priority: " << why << "\n";
      return 1;
    }
  }
  lcm::LCM lc(url);
  if (!lc.good()) {
    std::cerr << "roadprofile-estimator: cannot open LCM at " << url
              << " (for udpm on loopback, multicast needs a route: ip route add 224.0.0.0/4 dev lo)\n";
    return 1;
  }
  EstimatorNode node(config, [&](const std::string& ch, const std::vector<uint8_t>& data) {
    lc.publish(ch, data.data(), static_cast<unsigned>(data.size()));
  });
  struct Handler {
    EstimatorNode* node;
    void on(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
      node->on_message(channel, rbuf->data, static_cast<int>(rbuf->data_size));
    }
  } h{&node};
  for (const std::string& ch : node.input_channels()) {
    lcm::Subscription* sub = lc.subscribe(ch, &Handler::on, &h);
    // LCM's default queue of 30 drops new messages silently when full; losses show up as gaps in
    // utime and are counted as dropped in ESTIMATOR_STATUS.
    sub->setQueueCapacity(queue);
  }
  if (socket_filter && url.find("udpm://") != std::string::npos) {
    // LCM opened its receive socket when we subscribed. Without the filter nothing is lost, only
    // CPU: say so and go on.
    const std::vector<int> fds = multicast_receive_sockets();
    int filtered = 0;
    std::string why = fds.empty() ? "found no multicast receive socket" : "";
    for (int fd : fds) {
      if (attach_lcm_channel_filter(fd, node.input_channels())) ++filtered;
      else why = std::strerror(errno);
    }
    if (filtered == 0)
      std::fprintf(stderr, "roadprofile-estimator: no kernel channel filter on the receive socket (%s); "
                   "every packet on the bus wakes the process\n", why.c_str());
    else if (!quiet)
      std::fprintf(stderr, "roadprofile-estimator: kernel filter on the receive socket: only the %zu input channels pass\n",
                   node.input_channels().size());
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (!quiet) std::fprintf(stderr, "roadprofile-estimator: live on %s, mode %s\n", url.c_str(), to_string(config.estimator.mode).c_str());
  ServiceNotifier service;
  service.ready("subscribed to " + std::to_string(node.input_channels().size()) + " input channels on " + url);
  // A health line every health_s on stderr: `journalctl -u roadprofile-estimator` shows it.
  const int64_t health_us = static_cast<int64_t>(health_s * 1e6);
  int64_t next_health = now_utime() + health_us;
  while (!g_stop) {
    const int handled = lc.handleTimeout(50);
    if (handled < 0 && (g_stop || errno == EINTR)) continue;  // a signal: stop, or go on
    if (handled < 0) {
      std::fprintf(stderr, "roadprofile-estimator: LCM failed while receiving (%s); exiting so that it can be restarted\n",
                   std::strerror(errno));
      service.stopping();
      return 1;
    }
    const int64_t now = now_utime();
    node.on_clock(now);
    service.loop_pass(now, node.lasers_decoded(), node.profiles_published());
    if (health_us > 0 && now >= next_health) {
      if (!quiet) std::fprintf(stderr, "roadprofile-estimator: %s\n", node.health().c_str());
      service.status(node.health());
      next_health = now + health_us;
    }
  }
  service.stopping();
  if (!quiet) std::fprintf(stderr, "roadprofile-estimator: stopped after %lld profile points\n",
                           static_cast<long long>(node.profiles_published()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, mode, url, replay_in, replay_out, cpu_text;
  int queue = 2000, cpu = kStartCore;
  bool quiet = false, offline = false, no_socket_filter = false;
  double lag_s = 20.0;  // mode kalman offline: each point smoothed with at least this much later data
  CLI::App app{kAbout, "roadprofile-estimator"};
  app.footer(kFooter);
  add_version(app, "roadprofile-estimator");
  app.add_option("-c,--config", config_path, "YAML config (default: paper_halfcar.yaml, installed or of this checkout)")->type_name("FILE");
  app.add_option("--mode", mode, "override estimator.mode: kalman, complementary or paper")->type_name("MODE");
  app.add_option("--lcm-url", url, "LCM URL (default: $LCM_DEFAULT_URL as for LCM's own tools, else the config's\n"
                                    "estimator.lcm_url: udpm on loopback with ttl=0)")->type_name("URL");
  app.add_option("--queue", queue, "receive queue capacity per channel (default 2000 messages = 10 s at 200 Hz)")
      ->check(CLI::PositiveNumber)->type_name("N");
  app.add_option("--cpu", cpu_text, "live: run on CPU core N only (with LCM's receive thread), so that each\n"
                                     "message's hand-over between the two threads stays on one core.\n"
                                     "Default: the core the process starts on; any: no pinning at all")->type_name("N|any");
  app.add_flag("--no-socket-filter", no_socket_filter,
               "live: let every packet on the bus wake the process, as LCM alone does (default: a\n"
               "kernel filter on LCM's receive socket passes only the input channels)");
  app.add_option("--replay", replay_in, "replay this log instead of running live")->type_name("LOG");
  app.add_option("-o,--output", replay_out, "where replay writes (required with --replay; never the input)")->type_name("LOG");
  app.add_flag("--offline", offline,
               "with --replay: post-processing that may use future samples.\n"
               "Mode kalman: every road point (height and position) from the Rauch-Tung-Striebel\n"
               "smoother of the filter, each with at least --offline-lag-s of later data; memory about\n"
               "2.4 MB per second of lag whatever the log's length. Mode complementary: reads the log\n"
               "twice; speed and distance from a smoother over the whole log, heights causal");
  app.add_option("--offline-lag-s", lag_s, "mode kalman --offline: the least later data each point is smoothed\n"
                                          "with, in seconds (default 20)")
      ->check(CLI::Range(0.5, 600.0))->type_name("S");
  app.add_flag("-q,--quiet", quiet, "no progress or summary on stderr");
  double health_s = 10.0;
  app.add_option("--health-s", health_s, "live: a health line on stderr this often (state, faults, input rates;\n"
                                         "journalctl shows it); 0: none (default 10)")->check(CLI::Range(0.0, 3600.0))->type_name("S");
  int realtime_priority = 0;
  app.add_option("--realtime-priority", realtime_priority,
                 "live: run with SCHED_FIFO at this priority (1-99) and all memory locked; needs\n"
                 "CAP_SYS_NICE and CAP_IPC_LOCK (the systemd unit grants them). Default: normal scheduling")
      ->check(CLI::Range(1, 99))->type_name("N");
  std::string check_path;
  app.add_option("--check-config", check_path, "validate this config and print it as the estimator resolves it\n"
                                               "(every key, its value and unit), then exit")->type_name("FILE");
  if (int code = 0; !parse_command_line(app, argc, argv, "roadprofile-estimator", &code)) return code;
  const bool socket_filter = !no_socket_filter;
  if (!check_path.empty()) {
    try {
      const SystemConfig c = load_config(check_path);
      std::cout << "# " << check_path << ": a valid config; as the estimator resolves it:\n" << describe_config(c);
      return 0;
    } catch (const ConfigError& e) {
      std::cerr << "roadprofile-estimator: " << e.what() << "\n";
      return 2;
    }
  }
  if (!cpu_text.empty()) {
    char* end = nullptr;
    cpu = cpu_text == "any" ? kNoPinning : static_cast<int>(std::strtol(cpu_text.c_str(), &end, 10));
    if (cpu != kNoPinning && (*end || cpu < 0 || cpu >= CPU_SETSIZE)) {
      std::cerr << "roadprofile-estimator: --cpu needs a core number (0 to nproc - 1) or any, got '" << cpu_text << "'\n";
      return 2;
    }
  }
  SystemConfig config;
  try {
    config = load_config(config_path.empty() ? default_config_path() : config_path);
  } catch (const ConfigError& e) {
    std::cerr << "roadprofile-estimator: " << e.what() << "\n";
    return 2;
  }
  if (!mode.empty() && !parse_estimator_mode(mode, &config.estimator.mode)) {
    std::cerr << "roadprofile-estimator: --mode must be kalman, complementary or paper, got '" << mode << "'\n";
    return 2;
  }
  if (offline && replay_in.empty()) {
    std::cerr << "roadprofile-estimator: --offline needs --replay IN.lcmlog (live data has no future samples)\n";
    return 2;
  }
  if (!replay_in.empty()) return replay(config, replay_in, replay_out, offline, lag_s, quiet);
  // As LCM's own tools (lcm-logger, lcm-spy) choose their bus: the option, then the variable.
  const char* env_url = std::getenv("LCM_DEFAULT_URL");
  if (url.empty() && env_url && *env_url) url = env_url;
  return live(config, url.empty() ? config.estimator.lcm_url : url, queue, cpu, socket_filter, quiet, health_s,
              realtime_priority);
}
