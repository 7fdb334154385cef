// IRI (core/roughness/iri.hpp) against its closed form: on a long sinusoidal profile the golden
// car settles to a sinusoidal response, so the IRI is (2/pi) |H(j w)| times the slope amplitude
// of the 250 mm moving average, with H the car's response from road to suspension stroke.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include <Eigen/Dense>

#include "core/roughness/iri.hpp"

using namespace roadprofile;

namespace {

double closed_form_iri(double amplitude_m, double wavelength_m) {
  const double w = 2.0 * M_PI * IriFilter::kSpeedMps / wavelength_m;
  const Eigen::Matrix4cd a = IriFilter::system_matrix().cast<std::complex<double>>();
  const Eigen::Vector4cd b = IriFilter::input_vector().cast<std::complex<double>>();
  const Eigen::Vector4cd h = (std::complex<double>(0.0, w) * Eigen::Matrix4cd::Identity() - a).lu().solve(b);
  const double stroke = std::abs(h(0) - h(2));
  const double u = M_PI * IriFilter::kBaseLengthM / wavelength_m;
  const double slope = amplitude_m * 2.0 * M_PI / wavelength_m * std::sin(u) / u;  // the moving average's
  return 2.0 / M_PI * stroke * slope;
}

std::vector<double> sine(double amplitude_m, double wavelength_m, double length_m, double dx) {
  std::vector<double> h;
  for (double x = 0.0; x < length_m; x += dx) h.push_back(amplitude_m * std::sin(2.0 * M_PI * x / wavelength_m));
  return h;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

}  // namespace

TEST(Iri, SinusoidalProfilesGiveTheClosedForm) {
  // Around the car's two resonances (wheel hop near 2 m, body near 15 m at 80 km/h) and between.
  // The input is held over each step, so the spacing must resolve the wavelength: 20 samples per
  // wavelength here (at 4 per wavelength, 0.25 m on a 1 m wave, the IRI is 9 % low).
  for (double wavelength : {1.0, 2.4, 5.0, 15.0, 30.0}) {
    for (double dx : {0.05, 0.25}) {
      if (wavelength < 20.0 * dx) continue;
      const std::vector<double> h = sine(0.002, wavelength, 5000.0, dx);
      const std::vector<double> r = iri_rectified_slopes(h.data(), h.size(), dx);
      const double expected = closed_form_iri(0.002, wavelength);
      EXPECT_NEAR(mean(r), expected, 0.005 * expected) << "wavelength " << wavelength << " m, spacing " << dx;
    }
  }
}

TEST(Iri, AConstantGradeHasNoRoughness) {
  // The start at the first 11 m's mean slope: a ramp moves both masses together from the first step.
  std::vector<double> h;
  for (int i = 0; i < 4000; ++i) h.push_back(0.03 * 0.05 * i);
  const std::vector<double> r = iri_rectified_slopes(h.data(), h.size(), 0.05);
  ASSERT_EQ(r.size(), h.size() - 5);  // one step per 250 mm base
  for (double v : r) EXPECT_LT(v, 1e-12);
}

TEST(Iri, StreamingGivesTheSameStepsAsTheWholeProfile) {
  const std::vector<double> h = sine(0.003, 3.7, 300.0, 0.1);
  const std::vector<double> whole = iri_rectified_slopes(h.data(), h.size(), 0.1);
  IriFilter f(0.1);
  std::vector<double> buf(f.max_outputs()), got;
  for (double x : h) {
    const size_t m = f.add(x, buf.data());
    got.insert(got.end(), buf.begin(), buf.begin() + static_cast<long>(m));
    if (got.empty()) continue;
  }
  ASSERT_EQ(got.size(), whole.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_DOUBLE_EQ(got[i], whole[i]);
  // Nothing before the first 11 m are in: the start needs their mean slope.
  IriFilter g(0.1);
  for (int i = 0; i < 110; ++i) EXPECT_EQ(g.add(h[static_cast<size_t>(i)], buf.data()), 0u);
  EXPECT_EQ(g.add(h[110], buf.data()), g.max_outputs());
}

TEST(Iri, ASpacingBeyondTheBaseIsRefused) {
  EXPECT_THROW(IriFilter(0.3), std::invalid_argument);
  EXPECT_THROW(IriFilter(0.0), std::invalid_argument);
}

#include "core/roughness/segment_iri.hpp"

TEST(SegmentIri, SegmentsOfASineHaveItsIriAndAGapMakesOneInvalid) {
  // Profile points 4.2 cm apart (200 Hz at 30 km/h) on a 5 m sine; a 15 m gap (invalid points) in
  // the fourth 100 m segment: 85 % measured, under the 90 % a valid segment needs.
  SegmentIri s(10.0, 100.0);
  std::vector<RoughnessSegment> got;
  RoughnessSegment out[4];
  for (double x = 0.3; x < 620.0; x += 0.042) {
    const bool valid = !(x > 350.0 && x < 365.0);
    const int n = s.add(x, 0.002 * std::sin(2.0 * M_PI * x / 5.0), valid, out);
    got.insert(got.end(), out, out + n);
  }
  const double expected = closed_form_iri(0.002, 5.0) * 1e3;
  int long_segments = 0;
  for (const RoughnessSegment& g : got) {
    if (g.end_m - g.start_m != 100.0) continue;
    ++long_segments;
    if (g.start_m == 300.0) {
      EXPECT_FALSE(g.valid);
      EXPECT_NEAR(g.valid_fraction, 0.85, 0.003);
    } else if (g.start_m > 0.0) {
      EXPECT_TRUE(g.valid);
      EXPECT_NEAR(g.iri_m_per_km, expected, 0.01 * expected) << g.start_m;
    }
  }
  EXPECT_EQ(long_segments, 6);
}
