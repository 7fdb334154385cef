#include "calibrate/vehicle_fit.hpp"

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <iomanip>
#include <numeric>
#include <sstream>

#include "config/config_loader.hpp"
#include "config/yaml_edit.hpp"
#include "core/model/half_car_model.hpp"
#include "plant/half_car_dynamics.hpp"

namespace roadprofile::calib {

namespace {

// The parameters fitted, as relative changes on a log scale (value = config's * exp(d)).
enum Param { kInertia = 0, kCgFront, kStiffF, kStiffR, kDampF, kDampR, kCgHeight, kTyre, kParams };
const char* const kKeys[kParams] = {"pitch_inertia_kgm2", "cg_to_front_axle_m", "front_suspension_stiffness_npm",
                                    "rear_suspension_stiffness_npm", "front_suspension_damping_nspm",
                                    "rear_suspension_damping_nspm", "cg_height_m", "tyre_stiffness_npm"};
// The outputs compared.
enum Channel { kImuZ = 0, kGyro, kBodyF, kBodyR, kWheelF, kWheelR, kChannels };
const char* const kChannelNames[kChannels] = {"imu_z_mps2", "gyro_radps", "body_front_mps2", "body_rear_mps2",
                                              "wheel_front_mps2", "wheel_rear_mps2"};

constexpr double kSettleS = 2.0;          // the model's start from rest is not compared
constexpr double kMinSegmentS = kSettleS + 3.0;
constexpr double kMinComparedS = 10.0;    // less than this is refused
constexpr double kMaxRoadGapM = 0.3;      // a longer gap in laser 1's road ends a segment
constexpr double kHuber = 3.0;            // in sigmas of a channel's residual
constexpr double kUndeterminedRatio = 0.7;  // sigma after / prior above this: not determined
constexpr double kTraceS = 10.0;
// Above this the model is not the car: its tyre follows laser 1's road point by point, with the
// laser's noise and without the tyre's envelope. Both sides of the comparison are low-passed here
// (zero phase), well above the wheel hop (about 10 Hz).
constexpr double kModelBandHz = 20.0;

// Zero-phase Gaussian low-pass of one channel's series, half its amplitude (-6 dB) at kModelBandHz:
// exp(-(2 pi f sigma)^2 / 2) = 1/2 at sigma = sqrt(2 ln 2) / (2 pi f) = 0.1874 / f.
void lowpass(std::vector<double>* x, double fs) {
  if (x->size() < 3) return;
  const double sigma = 0.1874 * fs / kModelBandHz;  // samples
  const int half = static_cast<int>(std::ceil(3.0 * sigma));
  cv::Mat m(1, static_cast<int>(x->size()), CV_64F, x->data());
  cv::GaussianBlur(m.clone(), m, cv::Size(2 * half + 1, 1), sigma, 0.0, cv::BORDER_REFLECT);
}

double& param_ref(VehicleParams& v, int i) {
  switch (i) {
    case kInertia: return v.pitch_inertia_kgm2;
    case kCgFront: return v.cg_to_front_axle_m;
    case kStiffF: return v.front_suspension_stiffness_npm;
    case kStiffR: return v.rear_suspension_stiffness_npm;
    case kDampF: return v.front_suspension_damping_nspm;
    case kDampR: return v.rear_suspension_damping_nspm;
    case kCgHeight: return v.cg_height_m;
    default: return v.tyre_stiffness_npm;
  }
}

// One stretch of a log (on the uniform grid below) where no sample is missing and both wheels are
// on laser 1's road: the model's inputs and the measured outputs (means removed) at each instant.
// The model steps kSubsteps times per sample, its road input taken at each sub-step's position:
// over one sample's travel (4-7 cm at 30-50 km/h) a wave near the wheel hop is not a straight
// line, and a first-order hold over the whole sample would filter it like a damper.
constexpr int kSubsteps = 4;

struct Segment {
  size_t log = 0;
  double dt = 0.0;
  std::vector<double> t_s;
  // Per sub-step (kSubsteps per sample, sample i at i * kSubsteps): the road inputs (the
  // moment's place left 0) and the longitudinal acceleration (m/s^2).
  std::vector<Eigen::Matrix<double, 6, 1>> u_rest;
  std::vector<double> accel_x;
  std::vector<std::array<double, kChannels>> y;     // measured, means of the compared part removed
  size_t first_compared = 0;
};

// Laser 1's road (points in path order) at a position: height and slope of the chord there.
bool road_at(const std::vector<double>& x, const std::vector<double>& h, double at, double* height, double* slope) {
  const auto it = std::lower_bound(x.begin(), x.end(), at);
  if (it == x.begin() || it == x.end()) return false;
  const size_t j = static_cast<size_t>(it - x.begin());
  if (x[j] - x[j - 1] > kMaxRoadGapM || x[j] <= x[j - 1]) return false;
  *slope = (h[j] - h[j - 1]) / (x[j] - x[j - 1]);
  *height = h[j - 1] + *slope * (at - x[j - 1]);
  return true;
}

// A log's samples on a uniform grid of the nominal period, each channel interpolated linearly
// between the two samples around each instant: a real IMU's instants jitter, and the model steps
// at one period. An instant whose neighbours are more than 2.5 periods apart (a lost sample or
// more) is marked missing (NaN), which ends a segment.
VehicleData uniform(const VehicleData& d, double dt) {
  VehicleData u;
  u.log_path = d.log_path;
  u.road_x_m = d.road_x_m;
  u.road_h_m = d.road_h_m;
  if (d.t_s.size() < 2) return u;
  std::vector<double> VehicleData::*const series[] = {
      &VehicleData::axle_m, &VehicleData::speed_mps, &VehicleData::pitch_rad, &VehicleData::imu_x, &VehicleData::imu_z,
      &VehicleData::gyro, &VehicleData::body_f, &VehicleData::body_r, &VehicleData::wheel_f, &VehicleData::wheel_r};
  const size_t n = static_cast<size_t>(std::floor((d.t_s.back() - d.t_s.front()) / dt)) + 1;
  size_t j = 0;
  for (size_t k = 0; k < n; ++k) {
    const double t = d.t_s.front() + static_cast<double>(k) * dt;
    while (j + 2 < d.t_s.size() && d.t_s[j + 1] <= t) ++j;
    const double span = d.t_s[j + 1] - d.t_s[j];
    const bool ok = span > 0.0 && span <= 2.5 * dt && t >= d.t_s[j] && t <= d.t_s[j + 1];
    const double w = ok ? (t - d.t_s[j]) / span : 0.0;
    u.t_s.push_back(t);
    for (size_t c = 0; c < std::size(series); ++c) {
      const std::vector<double>& x = d.*series[c];
      (u.*series[c]).push_back(ok ? x[j] + w * (x[j + 1] - x[j]) : std::nan(""));
    }
  }
  return u;
}

std::vector<Segment> make_segments(const SystemConfig& c, const std::vector<VehicleData>& logs) {
  std::vector<Segment> out;
  const double dt = 1.0 / c.sensors.rate_hz, wb = c.vehicle.wheelbase_m;
  for (size_t k = 0; k < logs.size(); ++k) {
    const VehicleData d = uniform(logs[k], dt);
    // The road must be in path order for the lookup; a laser's points come in it.
    std::vector<double> rx, rh;
    for (size_t i = 0; i < d.road_x_m.size(); ++i)
      if (rx.empty() || d.road_x_m[i] > rx.back()) { rx.push_back(d.road_x_m[i]); rh.push_back(d.road_h_m[i]); }
    // The x accelerometer's offset: what its mean over the log has beyond the speed's change.
    double offset = 0.0;
    if (d.t_s.size() > 1) {
      const VehicleData& raw = logs[k];
      double sum = 0.0;
      for (size_t i = 0; i < raw.t_s.size(); ++i)
        sum += raw.imu_x[i] * std::cos(raw.pitch_rad[i]) + raw.imu_z[i] * std::sin(raw.pitch_rad[i]);
      offset = sum / static_cast<double>(raw.t_s.size()) -
               (raw.speed_mps.back() - raw.speed_mps.front()) / (raw.t_s.back() - raw.t_s.front());
    }
    Segment s;
    auto close = [&] {
      for (double& a : s.accel_x) a -= offset;
      const size_t n = s.t_s.size();
      if (n * dt >= kMinSegmentS) {
        s.first_compared = static_cast<size_t>(std::ceil(kSettleS / dt));
        std::vector<double> series(n);
        for (int ch = 0; ch < kChannels; ++ch) {
          for (size_t i = 0; i < n; ++i) series[i] = s.y[i][ch];
          lowpass(&series, 1.0 / dt);
          for (size_t i = 0; i < n; ++i) s.y[i][ch] = series[i];
        }
        std::array<double, kChannels> mean{};
        for (size_t i = s.first_compared; i < n; ++i)
          for (int ch = 0; ch < kChannels; ++ch) mean[ch] += s.y[i][ch];
        for (double& m : mean) m /= static_cast<double>(n - s.first_compared);
        for (auto& y : s.y)
          for (int ch = 0; ch < kChannels; ++ch) y[ch] -= mean[ch];
        out.push_back(std::move(s));
      }
      s = Segment();
    };
    std::vector<char> on(d.t_s.size());
    double h, sl;
    for (size_t i = 0; i < d.t_s.size(); ++i) {
      on[i] = std::isfinite(d.axle_m[i]) && road_at(rx, rh, d.axle_m[i], &h, &sl) &&
              road_at(rx, rh, d.axle_m[i] - wb, &h, &sl) && std::isfinite(d.imu_z[i]) && std::isfinite(d.gyro[i]) && std::isfinite(d.body_f[i]) &&
              std::isfinite(d.body_r[i]) && std::isfinite(d.speed_mps[i]) && d.speed_mps[i] > c.estimator.min_speed_mps;
    }
    for (size_t i = 1; i + 1 < d.t_s.size(); ++i) {
      if (!(on[i - 1] && on[i] && on[i + 1])) { close(); continue; }
      if (s.t_s.empty()) { s.log = k; s.dt = dt; }
      // The longitudinal acceleration: the specific force turned to the road by the body's
      // pitch (the speed's own derivative steps at each GPS sample), less the x offset below.
      auto accel = [&](size_t j) { return d.imu_x[j] * std::cos(d.pitch_rad[j]) + d.imu_z[j] * std::sin(d.pitch_rad[j]); };
      bool ok = true;
      for (int j = 0; j < kSubsteps && ok; ++j) {
        const double f = static_cast<double>(j) / kSubsteps;
        const double at = d.axle_m[i] + f * (d.axle_m[i + 1] - d.axle_m[i]);
        const double v = d.speed_mps[i] + f * (d.speed_mps[i + 1] - d.speed_mps[i]);
        double hf, sf, hr, sr;
        ok = road_at(rx, rh, at, &hf, &sf) && road_at(rx, rh, at - wb, &hr, &sr);
        Eigen::Matrix<double, 6, 1> u;
        u << hf, sf * v, hr, sr * v, 0.0, 1.0;
        s.u_rest.push_back(u);
        s.accel_x.push_back(accel(i) + f * (accel(i + 1) - accel(i)));
      }
      if (!ok) {
        s.u_rest.resize(s.t_s.size() * kSubsteps);
        s.accel_x.resize(s.t_s.size() * kSubsteps);
        close();
        continue;
      }
      s.t_s.push_back(d.t_s[i]);
      s.y.push_back({d.imu_z[i], d.gyro[i], d.body_f[i], d.body_r[i], d.wheel_f[i], d.wheel_r[i]});
    }
    close();
  }
  return out;
}

// The model's outputs at every compared instant of every segment, for the parameters d.
struct Simulator {
  const SystemConfig* c;
  const std::vector<Segment>* segs;
  bool wheels;

