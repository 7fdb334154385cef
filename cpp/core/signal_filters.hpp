// Small discrete filters on doubles, each a tested block. All are stepped with the sample interval
// dt_s of each call, so irregular sampling and dropouts are handled.
#pragma once

#include <cmath>

namespace roadprofile {

// The paper's integrating low-pass Int(s) = 1 / (s + beta) (eq. 7), discretised exactly for an
// input that is linear over the step (first-order hold).
class LeakyIntegrator {
 public:
  explicit LeakyIntegrator(double beta_radps = 0.0) : beta_(beta_radps) {}
  void set_beta(double beta_radps) { beta_ = beta_radps; }
  void reset(double y = 0.0) { y_ = y; }
  double step(double u_prev, double u, double dt_s);
  double value() const { return y_; }

 private:
  double beta_;
  double y_ = 0.0;
};

// Double integration of an acceleration with a third-order high-pass, z = s / (s + wc)^3 * a:
// the s^3 / (s + wc)^3 high-pass removes a constant accelerometer bias completely (no offset, no
// drift), and its corner wc can change every step (speed scheduling).
// Realised as the cascade high-pass(a) -> leaky integrator -> leaky integrator.
class HighPassDoubleIntegrator {
 public:
  void set_corner_radps(double wc) { wc_ = wm_ = wc; }
  // The mean tracker's corner apart from the integrators' (a warm restart: the input's offset is
  // known, the integrators' start is not).
  void set_corners_radps(double mean_wc, double integrator_wc) { wm_ = mean_wc; wc_ = integrator_wc; }
  double corner_radps() const { return wc_; }
  // Starts as if the input had been `a0` forever: output 0, nothing to settle.
  void reset(double a0);
  // Starts the integrators from rest, keeping the tracked mean (the input's offset).
  void restart_integrators();
  double mean() const { return mean_; }
  // Returns z (m) and updates the rate (m/s).
  double step(double a_mps2, double dt_s);
  double position() const { return z_; }
  double velocity() const { return v_; }

 private:
  double wc_ = 0.3, wm_ = 0.3;
  double a_prev_ = 0.0, mean_ = 0.0;  // high-pass = a - mean
  double hp_prev_ = 0.0;
  double v_ = 0.0, z_ = 0.0;
  bool started_ = false;
};

}  // namespace roadprofile
