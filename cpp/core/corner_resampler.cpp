#include "core/corner_resampler.hpp"

namespace roadprofile {

bool CornerResampler::at(int64_t utime, CornerAccelSample* out) const {
  if (count_ == 0) return false;
  if (last_.utime == utime) {
    *out = last_;  // synchronised sensors: the sample itself, not an interpolation
    return true;
  }
  if (count_ < 2 || prev_.utime > utime || last_.utime < utime || last_.utime - prev_.utime > max_span_us_)
    return false;
  const double w = static_cast<double>(utime - prev_.utime) / static_cast<double>(last_.utime - prev_.utime);
  out->utime = utime;
  for (size_t i = 0; i < out->body_mps2.size(); ++i) {
    out->body_mps2[i] = prev_.body_mps2[i] + w * (last_.body_mps2[i] - prev_.body_mps2[i]);
    out->wheel_mps2[i] = prev_.wheel_mps2[i] + w * (last_.wheel_mps2[i] - prev_.wheel_mps2[i]);
  }
  return true;
}

}  // namespace roadprofile
