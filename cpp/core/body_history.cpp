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
}  // namespace

bool BodyHistory::interpolate(int64_t utime, int64_t max_extrapolate_us, BodyState* out) const {
  if (count_ == 0) return false;
  const BodyState& newest = at(0);
  if (utime >= newest.utime) {
    if (utime - newest.utime > max_extrapolate_us) return false;
    if (count_ < 2 || utime == newest.utime) { *out = newest; out->utime = utime; return true; }
    *out = lerp(at(1), newest, utime);  // f > 1: linear extrapolation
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
