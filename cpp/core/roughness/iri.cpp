#include "core/roughness/iri.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace roadprofile {

namespace {
constexpr double kK1 = 653.0, kK2 = 63.3, kC = 6.0, kMu = 0.15;
}

Eigen::Matrix4d IriFilter::system_matrix() {
  Eigen::Matrix4d a;
  a << 0.0, 1.0, 0.0, 0.0,
       -kK2, -kC, kK2, kC,
       0.0, 0.0, 0.0, 1.0,
       kK2 / kMu, kC / kMu, -(kK1 + kK2) / kMu, -kC / kMu;
  return a;
}

Eigen::Vector4d IriFilter::input_vector() { return Eigen::Vector4d(0.0, 0.0, 0.0, kK1 / kMu); }

IriFilter::IriFilter(double spacing_m) : dx_(spacing_m) {
  if (!(spacing_m > 0.0) || spacing_m > kBaseLengthM + 1e-9)
    throw std::invalid_argument("IRI needs a profile spacing in (0, 0.25] m");
  base_ = std::max(1, static_cast<int>(std::lround(kBaseLengthM / dx_)));
  start_ = std::max(base_, static_cast<int>(std::lround(kStartLengthM / dx_)));
  // Exact discretisation over one spacing at 80 km/h, the input held over the step (Sayers' ST
  // and PR): exp([A B; 0 0] dt).
  const double dt = dx_ / kSpeedMps;
  Eigen::Matrix<double, 5, 5> aug = Eigen::Matrix<double, 5, 5>::Zero();
  aug.topLeftCorner<4, 4>() = system_matrix() * dt;
  aug.topRightCorner<4, 1>() = input_vector() * dt;
  const Eigen::Matrix<double, 5, 5> e = aug.exp();
  st_ = e.topLeftCorner<4, 4>();
  pr_ = e.topRightCorner<4, 1>();
  ring_.assign(static_cast<size_t>(start_) + 1, 0.0);
}

void IriFilter::reset() {
  z_.setZero();
  count_ = 0;
  started_ = false;
}

size_t IriFilter::add(double h, double* out) {
  const size_t n = ring_.size();  // start_ + 1: samples 0 .. start_ at the start
  const size_t k = count_++;      // this sample's index
  ring_[k % n] = h;
  const size_t base = static_cast<size_t>(base_);
  auto step = [&](size_t i) {  // the moving average's slope from sample i to i + base
    const double yp = (ring_[(i + base) % n] - ring_[i % n]) / (static_cast<double>(base_) * dx_);
    z_ = st_ * z_ + pr_ * yp;
    return std::abs(z_(0) - z_(2));
  };
  if (!started_) {
    if (k < static_cast<size_t>(start_)) return 0;
    // The first 11 m: both masses start moving with the profile's mean slope over it.
    const double slope = (ring_[k % n] - ring_[0]) / (static_cast<double>(start_) * dx_);
    z_ << slope, 0.0, slope, 0.0;
    started_ = true;
    size_t m = 0;
    for (size_t i = 0; i + base <= k; ++i) out[m++] = step(i);
    return m;
  }
  out[0] = step(k - base);
  return 1;
}

std::vector<double> iri_rectified_slopes(const double* h, size_t n, double spacing_m) {
  IriFilter f(spacing_m);
  std::vector<double> out, buf(f.max_outputs());
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t m = f.add(h[i], buf.data());
    out.insert(out.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(m));
  }
  return out;
}

}  // namespace roadprofile
