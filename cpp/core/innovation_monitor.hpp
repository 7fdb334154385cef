// Whether a Kalman filter's model has stopped fitting: the low-passed mean of its normalised
// innovations. While the model holds they are white, zero-mean and of unit variance, and their
// mean over a few seconds stays near zero; a persistent offset means the filter lags something
// its process model says cannot move that fast.
#pragma once

#include <cstdint>

namespace roadprofile {

class InnovationMonitor {
 public:
  InnovationMonitor(double time_constant_s, double threshold) : tau_s_(time_constant_s), threshold_(threshold) {}
  // One innovation divided by its predicted standard deviation, at its own instant (samples
  // older than the newest one are ignored: the mean is over time).
  void add(int64_t utime, double normalised_innovation);
  bool biased() const { return mean_ > threshold_ || mean_ < -threshold_; }

 private:
  double tau_s_, threshold_;
  double mean_ = 0.0;
  int64_t last_utime_ = 0;
  bool started_ = false;
};

}  // namespace roadprofile
