// roadprofile-recorder: every message on the car's LCM bus into log files, as lcm-logger writes
// them, without its losses. Why not lcm-logger itself: it subscribes with LCM's default queue of
// 30 messages, and of a burst that comes faster than it takes the messages it keeps about 30
// (the estimator publishes the points that waited for a late sensor node together). This one's
// subscription holds kQueueMessages.
//
// The options the recorder unit gave lcm-logger, with its meanings: the name (-o) goes through strftime
// and gets the first .NN suffix that does not exist yet; a new file every --split-mb, at each
// SIGHUP (systemctl reload) and at each start; while less than --disk-quota of the disk is free
// nothing is written and it exits 1 (systemd's restart limit then keeps the unit failed).
// SIGINT and SIGTERM close the file and exit 0. Errors: one line on stderr; 2 for bad options.
#include <lcm/lcm-cpp.hpp>
#include <sys/statvfs.h>

#include <CLI/CLI.hpp>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "estimator/command_line.hpp"

namespace {

// Messages the subscription may hold while the file takes what came before (at 1,000 messages
// a second of some 150 bytes: 100 s, 15 MB).
constexpr int kQueueMessages = 100'000;

volatile std::sig_atomic_t g_rotate = 0, g_stop = 0;
void on_hup(int) { g_rotate = 1; }
void on_stop(int) { g_stop = 1; }

// "2GB", "500 MB", "1.5G", "4096" (bytes) -> bytes; -1 when it is none of those.
double parse_size(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || !std::isfinite(v) || v < 0.0) return -1.0;
  std::string unit(end);
  unit.erase(0, unit.find_first_not_of(' '));
  for (char& c : unit) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (!unit.empty() && unit.back() == 'B') unit.pop_back();
  const char* units = "KMGT";
  if (unit.empty()) return v;
  if (unit.size() == 1) {
    const char* u = std::strchr(units, unit[0]);
    if (u != nullptr && *u != '\0') return v * std::pow(1024.0, static_cast<double>(u - units + 1));
  }
  return -1.0;
}

std::string human(double bytes) {
  char buf[32];
  if (bytes >= 1024.0 * 1024 * 1024) std::snprintf(buf, sizeof buf, "%.1f GB", bytes / (1024.0 * 1024 * 1024));
  else std::snprintf(buf, sizeof buf, "%.0f MB", bytes / (1024.0 * 1024));
  return buf;
}

class Recorder {
 public:
  Recorder(std::string pattern, double split_bytes, double quota_bytes, bool quiet)
      : pattern_(std::move(pattern)), split_bytes_(split_bytes), quota_bytes_(quota_bytes), quiet_(quiet) {}

  // "" or what is wrong (the disk is short of the quota, the file cannot be made).
  std::string open_next() {
    close();
    char name[4096];
    const std::time_t now = std::time(nullptr);
    std::tm local{};
    localtime_r(&now, &local);
    if (std::strftime(name, sizeof name, pattern_.c_str(), &local) == 0) return "FILE makes an empty name";
    const std::filesystem::path base(name);
    if (std::string e = disk_short(base); !e.empty()) return e;
    std::error_code ec;
    if (base.has_parent_path()) std::filesystem::create_directories(base.parent_path(), ec);
    for (int n = 0;; ++n) {
      char suffix[16];
      std::snprintf(suffix, sizeof suffix, ".%02d", n);
      path_ = base.string() + suffix;
      if (!std::filesystem::exists(path_, ec)) break;
    }
    log_ = std::make_unique<lcm::LogFile>(path_, "w");
    if (!log_->good()) return path_ + ": cannot be written (" + std::strerror(errno) + ")";
    size_ = 0.0;
    if (!quiet_) std::cerr << "roadprofile-recorder: writing " << path_ << "\n";
    return "";
  }

  void on_message(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    if (!log_ || !error_.empty()) return;
    lcm::LogEvent ev{};
    ev.timestamp = rbuf->recv_utime;
    ev.channel = channel;
    ev.datalen = static_cast<int32_t>(rbuf->data_size);
    ev.data = rbuf->data;
    if (log_->writeEvent(&ev) != 0) {
      error_ = path_ + ": " + std::strerror(errno);
      return;
    }
    ++messages_;
    size_ += 28.0 + static_cast<double>(channel.size()) + rbuf->data_size;  // LCM's event header
    if (split_bytes_ > 0.0 && size_ >= split_bytes_) error_ = open_next();
  }

  // Every second: the file on disk, and the disk still above the quota.
  void tick() {
    if (!log_ || !error_.empty()) return;
    if (std::fflush(log_->getFilePtr()) != 0) {
      error_ = path_ + ": " + std::strerror(errno);
      return;
    }
    error_ = disk_short(path_);
  }

