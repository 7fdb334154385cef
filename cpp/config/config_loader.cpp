#include "config/config_loader.hpp"

#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>
#include <vector>

namespace roadprofile {

std::string default_config_path() {
  const char* kName = "paper_halfcar.yaml";
  char exe[4096];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (n > 0) {
    exe[n] = 0;
    const std::string p(exe);
    const std::string prefix = p.substr(0, p.rfind('/')) + "/..";  // <prefix>/bin/<command>
    const std::string installed = prefix + "/share/roadprofile/config/" + kName;
    struct stat st;
    if (stat(installed.c_str(), &st) == 0) return installed;
  }
  return std::string(RP_SOURCE_DIR) + "/config/" + kName;
}

namespace {

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// Reads the keys of one YAML map and remembers which were read, so that unread keys can be
// reported as unknown with the closest known key as a suggestion.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string prefix, const std::string& file)
      : node_(node), prefix_(std::move(prefix)), file_(file) {
    if (!node_.IsMap()) fail(prefix_.empty() ? "the file" : prefix_, "must be a mapping of key: value");
  }

  template <typename T>
  void read(const std::string& key, T* out) {
    known_.insert(key);
    const YAML::Node v = node_[key];
    if (!v) {
      // Reported by finish(), after unknown keys: a misspelled key is both, and the unknown
      // key's message (with its suggestion) is the useful one.
      if (missing_.empty()) missing_ = key;
      return;
    }
    try {
      *out = v.as<T>();
    } catch (const YAML::Exception&) {
      fail(path(key), std::string("has the wrong type (expected ") + type_name<T>() + ")");
    }
  }
  YAML::Node child(const std::string& key) {
    known_.insert(key);
    const YAML::Node v = node_[key];
    if (!v) fail(path(key), "is missing");
    return v;
  }
  void skip(const std::string& key) { known_.insert(key); }
  void expect_keys(std::initializer_list<const char*> keys) {
    for (const char* k : keys) known_.insert(k);
    finish();
  }

  // Call after all reads: any key not read is unknown.
  void finish() const {
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (known_.count(key)) continue;
      std::string best;
      size_t best_d = 1000;
      for (const auto& k : known_) {
        const size_t d = edit_distance(key, k);
        if (d < best_d) { best_d = d; best = k; }
      }
      std::string msg = "is not a known key";
      if (best_d <= 4) msg += " (did you mean '" + path(best) + "'?)";
      fail(path(key), msg);
    }
    if (!missing_.empty()) fail(path(missing_), "is missing");
  }
  std::string path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw ConfigError(file_ + ": config key '" + key + "' " + what);
  }

 private:
  template <typename T> static const char* type_name() {
    if constexpr (std::is_same_v<T, std::string>) return "a string";
    else if constexpr (std::is_same_v<T, bool>) return "true or false";
    else return "a number";
  }
  YAML::Node node_;
  std::string prefix_;
  const std::string& file_;
  std::set<std::string> known_;
  std::string missing_;
};

void read_vehicle(MapReader r, VehicleParams* v) {
  r.read("body_mass_kg", &v->body_mass_kg);
  r.read("front_unsprung_mass_kg", &v->front_unsprung_mass_kg);
  r.read("rear_unsprung_mass_kg", &v->rear_unsprung_mass_kg);
  r.read("front_suspension_stiffness_npm", &v->front_suspension_stiffness_npm);
  r.read("rear_suspension_stiffness_npm", &v->rear_suspension_stiffness_npm);
  r.read("front_suspension_damping_nspm", &v->front_suspension_damping_nspm);
  r.read("rear_suspension_damping_nspm", &v->rear_suspension_damping_nspm);
  r.read("tyre_stiffness_npm", &v->tyre_stiffness_npm);
  r.read("tyre_damping_nspm", &v->tyre_damping_nspm);
  r.read("wheelbase_m", &v->wheelbase_m);
  r.read("cg_to_front_axle_m", &v->cg_to_front_axle_m);
  r.read("pitch_inertia_kgm2", &v->pitch_inertia_kgm2);
  r.read("cg_height_m", &v->cg_height_m);
  r.read("cg_height_sigma_m", &v->cg_height_sigma_m);
  r.read("model_sigma_fraction", &v->model_sigma_fraction);
  r.finish();
}

void read_laser(MapReader r, LaserParams* l) {
  r.read("sensor_id", &l->sensor_id);
  r.read("channel", &l->channel);
  r.read("ahead_of_front_axle_m", &l->ahead_of_front_axle_m);
  r.read("mount_height_m", &l->mount_height_m);
  r.read("beam_angle_from_vertical_deg", &l->beam_angle_from_vertical_deg);
  r.read("range_min_m", &l->range_min_m);
  r.read("range_max_m", &l->range_max_m);
  r.read("ahead_of_front_axle_sigma_m", &l->ahead_of_front_axle_sigma_m);
  r.read("mount_height_sigma_m", &l->mount_height_sigma_m);
  r.read("beam_angle_sigma_deg", &l->beam_angle_sigma_deg);
  r.finish();
}

