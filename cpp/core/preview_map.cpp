#include "core/preview_map.hpp"

#include <algorithm>
#include <cmath>

namespace roadprofile {

namespace {
constexpr double kMaxJoinGapM = 0.5;
constexpr double kMaxDistanceM = 1e9;  // a million km: beyond, the grid index would overflow
}

PreviewMap::PreviewMap(double spacing_m, double span_m, int num_lasers)
    : spacing_(spacing_m),
      cells_(static_cast<size_t>(std::ceil(span_m / spacing_m)) + 1),
      last_(static_cast<size_t>(num_lasers)) {}

void PreviewMap::clear() {
  for (Cell& c : cells_) c = Cell{};
  for (Last& l : last_) l.have = false;
}

void PreviewMap::put(int64_t index, double h) {
  const int64_t n = static_cast<int64_t>(cells_.size());
  Cell& c = cells_[static_cast<size_t>(((index % n) + n) % n)];
  if (c.index != index) c = Cell{index, 0.0, 0};  // a cell from a lap of the ring ago
  c.sum += h;
  c.count += 1;
}

void PreviewMap::unput(int64_t index, double h) {
  const int64_t n = static_cast<int64_t>(cells_.size());
  Cell& c = cells_[static_cast<size_t>(((index % n) + n) % n)];
  if (c.index != index || c.count == 0) return;  // overwritten since (a lap of the ring ago)
  c.sum -= h;
  c.count -= 1;
}

void PreviewMap::add(int laser, double x, double h) {
  if (!(std::abs(x) < kMaxDistanceM) || !std::isfinite(h)) return;
  Last& last = last_[static_cast<size_t>(laser)];
  // The previous point's own cell held it provisionally (its centre not yet reached by a line).
  if (last.provisional) unput(last.provisional_cell, last.h);
  last.provisional = false;
  if (last.have && std::abs(x - last.x) < kMaxJoinGapM) {
    // Every cell whose centre the line from the previous point to this one passes takes the
    // line's height at its centre: a cell's value is the road at its centre.
    const double lo = std::min(last.x, x), hi = std::max(last.x, x);
    const int64_t k0 = static_cast<int64_t>(std::ceil(lo / spacing_ - 0.5));
    const int64_t k1 = static_cast<int64_t>(std::floor(hi / spacing_ - 0.5));
    for (int64_t j = k0; j <= k1; ++j) {
      const double xc = (static_cast<double>(j) + 0.5) * spacing_;
      if (xc == last.x && x > last.x) continue;  // taken with the previous point's line already
      const double f = hi > lo ? std::clamp((xc - last.x) / (x - last.x), 0.0, 1.0) : 0.0;
      put(j, last.h + f * (h - last.h));
    }
  }
  // This point's own cell, if no line has reached its centre yet, holds the point until one does.
  const int64_t k = static_cast<int64_t>(std::floor(x / spacing_));
  const double xc = (static_cast<double>(k) + 0.5) * spacing_;
  const bool reached = last.have && std::abs(x - last.x) < kMaxJoinGapM &&
                       xc >= std::min(last.x, x) && xc <= std::max(last.x, x);
  last = {true, x, h};
  if (!reached) {
    put(k, h);
    last.provisional = true;
    last.provisional_cell = k;
  }
}

bool PreviewMap::cell(int64_t k, double* h) const {
  const int64_t n = static_cast<int64_t>(cells_.size());
  const Cell& c = cells_[static_cast<size_t>(((k % n) + n) % n)];
  if (c.index != k || c.count == 0) return false;
  *h = c.sum / c.count;
  return true;
}

bool PreviewMap::height_at(double x, double* height_m) const {
  if (!(std::abs(x) < kMaxDistanceM)) return false;
  return cell(static_cast<int64_t>(std::floor(x / spacing_)), height_m);
}

bool PreviewMap::interpolated_at(double x, double* height_m) const {
  if (!(std::abs(x) < kMaxDistanceM)) return false;
  const double u = x / spacing_ - 0.5;  // in units of cells, 0 at the centre of cell 0
  const int64_t k = static_cast<int64_t>(std::floor(u));
  const double f = u - static_cast<double>(k);
  double a, b;
  const bool ha = cell(k, &a), hb = cell(k + 1, &b);
  if (ha && hb) { *height_m = a + f * (b - a); return true; }
  if (ha || hb) { *height_m = ha ? a : b; return true; }
  return false;
}

}  // namespace roadprofile
