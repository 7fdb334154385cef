#include "core/signal_filters.hpp"

namespace roadprofile {

namespace {
// Exact solution over dt of y' = -b y + u with u linear from u0 to u1.
double lag_step(double y, double b, double u0, double u1, double dt) {
  if (b * dt < 1e-9) return y + 0.5 * (u0 + u1) * dt;  // plain trapezoidal integration
  const double e = std::exp(-b * dt);
  const double g0 = (1.0 - e) / b;                        // weight of a constant input
  const double g1 = (dt - g0) / (b * dt);                 // weight of the input's slope (u1-u0)
  return e * y + g0 * u0 + g1 * (u1 - u0);
}
}  // namespace

double LeakyIntegrator::step(double u_prev, double u, double dt_s) {
  y_ = lag_step(y_, beta_, u_prev, u, dt_s);
  return y_;
}

void HighPassDoubleIntegrator::reset(double a0) {
  a_prev_ = a0;
  mean_ = a0;
  hp_prev_ = 0.0;
  v_ = z_ = 0.0;
  started_ = true;
}

void HighPassDoubleIntegrator::restart_integrators() {
  if (!started_) return;
  a_prev_ = mean_;
  hp_prev_ = 0.0;
  v_ = z_ = 0.0;
}

double HighPassDoubleIntegrator::step(double a, double dt_s) {
  if (!started_) reset(a);
  // First-order high-pass s / (s + wc): hp = a - m, m' = wc (a - m). Tracking the mean m (rather
  // than an integral scaled by wc) keeps a constant input at zero output when wc changes.
  mean_ = lag_step(mean_, wm_, wm_ * a_prev_, wm_ * a, dt_s);
  const double hp = a - mean_;
  // Two leaky integrators 1 / (s + wc).
  const double v_prev = v_;
  v_ = lag_step(v_, wc_, hp_prev_, hp, dt_s);
  z_ = lag_step(z_, wc_, v_prev, v_, dt_s);
  hp_prev_ = hp;
  a_prev_ = a;
  return z_;
}

}  // namespace roadprofile
