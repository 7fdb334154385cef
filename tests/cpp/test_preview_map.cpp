// The road map's spike removal (core/preview_map.hpp): a point taken out leaves the map as if the
// laser had not seen it, and only a point the other laser shows was not there is taken out.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "core/preview_map.hpp"

namespace roadprofile {
namespace {

constexpr double kCell = 0.01, kSpan = 10.0;

// Two lasers along a road, laser 0 a step ahead of laser 1; height(laser, i) of sample i at
// x = 0.07 i (50 km/h at 200 Hz).
PreviewMap drive(const std::function<double(int, int)>& height, int samples, bool take_out) {
  PreviewMap m(kCell, kSpan, 2);
  for (int i = 0; i < samples; ++i) {
    for (int laser : {0, 1}) {
      const int j = laser == 0 ? i : i - 4;  // laser 1 sees the same places four samples later
      if (j < 0) continue;
      m.add(laser, 0.07 * j, height(laser, j));
      if (take_out && laser == 1) {
        m.take_out_spikes(1, 0, 1e-4, 0.0, 5.0);
        m.take_out_spikes(0, 1, 1e-4, 0.0, 5.0);
      }
    }
  }
  return m;
}

double road(double x) { return 0.002 * std::sin(2.0 * M_PI * x / 1.5); }

void expect_same_map(const PreviewMap& a, const PreviewMap& b, double tol) {
  int compared = 0;
  for (double x = 0.0; x < 4.0; x += kCell) {
    double ha, hb;
    const bool va = a.height_at(x, &ha), vb = b.height_at(x, &hb);
    ASSERT_EQ(va, vb) << "at " << x;
    if (!va) continue;
    EXPECT_NEAR(ha, hb, tol) << "at " << x;
    ++compared;
  }
  EXPECT_GT(compared, 300);
}

TEST(PreviewMap, ASpikeOfEitherLaserIsTakenOutAsIfNotSeen) {
  for (int spiked : {0, 1}) {
    auto with = [spiked](int laser, int j) { return road(0.07 * j) + (laser == spiked && j == 20 ? 0.03 : 0.0); };
    // Without the spike: the spiked laser's line simply joins samples 19 and 21.
    auto without = [](int, int j) { return road(0.07 * j); };
    const PreviewMap a = drive(with, 60, true);
    PreviewMap b(kCell, kSpan, 2);
    for (int i = 0; i < 60; ++i)
      for (int laser : {0, 1}) {
        const int j = laser == 0 ? i : i - 4;
        if (j < 0 || (laser == spiked && j == 20)) continue;
        b.add(laser, 0.07 * j, without(laser, j));
      }
    expect_same_map(a, b, 1e-12);
  }
}

TEST(PreviewMap, AFeatureBothLasersSeeStays) {
  // A step up one sample wide (a stone) that both lasers see: it stays, however sharp.
  auto stone = [](int, int j) { return road(0.07 * j) + (j == 20 ? 0.03 : 0.0); };
  expect_same_map(drive(stone, 60, true), drive(stone, 60, false), 0.0);
}

}  // namespace
}  // namespace roadprofile
