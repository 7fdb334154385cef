#include "calibrate/imu_mount.hpp"

#include <Eigen/Sparse>
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "config/config_loader.hpp"
#include "config/yaml_edit.hpp"
#include "core/corner_resampler.hpp"
#include "core/estimator.hpp"
#include "estimator/log_file_check.hpp"
#include "estimator/message_codec.hpp"

namespace roadprofile::calib {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kBinS = 0.1;            // readings averaged over this before the fit
constexpr double kKnotS = 2.0;           // the offsets' difference is a line between knots this far apart
constexpr double kMinStandstillS = 2.0;  // the shortest standstill the x offset is taken from
constexpr double kStandstillMarginS = 0.2;
constexpr double kMaxSigmaDeg = 0.1;     // a pitch less certain than this is refused
constexpr size_t kMinBins = 50;

}  // namespace

ImuMountData read_imu_mount_data(const SystemConfig& c, const std::string& path) {
  long size = 0;
  if (const std::string problem = log_file_problem(path, &size); !problem.empty()) throw std::runtime_error(problem);
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error(path + ": not an LCM log");
  std::vector<ImuSample> imu;
  std::vector<CornerAccelSample> corners;
  ImuMountData out;
  out.log_path = path;
  long good_end = 0;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    good_end = std::ftell(log.getFilePtr());
    if (ev->channel == c.sensors.imu_channel) {
      ImuSample s;
      if (decode_imu(ev->data, ev->datalen, &s)) imu.push_back(s);
    } else if (ev->channel == c.sensors.corner_accel_channel) {
      CornerAccelSample s;
      if (decode_corner_accel(ev->data, ev->datalen, &s)) corners.push_back(s);
    } else if (ev->channel == c.sensors.speed_channel) {
      SpeedSample s;
      if (decode_speed(ev->data, ev->datalen, &s) && s.valid && std::isfinite(s.speed_mps)) {
        out.speed_t_s.push_back(static_cast<double>(s.utime) * 1e-6);
        out.speed_mps.push_back(s.speed_mps);
      }
    }
  }
  if (good_end < size) out.damaged_at_byte = good_end;
  auto by_time = [](const auto& a, const auto& b) { return a.utime < b.utime; };
  std::stable_sort(imu.begin(), imu.end(), by_time);
  std::stable_sort(corners.begin(), corners.end(), by_time);
  // Each IMU sample with the corner readings at its instant, interpolated as the estimator does
  // (the sensors need not be synchronised).
  CornerResampler resampler(2 * static_cast<int64_t>(std::llround(1e6 / c.sensors.rate_hz)));
  size_t j = 0;
  int64_t newest = INT64_MIN;
  for (const ImuSample& s : imu) {
    while (j < corners.size() && newest < s.utime) {
      resampler.push(corners[j]);
      newest = corners[j++].utime;
    }
    CornerAccelSample at;
    if (!resampler.at(s.utime, &at)) continue;
    const double cz = corner_cg_accel_z_mps2(c.vehicle, at);
    if (!std::isfinite(s.accel_mps2[0]) || !std::isfinite(s.accel_mps2[2]) || !std::isfinite(cz)) continue;
    out.t_s.push_back(static_cast<double>(s.utime) * 1e-6);
    out.imu_x.push_back(s.accel_mps2[0]);
    out.imu_z.push_back(s.accel_mps2[2]);
    out.corner_z.push_back(cz);
  }
  return out;
}

