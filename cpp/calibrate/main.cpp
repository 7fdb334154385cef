// roadprofile-calibrate: solves laser 2's mount angle, position, height (and the laser/IMU time
// offset, when the data can separate it) from both lasers' views of the same bump.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "calibrate/calibrator.hpp"
#include "calibrate/imu_mount.hpp"
#include "calibrate/laser2_residual.hpp"
#include "calibrate/vehicle_fit.hpp"
#include "config/config_loader.hpp"
#include "estimator/command_line.hpp"
#include "estimator/output_file.hpp"

using namespace roadprofile;
using namespace roadprofile::calib;

namespace {

const char* kAbout = R"(Finds the geometry of a laser (by default the config's second) that makes its compensated profile
agree with the reference laser's (the first), which sees the same road a moment earlier or later.
Give one or more logs of driving over a bump; passes at different speeds also determine the time
offset between the laser stream and the IMU.

With --imu: finds instead the IMU's mounting pitch against the body (sensors.imu_pitch_deg), from
its z axis against the corner accelerometers while the car accelerates or brakes, and, when a log
holds a standstill of 2 s or more on level ground, the x accelerometer's offset in body axes.

With --vehicle: identifies instead the car's own half-car model (vehicle.*: pitch inertia, CG
position and height, front and rear suspension stiffness and damping, the tyre's stiffness with
wheel accelerometers) from ordinary drives and one with a braking: the model driven by laser 1's
road must move the body and wheels as the IMU, the gyro and the corner accelerometers saw.)";

const char* kFooter = R"(
The calibrated config is the input config with only the solved values and their 1-sigma changed
(its comments and other sections kept). Every output is written whole or not at all, and none may
be an input.

Exit codes: 0 calibrated; 1 an output could not be written (one line names it and why); 2 refused
(one line says why: no bump, a standing car, a laser invalid throughout, too few samples, no
convergence, with --imu too little longitudinal acceleration or no corner accelerometers, with
--vehicle too little driving on laser 1's road, an unreadable log, an output that is an input)
or bad arguments.)";

int refuse(const std::string& why) {
  std::cerr << "roadprofile-calibrate: refused: " << why << "\n";
  return 2;
}

// The calibrated config's first lines: what made it, from which logs, and its summary.
std::string config_header(const std::string& title, const std::vector<std::string>& logs, const std::string& summary) {
  std::string h = "# " + title + " from";
  for (const std::string& l : logs) h += " " + l;
  h += "\n";
  std::istringstream lines(summary);
  for (std::string l; std::getline(lines, l);) h += "#   " + l + "\n";
  return h;
}

// All or nothing: every output's temporary file first (an unwritable folder fails here, before
// anything is written), then the contents, then the renames. 0, or 1 with one line on stderr.
int write_all(const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<std::unique_ptr<OutputFile>> outs;
  for (const auto& f : files) {
    outs.push_back(std::make_unique<OutputFile>(f.first));
    if (!outs.back()->ok()) {
      std::cerr << "roadprofile-calibrate: " << outs.back()->error() << "\n";
      return 1;
    }
  }
  for (size_t i = 0; i < files.size(); ++i) {
    if (const std::string problem = write_text_to(*outs[i], files[i].second); !problem.empty()) {
      std::cerr << "roadprofile-calibrate: " << problem << "\n";
      return 1;
    }
  }
  for (auto& o : outs) {
    if (!o->commit()) {
      std::cerr << "roadprofile-calibrate: " << o->error() << "\n";
      return 1;
    }
  }
  return 0;
}

// Reads each log with `read` (progress on stderr unless quiet), with a warning for one that is
// damaged. 0, or 2 with one line for a log that cannot be read.
template <class Data, class Read>
int read_logs(const std::vector<std::string>& logs, bool quiet, Read read, std::vector<Data>* data) {
  for (size_t i = 0; i < logs.size(); ++i) {
    if (!quiet) std::fprintf(stderr, "[%zu/%zu] reading %s\n", i + 1, logs.size(), logs[i].c_str());
    try {
      data->push_back(read(logs[i]));
    } catch (const std::exception& e) {
      return refuse(e.what());
    }
    if (data->back().damaged_at_byte >= 0)
      std::fprintf(stderr, "roadprofile-calibrate: warning: %s is truncated or damaged at byte %ld; using what comes before\n",
                   logs[i].c_str(), data->back().damaged_at_byte);
  }
  return 0;
}

