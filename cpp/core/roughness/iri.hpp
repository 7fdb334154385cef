// The International Roughness Index (ASTM E1926; Sayers, "On the calculation of IRI from
// longitudinal road profile", 1995): the golden quarter car (k1 = 653, k2 = 63.3, c = 6,
// mu = 0.15, per unit sprung mass) driven at 80 km/h by the slope of the profile's 250 mm moving
// average, started at the mean slope of the first 11 m. The IRI of a stretch is the mean of
// |sprung - unsprung| rate over it, divided by the speed: m/m (x 1000 for m/km).
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <vector>

namespace roadprofile {

class IriFilter {
 public:
  // Profile heights come at a uniform spacing (m); at most 0.25 m (the moving average's base).
  explicit IriFilter(double spacing_m);

  // The next height. Writes the rectified slopes |z_s' - z_u'| (m/m) of the steps it completes
  // into out (room for max_outputs()) and returns how many: none while the first 11 m fill, then
  // all steps from the profile's first sample at once (the start needs the 11 m's mean slope),
  // then one per sample. Step i is the moving average's base from sample i to i + base.
  size_t add(double height_m, double* out);
  size_t max_outputs() const { return static_cast<size_t>(start_ - base_ + 1); }
  void reset();

  double spacing_m() const { return dx_; }
  // The golden car's continuous model (states z_s, z_s', z_u, z_u' per unit of slope input).
  static Eigen::Matrix4d system_matrix();
  static Eigen::Vector4d input_vector();
  static constexpr double kSpeedMps = 80.0 / 3.6;
  static constexpr double kBaseLengthM = 0.25;
  static constexpr double kStartLengthM = 11.0;

 private:
  double dx_;
  int base_;    // samples in the moving average's base
  int start_;   // samples in the first 11 m
  Eigen::Matrix4d st_;
  Eigen::Vector4d pr_;
  Eigen::Vector4d z_ = Eigen::Vector4d::Zero();
  std::vector<double> ring_;  // the last start_ + 1 heights (fixed size)
  size_t count_ = 0;
  bool started_ = false;
};

// The rectified slope of every step of a whole profile at a uniform spacing (IriFilter over it).
// The IRI of a stretch is their mean over it.
std::vector<double> iri_rectified_slopes(const double* heights_m, size_t n, double spacing_m);

}  // namespace roadprofile