void read_sensors(MapReader r, SensorParams* s) {
  r.read("rate_hz", &s->rate_hz);
  r.read("imu_channel", &s->imu_channel);
  r.read("corner_accel_channel", &s->corner_accel_channel);
  r.read("speed_channel", &s->speed_channel);
  r.read("speed_rate_hz", &s->speed_rate_hz);
  r.read("speed_latency_s", &s->speed_latency_s);
  r.read("laser_time_offset_s", &s->laser_time_offset_s);
  r.read("imu_pitch_deg", &s->imu_pitch_deg);
  r.read("accel_noise_density_mps2_per_rthz", &s->accel_noise_density_mps2_per_rthz);
  r.read("accel_bias_sigma_mps2", &s->accel_bias_sigma_mps2);
  r.read("accel_bias_drift_mps2_per_rts", &s->accel_bias_drift_mps2_per_rts);
  r.read("gyro_noise_density_radps_per_rthz", &s->gyro_noise_density_radps_per_rthz);
  r.read("gyro_bias_sigma_radps", &s->gyro_bias_sigma_radps);
  r.read("gyro_bias_drift_radps_per_rts", &s->gyro_bias_drift_radps_per_rts);
  r.read("laser_noise_m", &s->laser_noise_m);
  r.finish();
}

void read_estimator(MapReader r, EstimatorParams* e) {
  std::string mode;
  r.read("mode", &mode);
  if (!parse_estimator_mode(mode, &e->mode))
    r.fail(r.path("mode"), "must be 'kalman', 'complementary' or 'paper', got '" + mode + "'");
  r.read("reorder_window_s", &e->reorder_window_s);
  r.read("paper_integrator_cutoff_hz", &e->paper_integrator_cutoff_hz);
  r.read("heave_highpass_wavelength_m", &e->heave_highpass_wavelength_m);
  r.read("heave_highpass_min_hz", &e->heave_highpass_min_hz);
  r.read("heave_highpass_max_hz", &e->heave_highpass_max_hz);
  r.read("pitch_reference_time_constant_s", &e->pitch_reference_time_constant_s);
  r.read("gps_speed_sigma_mps", &e->gps_speed_sigma_mps);
  r.read("accel_noise_density_mps2_per_rthz", &e->accel_noise_density_mps2_per_rthz);
  r.read("accel_x_offset_mps2", &e->accel_x_offset_mps2);
  r.read("accel_bias_sigma_mps2", &e->accel_bias_sigma_mps2);
  r.read("accel_bias_outlier_sigma_mps2", &e->accel_bias_outlier_sigma_mps2);
  r.read("accel_bias_outlier_probability", &e->accel_bias_outlier_probability);
  r.read("accel_bias_drift_mps2_per_rts", &e->accel_bias_drift_mps2_per_rts);
  r.read("max_speed_sigma_mps", &e->max_speed_sigma_mps);
  r.read("min_speed_mps", &e->min_speed_mps);
  r.read("model_accel_noise_mps2_per_rthz", &e->model_accel_noise_mps2_per_rthz);
  r.read("sensor_timeout_s", &e->sensor_timeout_s);
  r.read("preview_spacing_m", &e->preview_spacing_m);
  r.read("preview_rate_hz", &e->preview_rate_hz);
  r.read("status_rate_hz", &e->status_rate_hz);
  r.read("profile_channel", &e->profile_channel);
  r.read("preview_channel", &e->preview_channel);
  r.read("status_channel", &e->status_channel);
  r.read("roughness_short_segment_m", &e->roughness_short_segment_m);
  r.read("roughness_long_segment_m", &e->roughness_long_segment_m);
  r.read("roughness_channel", &e->roughness_channel);
  for (const char* key : {"roughness_short_segment_m", "roughness_long_segment_m"}) {
    const double v = std::string(key) == "roughness_short_segment_m" ? e->roughness_short_segment_m
                                                                     : e->roughness_long_segment_m;
    if (!(v >= 1.0)) r.fail(r.path(key), "must be at least 1 m (a segment of road), got " + std::to_string(v));
  }
  r.read("lcm_url", &e->lcm_url);
  r.finish();
}

}  // namespace

