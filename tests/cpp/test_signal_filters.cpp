// Filters on analytic signals: gain and phase against their transfer functions at the body modes.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "core/signal_filters.hpp"

using namespace roadprofile;

namespace {
// Amplitude and phase (rad) of y relative to sin(w t), fitted over whole periods at the end.
std::complex<double> response(const std::vector<double>& t, const std::vector<double>& y, double w, double from_s) {
  double s = 0, c = 0;
  int n = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i] < from_s) continue;
    s += y[i] * std::sin(w * t[i]);
    c += y[i] * std::cos(w * t[i]);
    ++n;
  }
  return std::complex<double>(2.0 * s / n, 2.0 * c / n);  // y = Re(H) sin + Im(H) cos
}
}  // namespace

TEST(LeakyIntegrator, MatchesOneOverSPlusBetaAtTheBodyModes) {
  // WHEN: the paper's Int(s) = 1/(s + beta), beta = 2 pi 1 Hz, integrates sin(w t)
  const double beta = 2 * M_PI * 1.0, dt = 0.005;
  for (double f : {1.04, 1.34, 10.0}) {
    const double w = 2 * M_PI * f;
    LeakyIntegrator li(beta);
    std::vector<double> t, y;
    double u_prev = 0;
    for (int k = 1; k <= 4000; ++k) {
      const double tk = k * dt, u = std::sin(w * tk);
      y.push_back(li.step(u_prev, u, dt));
      t.push_back(tk);
      u_prev = u;
    }
    // THEN: gain and phase are those of 1 / (j w + beta)
    const std::complex<double> h = 1.0 / std::complex<double>(beta, w);
    // fit over a whole number of periods at the end (the start-up transient has decayed)
    const double from = t.back() - std::floor((t.back() - 10.0) * f) / f;
    const std::complex<double> got = response(t, y, w, from);
    // The first-order hold interpolates the sampled input linearly: (w dt)^2 / 12 of amplitude.
    const double tol = std::max(2e-3, std::pow(w * dt, 2) / 12.0 * 1.2);
    EXPECT_NEAR(std::abs(got), std::abs(h), tol * std::abs(h)) << f;
    EXPECT_NEAR(std::arg(got), std::arg(h), tol) << f;
  }
}

TEST(LeakyIntegrator, WithZeroBetaIsAnExactIntegratorOfARamp) {
  LeakyIntegrator li(0.0);
  double u_prev = 0;
  for (int k = 1; k <= 100; ++k) {
    const double u = 2.0 * k * 0.01;
    li.step(u_prev, u, 0.01);
    u_prev = u;
  }
  EXPECT_NEAR(li.value(), 1.0, 1e-12);  // integral of 2t over 1 s
}

TEST(HighPassDoubleIntegrator, RecoversASineDisplacementAtTheBodyModesWithTheTransferFunctionsPhase) {
  const double dt = 0.005, wc = 2 * M_PI * 0.02;
  for (double f : {1.04, 1.34}) {
    const double w = 2 * M_PI * f;
    HighPassDoubleIntegrator hp;
    hp.set_corner_radps(wc);
    std::vector<double> t, y;
    for (int k = 0; k <= 60000; ++k) {
      const double tk = k * dt;
      y.push_back(hp.step(-w * w * std::sin(w * tk), dt));  // acceleration of z = sin(w t)
      t.push_back(tk);
    }
    // THEN: z / z_true = (jw)^3 / (jw + wc)^3, within 0.5 % of 1 at the body modes
    const std::complex<double> jw(0, w);
    const std::complex<double> h = std::pow(jw / (jw + wc), 3);
    const std::complex<double> got = response(t, y, w, t.back() - std::floor((t.back() - 200.0) * f) / f);
    EXPECT_NEAR(std::abs(got), std::abs(h), 2e-3) << f;
    EXPECT_NEAR(std::arg(got), std::arg(h), 2e-3) << f;
    EXPECT_LT(std::abs(got - 1.0), 0.06) << f;
  }
}

TEST(HighPassDoubleIntegrator, AConstantAccelerometerBiasLeavesNoOffsetOrDrift) {
  // GIVEN: a bias step of 0.05 m/s^2 (an accelerometer bias appearing after start)
  HighPassDoubleIntegrator hp;
  hp.set_corner_radps(2 * M_PI * 0.05);
  hp.reset(0.0);
  double peak = 0, z = 0;
  for (int k = 0; k < 200 * 600; ++k) {
    z = hp.step(0.05, 0.005);
    peak = std::max(peak, std::abs(z));
  }
  // THEN: the third-order high-pass returns to zero: no steady offset, no drift
  EXPECT_LT(std::abs(z), 1e-6);
  EXPECT_LT(std::abs(hp.velocity()), 1e-7);
  EXPECT_LT(peak, 0.05 / std::pow(2 * M_PI * 0.05, 2));  // bounded transient
}

TEST(HighPassDoubleIntegrator, StartsAtRestWhateverTheFirstSample) {
  // A bias present from the first sample is taken as the starting level: nothing to settle.
  HighPassDoubleIntegrator hp;
  hp.set_corner_radps(2 * M_PI * 0.05);
  for (int k = 0; k < 2000; ++k) EXPECT_NEAR(hp.step(9.8 + 0.05, 0.005), 0.0, 1e-12);
}
