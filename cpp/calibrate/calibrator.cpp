#include "calibrate/calibrator.hpp"

#include "config/config_loader.hpp"
#include "config/yaml_edit.hpp"

#include <opencv2/imgproc.hpp>
#include <unsupported/Eigen/Splines>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <iomanip>
#include <sstream>

#include "calibrate/laser2_residual.hpp"

namespace roadprofile::calib {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kTimeOffsetPriorSigmaS = 0.02;
constexpr double kMinSpeedRatioForTimeOffset = 1.3;
constexpr double kWanderBinM = 0.5;         // the lasers' views compared over this much road
constexpr double kMinOffsetSigmaM = 1e-6;
constexpr size_t kAllPasses = SIZE_MAX;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Points (x, h) onto a uniform grid [x0, x0 + n dx]: bin means, linear fill between bins.
std::vector<double> resample(const std::vector<double>& x, const std::vector<double>& h, double x0, double dx, size_t n) {
  std::vector<double> sum(n, 0.0), cnt(n, 0.0), out(n, 0.0);
  for (size_t i = 0; i < x.size(); ++i) {
    const long k = std::lround((x[i] - x0) / dx);
    if (k >= 0 && k < static_cast<long>(n)) { sum[static_cast<size_t>(k)] += h[i]; cnt[static_cast<size_t>(k)] += 1; }
  }
  long last = -1;
  for (size_t k = 0; k < n; ++k) {
    if (cnt[k] == 0) continue;
    out[k] = sum[k] / cnt[k];
    if (last >= 0)
      for (size_t j = static_cast<size_t>(last) + 1; j < k; ++j)
        out[j] = out[static_cast<size_t>(last)] + (out[k] - out[static_cast<size_t>(last)]) * double(j - static_cast<size_t>(last)) / double(k - static_cast<size_t>(last));
    else
      for (size_t j = 0; j < k; ++j) out[j] = out[k];
    last = static_cast<long>(k);
  }
  for (size_t j = static_cast<size_t>(std::max(last, 0L)) + 1; j < n && last >= 0; ++j) out[j] = out[static_cast<size_t>(last)];
  return out;
}

// Laser 1's samples (irregular positions) through a cubic spline onto a uniform grid. Linear
// interpolation would cost millimetres on a 0.35 m bump sampled every 5.5 cm at 40 km/h.
std::vector<double> spline_resample(const std::vector<double>& x_in, const std::vector<double>& h_in, double x0,
                                    double dx, size_t n) {
  const double lo = x0 - 0.5, hi = x0 + dx * static_cast<double>(n) + 0.5;
  std::vector<std::pair<double, double>> pts;
  for (size_t i = 0; i < x_in.size(); ++i)
    if (x_in[i] >= lo && x_in[i] <= hi) pts.emplace_back(x_in[i], h_in[i]);
  std::sort(pts.begin(), pts.end());
  std::vector<double> x, h;  // strictly increasing: average repeated positions (a slow car)
  for (const auto& [xi, hi_] : pts) {
    if (!x.empty() && xi - x.back() < 1e-4) { h.back() = 0.5 * (h.back() + hi_); continue; }
    x.push_back(xi);
    h.push_back(hi_);
  }
  if (x.size() < 8) return resample(x_in, h_in, x0, dx, n);
  const double span = x.back() - x.front();
  Eigen::RowVectorXd knots(static_cast<Eigen::Index>(x.size())), values(static_cast<Eigen::Index>(x.size()));
  for (size_t i = 0; i < x.size(); ++i) {
    knots(static_cast<Eigen::Index>(i)) = (x[i] - x.front()) / span;
    values(static_cast<Eigen::Index>(i)) = h[i];
  }
  const auto spline = Eigen::SplineFitting<Eigen::Spline<double, 1>>::Interpolate(values, 3, knots);
  std::vector<double> out(n);
  for (size_t k = 0; k < n; ++k) {
    const double u = std::clamp((x0 + dx * static_cast<double>(k) - x.front()) / span, 0.0, 1.0);
    out[k] = spline(u)(0);
  }
  return out;
}

struct Pass {
  const PassData* data;
  Laser1Profile profile;
  double bump_x = 0.0;        // laser 1's highest point
  double bump_start_x = 0.0;  // where laser 1's profile starts to rise to it
};

}  // namespace

