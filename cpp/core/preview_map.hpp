// The road ahead on a uniform distance grid, fused from every laser. A ring buffer of cells
// indexed by the global cell number floor(x / spacing); each cell averages every laser sample (and
// the line between a laser's consecutive samples) that falls in it. Fixed size: no allocation after
// construction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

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
  double spacing_m() const { return spacing_; }

 private:
  struct Cell { int64_t index = INT64_MIN; double sum = 0.0; int count = 0; };
  struct Last {
    bool have = false;
    double x = 0.0, h = 0.0;
    bool provisional = false;  // the point itself sits in its cell until a line reaches the centre
    int64_t provisional_cell = 0;
  };
  void put(int64_t index, double h);
  void unput(int64_t index, double h);
  bool cell(int64_t index, double* h) const;
  double spacing_;
  std::vector<Cell> cells_;
  std::vector<Last> last_;
};

}  // namespace roadprofile
