// Filters on analytic signals: gain and phase against their transfer functions at the body modes.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "core/pitch_filters.hpp"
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

namespace {
// Pitch from a reference sin(w t) and a silent gyro: the reference's low-pass at w.
template <class Filter>
std::complex<double> pitch_response_to_reference(double f_hz, double corner_radps) {
  const double dt = 0.005, w = 2 * M_PI * f_hz;
  Filter filter;
  filter.reset(0.0);
  std::vector<double> t, y;
  for (int k = 1; k <= 200 * 120; ++k) {
    const double tk = k * dt;
    y.push_back(filter.step(0.0, 0.0, std::sin(w * tk), corner_radps, corner_radps, dt));
    t.push_back(tk);
  }
  return response(t, y, w, t.back() - std::floor((t.back() - 60.0) * f_hz) / f_hz);
}

// A PI pitch filter after 60 s level on the flat with a gyro of constant bias: the bias learnt.
PiPitchFilter pi_with_learnt_bias(double bias_radps, double wc_radps, double dt_s) {
  PiPitchFilter f;
  f.reset(0.0);
  for (long k = 0; k < std::lround(60.0 / dt_s); ++k) f.step(bias_radps, bias_radps, 0.0, wc_radps, wc_radps, dt_s);
  return f;
}

}  // namespace

TEST(PitchFilters, TheReferenceLeaksInAtThePitchModeAsTheirLowPassesSay) {
  // GIVEN: the model's pitch wrong by a sine at the body's pitch mode and at the heave mode, the
  // gyro exact (here: zero), w = 1/3 rad/s (the default 3 s time constant)
  const double wc = 1.0 / 3.0;
  for (double f : {1.1, 1.5}) {
    const std::complex<double> s(0, 2 * M_PI * f);
    const std::complex<double> lp2 = (1.4 * wc * s + wc * wc) / (s * s + 1.4 * wc * s + wc * wc);
    const std::complex<double> lp3 = (3 * wc * wc * s + wc * wc * wc) / std::pow(s + wc, 3);
    // THEN: the PI filter passes LP2 = (k1 s + k2) / (s^2 + k1 s + k2) of the error, ~5 %
    const std::complex<double> pi = pitch_response_to_reference<PiPitchFilter>(f, wc);
    EXPECT_NEAR(std::abs(pi), std::abs(lp2), 0.02 * std::abs(lp2)) << f;
    EXPECT_GT(std::abs(pi), 0.04) << f;
    // AND: the third-order filter passes LP3 = (3 w^2 s + w^3) / (s + w)^3: 2.1 w / omega of LP2,
    // a tenth at these modes
    const std::complex<double> third = pitch_response_to_reference<ThirdOrderPitchFilter>(f, wc);
    EXPECT_NEAR(std::abs(third), std::abs(lp3), 0.05 * std::abs(lp3)) << f;
    EXPECT_LT(std::abs(third), 0.12 * std::abs(pi)) << f;
  }
}

TEST(PitchFilters, AConstantGyroBiasLeavesNoPitchErrorAndIsEstimated) {
  // GIVEN: the body level (reference 0), a gyro reading its bias of 0.1 deg/s (the plant's 1 sigma)
  const double bias = 0.0017, dt = 0.005, wc = 1.0 / 3.0;
  PiPitchFilter pi;
  ThirdOrderPitchFilter third;
  pi.reset(0.0);
  third.reset(0.0);
  double peak = 0;
  for (int k = 0; k < 200 * 120; ++k) {
    pi.step(bias, bias, 0.0, wc, wc, dt);
    third.step(bias, bias, 0.0, wc, wc, dt);
    peak = std::max(peak, std::abs(third.pitch_rad()));
  }
  // THEN: both return to zero pitch (a double zero of HP at DC for the third-order one) and know the bias
  EXPECT_LT(std::abs(pi.pitch_rad()), 1e-6);
  EXPECT_LT(std::abs(third.pitch_rad()), 1e-6);
  EXPECT_NEAR(pi.bias_radps(), bias, 1e-7);
  EXPECT_NEAR(third.bias_radps(), bias, 1e-7);
  EXPECT_LT(peak, 3.0 * bias / wc);  // a bounded transient on the way
}

