// The corner accelerometers at the IMU's instants. Why: the sensors are not synchronised, and
// their messages come in any order. The IMU sample of an instant may arrive before or after the
// corner sample of the same instant, or the corners may sample with a phase offset. Each IMU
// sample takes the corner readings linearly interpolated to its own instant (the exact sample
// when the instants agree), between the two kept samples that bracket it.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/fusion/ring_buffer.hpp"
#include "core/samples.hpp"

namespace roadprofile {

class CornerResampler {
 public:
  // max_span_us: the longest interval to interpolate across (a corner sample lost in between
  // makes the interval too long, and the IMU sample then goes without corners). capacity: how
  // many of the newest samples are kept (enough for IMU samples that come later than the
  // corners' by up to the reorder window).
  explicit CornerResampler(int64_t max_span_us, size_t capacity = 2) : max_span_us_(max_span_us), kept_(capacity) {}
  void clear() { kept_.clear(); }
  void push(const CornerAccelSample& s) { kept_.push_back(s); }
  // The corner readings at utime: a kept sample at utime, or two consecutive kept samples that
  // bracket it.
  bool at(int64_t utime, CornerAccelSample* out) const;

 private:
  int64_t max_span_us_;
  RingBuffer<CornerAccelSample> kept_;
};

}  // namespace roadprofile
