// The road ahead on a uniform distance grid, fused from every laser. A ring buffer of cells
// indexed by the global cell number floor(x / spacing); each cell averages every laser sample (and
// the line between a laser's consecutive samples) that falls in it. Fixed size: no allocation after
// construction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/fusion/ring_buffer.hpp"

namespace roadprofile {

class PreviewMap {
 public:
  PreviewMap(double spacing_m, double span_m, int num_lasers);
  // Adds a laser's road point. Consecutive points of the same laser closer than max_gap_m are
  // joined by a line, so that every cell they pass gets a value at any speed.
  void add(int laser, double distance_m, double height_m);
  // A laser lost track (invalid sample): do not join its next point to the previous one.
  // (Its last point keeps its cell.)
  void break_line(int laser) { last_[laser].have = false; last_[laser].provisional = false; }
  void clear();
  // Height at distance x (nearest cell); false when no laser has measured that cell.
  bool height_at(double x_m, double* height_m) const;
  // Height at x linearly interpolated between the cell centres around it (the nearest cell
  // where only one of them is measured); false when neither is.
  bool interpolated_at(double x_m, double* height_m) const;
  // The span of road any cell was written in since the last clear (false: none): no road
  // outside it is mapped.
  bool written_span(double* from_m, double* to_m) const;
  double spacing_m() const { return spacing_; }

  // Takes out of the map the one-sample spikes of `laser` that `other` (a laser that sees the
  // same road) shows it did not see: a point of `laser` that bulges off the chord of its
  // neighbours by more than `gate` sigmas of their noise and of the road between them, where the
  // two lasers' difference bulges by as much the other way. A road feature both see does not
  // change their difference, however sharp it is. Each point is tested once, when its next point
  // has come and `other` has covered all three.
  void take_out_spikes(int laser, int other, double noise_m, double roughness_m2pm, double gate);
  // The height of `laser`'s own line at x_m (between two of its joined points); false off it.
  bool line_at(int laser, double x_m, double* h_m) const;

 private:
  struct Cell { int64_t index = INT64_MIN; double sum = 0.0; int count = 0; };
  struct Last {
    bool have = false;
    double x = 0.0, h = 0.0;
    bool provisional = false;  // the point itself sits in its cell until a line reaches the centre
    int64_t provisional_cell = 0;
  };
  // A laser's point: where, how high, and whether a line from the previous point was drawn.
  struct Point { double x = 0.0, h = 0.0; bool joined = false; };
  static constexpr size_t kHistory = 64;  // points per laser kept for retract()
  // Adds (sign +1) or takes out (-1) the cells of the line from a to b, as add() draws it.
  void line(const Point& a, const Point& b, int sign);
  // Point i of `laser` goes: its two lines are replaced by one joining its neighbours.
  void retract(int laser, size_t i);
  void put(int64_t index, double h);
  void unput(int64_t index, double h);
  bool cell(int64_t index, double* h) const;
  double spacing_;
  std::vector<Cell> cells_;
  std::vector<Last> last_;
  std::vector<RingBuffer<Point>> points_;
  std::vector<double> tested_x_;  // per laser: its points up to here have been tested for spikes
  int64_t lowest_written_ = INT64_MAX, highest_written_ = INT64_MIN;  // cell indices
};

}  // namespace roadprofile