SystemConfig parse_config(const std::string& yaml_text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source_name + ": not valid YAML: " + e.what());
  }
  SystemConfig c;
  c.source_path = source_name;
  MapReader top(root, "", source_name);
  top.expect_keys({"vehicle", "lasers", "sensors", "estimator", "simulation", "calibration"});
  read_vehicle(MapReader(top.child("vehicle"), "vehicle", source_name), &c.vehicle);
  const YAML::Node lasers = top.child("lasers");
  if (!lasers.IsSequence() || lasers.size() == 0)
    top.fail("lasers", "must be a non-empty list of lasers");
  c.lasers.clear();
  for (size_t i = 0; i < lasers.size(); ++i) {
    LaserParams l;
    read_laser(MapReader(lasers[i], "lasers[" + std::to_string(i) + "]", source_name), &l);
    c.lasers.push_back(l);
  }
  read_sensors(MapReader(top.child("sensors"), "sensors", source_name), &c.sensors);
  read_estimator(MapReader(top.child("estimator"), "estimator", source_name), &c.estimator);
  const std::string problem = validate(c);
  if (!problem.empty()) throw ConfigError(source_name + ": " + problem);
  return c;
}

SystemConfig load_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open config file (check the path, or use config/paper_halfcar.yaml)");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_config(ss.str(), path);
}

std::string to_yaml(const SystemConfig& c, const std::string& extra_comment) {
  std::ostringstream o;
  o << std::setprecision(10);
  if (!extra_comment.empty()) {
    std::istringstream lines(extra_comment);
    for (std::string line; std::getline(lines, line);) o << "# " << line << "\n";
  }
  const VehicleParams& v = c.vehicle;
  o << "vehicle:\n"
    << "  body_mass_kg: " << v.body_mass_kg << "\n"
    << "  front_unsprung_mass_kg: " << v.front_unsprung_mass_kg << "\n"
    << "  rear_unsprung_mass_kg: " << v.rear_unsprung_mass_kg << "\n"
    << "  front_suspension_stiffness_npm: " << v.front_suspension_stiffness_npm << "\n"
    << "  rear_suspension_stiffness_npm: " << v.rear_suspension_stiffness_npm << "\n"
    << "  front_suspension_damping_nspm: " << v.front_suspension_damping_nspm << "\n"
    << "  rear_suspension_damping_nspm: " << v.rear_suspension_damping_nspm << "\n"
    << "  tyre_stiffness_npm: " << v.tyre_stiffness_npm << "\n"
    << "  tyre_damping_nspm: " << v.tyre_damping_nspm << "\n"
    << "  wheelbase_m: " << v.wheelbase_m << "\n"
    << "  cg_to_front_axle_m: " << v.cg_to_front_axle_m << "\n"
    << "  pitch_inertia_kgm2: " << v.pitch_inertia_kgm2 << "\n"
    << "  cg_height_m: " << v.cg_height_m << "\n"
    << "  cg_height_sigma_m: " << v.cg_height_sigma_m << "\n"
    << "  model_sigma_fraction: " << v.model_sigma_fraction << "\n";
  o << "lasers:\n";
  for (const LaserParams& l : c.lasers) {
    o << "  - sensor_id: " << l.sensor_id << "\n"
      << "    channel: " << l.channel << "\n"
      << "    ahead_of_front_axle_m: " << l.ahead_of_front_axle_m << "\n"
      << "    mount_height_m: " << l.mount_height_m << "\n"
      << "    beam_angle_from_vertical_deg: " << l.beam_angle_from_vertical_deg << "\n"
      << "    range_min_m: " << l.range_min_m << "\n"
      << "    range_max_m: " << l.range_max_m << "\n"
      << "    ahead_of_front_axle_sigma_m: " << l.ahead_of_front_axle_sigma_m << "\n"
      << "    mount_height_sigma_m: " << l.mount_height_sigma_m << "\n"
      << "    beam_angle_sigma_deg: " << l.beam_angle_sigma_deg << "\n";
  }
  const SensorParams& s = c.sensors;
  o << "sensors:\n"
    << "  rate_hz: " << s.rate_hz << "\n"
    << "  imu_channel: " << s.imu_channel << "\n"
    << "  corner_accel_channel: " << s.corner_accel_channel << "\n"
    << "  speed_channel: " << s.speed_channel << "\n"
    << "  speed_rate_hz: " << s.speed_rate_hz << "\n"
    << "  speed_latency_s: " << s.speed_latency_s << "\n"
    << "  laser_time_offset_s: " << s.laser_time_offset_s << "\n"
    << "  imu_pitch_deg: " << s.imu_pitch_deg << "\n"
    << "  accel_noise_density_mps2_per_rthz: " << s.accel_noise_density_mps2_per_rthz << "\n"
    << "  accel_bias_sigma_mps2: " << s.accel_bias_sigma_mps2 << "\n"
    << "  accel_bias_drift_mps2_per_rts: " << s.accel_bias_drift_mps2_per_rts << "\n"
    << "  gyro_noise_density_radps_per_rthz: " << s.gyro_noise_density_radps_per_rthz << "\n"
    << "  gyro_bias_sigma_radps: " << s.gyro_bias_sigma_radps << "\n"
    << "  gyro_bias_drift_radps_per_rts: " << s.gyro_bias_drift_radps_per_rts << "\n"
    << "  laser_noise_m: " << s.laser_noise_m << "\n";
  const EstimatorParams& e = c.estimator;
  o << "estimator:\n"
    << "  mode: " << to_string(e.mode) << "\n"
    << "  reorder_window_s: " << e.reorder_window_s << "\n"
    << "  paper_integrator_cutoff_hz: " << e.paper_integrator_cutoff_hz << "\n"
    << "  heave_highpass_wavelength_m: " << e.heave_highpass_wavelength_m << "\n"
    << "  heave_highpass_min_hz: " << e.heave_highpass_min_hz << "\n"
    << "  heave_highpass_max_hz: " << e.heave_highpass_max_hz << "\n"
    << "  pitch_reference_time_constant_s: " << e.pitch_reference_time_constant_s << "\n"
    << "  gps_speed_sigma_mps: " << e.gps_speed_sigma_mps << "\n"
    << "  accel_noise_density_mps2_per_rthz: " << e.accel_noise_density_mps2_per_rthz << "\n"
    << "  accel_x_offset_mps2: " << e.accel_x_offset_mps2 << "\n"
    << "  accel_bias_sigma_mps2: " << e.accel_bias_sigma_mps2 << "\n"
    << "  accel_bias_outlier_sigma_mps2: " << e.accel_bias_outlier_sigma_mps2 << "\n"
    << "  accel_bias_outlier_probability: " << e.accel_bias_outlier_probability << "\n"
    << "  accel_bias_drift_mps2_per_rts: " << e.accel_bias_drift_mps2_per_rts << "\n"
    << "  max_speed_sigma_mps: " << e.max_speed_sigma_mps << "\n"
    << "  min_speed_mps: " << e.min_speed_mps << "\n"
    << "  model_accel_noise_mps2_per_rthz: " << e.model_accel_noise_mps2_per_rthz << "\n"
    << "  sensor_timeout_s: " << e.sensor_timeout_s << "\n"
    << "  preview_spacing_m: " << e.preview_spacing_m << "\n"
    << "  preview_rate_hz: " << e.preview_rate_hz << "\n"
    << "  status_rate_hz: " << e.status_rate_hz << "\n"
    << "  profile_channel: " << e.profile_channel << "\n"
    << "  preview_channel: " << e.preview_channel << "\n"
    << "  status_channel: " << e.status_channel << "\n"
    << "  roughness_short_segment_m: " << e.roughness_short_segment_m << "\n"
    << "  roughness_long_segment_m: " << e.roughness_long_segment_m << "\n"
    << "  roughness_channel: " << e.roughness_channel << "\n"
    << "  lcm_url: \"" << e.lcm_url << "\"\n";
  return o.str();
}

}  // namespace roadprofile

