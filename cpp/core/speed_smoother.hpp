// Offline speed and distance: the speed filter's model (speed_estimator.hpp), smoothed over the
// whole log with the Rauch-Tung-Striebel fixed-interval smoother. Every GPS sample, before and
// after an instant, informs that instant's speed, so the start-up (where the causal filter has only
// averaged a few GPS samples) and every stretch between GPS samples are as good as the middle.
//
//   forward:  x = [v, b],  x_k = F_k x_{k-1} + [a_k dt_k, 0],  F_k = [[1, -dt_k], [0, 1]],
//             P_k = F_k P_{k-1} F_k^T + diag(q_a dt_k, q_b dt_k)
//             GPS at t_g in (t_{k-1}, t_k]:  z + (t_k - t_g) a_k = [1, t_k - t_g] x_k + n
//   backward: C_k = P_k F_{k+1}^T Ppred_{k+1}^-1,  xs_k = x_k + C_k (xs_{k+1} - xpred_{k+1})
//   distance: trapezoid of max(v, 0) where v >= kStandingEnterFraction * min_speed (standing)
//
// Use: record a whole log through an Estimator with record_travel() (which feeds add_accel and
// add_gps exactly as the causal filter sees them), call smooth(), and replay the log again with
// Estimator::use_travel(). A restart of the estimator (its clock went back) starts a new segment;
// distance counts from zero in each, as the causal estimator's does.
//
// Memory: about 100 bytes per inertial sample (70 MB per hour at 200 Hz): an offline tool.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/speed_estimator.hpp"

namespace roadprofile {

// Smoothed speed and distance over time, per estimator segment.
class TravelTrack {
 public:
  struct Segment {
    std::vector<int64_t> utime;
    std::vector<double> speed_mps, distance_m;
  };
  std::vector<Segment> segments;

  // Speed and distance at utime in segment `segment` (linear between samples, held at the ends).
  // False when the segment does not exist or is empty. `cursor` speeds up monotonic lookups.
  bool at(size_t segment, int64_t utime, size_t* cursor, double* speed_mps, double* distance_m) const;
};

class SpeedSmoother {
 public:
  SpeedSmoother(const SpeedNoise& noise, double min_speed_mps);
  explicit SpeedSmoother(const EstimatorParams& e);

  // The bias-free-model input of one inertial step (the same value the causal filter propagates
  // with), in time order within a segment.
  void add_accel(int64_t utime, double accel_x_mps2);
  // A GPS sample at its own instant (any order within a segment).
  void add_gps(int64_t utime, double speed_mps);
  // The estimator restarted on a new clock: what follows is a new segment.
  void begin_segment();

  TravelTrack smooth() const;
  size_t gps_count() const;

 private:
  struct Step { int64_t utime; double accel_mps2; };
  struct Gps { int64_t utime; double speed_mps; };
  struct Recording { std::vector<Step> steps; std::vector<Gps> gps; };
  TravelTrack::Segment smooth_segment(const Recording& r) const;

  SpeedNoise noise_;
  double min_speed_mps_;
  std::vector<Recording> recordings_;
};

}  // namespace roadprofile