CalibrationResult calibrate(const SystemConfig& config, const std::vector<PassData>& passes, int laser2,
                            const CalibrationOptions& o) {
  CalibrationResult r;
  const LaserParams& lp = config.lasers[static_cast<size_t>(laser2)];
  const double lf = config.vehicle.cg_to_front_axle_m, hcg = config.vehicle.cg_height_m;
  r.nominal = {lp.beam_angle_from_vertical_deg * kDeg, lp.ahead_of_front_axle_m, lp.mount_height_m,
               config.sensors.laser_time_offset_s};
  const double prior_sigma[4] = {lp.beam_angle_sigma_deg * kDeg, lp.ahead_of_front_axle_sigma_m,
                                 lp.mount_height_sigma_m, kTimeOffsetPriorSigmaS};

  // Laser 1's profile around its bump, per pass.
  std::vector<Pass> ps;
  for (const PassData& d : passes) {
    if (d.laser1_x_m.size() < o.min_samples) {
      r.refusal = d.log_path + ": the car did not move (or laser 1 has no valid samples): nothing to calibrate on";
      return r;
    }
    if (d.laser2.size() < o.min_samples) {
      r.refusal = d.log_path + ": laser 2 has too few valid samples (" + std::to_string(d.laser2.size()) + ")";
      return r;
    }
    if (d.mean_speed_mps < config.estimator.min_speed_mps) {
      r.refusal = d.log_path + ": the car did not move: nothing to calibrate on";
      return r;
    }
    const double base = median(d.laser1_h_m);
    size_t ib = 0;
    for (size_t i = 0; i < d.laser1_h_m.size(); ++i)
      if (d.laser1_h_m[i] - base > d.laser1_h_m[ib] - base) ib = i;
    if (d.laser1_h_m[ib] - base < o.min_bump_height_m) {
      r.refusal = d.log_path + ": no bump seen by laser 1 (highest point " +
                  std::to_string(1e3 * (d.laser1_h_m[ib] - base)) + " mm above the road): drive over a bump";
      return r;
    }
    Pass p;
    p.data = &d;
    p.bump_x = d.laser1_x_m[ib];
    // The bump's start: going back from the top, the first point below a tenth of its height.
    p.bump_start_x = p.bump_x;
    {
      const double top = d.laser1_h_m[ib] - base;
      for (size_t i = ib + 1; i-- > 0;) {
        if (d.laser1_x_m[i] < p.bump_x - o.window_m) break;
        if (d.laser1_h_m[i] - base < 0.1 * top) { p.bump_start_x = d.laser1_x_m[i]; break; }
      }
    }
    p.profile.spacing_m = o.profile_spacing_m;
    p.profile.x0_m = p.bump_x - o.window_m - 1.0;
    const size_t n = static_cast<size_t>(std::ceil(2 * (o.window_m + 1.0) / o.profile_spacing_m)) + 1;
    p.profile.h_m = spline_resample(d.laser1_x_m, d.laser1_h_m, p.profile.x0_m, o.profile_spacing_m, n);
    ps.push_back(std::move(p));
  }
  for (Pass& p : ps) {
    p.profile.grid = std::make_unique<ceres::Grid1D<double>>(p.profile.h_m.data(), 0, static_cast<int>(p.profile.h_m.size()));
    p.profile.interp = std::make_unique<ceres::CubicInterpolator<ceres::Grid1D<double>>>(*p.profile.grid);
  }

  // Coarse alignment: where laser 2's bump (nominal geometry) sits against laser 1's, by
  // normalised cross-correlation; the shift goes into the mount position's start value.
  std::array<double, 4> q = r.nominal;
  {
    std::vector<double> shifts;
    for (const Pass& p : ps) {
      std::vector<double> x2, z2;
      for (const Laser2Sample& s : p.data->laser2) {
        double x, z;
        laser2_point(s, q.data(), lf, hcg, &x, &z);
        if (std::abs(x - p.bump_x) < o.window_m + 0.5) { x2.push_back(x); z2.push_back(z); }
      }
      if (x2.size() < o.min_samples) continue;
      const double half = 0.5;  // template: 1 m of laser 2 around the bump
      const size_t nt = static_cast<size_t>(2 * half / o.profile_spacing_m);
      std::vector<double> t = resample(x2, z2, p.bump_x - half, o.profile_spacing_m, nt);
      // Search only shifts a mounting error can make: on flat road (zero variance, as with ideal
      // sensors) the normalised correlation is undefined and its maximum can land anywhere.
      const long first = std::max(0L, std::lround((p.bump_x - half - o.max_coarse_shift_m - p.profile.x0_m) / o.profile_spacing_m));
      const long last = std::min(static_cast<long>(p.profile.h_m.size()),
                                 std::lround((p.bump_x + half + o.max_coarse_shift_m - p.profile.x0_m) / o.profile_spacing_m));
      if (last - first <= static_cast<long>(nt)) continue;
      cv::Mat image(1, static_cast<int>(last - first), CV_32F), templ(1, static_cast<int>(nt), CV_32F);
      for (long i = first; i < last; ++i) image.at<float>(0, static_cast<int>(i - first)) = static_cast<float>(p.profile.h_m[static_cast<size_t>(i)]);
      for (size_t i = 0; i < nt; ++i) templ.at<float>(0, static_cast<int>(i)) = static_cast<float>(t[i]);
      cv::Mat score;
      cv::matchTemplate(image, templ, score, cv::TM_CCOEFF_NORMED);
      cv::Point best;
      cv::minMaxLoc(score, nullptr, nullptr, nullptr, &best);
      // Template start x = bump_x - half; its best match starts at x0 + (first + best.x) * dx.
      const double matched_start = p.profile.x0_m + static_cast<double>(first + best.x) * o.profile_spacing_m;
      shifts.push_back((p.bump_x - half) - matched_start);  // laser 2 appears this far ahead
    }
    if (!shifts.empty()) {
      r.coarse_shift_m = median(shifts);
      q[1] -= r.coarse_shift_m;
    }
  }

  // The time offset is interchangeable with the mount position at one speed.
  double vmin = 1e9, vmax = 0;
  for (const Pass& p : ps) { vmin = std::min(vmin, p.data->mean_speed_mps); vmax = std::max(vmax, p.data->mean_speed_mps); }
  r.time_offset_solved = o.solve_time_offset && vmax / vmin > kMinSpeedRatioForTimeOffset;
  r.time_offset_note = r.time_offset_solved
      ? "solved (passes at different speeds separate it from the mount position)"
      : "held at the config value: at a single speed it cannot be told from the mount position";

  // The samples the fit uses: footprint near the bump, taken while the body was still calm.
  auto in_window = [&](const Pass& p, const Laser2Sample& s, double x) {
    return std::abs(x - p.bump_x) <= o.window_m && (!o.only_before_wheel_hits || s.axle_m < p.bump_start_x);
  };
  // A footprint off laser 1's profile has zero slope there: a solver can slide samples onto flat
  // road and still "converge". Such samples are skipped and counted.
  auto on_profile = [&](const Pass& p, double x) { return x >= p.profile.x0_m + 0.2 && x <= p.profile.x_end_m() - 0.2; };

  // Each pass's offset between the lasers' views (PassOffsetPrior), solved in the second round.
  std::vector<double> offset(ps.size(), 0.0), offset_sigma(ps.size(), 0.0);
  // Residual RMS of laser 2 against laser 1's profile, over all passes or only pass `only`.
  auto rms_mm = [&](const std::array<double, 4>& qq, size_t only = kAllPasses) {
    double sum = 0;
    size_t n = 0;
    for (size_t i = 0; i < ps.size(); ++i) {
      if (only != kAllPasses && only != i) continue;
      const Pass& p = ps[i];
      for (const Laser2Sample& s : p.data->laser2) {
        double x, z;
        laser2_point(s, qq.data(), lf, hcg, &x, &z);
        if (!in_window(p, s, x) || !on_profile(p, x)) continue;
        double h1;
        p.profile.interp->Evaluate((x - p.profile.x0_m) / p.profile.spacing_m, &h1);
        h1 += offset[i];
        sum += (z - h1) * (z - h1);
        ++n;
      }
    }
    return n ? 1e3 * std::sqrt(sum / n) : NAN;
  };
  r.rms_before_mm = rms_mm(r.nominal);

  // The residuals of a pass are not independent (the body-motion estimate's errors and laser 1's
  // interpolation errors run along it): its integrated autocorrelation 1 + 2 sum(rho_k) is the
  // factor by which its residuals count as fewer independent ones. Each pass is whitened by its
  // residual RMS times the square root of this factor.
  auto correlation_factor = [&](size_t pass, const std::array<double, 4>& qq) {
    const Pass& p = ps[pass];
    std::vector<double> e;
    for (const Laser2Sample& smp : p.data->laser2) {
      double x, z, h1;
      laser2_point(smp, qq.data(), lf, hcg, &x, &z);
      if (!in_window(p, smp, x) || !on_profile(p, x)) continue;
      p.profile.interp->Evaluate((x - p.profile.x0_m) / p.profile.spacing_m, &h1);
      e.push_back(z - h1 - offset[pass]);
    }
    if (e.size() < 20) return 1.0;
    const double mean = std::accumulate(e.begin(), e.end(), 0.0) / static_cast<double>(e.size());
    double c0 = 0;
    for (double v : e) c0 += (v - mean) * (v - mean);
    auto rho = [&](size_t k) {
      double ck = 0;
      for (size_t i = k; i < e.size(); ++i) ck += (e[i] - mean) * (e[i - k] - mean);
      return ck / c0;
    };
    // Geyer's initial positive sequence: sum the lags in pairs while a pair's sum is positive. A
    // small but long-correlated part (the pitch estimate's error under white laser noise) has
    // every single rho_k small; a threshold on rho_k would stop before its tail.
    double acc = 0;
    const size_t max_lag = e.size() / 2;
    for (size_t k = 1; k + 1 < max_lag; k += 2) {
      const double pair = rho(k) + rho(k + 1);
      if (pair <= 0) break;
      acc += pair;
    }
    return std::max(1.0, 1.0 + 2.0 * acc);
  };

  // How much laser 2's road and laser 1's wander against each other at low frequency, away from
  // the bump: the standard deviation of their difference's means over kWanderBinM of road.
  auto view_wander_m = [&](const Pass& p, const std::array<double, 4>& qq, double fallback_m) {
    const std::vector<double>& x1 = p.data->laser1_x_m;
    const std::vector<double>& h1 = p.data->laser1_h_m;
    std::map<long, std::pair<double, int>> bins;
    for (const Laser2Sample& smp : p.data->laser2) {
      double x, z;
      laser2_point(smp, qq.data(), lf, hcg, &x, &z);
      if (std::abs(x - p.bump_x) < o.window_m + 0.5) continue;
      const auto it = std::lower_bound(x1.begin(), x1.end(), x);
      if (it == x1.begin() || it == x1.end()) continue;
      const size_t j = static_cast<size_t>(it - x1.begin());
      if (x1[j] - x1[j - 1] < 1e-6 || x1[j] - x1[j - 1] > 0.2) continue;  // a gap in laser 1
      const double h = h1[j - 1] + (h1[j] - h1[j - 1]) * (x - x1[j - 1]) / (x1[j] - x1[j - 1]);
      auto& b = bins[static_cast<long>(std::floor(x / kWanderBinM))];
      b.first += z - h;
      b.second += 1;
    }
    std::vector<double> means;
    for (const auto& [k, b] : bins)
      if (b.second >= 5) means.push_back(b.first / b.second);
    if (means.size() < 4) return fallback_m;  // too little road outside the bump to tell
    const double m = std::accumulate(means.begin(), means.end(), 0.0) / static_cast<double>(means.size());
    double v = 0;
    for (double x : means) v += (x - m) * (x - m);
    return std::max(kMinOffsetSigmaM, std::sqrt(v / static_cast<double>(means.size() - 1)));
  };

  // Two solves: the first with a nominal noise, the second whitened by the residual RMS it found
  // in each pass, so that the covariance is in real units and each pass weighs what it is worth:
  // besides the lasers' noise, laser 1's profile between its samples is an interpolation whose
  // error grows with the sample spacing squared (a pass at twice the speed has four times the
  // error at the bump's edges).
  std::vector<double> sigma_m(ps.size(), 0.5e-3);
  ceres::Solver::Summary summary;
  for (int round = 0; round < 2; ++round) {
    ceres::Problem problem;
    size_t used = 0;
    for (size_t i = 0; i < ps.size(); ++i)
      for (const Laser2Sample& s : ps[i].data->laser2) {
        double x, z;
        laser2_point(s, q.data(), lf, hcg, &x, &z);
        if (!in_window(ps[i], s, x)) continue;
        if (!on_profile(ps[i], x)) { if (round == 0) ++r.samples_outside_profile; continue; }
        problem.AddResidualBlock(Laser2Residual::Create(s, ps[i].profile, lf, hcg, sigma_m[i]),
                                 new ceres::HuberLoss(o.huber_scale), q.data(), &offset[i]);
        ++used;
      }
    if (used < o.min_samples) {
      r.refusal = "too few laser-2 samples on laser 1's profile near the bump (" + std::to_string(used) + ")";
      return r;
    }
    problem.AddResidualBlock(PriorResidual::Create(r.nominal.data(), prior_sigma), nullptr, q.data());
    for (size_t i = 0; i < ps.size(); ++i) {
      if (round == 0) {
        problem.SetParameterBlockConstant(&offset[i]);  // the first round fits the geometry alone
      } else {
        problem.AddResidualBlock(PassOffsetPrior::Create(offset_sigma[i]), nullptr, &offset[i]);
      }
    }
    const double half_range[4] = {10 * kDeg, 0.2, 0.05, 0.1};
    for (int i = 0; i < 4; ++i) {
      problem.SetParameterLowerBound(q.data(), i, r.nominal[i] - half_range[i]);
      problem.SetParameterUpperBound(q.data(), i, r.nominal[i] + half_range[i]);
    }
    if (!r.time_offset_solved) problem.SetManifold(q.data(), new ceres::SubsetManifold(4, {3}));
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 100;
    so.function_tolerance = 1e-10;
    so.parameter_tolerance = 1e-10;
    ceres::Solve(so, &problem, &summary);
    r.iterations += static_cast<int>(summary.iterations.size());
    if (summary.termination_type != ceres::CONVERGENCE) {
      r.refusal = "the solver did not converge (" + summary.message + ")";
      return r;
    }
    if (round == 0) {
      for (size_t i = 0; i < ps.size(); ++i) {
        const double factor = correlation_factor(i, q);
        r.residual_correlation_inflation = std::max(r.residual_correlation_inflation, factor);
        sigma_m[i] = std::max(1e-5, 1e-3 * rms_mm(q, i)) * std::sqrt(factor);
        offset_sigma[i] = view_wander_m(ps[i], q, sigma_m[i]);
      }
      continue;
    }
    r.samples_used = used;
    ceres::Covariance::Options co;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks{{q.data(), q.data()}};
    double c[16];
    if (!cov.Compute(blocks, &problem) || !cov.GetCovarianceBlock(q.data(), q.data(), c)) {
      r.refusal = "the data do not determine the geometry (covariance cannot be computed): add passes";
      return r;
    }
    for (int i = 0; i < 4; ++i) r.sigma[i] = std::sqrt(std::max(0.0, c[i * 4 + i]));
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        r.correlation[i * 4 + j] = (r.sigma[i] > 0 && r.sigma[j] > 0) ? c[i * 4 + j] / (r.sigma[i] * r.sigma[j]) : (i == j ? 1.0 : 0.0);
    for (int i = 0; i < 4; ++i) r.determined[i] = r.sigma[i] < 0.5 * prior_sigma[i];
  }
  r.solved = q;
  r.pass_offset_m = offset;
  r.pass_offset_sigma_m = offset_sigma;
  r.rms_after_mm = rms_mm(q);
  for (const PassData& d : passes) r.samples_invalid += d.laser2_invalid;
  r.ceres_report = summary.BriefReport();
  r.ok = true;
  return r;
}