ImuMountResult solve_imu_mount(const SystemConfig& c, const std::vector<ImuMountData>& logs) {
  ImuMountResult r;
  const VehicleParams& v = c.vehicle;
  // The noise of y = IMU z - corners at the CG: the IMU's and the corners' combination's.
  const double lf = v.cg_to_front_axle_m, lr = v.cg_to_rear_axle_m(), wb = v.wheelbase_m;
  const double corner_share = (lf * lf + lr * lr) / (2.0 * wb * wb);
  const double density = c.sensors.accel_noise_density_mps2_per_rthz * std::sqrt(1.0 + corner_share);
  const double drift = c.sensors.accel_bias_drift_mps2_per_rts * std::sqrt(1.0 + corner_share);

  // Bins of kBinS: the mean of x and y, and their instant.
  struct Bin { size_t log; double t, x, y; int n; };
  std::vector<Bin> bins;
  std::vector<double> t0(logs.size(), 0.0);
  std::vector<int> knots(logs.size(), 0), first_knot(logs.size(), 0);
  int n_knots = 0;
  for (size_t k = 0; k < logs.size(); ++k) {
    const ImuMountData& d = logs[k];
    if (d.t_s.empty()) {
      r.refusal = d.log_path + ": no IMU sample with a corner accelerometer sample of its instant: the IMU's pitch "
                  "is measured against the corner accelerometers (channels " + c.sensors.imu_channel + ", " +
                  c.sensors.corner_accel_channel + ")";
      return r;
    }
    t0[k] = d.t_s.front();
    const double span = d.t_s.back() - t0[k];
    knots[k] = static_cast<int>(std::floor(span / kKnotS)) + 2;
    first_knot[k] = n_knots;
    n_knots += knots[k];
    long current = -1;
    for (size_t i = 0; i < d.t_s.size(); ++i) {
      const long b = static_cast<long>(std::floor((d.t_s[i] - t0[k]) / kBinS));
      if (b != current) {
        bins.push_back({k, 0.0, 0.0, 0.0, 0});
        current = b;
      }
      Bin& bin = bins.back();
      bin.t += d.t_s[i] - t0[k];
      bin.x += d.imu_x[i];
      bin.y += d.imu_z[i] - d.corner_z[i];
      ++bin.n;
    }
  }
  for (Bin& b : bins) { b.t /= b.n; b.x /= b.n; b.y /= b.n; }
  if (bins.size() < kMinBins) {
    char b[160];
    std::snprintf(b, sizeof b, "the logs hold %.1f s of IMU and corner data (%.0f s at least): drive longer",
                  static_cast<double>(bins.size()) * kBinS, static_cast<double>(kMinBins) * kBinS);
    r.refusal = b;
    return r;
  }

  // Weighted least squares in [m, D at every knot]: a row per bin, y = m x + D(t), and a row per
  // pair of neighbouring knots for D's random walk.
  const int n = 1 + n_knots;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  Eigen::SparseMatrix<double> A(n, n);
  std::vector<Eigen::Triplet<double>> normal;
  auto add_row = [&](const std::vector<std::pair<int, double>>& row, double value, double sigma) {
    const double w = 1.0 / (sigma * sigma);
    for (const auto& [i, a] : row) {
      rhs(i) += w * a * value;
      for (const auto& [j, b] : row) normal.emplace_back(i, j, w * a * b);
    }
  };
  // A reading's place on D's line: the knot before it (from its log's first), and how far on.
  auto knot_of = [&](const Bin& b) {
    const double u = b.t / kKnotS;
    const int k0 = std::min(static_cast<int>(std::floor(u)), knots[b.log] - 2);
    return std::pair<int, double>(k0, u - k0);
  };
  std::vector<double> bin_sigma(bins.size());
  for (size_t i = 0; i < bins.size(); ++i) {
    const Bin& b = bins[i];
    const auto [k0, f] = knot_of(b);
    // The mean of n samples of white noise of one-sided density N at the sensors' rate.
    bin_sigma[i] = density * std::sqrt(c.sensors.rate_hz / 2.0 / b.n);
    add_row({{0, b.x}, {1 + first_knot[b.log] + k0, 1.0 - f}, {1 + first_knot[b.log] + k0 + 1, f}}, b.y, bin_sigma[i]);
  }
  for (size_t k = 0; k < logs.size(); ++k)
    for (int i = 0; i + 1 < knots[k]; ++i)
      add_row({{1 + first_knot[k] + i, -1.0}, {1 + first_knot[k] + i + 1, 1.0}}, 0.0, drift * std::sqrt(kKnotS));
  A.setFromTriplets(normal.begin(), normal.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
  if (solver.info() != Eigen::Success) {
    r.refusal = "the IMU's pitch is not determined by these logs (the fit is singular): accelerate or brake";
    return r;
  }
  const Eigen::VectorXd p = solver.solve(rhs);
  Eigen::VectorXd e0 = Eigen::VectorXd::Zero(n);
  e0(0) = 1.0;
  const double var_m = solver.solve(e0)(0);
  // The residuals against the noise the datasheet gives: more scatter (quantisation, a sensor
  // worse than its datasheet) widens the result's sigma.
  double chi2 = 0.0, sum2 = 0.0;
  for (size_t i = 0; i < bins.size(); ++i) {
    const Bin& b = bins[i];
    const auto [k0, f] = knot_of(b);
    const double drift_part = (1.0 - f) * p(1 + first_knot[b.log] + k0) + f * p(1 + first_knot[b.log] + k0 + 1);
    const double e = b.y - p(0) * b.x - drift_part;
    chi2 += e * e / (bin_sigma[i] * bin_sigma[i]);
    sum2 += e * e;
    r.readings.push_back({b.log, b.t, b.x, b.y, drift_part});
  }
  r.samples = bins.size();
  r.residual_rms_mps2 = std::sqrt(sum2 / static_cast<double>(bins.size()));
  r.residual_ratio = std::sqrt(chi2 / static_cast<double>(bins.size()));
  r.pitch_rad = p(0);
  r.sigma_rad = std::sqrt(std::max(0.0, var_m)) * std::max(1.0, r.residual_ratio);
  // How much x varied beyond the drift: the information the slope came from, as an RMS.
  r.excitation_mps2 = var_m > 0.0 ? bin_sigma[0] / std::sqrt(var_m * static_cast<double>(bins.size())) : 0.0;
  if (!(r.sigma_rad <= kMaxSigmaDeg * kDeg)) {
    std::ostringstream s;
    s.setf(std::ios::fixed);
    s << std::setprecision(2) << "the logs determine the IMU's pitch only to " << r.sigma_rad / kDeg
      << " deg (1 sigma; at most " << kMaxSigmaDeg << "): they hold too little longitudinal acceleration. "
      << "Accelerate or brake at 1 m/s^2 or more for a few seconds";
    r.refusal = s.str();
    return r;
  }

  // The x offset in body axes, from the longest standstill (speed within 3 sigma of zero).
  const double still = 3.0 * c.estimator.gps_speed_sigma_mps;
  double best_a = 0.0, best_b = 0.0;
  size_t best_log = 0;
  for (size_t k = 0; k < logs.size(); ++k) {
    const ImuMountData& d = logs[k];
    size_t i = 0;
    while (i < d.speed_mps.size()) {
      if (std::abs(d.speed_mps[i]) > still) { ++i; continue; }
      size_t j = i;
      while (j + 1 < d.speed_mps.size() && std::abs(d.speed_mps[j + 1]) <= still) ++j;
      const double a = d.speed_t_s[i] + kStandstillMarginS, b = d.speed_t_s[j] - kStandstillMarginS;
      if (b - a > best_b - best_a) { best_a = a; best_b = b; best_log = k; }
      i = j + 1;
    }
  }
  if (best_b - best_a >= kMinStandstillS) {
    const ImuMountData& d = logs[best_log];
    double sx = 0.0, sz = 0.0;
    int cnt = 0;
    for (size_t i = 0; i < d.t_s.size(); ++i)
      if (d.t_s[i] >= best_a && d.t_s[i] <= best_b) { sx += d.imu_x[i]; sz += d.imu_z[i]; ++cnt; }
    if (cnt > 0) {
      const double mx = sx / cnt, mz = sz / cnt, m = r.pitch_rad;
      r.have_standstill = true;
      r.standstill_s = best_b - best_a;
      r.accel_x_offset_mps2 = std::cos(m) * mx + std::sin(m) * mz;
      const double noise = c.sensors.accel_noise_density_mps2_per_rthz / std::sqrt(2.0 * r.standstill_s);
      r.accel_x_offset_sigma_mps2 = std::hypot(noise, mz * r.sigma_rad);
    }
  }
  r.ok = true;
  return r;
}

std::string imu_calibrated_config_text(const std::string& source, const ImuMountResult& r) {
  std::string t = set_yaml_value(source, "sensors", "", "imu_pitch_deg", yaml_number(r.pitch_rad / kDeg));
  if (r.have_standstill) t = set_yaml_value(t, "estimator", "", "accel_x_offset_mps2", yaml_number(r.accel_x_offset_mps2));
  const SystemConfig back = parse_config(t, "the calibrated config");
  auto same = [](double a, double b) { return std::abs(a - b) <= 1e-7 * std::max(1.0, std::abs(b)); };
  if (!same(back.sensors.imu_pitch_deg, r.pitch_rad / kDeg) ||
      (r.have_standstill && !same(back.estimator.accel_x_offset_mps2, r.accel_x_offset_mps2)))
    throw ConfigError("the calibrated config does not read back as calibrated (a bug: please report it)");
  return t;
}

std::string imu_summary(const ImuMountResult& r, double nominal_pitch_deg) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s << "calibration of the IMU's mounting pitch: " << (r.ok ? "converged" : "refused: " + r.refusal) << "\n";
  if (!r.ok) return s.str();
  s << std::setprecision(4) << "  pitch against the body (nose down +) [deg]: " << r.pitch_rad / kDeg << " +- "
    << r.sigma_rad / kDeg << " (1 sigma; was " << nominal_pitch_deg << "; sensors.imu_pitch_deg)\n";
  s << "  from the IMU's z axis against the corner accelerometers over " << r.samples << " readings of "
    << kBinS << " s; the x axis varied by " << std::setprecision(3) << r.excitation_mps2 << " m/s^2 RMS beyond the "
    << "offsets' drift; residual " << 1e3 * r.residual_rms_mps2 << " mm/s^2 RMS (" << std::setprecision(2)
    << r.residual_ratio << " of the datasheet's noise)\n";
  if (r.have_standstill)
    s << std::setprecision(4) << "  x accelerometer offset in body axes: " << r.accel_x_offset_mps2 << " +- "
      << r.accel_x_offset_sigma_mps2 << " m/s^2, from " << std::setprecision(1) << r.standstill_s
      << " s standing (taken as level; estimator.accel_x_offset_mps2)\n";
  else
    s << "  x accelerometer offset: not changed (no standstill of " << kMinStandstillS << " s in the logs)\n";
  return s.str();
}

}  // namespace roadprofile::calib