// --imu: the IMU's mounting pitch (calibrate/imu_mount.hpp).
int calibrate_imu(const SystemConfig& config, const std::string& config_source, const std::vector<std::string>& logs,
                  const std::string& out_config, const std::string& summary_path, const std::string& json_path,
                  const std::string& csv_path, bool quiet) {
  std::vector<ImuMountData> data;
  auto read = [&](const std::string& log) { return read_imu_mount_data(config, log); };
  if (int code = read_logs(logs, quiet, read, &data); code != 0) return code;
  const ImuMountResult r = solve_imu_mount(config, data);
  if (!r.ok) return refuse(r.refusal);
  const std::string text = imu_summary(r, config.sensors.imu_pitch_deg);
  std::string config_text;
  try {
    config_text = imu_calibrated_config_text(config_source, r);
  } catch (const ConfigError& e) {
    return refuse(e.what());
  }
  std::vector<std::pair<std::string, std::string>> files = {
      {out_config, config_header("IMU mounting calibrated by roadprofile-calibrate --imu", logs, text) + config_text}};
  if (!summary_path.empty()) files.emplace_back(summary_path, text);
  if (!json_path.empty()) {
    nlohmann::json j;
    j["imu_pitch_rad"] = r.pitch_rad;
    j["imu_pitch_sigma_rad"] = r.sigma_rad;
    j["excitation_mps2"] = r.excitation_mps2;
    j["residual_rms_mps2"] = r.residual_rms_mps2;
    j["residual_ratio"] = r.residual_ratio;
    j["samples"] = r.samples;
    j["standstill_s"] = r.have_standstill ? r.standstill_s : 0.0;
    if (r.have_standstill) {
      j["accel_x_offset_mps2"] = r.accel_x_offset_mps2;
      j["accel_x_offset_sigma_mps2"] = r.accel_x_offset_sigma_mps2;
    }
    files.emplace_back(json_path, j.dump(1) + "\n");
  }
  if (!csv_path.empty()) {
    std::ostringstream f;
    f.precision(9);
    f << "log,t_s,imu_x_mps2,z_less_corners_mps2,offsets_difference_mps2,pitch_rad\n";
    for (const ImuMountResult::Reading& k : r.readings)
      f << k.log << "," << k.t_s << "," << k.x_mps2 << "," << k.y_mps2 << "," << k.d_mps2 << "," << r.pitch_rad << "\n";
    files.emplace_back(csv_path, f.str());
  }
  if (int code = write_all(files); code != 0) return code;
  std::cout << text << "calibrated config: " << out_config << "\n";
  if (!csv_path.empty()) std::cout << "readings: " << csv_path << "\n";
  return 0;
}

