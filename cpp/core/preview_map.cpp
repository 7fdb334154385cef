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
      last_(static_cast<size_t>(num_lasers)),
      points_(static_cast<size_t>(num_lasers), RingBuffer<Point>(kHistory)),
      tested_x_(static_cast<size_t>(num_lasers), -kMaxDistanceM) {}

void PreviewMap::clear() {
  for (Cell& c : cells_) c = Cell{};
  for (Last& l : last_) l.have = false;
  for (auto& p : points_) p.clear();
  std::fill(tested_x_.begin(), tested_x_.end(), -kMaxDistanceM);
  lowest_written_ = INT64_MAX;
  highest_written_ = INT64_MIN;
}

bool PreviewMap::written_span(double* from_m, double* to_m) const {
  if (highest_written_ < lowest_written_) return false;
  *from_m = static_cast<double>(lowest_written_) * spacing_;
  *to_m = static_cast<double>(highest_written_ + 1) * spacing_;
  return true;
}

void PreviewMap::put(int64_t index, double h) {
  const int64_t n = static_cast<int64_t>(cells_.size());
  Cell& c = cells_[static_cast<size_t>(((index % n) + n) % n)];
  if (c.index != index) c = Cell{index, 0.0, 0};  // a cell from a lap of the ring ago
  lowest_written_ = std::min(lowest_written_, index);
  highest_written_ = std::max(highest_written_, index);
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

void PreviewMap::line(const Point& a, const Point& b, int sign) {
  // Every cell whose centre the line from a to b passes takes the line's height at its centre:
  // a cell's value is the road at its centre.
  const double lo = std::min(a.x, b.x), hi = std::max(a.x, b.x);
  const int64_t k0 = static_cast<int64_t>(std::ceil(lo / spacing_ - 0.5));
  const int64_t k1 = static_cast<int64_t>(std::floor(hi / spacing_ - 0.5));
  for (int64_t j = k0; j <= k1; ++j) {
    const double xc = (static_cast<double>(j) + 0.5) * spacing_;
    if (xc == a.x && b.x > a.x) continue;  // taken with the line before a already
    const double f = hi > lo ? std::clamp((xc - a.x) / (b.x - a.x), 0.0, 1.0) : 0.0;
    const double v = a.h + f * (b.h - a.h);
    if (sign > 0) put(j, v); else unput(j, v);
  }
}

void PreviewMap::add(int laser, double x, double h) {
  if (!(std::abs(x) < kMaxDistanceM) || !std::isfinite(h)) return;
  Last& last = last_[static_cast<size_t>(laser)];
  // The previous point's own cell held it provisionally (its centre not yet reached by a line).
  if (last.provisional) unput(last.provisional_cell, last.h);
  last.provisional = false;
  const bool joined = last.have && std::abs(x - last.x) < kMaxJoinGapM;
  if (joined) line({last.x, last.h, false}, {x, h, false}, +1);
  // This point's own cell, if no line has reached its centre yet, holds the point until one does.
  const int64_t k = static_cast<int64_t>(std::floor(x / spacing_));
  const double xc = (static_cast<double>(k) + 0.5) * spacing_;
  const bool reached = joined && xc >= std::min(last.x, x) && xc <= std::max(last.x, x);
  last = {true, x, h};
  if (!reached) {
    put(k, h);
    last.provisional = true;
    last.provisional_cell = k;
  }
  points_[static_cast<size_t>(laser)].push_back({x, h, joined});
}

bool PreviewMap::line_at(int laser, double x, double* h) const {
  const RingBuffer<Point>& p = points_[static_cast<size_t>(laser)];
  for (size_t i = p.size(); i-- > 1;) {
    const Point &a = p[i - 1], &b = p[i];
    if (!b.joined || b.x == a.x) continue;
    if ((x - a.x) * (x - b.x) <= 0.0) {
      *h = a.h + (x - a.x) / (b.x - a.x) * (b.h - a.h);
      return true;
    }
  }
  return false;
}

void PreviewMap::retract(int laser, size_t i) {
  RingBuffer<Point>& p = points_[static_cast<size_t>(laser)];
  // The point's own cell was provisional only until the next line reached it: that is past.
  line(p[i - 1], p[i], -1);
  line(p[i], p[i + 1], -1);
  line(p[i - 1], p[i + 1], +1);
  for (size_t j = i; j + 1 < p.size(); ++j) p[j] = p[j + 1];
  p.pop_back();
}

void PreviewMap::take_out_spikes(int laser, int other, double noise, double roughness, double gate) {
  RingBuffer<Point>& p = points_[static_cast<size_t>(laser)];
  const RingBuffer<Point>& o = points_[static_cast<size_t>(other)];
  double& tested = tested_x_[static_cast<size_t>(laser)];
  // The first untested point, from the newest back (a few).
  size_t first = p.size();
  while (first > 1 && p[first - 1].x > tested) --first;
  for (size_t i = std::max<size_t>(first, 1); i + 1 < p.size(); ++i) {
    const Point &a = p[i - 1], &m = p[i], &b = p[i + 1];
    if (o.empty() || b.x > o.back().x) break;  // the other laser has not got that far yet
    tested = m.x;
    double oa, om, ob;
    // Only a point between joined neighbours, driving forward (both lines are then one road).
    if (!m.joined || !b.joined || !(a.x < m.x && m.x < b.x) || b.x - a.x >= kMaxJoinGapM) continue;
    if (!line_at(other, a.x, &oa) || !line_at(other, m.x, &om) || !line_at(other, b.x, &ob)) continue;
    const double w = (m.x - a.x) / (b.x - a.x);
    const double bulge = m.h - (a.h + w * (b.h - a.h));
    const double da = oa - a.h, dm = om - m.h, db = ob - b.h;
    const double dbulge = dm - (da + w * (db - da));
    // The middle point against its neighbours' chord: its noise and half theirs, the road
    // between them (a random walk of roughness r strays from the chord by r spacing / 4 midway),
    // and how fast the two lasers' difference changes there (on a steep flank, a footprint a
    // little off changes it by slope times that).
    const double sigma = std::sqrt(1.5 * noise * noise + roughness * (b.x - a.x) / 4.0 + (db - da) * (db - da));
    if (std::abs(bulge) > gate * sigma && std::abs(dbulge + bulge) < 0.5 * std::abs(bulge)) {
      retract(laser, i);
      --i;  // the next point now sits at i
    }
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