  VehicleParams vehicle(const double* d) const {
    VehicleParams v = c->vehicle;
    for (int i = 0; i < kParams; ++i) param_ref(v, i) *= std::exp(d[i]);
    return v;
  }

  // Calls out(segment, index, outputs) for each compared instant; the outputs' means over each
  // segment's compared part are removed (the sensors' offsets are not the model's).
  template <class Out>
  bool run(const double* d, Out out) const {
    const VehicleParams v = vehicle(d);
    if (!(v.cg_to_front_axle_m > 0.0 && v.cg_to_front_axle_m < v.wheelbase_m)) return false;
    const double lf = v.cg_to_front_axle_m, lr = v.cg_to_rear_axle_m();
    std::vector<std::array<double, kChannels>> sim;
    std::vector<double> series;
    for (size_t si = 0; si < segs->size(); ++si) {
      const Segment& s = (*segs)[si];
      const plant::HalfCarDynamics dyn(v, s.dt / kSubsteps, true);
      auto input = [&](size_t i) {
        plant::Input u = s.u_rest[i];
        u(HalfCarModel::kPitchMoment) = -v.body_mass_kg * v.cg_height_m * s.accel_x[i];
        return u;
      };
      // Start at rest on the first road (the equilibrium of the first input).
      plant::Input u0 = input(0);
      plant::State x = -dyn.A(plant::ContactMode()).colPivHouseholderQr().solve(dyn.B(plant::ContactMode()) * u0);
      sim.assign(s.t_s.size(), {});
      for (size_t i = 0; i < s.t_s.size(); ++i) {
        const size_t m = i * kSubsteps;
        for (size_t j = m - (i > 0 ? kSubsteps : 0); j < m; ++j) {
          const plant::Input u = input(j + 1);
          x = dyn.step(x, u0, u, dyn.contact_mode(x, u0));
          u0 = u;
        }
        const plant::Input u = input(m);
        const plant::State dx = dyn.derivative(x, u, dyn.contact_mode(x, u));
        const double tdd = dx(5), th = x(1);
        // The body's z axis reads a_x sin(theta) + (g + z'') cos(theta) (less g: means are removed).
        const double zdd = s.accel_x[m] * std::sin(th) + (kGravityMps2 + dx(4)) * std::cos(th) - kGravityMps2;
        sim[i] = {zdd, x(5), zdd - lf * tdd, zdd + lr * tdd, dx(6), dx(7)};
        if (!std::isfinite(zdd)) return false;
      }
      // The measured outputs' band, and their means removed likewise.
      std::array<double, kChannels> mean{};
      for (int ch = 0; ch < kChannels; ++ch) {
        series.resize(sim.size());
        for (size_t i = 0; i < sim.size(); ++i) series[i] = sim[i][ch];
        lowpass(&series, 1.0 / s.dt);
        for (size_t i = 0; i < sim.size(); ++i) {
          sim[i][ch] = series[i];
          if (i >= s.first_compared) mean[ch] += series[i];
        }
      }
      for (double& m : mean) m /= static_cast<double>(s.t_s.size() - s.first_compared);
      for (size_t i = s.first_compared; i < s.t_s.size(); ++i) {
        std::array<double, kChannels> o = sim[i];
        for (int ch = 0; ch < kChannels; ++ch) o[ch] -= mean[ch];
        out(si, i, o);
      }
    }
    return true;
  }
};

// All residuals at once: whitened by each channel's sigma and robustified (Huber) one by one, so
// that a stretch the model cannot follow (a laser's road gone wrong) weighs as little as an outlier.
struct OutputError {
  Simulator sim;
  std::array<double, kChannels> sigma;
  int channels;

