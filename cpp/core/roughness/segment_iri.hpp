// The IRI of each completed segment of one laser's profile, live: the profile points (in the
// order they come, distance along the path increasing) are put on a uniform grid from distance
// 0, run through IriFilter, and summed per segment [k L, (k + 1) L) for two segment lengths.
// Gaps (invalid points, or valid ones further apart than the IRI's 250 mm base) are bridged by
// the straight line for the filter and counted as unmeasured. Fixed size: no allocation after
// construction.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/roughness/iri.hpp"

namespace roadprofile {

struct RoughnessSegment {
  double start_m = 0.0, end_m = 0.0;
  double iri_m_per_km = 0.0;
  double valid_fraction = 0.0;  // of the segment's grid points, those a laser sample measured
  bool valid = false;           // at least kMinValidFraction measured
};

class SegmentIri {
 public:
  static constexpr double kMinValidFraction = 0.9;
  // Segment lengths (m, at least 1); grid spacing at most 0.25 m. The first segments end after
  // the IRI's 11 m start has been driven.
  SegmentIri(double short_segment_m, double long_segment_m, double spacing_m = 0.05);

  // One profile point. Returns how many segments it completed, written to out (room for 4).
  int add(double distance_m, double height_m, bool valid, RoughnessSegment* out);
  void reset();

 private:
  struct Open {
    double length_m = 0.0;
    int64_t index = INT64_MIN;  // which segment (start = index * length) is open
    double sum = 0.0;
    int64_t steps = 0, measured = 0;
  };
  void grid_point(double height_m, bool measured, RoughnessSegment* out, int* n);
  void step(int64_t grid_index, double rectified, RoughnessSegment* out, int* n);

  double dx_;
  IriFilter filter_;
  std::vector<double> buf_;            // IriFilter's outputs of one sample
  std::vector<uint8_t> measured_ring_; // per grid point still awaiting its step: measured?
  std::array<Open, 2> open_;
  bool have_last_ = false;
  double last_x_ = 0.0, last_h_ = 0.0;
  bool last_valid_ = false;
  int64_t next_grid_ = 0;    // the next grid point to fill
  int64_t first_grid_ = 0;   // the filter's first grid point (its step 0)
  int64_t steps_done_ = 0;   // steps the filter has completed
};

}  // namespace roadprofile