TEST(PitchFilters, FollowAPitchTheGyroSeesExactlyWhateverTheReferenceLag) {
  // GIVEN: a steady braking pitch of 20 mrad reached in 0.5 s, seen exactly by the gyro, and a
  // reference that is right only at rest (a step 1 s late)
  const double dt = 0.005, wc = 1.0 / 3.0, step_rad = 0.02;
  PiPitchFilter pi;
  ThirdOrderPitchFilter third;
  pi.reset(0.0);
  third.reset(0.0);
  double q_prev = 0, worst_pi = 0, worst_third = 0;
  for (int k = 1; k <= 200 * 60; ++k) {
    const double t = k * dt;
    const double theta = t < 1.0 ? 0.0 : (t < 1.5 ? step_rad * (t - 1.0) / 0.5 : step_rad);
    const double q = (t > 1.0 && t <= 1.5) ? step_rad / 0.5 : 0.0;
    const double ref = t < 2.5 ? 0.0 : step_rad;
    pi.step(q_prev, q, ref, wc, wc, dt);
    third.step(q_prev, q, ref, wc, wc, dt);
    q_prev = q;
    worst_pi = std::max(worst_pi, std::abs(pi.pitch_rad() - theta));
    worst_third = std::max(worst_third, std::abs(third.pitch_rad() - theta));
  }
  // THEN: the reference's 1 s error pulls each only by the low-pass's share of it, and both
  // settle on the braking pitch
  EXPECT_LT(worst_pi, 0.5 * step_rad);
  EXPECT_LT(worst_third, 0.5 * step_rad);
  EXPECT_NEAR(pi.pitch_rad(), step_rad, 1e-5);
  EXPECT_NEAR(third.pitch_rad(), step_rad, 1e-5);
}

TEST(PitchFilters, TheRobustPiFilterLeavesAWrongReferenceAndKeepsItsBias) {
  // GIVEN: a learnt gyro bias of 1 mrad/s, then a grade the reference cannot see: the true pitch
  // ramps to 60 mrad over 6 s and back (the gyro sees it, plus its bias), the reference stays 0.
  const double dt = 0.005, wc = 1.0 / 3.0, bias = 0.001;
  PiPitchFilter plain = pi_with_learnt_bias(bias, wc, dt), robust = plain;
  double q_prev = bias, worst_plain = 0, worst_robust = 0;
  for (int k = 1; k <= 200 * 30; ++k) {
    const double t = k * dt;
    const double rate = t < 6 ? 0.01 : (t < 12 ? -0.01 : 0.0);
    const double theta = t < 6 ? 0.01 * t : (t < 12 ? 0.06 - 0.01 * (t - 6) : 0.0);
    const double q = rate + bias;
    plain.step(q_prev, q, 0.0, wc, wc, dt);
    robust.step_robust(q_prev, q, 0.0, wc, wc, RobustReference{0.005, 1e-5, 60.0, 30.0}, dt);
    q_prev = q;
    worst_plain = std::max(worst_plain, std::abs(plain.pitch_rad() - theta));
    worst_robust = std::max(worst_robust, std::abs(robust.pitch_rad() - theta));
  }
  // THEN: the plain filter is pulled to the reference and learns the grade's rate as bias; the
  // robust one follows the gyro (its error stays below twice the trust band, where the reference
  // still has some weight) and its bias moved by at most the rate limit times the time.
  EXPECT_GT(worst_plain, 0.02);
  EXPECT_LT(worst_robust, 0.01);
  EXPECT_NEAR(robust.bias_radps(), bias, 1e-5 * 30 + 1e-9);
  EXPECT_LT(std::abs(robust.pitch_rad()), 1e-3);  // back on the flat, back on the reference
}

