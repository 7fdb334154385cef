// A fixed-size ring buffer of body states at the inertial sample instants, so that each laser
// sample (not synchronised with the IMU) gets the body state at its own instant by interpolation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace roadprofile {

struct BodyState {
  int64_t utime = 0;
  double heave_m = 0.0;
  double pitch_rad = 0.0;
  double distance_m = 0.0;   // front axle path position (the estimator's own, causal)
  // The position reported with outputs: distance_m, or in offline mode the smoothed one (the
  // body-motion estimate and the road map keep the causal one, so that offline heights are
  // exactly the default mode's).
  double output_distance_m = 0.0;
  double speed_mps = 0.0;
  bool stopped = false;
  bool valid = false;
};

class BodyHistory {
 public:
  explicit BodyHistory(size_t capacity) : buf_(capacity) {}
  void clear() { count_ = 0; }
  void push(const BodyState& s) {
    buf_[head_] = s;
    head_ = (head_ + 1) % buf_.size();
    if (count_ < buf_.size()) ++count_;
  }
  bool empty() const { return count_ == 0; }
  // Overwrites the newest state (a step taken again); push() if there is none.
  void replace_newest(const BodyState& s) {
    if (count_ == 0) { push(s); return; }
    buf_[(head_ + buf_.size() - 1) % buf_.size()] = s;
  }
  const BodyState& newest() const { return at(0); }
  // The state at utime: interpolated between stored states, or extrapolated linearly from the
  // newest two by at most max_extrapolate_us. Returns false when utime is outside that range.
  bool interpolate(int64_t utime, int64_t max_extrapolate_us, BodyState* out) const;

 private:
  const BodyState& at(size_t back) const { return buf_[(head_ + buf_.size() - 1 - back) % buf_.size()]; }
  std::vector<BodyState> buf_;
  size_t head_ = 0, count_ = 0;
};

}  // namespace roadprofile
