// The corner accelerometers at the IMU's instants. Why: the sensors are not synchronised, and
// their messages come in any order. The IMU sample of an instant may arrive before or after the
// corner sample of the same instant, or the corners may sample with a phase offset. Each IMU
// sample takes the corner readings linearly interpolated to its own instant (the exact sample
// when the instants agree), between the two newest corner samples, if they bracket it.
#pragma once

#include <cstdint>

#include "core/samples.hpp"

namespace roadprofile {

class CornerResampler {
 public:
  // max_span_us: the longest interval to interpolate across (a corner sample lost in between
  // makes the interval too long, and the IMU sample then goes without corners).
  explicit CornerResampler(int64_t max_span_us) : max_span_us_(max_span_us) {}
  void clear() { count_ = 0; }
  void push(const CornerAccelSample& s) {
    prev_ = last_;
    last_ = s;
    if (count_ < 2) ++count_;
  }
  // The corner readings at utime, if the newest sample is at utime or the two newest bracket it.
  bool at(int64_t utime, CornerAccelSample* out) const;

 private:
  int64_t max_span_us_;
  CornerAccelSample prev_, last_;
  int count_ = 0;
};

}  // namespace roadprofile
