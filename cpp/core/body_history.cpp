#include "core/body_history.hpp"

namespace roadprofile {

namespace {
BodyState lerp(const BodyState& a, const BodyState& b, int64_t utime) {
  const double f = double(utime - a.utime) / double(b.utime - a.utime);
  BodyState s = b;
  s.utime = utime;
  s.heave_m = a.heave_m + f * (b.heave_m - a.heave_m);
  s.pitch_rad = a.pitch_rad + f * (b.pitch_rad - a.pitch_rad);
  s.distance_m = a.distance_m + f * (b.distance_m - a.distance_m);
  s.output_distance_m = a.output_distance_m + f * (b.output_distance_m - a.output_distance_m);
  s.speed_mps = a.speed_mps + f * (b.speed_mps - a.speed_mps);
  s.valid = a.valid && b.valid;
  s.stopped = a.stopped || b.stopped;
  return s;
}

// Heave and pitch at utime past the newest state c, from the parabola through a, b, c (Lagrange).
// Why: a laser sample that arrives before the IMU sample of its instant (or between two IMU
// samples) needs the body state ahead of the newest one. The body's acceleration is continuous,
// so the parabola's error is third order in time; the line's is the acceleration times the time
// ahead times (that time plus the sample spacing) over two: 25 um at 1 m/s^2, 200 Hz, a period ahead.
void extrapolate_quadratic(const BodyState& a, const BodyState& b, const BodyState& c, int64_t utime, BodyState* s) {
  const double ta = double(a.utime - c.utime), tb = double(b.utime - c.utime), t = double(utime - c.utime);
  const double la = (t - tb) * t / ((ta - tb) * ta);
  const double lb = (t - ta) * t / ((tb - ta) * tb);
  const double lc = 1.0 - la - lb;
  s->heave_m = la * a.heave_m + lb * b.heave_m + lc * c.heave_m;
  s->pitch_rad = la * a.pitch_rad + lb * b.pitch_rad + lc * c.pitch_rad;
}
}  // namespace

bool BodyHistory::interpolate(int64_t utime, int64_t max_extrapolate_us, BodyState* out) const {
  if (count_ == 0) return false;
  const BodyState& newest = at(0);
  if (utime >= newest.utime) {
    if (utime - newest.utime > max_extrapolate_us) return false;
    if (count_ < 2 || utime == newest.utime) { *out = newest; out->utime = utime; return true; }
    *out = lerp(at(1), newest, utime);  // f > 1: linear extrapolation
    // The parabola only over evenly spaced states (not across a gap), where it cannot overshoot.
    if (count_ >= 3) {
      const int64_t h1 = newest.utime - at(1).utime, h2 = at(1).utime - at(2).utime;
      if (h1 > 0 && h2 > 0 && 2 * h1 > h2 && 2 * h2 > h1 && utime - newest.utime <= 2 * h1)
        extrapolate_quadratic(at(2), at(1), newest, utime, out);
    }
    return true;
  }
  for (size_t i = 1; i < count_; ++i) {
    const BodyState& older = at(i);
    if (older.utime <= utime) {
      *out = lerp(older, at(i - 1), utime);
      return true;
    }
  }
  return false;  // older than everything kept
}

}  // namespace roadprofile