  void close() {
    if (log_) std::fflush(log_->getFilePtr());
    log_.reset();
  }
  const std::string& error() const { return error_; }
  void set_error(std::string e) { error_ = std::move(e); }
  long long messages() const { return messages_; }

 private:
  std::string disk_short(const std::filesystem::path& p) const {
    if (quota_bytes_ <= 0.0) return "";
    // The folder, or the nearest one above it that exists (it is made only once there is room).
    std::filesystem::path dir = std::filesystem::absolute(p).parent_path();
    std::error_code ec;
    while (!std::filesystem::exists(dir, ec) && dir.has_parent_path() && dir.parent_path() != dir) dir = dir.parent_path();
    struct statvfs s{};
    if (statvfs(dir.c_str(), &s) != 0) return dir.string() + ": " + std::strerror(errno);
    const double free_bytes = static_cast<double>(s.f_bavail) * static_cast<double>(s.f_frsize);
    if (free_bytes >= quota_bytes_) return "";
    return "only " + human(free_bytes) + " free on the disk of " + dir.string() + ", less than --disk-quota " +
           human(quota_bytes_) + ": not recording (free space, then start it again)";
  }

  std::string pattern_;
  double split_bytes_, quota_bytes_;
  bool quiet_;
  std::unique_ptr<lcm::LogFile> log_;
  std::string path_, error_;
  double size_ = 0.0;
  long long messages_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Records every message on the LCM bus into log files (lcm-logger's format), a new file every "
               "--split-mb and at each SIGHUP; stops while the disk has less than --disk-quota free."};
  std::string pattern, url, quota = "0", split = "0";
  bool quiet = false;
  app.add_option("-o,--output", pattern, "the logs' name, through strftime (e.g. drive-%Y%m%d-%H%M%S.lcmlog); "
                 ".00, .01... is added (required)");
  app.add_option("--lcm-url", url, "LCM URL (default: $LCM_DEFAULT_URL, as LCM's own tools)");
  app.add_option("--split-mb", split, "a new file after this many MB (0: never)");
  app.add_option("--disk-quota", quota, "keep at least this much of the disk free, e.g. 2GB (0: no quota)");
  app.add_flag("-q,--quiet", quiet, "print only errors");
  roadprofile::add_version(app, "roadprofile-recorder");
  if (int code = 0; !roadprofile::parse_command_line(app, argc, argv, "roadprofile-recorder", &code)) return code;
  if (pattern.empty()) {
    std::cerr << "roadprofile-recorder: -o/--output is required: the logs' name (see --help)\n";
    return 2;
  }
  char* end = nullptr;
  double split_mb = std::strtod(split.c_str(), &end);
  if (end == split.c_str() || *end != '\0' || !std::isfinite(split_mb)) split_mb = -1.0;
  const double quota_bytes = parse_size(quota);
  if (split_mb < 0.0) {
    std::cerr << "roadprofile-recorder: --split-mb " << split << " is not a number of MB\n";
    return 2;
  }
  if (quota_bytes < 0.0) {
    std::cerr << "roadprofile-recorder: --disk-quota " << quota << " is not a size (e.g. 2GB, 500MB)\n";
    return 2;
  }

  Recorder rec(pattern, split_mb * 1024.0 * 1024.0, quota_bytes, quiet);
  if (std::string e = rec.open_next(); !e.empty()) {
    std::cerr << "roadprofile-recorder: " << e << "\n";
    return 1;
  }
  lcm::LCM lc(url);
  if (!lc.good()) {
    std::cerr << "roadprofile-recorder: cannot join the LCM bus " << (url.empty() ? "(default URL)" : url) << "\n";
    return 1;
  }
  lcm::Subscription* sub = lc.subscribe(".*", &Recorder::on_message, &rec);
  sub->setQueueCapacity(kQueueMessages);

  std::signal(SIGHUP, on_hup);
  std::signal(SIGINT, on_stop);
  std::signal(SIGTERM, on_stop);
  auto next_tick = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (!g_stop && rec.error().empty()) {
    lc.handleTimeout(100);
    if (g_rotate) {
      g_rotate = 0;
      rec.set_error(rec.open_next());
    }
    if (std::chrono::steady_clock::now() >= next_tick) {
      rec.tick();
      next_tick += std::chrono::seconds(1);
    }
  }
  lc.unsubscribe(sub);
  rec.close();
  if (!rec.error().empty()) {
    std::cerr << "roadprofile-recorder: " << rec.error() << "\n";
    return 1;
  }
  if (!quiet) std::cerr << "roadprofile-recorder: stopped after " << rec.messages() << " messages\n";
  return 0;
}
