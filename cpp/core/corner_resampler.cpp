#include "core/corner_resampler.hpp"

namespace roadprofile {

bool CornerResampler::at(int64_t utime, CornerAccelSample* out) const {
  // From the newest back: an IMU sample is nearly always for one of the newest corner samples.
  for (size_t k = kept_.size(); k-- > 0;) {
    const CornerAccelSample& last = kept_[k];
    if (last.utime == utime) {
      *out = last;  // synchronised sensors: the sample itself, not an interpolation
      return true;
    }
    if (last.utime < utime) return false;  // newer than every kept sample (k newest) or in a gap
    if (k == 0) return false;
    const CornerAccelSample& prev = kept_[k - 1];
    if (prev.utime > utime) continue;
    if (last.utime - prev.utime > max_span_us_) return false;
    if (prev.utime == utime) {
      *out = prev;
      return true;
    }
    const double w = static_cast<double>(utime - prev.utime) / static_cast<double>(last.utime - prev.utime);
    out->utime = utime;
    for (size_t i = 0; i < out->body_mps2.size(); ++i) {
      out->body_mps2[i] = prev.body_mps2[i] + w * (last.body_mps2[i] - prev.body_mps2[i]);
      out->wheel_mps2[i] = prev.wheel_mps2[i] + w * (last.wheel_mps2[i] - prev.wheel_mps2[i]);
    }
    return true;
  }
  return false;
}

}  // namespace roadprofile
