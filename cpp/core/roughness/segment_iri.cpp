#include "core/roughness/segment_iri.hpp"

#include <cmath>
#include <stdexcept>

namespace roadprofile {

SegmentIri::SegmentIri(double short_segment_m, double long_segment_m, double spacing_m)
    : dx_(spacing_m), filter_(spacing_m) {
  if (!(short_segment_m >= 1.0) || !(long_segment_m >= 1.0))
    throw std::invalid_argument("IRI segments must be at least 1 m");
  open_[0].length_m = short_segment_m;
  open_[1].length_m = long_segment_m;
  buf_.assign(filter_.max_outputs(), 0.0);
  // Grid points wait for their step at most the filter's start (11 m) plus one base.
  measured_ring_.assign(filter_.max_outputs() + static_cast<size_t>(std::lround(IriFilter::kBaseLengthM / dx_)) + 2, 0);
}

void SegmentIri::reset() {
  filter_.reset();
  for (Open& o : open_) { o.index = INT64_MIN; o.sum = 0.0; o.steps = o.measured = 0; }
  have_last_ = false;
  steps_done_ = 0;
}

void SegmentIri::step(int64_t g, double rectified, RoughnessSegment* out, int* n) {
  // Step g of the grid: the 250 mm base from grid point g. Closes a segment when g leaves it.
  const bool measured = measured_ring_[static_cast<size_t>(g) % measured_ring_.size()] != 0;
  const double x = static_cast<double>(g) * dx_;
  for (Open& o : open_) {
    const int64_t k = static_cast<int64_t>(std::floor((x + 1e-9) / o.length_m));
    if (o.index != k) {
      if (o.index != INT64_MIN && o.steps > 0 && *n < 4) {
        RoughnessSegment& s = out[(*n)++];
        s.start_m = static_cast<double>(o.index) * o.length_m;
        s.end_m = s.start_m + o.length_m;
        const double expected = o.length_m / dx_;
        s.valid_fraction = std::min(1.0, static_cast<double>(o.measured) / expected);
        s.valid = s.valid_fraction >= kMinValidFraction;
        s.iri_m_per_km = s.valid ? o.sum / static_cast<double>(o.steps) * 1e3 : 0.0;
      }
      o.index = k;
      o.sum = 0.0;
      o.steps = o.measured = 0;
    }
    o.sum += rectified;
    ++o.steps;
    if (measured) ++o.measured;
  }
}

void SegmentIri::grid_point(double h, bool measured, RoughnessSegment* out, int* n) {
  const int64_t g = next_grid_++;
  measured_ring_[static_cast<size_t>(g) % measured_ring_.size()] = measured ? 1 : 0;
  const size_t m = filter_.add(h, buf_.data());
  for (size_t i = 0; i < m; ++i) step(first_grid_ + steps_done_++, buf_[i], out, n);
}

int SegmentIri::add(double x, double h, bool valid, RoughnessSegment* out) {
  int n = 0;
  if (!std::isfinite(x) || (valid && !std::isfinite(h))) return 0;
  if (!valid) { last_valid_ = false; return 0; }
  if (!have_last_) {
    // The grid starts at the first grid point at or after the first valid point.
    next_grid_ = static_cast<int64_t>(std::ceil(x / dx_ - 1e-9));
    first_grid_ = next_grid_;
    have_last_ = true;
    last_x_ = x;
    last_h_ = h;
    last_valid_ = true;
    if (std::abs(static_cast<double>(next_grid_) * dx_ - x) < 1e-9) grid_point(h, true, out, &n);
    return n;
  }
  if (x <= last_x_) { last_valid_ = true; return 0; }  // standing, or out of order: nothing new
  // A gap: invalid points between, or valid ones further apart than the IRI's base.
  const bool measured = last_valid_ && x - last_x_ <= IriFilter::kBaseLengthM;
  while (static_cast<double>(next_grid_) * dx_ <= x + 1e-12) {
    const double gx = static_cast<double>(next_grid_) * dx_;
    const double a = (gx - last_x_) / (x - last_x_);
    grid_point(last_h_ + a * (h - last_h_), measured, out, &n);
  }
  last_x_ = x;
  last_h_ = h;
  last_valid_ = true;
  return n;
}

}  // namespace roadprofile