// --vehicle: the car's own model (calibrate/vehicle_fit.hpp).
int calibrate_vehicle(const SystemConfig& config, const std::string& config_source, const std::vector<std::string>& logs,
                      const std::string& out_config, const std::string& summary_path, const std::string& json_path,
                      const std::string& csv_path, bool quiet) {
  std::vector<VehicleData> data;
  auto read = [&](const std::string& log) { return extract_vehicle_pass(config, log); };
  if (int code = read_logs(logs, quiet, read, &data); code != 0) return code;
  if (!quiet) std::fprintf(stderr, "fitting the car's model\n");
  const VehicleFitResult r = fit_vehicle(config, data);
  if (!r.ok) return refuse(r.refusal);
  const std::string text = vehicle_summary(r);
  std::string config_text;
  try {
    config_text = vehicle_calibrated_config_text(config_source, r);
  } catch (const ConfigError& e) {
    return refuse(e.what());
  }
  std::vector<std::pair<std::string, std::string>> files = {
      {out_config, config_header("Car's model identified by roadprofile-calibrate --vehicle", logs, text) + config_text}};
  if (!summary_path.empty()) files.emplace_back(summary_path, text);
  if (!json_path.empty()) {
    nlohmann::json j;
    j["keys"] = r.keys;
    j["nominal"] = r.nominal;
    j["solved"] = r.solved;
    j["sigma"] = r.sigma;
    j["prior_sigma_fraction"] = r.prior_sigma;
    j["determined"] = r.determined;
    j["correlation"] = r.correlation;
    j["channels"] = r.channels;
    j["rms_before"] = r.rms_before;
    j["rms_after"] = r.rms_after;
    j["noise"] = r.noise;
    j["samples"] = r.samples;
    j["iterations"] = r.iterations;
    j["solve_s"] = r.solve_s;
    j["not_fitted"] = r.not_determined_why;
    files.emplace_back(json_path, j.dump(1) + "\n");
  }
  if (!csv_path.empty()) {
    std::ostringstream f;
    f.precision(9);
    f << "t_s";
    for (const std::string& ch : r.channels) f << "," << ch << "_measured," << ch << "_config," << ch << "_fitted";
    f << "\n";
    for (const VehicleFitResult::Trace& t : r.trace) {
      f << t.t_s;
      for (size_t k = 0; k < t.measured.size(); ++k) f << "," << t.measured[k] << "," << t.before[k] << "," << t.after[k];
      f << "\n";
    }
    files.emplace_back(csv_path, f.str());
  }
  if (int code = write_all(files); code != 0) return code;
  std::cout << text << "calibrated config: " << out_config << "\n";
  if (!csv_path.empty()) std::cout << "outputs compared: " << csv_path << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path = default_config_path();
  std::string out_config = "calibrated.yaml", summary_path, csv_path, json_path, laser_id;
  std::vector<std::string> logs;
  CalibrationOptions opt;
  bool quiet = false, no_time_offset = false;
  CLI::App app{kAbout, "roadprofile-calibrate"};
  app.footer(kFooter);
  add_version(app, "roadprofile-calibrate");
  app.add_option("logs", logs, "logs of drives over a bump, with --imu of drives that accelerate or brake,\n"
                               "with --vehicle of ordinary drives and a braking (LCM logs of the car's sensors)")
      ->type_name("LOG");
  app.add_option("-c,--config", config_path, "YAML config with the nominal geometry and its uncertainties\n"
                                            "(default: paper_halfcar.yaml, installed or of this checkout)")->type_name("FILE");
  app.add_option("-o,--output", out_config, "write the calibrated config here (default: calibrated.yaml)")->type_name("FILE");
  app.add_option("--summary", summary_path, "also write the summary here")->type_name("FILE");
  app.add_option("--csv", csv_path, "profiles before/after (with --imu: the readings fitted; with --vehicle:\n"
                                    "the outputs compared), for `roadprofile plot-calibration`")->type_name("FILE");
  app.add_option("--json", json_path, "the result as JSON (values, 1-sigma, correlation, residuals)")->type_name("FILE");
  app.add_option("--laser", laser_id, "the laser to calibrate (default: the config's second)")->type_name("ID");
  app.add_flag("--no-time-offset", no_time_offset, "never solve the time offset");
  bool imu = false;
  app.add_flag("--imu", imu, "calibrate the IMU's mounting pitch (and the x accelerometer's offset) instead\n"
                             "of a laser: give drives that accelerate or brake, one starting standing");
  bool vehicle = false;
  app.add_flag("--vehicle", vehicle, "identify the car's own model (vehicle.*) instead of a laser: give\n"
                                     "ordinary drives, one with a braking")->excludes("--imu");
  std::string body_estimate = "complementary";
  app.add_option("--body-estimate", body_estimate,
                 "where the body's motion at each laser-2 sample comes from: complementary (the\n"
                 "default: mode complementary on laser 1 alone, the speed smoothed over the log) or\n"
                 "kalman (mode kalman's smoother, laser 2 observed only; today less precise, see\n"
                 "docs/kalman.md)")
      ->check(CLI::IsMember({"complementary", "kalman"}))->type_name("FROM");
  app.add_flag("-q,--quiet", quiet, "no progress");
  if (int code = 0; !parse_command_line(app, argc, argv, "roadprofile-calibrate", &code)) return code;
  opt.solve_time_offset = !no_time_offset;
  if (logs.empty()) {
    std::cerr << "roadprofile-calibrate: give one or more LOG files of drives over a bump, with --imu of drives "
                 "that accelerate or brake, with --vehicle of ordinary drives and a braking (see --help)\n";
    return 2;
  }
  // No output may be one of the inputs (a failed or finished run would have replaced it).
  for (const std::string& out : {out_config, summary_path, csv_path, json_path}) {
    if (out.empty()) continue;
    if (out == config_path || same_file(out, config_path))
      return refuse(out + " is the input config (--config): write the calibrated config to a new file");
    for (const std::string& l : logs)
      if (out == l || same_file(out, l)) return refuse(out + " is an input log: write outputs to new files");
  }
  SystemConfig config;
  std::string config_source;
  try {
    config = load_config(config_path);
    std::ifstream in(config_path);
    std::ostringstream ss;
    ss << in.rdbuf();
    config_source = ss.str();
  } catch (const ConfigError& e) {
    std::cerr << "roadprofile-calibrate: " << e.what() << "\n";
    return 2;
  }
  if (imu || vehicle) {
    const std::string mode = imu ? "--imu" : "--vehicle";
    for (const char* flag : {"--laser", "--no-time-offset", "--body-estimate"})
      if (app.count(flag) > 0) return refuse(std::string(flag) + " is the laser calibration's: it means nothing with " + mode);
    if (vehicle) return calibrate_vehicle(config, config_source, logs, out_config, summary_path, json_path, csv_path, quiet);
    return calibrate_imu(config, config_source, logs, out_config, summary_path, json_path, csv_path, quiet);
  }
  if (config.lasers.size() < 2) return refuse(config_path + " has one laser: calibration needs two");
  int laser2 = 1;
  if (!laser_id.empty()) {
    laser2 = -1;
    for (size_t i = 0; i < config.lasers.size(); ++i)
      if (config.lasers[i].sensor_id == laser_id) laser2 = static_cast<int>(i);
    if (laser2 <= 0) return refuse("--laser " + laser_id + " is not a laser of the config other than the first");
  }
  std::vector<PassData> passes;
  for (size_t i = 0; i < logs.size(); ++i) {
    if (!quiet) std::fprintf(stderr, "[%zu/%zu] reading %s\n", i + 1, logs.size(), logs[i].c_str());
    try {
      passes.push_back(extract_pass(config, logs[i], 0, laser2,
                                    body_estimate == "kalman" ? BodyEstimate::kKalman : BodyEstimate::kComplementary));
    } catch (const std::exception& e) {
      return refuse(e.what());
    }
    const PassData& p = passes.back();
    if (p.damaged_at_byte >= 0)
      std::fprintf(stderr, "roadprofile-calibrate: warning: %s is truncated or damaged at byte %ld; using what comes before\n",
                   logs[i].c_str(), p.damaged_at_byte);
    if (!quiet)
      std::fprintf(stderr, "      %zu laser-1 points, %zu laser-2 samples (%zu invalid), %.1f km/h\n", p.laser1_x_m.size(),
                   p.laser2.size(), p.laser2_invalid, 3.6 * p.mean_speed_mps);
  }
  const CalibrationResult r = calibrate(config, passes, laser2, opt);
  const std::string text = summary(r, config.lasers[static_cast<size_t>(laser2)].sensor_id);
  if (!r.ok) return refuse(r.refusal);
  SystemConfig calibrated = calibrated_config(config, laser2, r);
  // The x accelerometer's offset (bias plus g times the IMU's mounting pitch), the mean of what
  // each pass's speed filter learnt: the estimator's prior for it from now on.
  double offset_sum = 0.0;
  for (const PassData& p : passes) offset_sum += p.accel_x_offset_mps2;
  calibrated.estimator.accel_x_offset_mps2 = offset_sum / static_cast<double>(passes.size());
  char offset_line[160];
  std::snprintf(offset_line, sizeof offset_line, "x accelerometer offset: %.4f m/s^2 (was %.4f; estimator.accel_x_offset_mps2)\n",
                calibrated.estimator.accel_x_offset_mps2, config.estimator.accel_x_offset_mps2);

  // Every output is made first, then written (each complete or not at all).
  std::string config_text;
  try {
    config_text = calibrated_config_text(config_source, calibrated, laser2, r.time_offset_solved);
  } catch (const ConfigError& e) {
    return refuse(e.what());
  }
  config_text = config_header("Calibrated by roadprofile-calibrate", logs, text + offset_line) + config_text;
  std::vector<std::pair<std::string, std::string>> files = {{out_config, config_text}};
  if (!summary_path.empty()) files.emplace_back(summary_path, text + offset_line);
  if (!json_path.empty()) {
    nlohmann::json j;
    j["nominal"] = r.nominal;
    j["solved"] = r.solved;
    j["sigma"] = r.sigma;
    j["units"] = {"rad", "m", "m", "s"};
    j["correlation"] = r.correlation;
    j["time_offset_solved"] = r.time_offset_solved;
    j["rms_before_mm"] = r.rms_before_mm;
    j["rms_after_mm"] = r.rms_after_mm;
    j["samples_used"] = r.samples_used;
    j["iterations"] = r.iterations;
    files.emplace_back(json_path, j.dump(1) + "\n");
  }
  if (!csv_path.empty()) {
    std::ostringstream f;
    f << "pass,kind,x_m,height_m\n";
    for (size_t k = 0; k < passes.size(); ++k) {
      const PassData& p = passes[k];
      for (size_t i = 0; i < p.laser1_x_m.size(); ++i) f << k << ",laser1," << p.laser1_x_m[i] << "," << p.laser1_h_m[i] << "\n";
      for (int which = 0; which < 2; ++which) {
        const auto& q = which == 0 ? r.nominal : r.solved;
        for (const Laser2Sample& s : p.laser2) {
          double x, z;
          laser2_point(s, q.data(), config.vehicle.cg_to_front_axle_m, config.vehicle.cg_height_m, &x, &z);
          f << k << (which == 0 ? ",laser2_before," : ",laser2_after,") << x << "," << z << "\n";
        }
      }
    }
    files.emplace_back(csv_path, f.str());
  }
  if (int code = write_all(files); code != 0) return code;
  std::cout << text << offset_line;
  std::cout << "calibrated config: " << out_config << "\n";
  if (!csv_path.empty()) std::cout << "profiles: " << csv_path << "\n";
  return 0;
}