  bool operator()(double const* const* p, double* r) const {
    size_t n = 0;
    const bool ok = sim.run(p[0], [&](size_t si, size_t i, const std::array<double, kChannels>& o) {
      const auto& y = (*sim.segs)[si].y[i];
      for (int ch = 0; ch < channels; ++ch) {
        const double e = (o[ch] - y[ch]) / sigma[ch];
        const double a = std::abs(e);
        r[n++] = a <= kHuber ? e : std::copysign(std::sqrt(2.0 * kHuber * a - kHuber * kHuber), e);
      }
    });
    return ok;
  }
};

}  // namespace

VehicleFitResult fit_vehicle(const SystemConfig& c, const std::vector<VehicleData>& logs) {
  VehicleFitResult r;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Segment> segs = make_segments(c, logs);
  size_t compared = 0;
  for (const Segment& s : segs) compared += s.t_s.size() - s.first_compared;
  const double compared_s = static_cast<double>(compared) / c.sensors.rate_hz;
  if (compared_s < kMinComparedS) {
    std::ostringstream why;
    why << std::fixed << std::setprecision(1) << "only " << compared_s << " s of driving with both wheels on laser 1's road "
        << "and every sensor (at least " << kMinComparedS << " s, in stretches of " << kMinSegmentS
        << " s or more): drive longer, above estimator.min_speed_mps";
    r.refusal = why.str();
    return r;
  }
  // The wheel accelerometers are fitted when they read something (a car without them sends 0).
  double wheel_var = 0.0;
  for (const Segment& s : segs)
    for (const auto& y : s.y) wheel_var += y[kWheelF] * y[kWheelF] + y[kWheelR] * y[kWheelR];
  const bool wheels = std::isfinite(wheel_var) && wheel_var / (2.0 * static_cast<double>(compared)) > 1e-6;
  const int channels = wheels ? kChannels : kWheelF;

  // Priors (relative, 1 sigma): the CG height's own, the others' the config's fraction.
  const VehicleParams& v = c.vehicle;
  std::array<double, kParams> prior;
  prior.fill(v.model_sigma_fraction);
  prior[kCgHeight] = std::max(v.cg_height_sigma_m / v.cg_height_m, 1e-6);
  // The tyre's stiffness needs the wheel accelerometers. (What else the drives cannot tell, the
  // CG height without a braking, say, their sigma after the fit says.)
  std::array<bool, kParams> fixed{};
  if (!wheels) {
    fixed[kTyre] = true;
    r.not_determined_why.push_back(std::string(kKeys[kTyre]) + ": no wheel accelerometers in the logs");
  }
  r.not_determined_why.push_back("body_mass_kg, the unsprung masses, tyre_damping_nspm, wheelbase_m: kept (accelerations "
                                 "fix the others relative to the body's mass; weigh the car and measure the wheelbase)");

  Simulator sim{&c, &segs, wheels};
  // Each channel's sigma: the datasheet's noise per sample, then what the model with the
  // config's values leaves (the road from laser 1 is not exact), whichever is larger.
  const double fs = c.sensors.rate_hz;
  const double accel = c.sensors.accel_noise_density_mps2_per_rthz * std::sqrt(fs / 2.0);
  std::array<double, kChannels> noise = {accel, c.sensors.gyro_noise_density_radps_per_rthz * std::sqrt(fs / 2.0),
                                         accel / std::sqrt(2.0), accel / std::sqrt(2.0), accel / std::sqrt(2.0),
                                         accel / std::sqrt(2.0)};
  auto channel_rms = [&](const double* d, std::array<double, kChannels>* rms) {
    std::array<double, kChannels> sum{};
    size_t n = 0;
    const bool ok = sim.run(d, [&](size_t si, size_t i, const std::array<double, kChannels>& o) {
      for (int ch = 0; ch < kChannels; ++ch) sum[ch] += (o[ch] - segs[si].y[i][ch]) * (o[ch] - segs[si].y[i][ch]);
      ++n;
    });
    for (int ch = 0; ch < kChannels; ++ch) (*rms)[ch] = std::sqrt(sum[ch] / static_cast<double>(std::max<size_t>(n, 1)));
    return ok;
  };
  // Each channel's residuals are not white: what laser 1's road gets wrong goes through the
  // suspension's dynamics. The integrated autocorrelation time (in samples; Geyer's initial
  // positive sequence) says how many samples count as one independent one.
  auto correlation_time = [&](const double* d, std::array<double, kChannels>* tau) {
    std::vector<std::vector<std::vector<double>>> res(segs.size(), std::vector<std::vector<double>>(kChannels));
    sim.run(d, [&](size_t si, size_t i, const std::array<double, kChannels>& o) {
      for (int ch = 0; ch < kChannels; ++ch) res[si][ch].push_back(o[ch] - segs[si].y[i][ch]);
    });
    constexpr size_t kMaxLag = 400;
    for (int ch = 0; ch < kChannels; ++ch) {
      std::vector<double> acf(kMaxLag + 1, 0.0);
      for (const auto& seg : res) {
        const std::vector<double>& e = seg[ch];
        for (size_t lag = 0; lag <= kMaxLag && lag < e.size(); ++lag)
          for (size_t i = lag; i < e.size(); ++i) acf[lag] += e[i] * e[i - lag];
      }
      double t = 1.0;
      for (size_t lag = 1; lag + 1 <= kMaxLag && acf[0] > 0.0; lag += 2) {
        const double pair = (acf[lag] + acf[lag + 1]) / acf[0];
        if (pair <= 0.0) break;
        t += 2.0 * pair;
      }
      (*tau)[ch] = std::max(1.0, t);
    }
  };
  std::array<double, kParams> d{};
  std::array<double, kChannels> rms0{};
  if (!channel_rms(d.data(), &rms0)) {
    r.refusal = "the config's car cannot be simulated (vehicle section out of range)";
    return r;
  }

  std::array<double, kChannels> sigma{};
  std::array<double, kChannels> rms1{};
  std::array<double, kChannels> tau;
  tau.fill(1.0);
  ceres::Solver::Summary summary;
  std::unique_ptr<ceres::Problem> problem;
  ceres::ResidualBlockId data_block = nullptr;
  // Twice: once against the config's residuals, then with each channel's sigma what the fitted
  // model leaves, widened by its correlation time, so that the data weigh against the priors
  // as much as they know and the covariance is in the residuals' own scale.
  for (int pass = 0; pass < 2; ++pass) {
    const std::array<double, kChannels>& scale = pass == 0 ? rms0 : rms1;
    if (pass == 1) correlation_time(d.data(), &tau);
    for (int ch = 0; ch < kChannels; ++ch) sigma[ch] = std::max(noise[ch], scale[ch]) * std::sqrt(tau[ch]);
    problem = std::make_unique<ceres::Problem>();
    auto* cost = new ceres::DynamicNumericDiffCostFunction<OutputError, ceres::CENTRAL>(
        new OutputError{sim, sigma, channels});
    cost->AddParameterBlock(kParams);
    cost->SetNumResiduals(static_cast<int>(compared) * channels);
    data_block = problem->AddResidualBlock(cost, nullptr, d.data());
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(kParams, kParams);
    for (int i = 0; i < kParams; ++i) a(i, i) = 1.0 / prior[static_cast<size_t>(i)];
    problem->AddResidualBlock(new ceres::NormalPrior(a, Eigen::VectorXd::Zero(kParams)), nullptr, d.data());
    std::vector<int> held;
    for (int i = 0; i < kParams; ++i)
      if (fixed[static_cast<size_t>(i)]) held.push_back(i);
    if (!held.empty()) problem->SetManifold(d.data(), new ceres::SubsetManifold(kParams, held));
    ceres::Solver::Options o;
    o.linear_solver_type = ceres::DENSE_QR;
    o.max_num_iterations = 50;
    o.num_threads = 1;
    ceres::Solve(o, problem.get(), &summary);
    r.iterations += static_cast<int>(summary.iterations.size());
    if (!summary.IsSolutionUsable() || !channel_rms(d.data(), &rms1)) {
      r.refusal = "the fit did not converge (" + summary.message + ")";
      return r;
    }
  }

  // Covariance of the free parameters.
  std::vector<int> free;
  for (int i = 0; i < kParams; ++i)
    if (!fixed[static_cast<size_t>(i)]) free.push_back(i);
  // The covariance counts what the residuals share: the road from laser 1 is one input to every
  // output, so its errors move them all together, and each for a while. A sandwich over blocks
  // of one second (Newey-West's with the blocks' own sums) takes that in where the Gauss-Newton
  // covariance H^-1 would count every sample of every output as independent:
  //   cov = H^-1 (sum_b g_b g_b^T + prior) H^-1,  H = J^T J + prior,  g_b = J_b^T r_b.
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(kParams, kParams);
  {
    ceres::Problem::EvaluateOptions eo;
    eo.residual_blocks = {data_block};
    eo.num_threads = 1;
    std::vector<double> res;
    ceres::CRSMatrix jac;
    const long nf = static_cast<long>(free.size());
    if (!problem->Evaluate(eo, nullptr, &res, nullptr, &jac) || jac.num_cols != nf) {
      r.refusal = "the fit's covariance could not be computed";
      return r;
    }
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(nf, nf), meat = Eigen::MatrixXd::Zero(nf, nf);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(nf), row(nf);
    const size_t per_block = static_cast<size_t>(channels) * static_cast<size_t>(std::lround(fs));
    for (int i = 0; i < jac.num_rows; ++i) {
      row.setZero();
      for (int k = jac.rows[static_cast<size_t>(i)]; k < jac.rows[static_cast<size_t>(i) + 1]; ++k)
        row(jac.cols[static_cast<size_t>(k)]) = jac.values[static_cast<size_t>(k)];
      h += row * row.transpose();
      g += row * res[static_cast<size_t>(i)];
      if ((static_cast<size_t>(i) + 1) % per_block == 0 || i + 1 == jac.num_rows) {
        meat += g * g.transpose();
        g.setZero();
      }
    }
    for (long a = 0; a < nf; ++a) {
      const double lambda = 1.0 / (prior[static_cast<size_t>(free[static_cast<size_t>(a)])] *
                                   prior[static_cast<size_t>(free[static_cast<size_t>(a)])]);
      h(a, a) += lambda;
      meat(a, a) += lambda;
    }
    const Eigen::MatrixXd hinv = h.ldlt().solve(Eigen::MatrixXd::Identity(nf, nf));
    const Eigen::MatrixXd cm = hinv * meat * hinv;
    if (!cm.allFinite()) {
      r.refusal = "the fit's covariance could not be computed";
      return r;
    }
    for (size_t a = 0; a < free.size(); ++a)
      for (size_t b = 0; b < free.size(); ++b) cov(free[a], free[b]) = cm(static_cast<long>(a), static_cast<long>(b));
  }
  // Determined or not: the sigma after the fit against the prior's. One not determined goes back
  // to the config's value (the data said little; the prior said it).
  VehicleParams fitted = sim.vehicle(d.data());
  r.keys.assign(kKeys, kKeys + kParams);
  r.correlation.assign(kParams, std::vector<double>(kParams, 0.0));
  VehicleParams nominal = c.vehicle;
  for (int i = 0; i < kParams; ++i) {
    const double s_rel = std::sqrt(std::max(cov(i, i), 0.0));
    const bool det = !fixed[static_cast<size_t>(i)] && s_rel < kUndeterminedRatio * prior[static_cast<size_t>(i)];
    const double nom = param_ref(nominal, i);
    r.nominal.push_back(nom);
    r.prior_sigma.push_back(prior[static_cast<size_t>(i)]);
    r.determined.push_back(det);
    if (!det) {
      param_ref(fitted, i) = nom;
      if (!fixed[static_cast<size_t>(i)])
        r.not_determined_why.push_back(std::string(kKeys[i]) + ": these drives say little about it (sigma " +
                                       std::to_string(static_cast<int>(std::lround(100 * s_rel))) + " % against a prior of " +
                                       std::to_string(static_cast<int>(std::lround(100 * prior[static_cast<size_t>(i)]))) + " %" +
                                       (i == kCgHeight ? "; it acts through the pitch of braking: give a drive with one)" : ")"));
    }
    r.solved.push_back(param_ref(fitted, i));
    r.sigma.push_back(det ? param_ref(fitted, i) * s_rel : nom * prior[static_cast<size_t>(i)]);
    for (int j = 0; j < kParams; ++j) {
      const double den = std::sqrt(cov(i, i) * cov(j, j));
      r.correlation[static_cast<size_t>(i)][static_cast<size_t>(j)] = den > 0.0 ? cov(i, j) / den : (i == j ? 1.0 : 0.0);
    }
  }
  // What the model with the kept values leaves.
  std::array<double, kParams> d_kept{};
  for (int i = 0; i < kParams; ++i) d_kept[i] = std::log(r.solved[static_cast<size_t>(i)] / r.nominal[static_cast<size_t>(i)]);
  std::array<double, kChannels> rms_after{};
  channel_rms(d_kept.data(), &rms_after);
  for (int ch = 0; ch < channels; ++ch) {
    r.channels.push_back(kChannelNames[ch]);
    r.rms_before.push_back(rms0[ch]);
    r.rms_after.push_back(rms_after[ch]);
    r.noise.push_back(noise[ch]);
    r.correlation_time_s.push_back(tau[ch] / fs);
  }
  r.samples = compared;
  r.compared_s = compared_s;
  // The plot's trace: the first segment's first seconds compared.
  {
    std::vector<std::array<double, kChannels>> before, after;
    const Segment& s0 = segs.front();
    const size_t n = std::min(s0.t_s.size(), s0.first_compared + static_cast<size_t>(kTraceS * fs));
    auto keep = [&](std::vector<std::array<double, kChannels>>* into) {
      return [&, into](size_t si, size_t i, const std::array<double, kChannels>& o) {
        if (si == 0 && i < n) into->push_back(o);
      };
    };
    sim.run(std::array<double, kParams>{}.data(), keep(&before));
    sim.run(d_kept.data(), keep(&after));
    for (size_t k = 0; k < before.size() && k < after.size(); ++k) {
      const size_t i = s0.first_compared + k;
      VehicleFitResult::Trace t{s0.t_s[i] - logs[s0.log].t_s.front(), {}, {}, {}};
      for (int ch = 0; ch < channels; ++ch) {
        t.measured.push_back(s0.y[i][ch]);
        t.before.push_back(before[k][ch]);
        t.after.push_back(after[k][ch]);
      }
      r.trace.push_back(std::move(t));
    }
  }
  r.solve_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.ok = true;
  return r;
}

std::string vehicle_calibrated_config_text(const std::string& source, const VehicleFitResult& r) {
  std::string t = source;
  for (size_t i = 0; i < r.keys.size(); ++i)
    if (r.determined[i]) t = set_yaml_value(t, "vehicle", "", r.keys[i], yaml_number(r.solved[i]));
  const SystemConfig back = parse_config(t, "the calibrated config");
  VehicleParams v = back.vehicle;
  for (size_t i = 0; i < r.keys.size(); ++i) {
    const double got = param_ref(v, static_cast<int>(i));
    if (r.determined[i] && std::abs(got - r.solved[i]) > 1e-5 * std::abs(r.solved[i]))
      throw ConfigError("the calibrated config does not read back as calibrated (a bug: please report it)");
  }
  return t;
}

std::string vehicle_summary(const VehicleFitResult& r) {
  std::ostringstream s;
  s << "identification of the car's model: " << (r.ok ? "converged" : "refused: " + r.refusal) << "\n";
  if (!r.ok) return s.str();
  s << std::fixed;
  for (size_t i = 0; i < r.keys.size(); ++i) {
    const double change = 100.0 * (r.solved[i] / r.nominal[i] - 1.0);
    s << "  " << std::left << std::setw(31) << r.keys[i] << std::right << std::setprecision(4) << std::setw(11)
      << r.solved[i] << " +- " << std::setw(9) << r.sigma[i] << std::setprecision(1) << "  (" << std::showpos
      << change << std::noshowpos << " % from " << std::setprecision(4) << r.nominal[i] << ")"
      << (r.determined[i] ? "" : "  not determined: kept") << "\n";
  }
  s << "  from " << r.samples << " instants (" << std::setprecision(1) << r.compared_s << " s), " << r.iterations << " iterations, " << std::setprecision(2) << r.solve_s << " s\n";
  s << "  residual RMS per output, the config's model -> the fitted one (datasheet noise), and how long\n"
       "  its residual stays correlated (its weight counts one sample per that time; the sigmas come from\n"
       "  one-second blocks of all outputs together):\n";
  for (size_t k = 0; k < r.channels.size(); ++k)
    s << "    " << std::left << std::setw(18) << r.channels[k] << std::right << std::setprecision(5) << r.rms_before[k]
      << " -> " << r.rms_after[k] << " (" << r.noise[k] << "); correlated over " << std::setprecision(3)
      << r.correlation_time_s[k] << " s\n";
  for (const std::string& w : r.not_determined_why) s << "  not fitted: " << w << "\n";
  return s.str();
}

}  // namespace roadprofile::calib