TEST(PitchFilters, ABiasBandKeepsASlowGradeFromBeingLearntAsGyroBias) {
  // GIVEN: robust PI filters with a learnt gyro bias of 1 mrad/s, one with the bias band at the
  // trust band (the bias learnt wherever the reference is trusted) and one at 1.5 mrad; then a
  // slow grade the reference cannot see: the true pitch ramps at 3 mrad/s for 10 s to 30 mrad and
  // stays there. Its pull on the plain PI filter peaks at about 0.46 rate / w = 4.1 mrad, inside
  // the 5 mrad trust band.
  const double dt = 0.005, wc = 1.0 / 3.0, bias = 0.001, rate = 0.003, theta = 10 * rate;
  const RobustReference wide{0.005, 1e-5, 60.0, 30.0, 0.005}, banded{0.005, 1e-5, 60.0, 30.0, 0.0015};
  PiPitchFilter a = pi_with_learnt_bias(bias, wc, dt), b = a;
  double q_prev = bias;
  auto drive = [&](double seconds, double r) {
    for (int k = 0; k < static_cast<int>(200 * seconds); ++k) {
      const double q = r + bias;
      a.step_robust(q_prev, q, 0.0, wc, wc, wide, dt);
      b.step_robust(q_prev, q, 0.0, wc, wc, banded, dt);
      q_prev = q;
    }
  };
  drive(10.0, rate);
  // THEN, at the top of the ramp: without the band the filter stayed on the reference and took
  // the ramp into its bias; with it the bias moved by less than 5 % of the ramp's rate (freely
  // only in the ramp's first half second, inside the band; then at the rate limit), and the
  // pitch left the reference for the gyro (it took half the grade: the reference kept some
  // weight until the estimate was twice the trust band away).
  EXPECT_GT(std::abs(a.bias_radps() - bias), 0.5 * rate);
  EXPECT_GT(std::abs(a.pitch_rad() - theta), 0.8 * theta);
  EXPECT_LT(std::abs(b.bias_radps() - bias), 0.05 * rate);
  EXPECT_LT(std::abs(b.pitch_rad() - theta), 0.6 * theta);
  // AND 10 s up the held grade: the one whose bias learnt the ramp is back on the reference, the
  // banded one still holds what it took of the grade.
  drive(10.0, 0.0);
  EXPECT_GT(std::abs(a.pitch_rad() - theta), 0.9 * theta);
  EXPECT_LT(std::abs(b.pitch_rad() - theta), 0.6 * theta);
}

TEST(PitchFilters, ARobustFilterThatDivergedTrustsItsReferenceAgainAfterTheRecoveryTime) {
  // GIVEN: robust PI and third-order filters on a level body whose gyro bias jumps by 5 mrad/s
  // (far outside its drift) after they learnt it: the estimates leave the reference's band.
  const double dt = 0.005, wc = 1.0 / 3.0;
  const RobustReference lim{0.005, 1e-5, 20.0, 30.0};
  PiPitchFilter pi;
  ThirdOrderPitchFilter third;
  pi.reset(0.0);
  third.reset(0.0);
  double worst_pi = 0, worst_third = 0;
  for (int k = 0; k < 200 * 120; ++k) {
    const double q = k * dt < 10 ? 0.0 : 0.005;
    pi.step_robust(q, q, 0.0, wc, wc, lim, dt);
    third.step_robust(q, q, 0.0, wc, wc, lim, dt);
    worst_pi = std::max(worst_pi, std::abs(pi.pitch_rad()));
    worst_third = std::max(worst_third, std::abs(third.pitch_rad()));
  }
  // THEN: both went far out (beyond twice the band, where the reference has no weight) and came
  // back to it once the reference was trusted again.
  EXPECT_GT(worst_pi, 0.05);
  EXPECT_GT(worst_third, 0.05);
  EXPECT_LT(std::abs(pi.pitch_rad()), 0.005);
  EXPECT_LT(std::abs(third.pitch_rad()), 0.005);
}
