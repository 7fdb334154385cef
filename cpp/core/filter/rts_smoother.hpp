// The Rauch-Tung-Striebel smoother of HalfCarFilter's steps (mode kalman's --offline).
//
// The forward filter hands over each step once it is final (no late GPS sample can change it any
// more): its prior x(k|k-1), P(k|k-1), the transition from the step before, and its posterior
// x(k|k), P(k|k). The backward pass is the smoother of the same linearised model:
//   C(k)   = P(k|k) F(k+1)' P(k+1|k)^-1
//   x(k|N) = x(k|k) + C(k) (x(k+1|N) - x(k+1|k))
//   P(k|N) = P(k|k) + C(k) (P(k+1|N) - P(k+1|k)) C(k)'
// N is the newest buffered step. The steps are smoothed in batches: when the buffer holds two
// lags, the backward pass runs from its newest step and the oldest lag's steps are final, each
// smoothed with at least one lag of later data; the rest stay for the next batch. The memory is
// bounded (about 6 kB per step), the result the fixed-interval smoother's wherever the filter's
// memory is shorter than the lag. At the end of the data (finish()) everything is smoothed.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/filter/half_car_filter.hpp"
#include "core/fusion/ring_buffer.hpp"

namespace roadprofile {

class RtsSmoother {
 public:
  using Vec = HalfCarFilter::Vec;
  using Mat = HalfCarFilter::Mat;
  struct Step {
    int64_t utime = 0;
    bool chain_start = false;  // its prior is not a prediction from the step before (a restart)
    Vec x_prior, x_post;
    Mat P_prior, P_post;
    HalfCarFilter::MovingMat transition;
    // The smoothed state and the variances outputs need.
    Vec xs;
    double heave_var = 0.0, speed_var = 0.0;
  };

  // capacity: the most steps buffered (two lags: see above).
  explicit RtsSmoother(size_t capacity) : buffer_(capacity) {}

  // The slot for the next final step, filled in place (the oldest is dropped when full: smooth
  // and take the final steps before that).
  Step& push() { return buffer_.push_back(); }
  bool full() const { return buffer_.full(); }
  bool empty() const { return buffer_.empty(); }
  size_t size() const { return buffer_.size(); }
  size_t capacity() const { return buffer_.capacity(); }
  const Step& operator[](size_t i) const { return buffer_[i]; }
  void pop_front() { buffer_.pop_front(); }
  void clear() { buffer_.clear(); }
  // The backward pass over the buffer, from its newest step (smoothed = filtered there).
  void smooth();

 private:
  RingBuffer<Step> buffer_;
};

}  // namespace roadprofile