SystemConfig calibrated_config(const SystemConfig& config, int laser2, const CalibrationResult& r) {
  SystemConfig c = config;
  LaserParams& l = c.lasers[static_cast<size_t>(laser2)];
  l.beam_angle_from_vertical_deg = r.solved[0] / kDeg;
  l.ahead_of_front_axle_m = r.solved[1];
  l.mount_height_m = r.solved[2];
  l.beam_angle_sigma_deg = std::max(1e-4, r.sigma[0] / kDeg);
  l.ahead_of_front_axle_sigma_m = std::max(1e-5, r.sigma[1]);
  l.mount_height_sigma_m = std::max(1e-5, r.sigma[2]);
  if (r.time_offset_solved) c.sensors.laser_time_offset_s = r.solved[3];
  return c;
}

std::string calibrated_config_text(const std::string& source, const SystemConfig& calibrated, int laser2,
                                   bool time_offset_solved) {
  const LaserParams& l = calibrated.lasers[static_cast<size_t>(laser2)];
  std::string t = source;
  t = set_yaml_value(t, "lasers", l.sensor_id, "beam_angle_from_vertical_deg", yaml_number(l.beam_angle_from_vertical_deg));
  t = set_yaml_value(t, "lasers", l.sensor_id, "ahead_of_front_axle_m", yaml_number(l.ahead_of_front_axle_m));
  t = set_yaml_value(t, "lasers", l.sensor_id, "mount_height_m", yaml_number(l.mount_height_m));
  // The values' 1-sigma is now the calibration's (the prior of a later calibration).
  t = set_yaml_value(t, "lasers", l.sensor_id, "beam_angle_sigma_deg", yaml_number(l.beam_angle_sigma_deg));
  t = set_yaml_value(t, "lasers", l.sensor_id, "ahead_of_front_axle_sigma_m", yaml_number(l.ahead_of_front_axle_sigma_m));
  t = set_yaml_value(t, "lasers", l.sensor_id, "mount_height_sigma_m", yaml_number(l.mount_height_sigma_m));
  if (time_offset_solved) t = set_yaml_value(t, "sensors", "", "laser_time_offset_s", yaml_number(calibrated.sensors.laser_time_offset_s));
  t = set_yaml_value(t, "estimator", "", "accel_x_offset_mps2", yaml_number(calibrated.estimator.accel_x_offset_mps2));
  // What the estimator will read from it.
  const SystemConfig back = parse_config(t, "the calibrated config");
  const LaserParams& b = back.lasers[static_cast<size_t>(laser2)];
  auto same = [](double a, double c) { return std::abs(a - c) <= 1e-7 * std::max(1.0, std::abs(c)); };
  if (!same(b.beam_angle_from_vertical_deg, l.beam_angle_from_vertical_deg) || !same(b.ahead_of_front_axle_m, l.ahead_of_front_axle_m) ||
      !same(b.mount_height_m, l.mount_height_m) || !same(b.beam_angle_sigma_deg, l.beam_angle_sigma_deg) ||
      !same(back.sensors.laser_time_offset_s, calibrated.sensors.laser_time_offset_s) ||
      !same(back.estimator.accel_x_offset_mps2, calibrated.estimator.accel_x_offset_mps2))
    throw ConfigError("the calibrated config does not read back as calibrated (a bug: please report it)");
  return t;
}

