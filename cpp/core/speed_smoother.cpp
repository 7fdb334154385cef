#include "core/speed_smoother.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace roadprofile {

namespace {
constexpr double kGateSigmas = 5.0;             // as the causal filter's innovation gate
constexpr double kUnknownSpeedSigmaMps = 10.0;  // before any GPS: the speed is not known
}  // namespace

bool TravelTrack::at(size_t segment, int64_t utime, size_t* cursor, double* speed_mps, double* distance_m) const {
  if (segment >= segments.size() || segments[segment].utime.empty()) return false;
  const Segment& s = segments[segment];
  const size_t n = s.utime.size();
  size_t i = std::min(*cursor, n - 1);
  if (s.utime[i] > utime) i = static_cast<size_t>(std::upper_bound(s.utime.begin(), s.utime.end(), utime) - s.utime.begin());
  while (i < n && s.utime[i] < utime) ++i;  // first sample at or after utime
  *cursor = i == 0 ? 0 : i - 1;
  if (i == 0) { *speed_mps = s.speed_mps[0]; *distance_m = s.distance_m[0]; return true; }
  if (i == n) { *speed_mps = s.speed_mps[n - 1]; *distance_m = s.distance_m[n - 1]; return true; }
  const double f = double(utime - s.utime[i - 1]) / double(std::max<int64_t>(1, s.utime[i] - s.utime[i - 1]));
  *speed_mps = s.speed_mps[i - 1] + f * (s.speed_mps[i] - s.speed_mps[i - 1]);
  *distance_m = s.distance_m[i - 1] + f * (s.distance_m[i] - s.distance_m[i - 1]);
  return true;
}

SpeedSmoother::SpeedSmoother(const SpeedNoise& noise, double min_speed_mps)
    : noise_(noise), min_speed_mps_(min_speed_mps), recordings_(1) {}

SpeedSmoother::SpeedSmoother(const EstimatorParams& e)
    : SpeedSmoother(speed_noise(e), e.min_speed_mps) {}

void SpeedSmoother::add_accel(int64_t utime, double accel_x_mps2) {
  std::vector<Step>& steps = recordings_.back().steps;
  if (!steps.empty() && utime <= steps.back().utime) return;  // the estimator never does this
  steps.push_back({utime, accel_x_mps2});
}

void SpeedSmoother::add_gps(int64_t utime, double speed_mps) { recordings_.back().gps.push_back({utime, speed_mps}); }

void SpeedSmoother::begin_segment() { recordings_.emplace_back(); }

size_t SpeedSmoother::gps_count() const {
  size_t n = 0;
  for (const Recording& r : recordings_) n += r.gps.size();
  return n;
}

TravelTrack SpeedSmoother::smooth() const {
  TravelTrack t;
  for (const Recording& r : recordings_) t.segments.push_back(smooth_segment(r));
  return t;
}

TravelTrack::Segment SpeedSmoother::smooth_segment(const Recording& rec) const {
  TravelTrack::Segment out;
  const size_t n = rec.steps.size();
  if (n == 0 || rec.gps.empty()) return out;  // no speed at all: no track (points stay invalid)
  std::vector<Gps> gps = rec.gps;
  std::stable_sort(gps.begin(), gps.end(), [](const Gps& a, const Gps& b) { return a.utime < b.utime; });

  const double qa = noise_.accel_noise_density_mps2_per_rthz * noise_.accel_noise_density_mps2_per_rthz;
  const double r = noise_.gps_speed_sigma_mps * noise_.gps_speed_sigma_mps;
  using Eigen::Matrix2d;
  using Eigen::Vector2d;
  std::vector<Vector2d> xf(n), xp(n);
  std::vector<Matrix2d> pf(n), pp(n);

  Vector2d x(gps.front().speed_mps, noise_.accel_bias_mean_mps2);
  Matrix2d p = Matrix2d::Zero();
  p(0, 0) = kUnknownSpeedSigmaMps * kUnknownSpeedSigmaMps;
  p(1, 1) = noise_.accel_bias_sigma_mps2 * noise_.accel_bias_sigma_mps2;
  size_t g = 0;
  InnovationMonitor innovations(kInnovationTimeConstantS, kInnovationThreshold);
  for (size_t k = 0; k < n; ++k) {
    const double dt = k == 0 ? 0.0 : (rec.steps[k].utime - rec.steps[k - 1].utime) * 1e-6;
    const double a = rec.steps[k].accel_mps2;
    Matrix2d f;
    f << 1.0, -dt, 0.0, 1.0;
    x = f * x + Vector2d(a * dt, 0.0);
    p = f * p * f.transpose();
    p(0, 0) += qa * dt;
    p(1, 1) += bias_walk_variance_rate(noise_, innovations) * dt;
    xp[k] = x;
    pp[k] = p;
    // Every GPS sample up to this step's instant (the first step takes the ones before it).
    while (g < gps.size() && (gps[g].utime <= rec.steps[k].utime || k + 1 == n)) {
      const double lead = std::max(0.0, (rec.steps[k].utime - gps[g].utime) * 1e-6);
      const Eigen::RowVector2d h(1.0, lead);
      const double z = gps[g].speed_mps + lead * a;
      const double innovation = z - h * x;
      double s = h * p * h.transpose() + r;
      innovations.add(gps[g].utime, innovation / std::sqrt(s));  // as the causal filter's
      if (innovation * innovation > kGateSigmas * kGateSigmas * s) {
        // Beyond belief (a wheel spin, a GPS step): as the causal filter, believe the GPS; here by
        // opening the speed's variance at this step.
        p(0, 0) += innovation * innovation;
        pp[k] = p;
        s = h * p * h.transpose() + r;
      }
      const Vector2d kgain = p * h.transpose() / s;
      x += kgain * innovation;
      p -= kgain * h * p;
      ++g;
    }
    xf[k] = x;
    pf[k] = p;
  }

  // Rauch-Tung-Striebel, backwards.
  std::vector<double> vs(n);
  Vector2d xs = xf[n - 1];
  vs[n - 1] = xs(0);
  for (size_t k = n - 1; k-- > 0;) {
    const double dt = (rec.steps[k + 1].utime - rec.steps[k].utime) * 1e-6;
    Matrix2d f;
    f << 1.0, -dt, 0.0, 1.0;
    const Matrix2d c = pf[k] * f.transpose() * pp[k + 1].inverse();
    xs = xf[k] + c * (xs - xp[k + 1]);
    vs[k] = xs(0);
  }

  out.utime.resize(n);
  out.speed_mps.resize(n);
  out.distance_m.resize(n);
  double s = 0.0;
  for (size_t k = 0; k < n; ++k) {
    if (k > 0 && std::max(vs[k - 1], vs[k]) >= kStandingEnterFraction * min_speed_mps_)
      s += 0.5 * (std::max(vs[k - 1], 0.0) + std::max(vs[k], 0.0)) * (rec.steps[k].utime - rec.steps[k - 1].utime) * 1e-6;
    out.utime[k] = rec.steps[k].utime;
    out.speed_mps[k] = vs[k];
    out.distance_m[k] = s;
  }
  return out;
}

}  // namespace roadprofile