namespace roadprofile {

std::string describe_config(const SystemConfig& c) {
  // Longest suffix first: _mps2 before _m, _nspm before _npm.
  static const std::pair<const char*, const char*> kUnits[] = {
      {"_mps2_per_rthz", "m/s^2/sqrt(Hz)"}, {"_radps_per_rthz", "rad/s/sqrt(Hz)"}, {"_mps2_per_rts", "m/s^2/sqrt(s)"},
      {"_radps_per_rts", "rad/s/sqrt(s)"}, {"_mps_per_rthz", "m/s/sqrt(Hz)"}, {"_m2pm", "m^2/m"}, {"_kgm2", "kg m^2"},
      {"_nspm", "N s/m"}, {"_npm", "N/m"}, {"_mps2", "m/s^2"}, {"_radps", "rad/s"}, {"_mps", "m/s"}, {"_kph", "km/h"},
      {"_deg", "deg"}, {"_rad", "rad"}, {"_hz", "Hz"}, {"_kg", "kg"}, {"_m", "m"}, {"_s", "s"},
      {"_probability", "fraction"}, {"_fraction", "fraction"}};
  std::istringstream in(to_yaml(c));
  std::ostringstream out;
  for (std::string line; std::getline(in, line);) {
    const size_t colon = line.find(':');
    std::string unit;
    if (colon != std::string::npos && colon + 1 < line.size()) {
      const std::string key = line.substr(0, colon);
      for (const auto& [suffix, u] : kUnits) {
        const std::string sfx(suffix);
        if (key.size() > sfx.size() && key.compare(key.size() - sfx.size(), sfx.size(), sfx) == 0) {
          unit = u;
          break;
        }
      }
    }
    out << line;
    if (!unit.empty()) out << std::string(line.size() < 48 ? 48 - line.size() : 1, ' ') << "# " << unit;
    out << "\n";
  }
  return out.str();
}

}  // namespace roadprofile