std::string summary(const CalibrationResult& r, const std::string& id) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  const char* names[4] = {"beam angle from vertical [deg]", "mount ahead of front axle [m]", "mount height [m]",
                          "laser time offset [s]"};
  const double scale[4] = {1 / kDeg, 1, 1, 1};
  s << "calibration of " << id << ": " << (r.ok ? "converged" : "refused: " + r.refusal) << "\n";
  if (!r.ok) return s.str();
  s << "  coarse alignment (cross-correlation): laser 2 was " << std::setprecision(3) << 100 * r.coarse_shift_m
    << " cm ahead of laser 1\n";
  s << "  " << std::left << std::setw(34) << "parameter" << std::right << std::setw(10) << "nominal" << std::setw(10)
    << "solved" << std::setw(10) << "1-sigma" << std::setw(10) << "change" << "  determined by\n";
  for (int i = 0; i < 4; ++i) {
    s << "  " << std::left << std::setw(34) << names[i] << std::right << std::setprecision(4) << std::setw(10)
      << r.nominal[i] * scale[i] << std::setw(10) << r.solved[i] * scale[i] << std::setw(10) << r.sigma[i] * scale[i]
      << std::setw(10) << (r.solved[i] - r.nominal[i]) * scale[i] << "  "
      << (i == 3 && !r.time_offset_solved ? "held" : (r.determined[i] ? "the data" : "mostly the prior")) << "\n";
  }
  s << "  time offset: " << r.time_offset_note << "\n";
  s << "  1-sigma includes up to a factor " << std::setprecision(2) << std::sqrt(r.residual_correlation_inflation)
    << " for correlated residuals\n";
  s << "  offset between the lasers' views per pass (body-motion error; prior from their wander elsewhere):";
  for (size_t i = 0; i < r.pass_offset_m.size(); ++i)
    s << " " << std::setprecision(3) << 1e3 * r.pass_offset_m[i] << " mm (prior " << 1e3 * r.pass_offset_sigma_m[i] << ")";
  s << "\n";
  s << "  correlation:\n";
  for (int i = 0; i < 4; ++i) {
    s << "    ";
    for (int j = 0; j < 4; ++j) s << std::setw(7) << std::setprecision(2) << r.correlation[i * 4 + j];
    s << "\n";
  }
  s << "  residual RMS: " << std::setprecision(3) << r.rms_before_mm << " mm before, " << r.rms_after_mm << " mm after; "
    << r.samples_used << " samples used, " << r.samples_outside_profile << " off laser 1's profile (skipped), "
    << r.samples_invalid << " invalid; " << r.iterations << " iterations\n";
  s << "  ceres: " << r.ceres_report << "\n";
  return s.str();
}

}  // namespace roadprofile::calib
