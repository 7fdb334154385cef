// Mode kalman: one Kalman filter (filter/half_car_filter.hpp) fused on a delayed horizon.
//
// Every input goes into its channel's buffer; the filter steps at the IMU's instants, each step
// once the corner accelerometers and the lasers have covered its instant (a channel silent for
// the reorder window is not waited for, and the step goes without it). A laser sample becomes a road point as soon as the
// filter has stepped past its instant, from the state interpolated to it; the road map it writes
// drives the model when the wheels get there. A GPS sample is fused at its own instant however
// late it comes within the history: the filter goes back to the step of its instant, fuses it and
// steps forward again through the stored inputs. So nothing valid is lost to arrival order, and a
// laser waits only for the inertial data of its own instant. The preview is the newest state
// carried to the newest input's instant (the output predictor).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/beam_geometry.hpp"
#include "core/body_history.hpp"
#include "core/filter/half_car_filter.hpp"
#include "core/filter/rts_smoother.hpp"
#include "core/fusion/ring_buffer.hpp"
#include "core/params.hpp"
#include "core/preview_map.hpp"
#include "core/samples.hpp"

namespace roadprofile {

enum class InputResult;
struct Preview;

class KalmanEstimator {
 public:
  explicit KalmanEstimator(const SystemConfig& config);

  InputResult add_imu(const ImuSample& s);
  InputResult add_corner_accel(const CornerAccelSample& s);
  InputResult add_speed(const SpeedSample& s);
  InputResult add_laser(const LaserSample& s);
  // The road points that are ready, oldest first.
  bool next_point(ProfilePoint* out);
  // The input has gone quiet: process what waits for other channels.
  void flush();
  // The input has ended (the end of a log): flush(), and offline smooth what is left.
  void finish();
  // Offline (--offline): every road point from the Rauch-Tung-Striebel smoother of the same
  // filter (filter/rts_smoother.hpp), smoothed with at least lag_s of later data (all of it in
  // a drive shorter than twice that). The points come lag_s to 2 lag_s late. Memory: about
  // 2.4 MB per lag second. Call before the first input.
  void smooth_offline(double lag_s);
  void fill_preview(Preview* p) const;
  // This laser's samples are not measurements: each gets its point (the body's state at its
  // instant, offline the smoothed one) but fuses nothing and maps no road. For calibrating its
  // geometry against the others' road. Call before the first input.
  void observe_only(int laser);

  int32_t fault_flags(int64_t now_utime) const;
  int64_t newest_utime() const { return newest_utime_; }
  double gyro_bias_radps() const { return filter_.x()(HalfCarFilter::kBg); }
  double accel_x_offset_mps2() const { return filter_.x()(HalfCarFilter::kBx); }
  bool speed_known() const { return have_speed_; }
  bool body_state_at(int64_t utime, BodyState* out) const;
  const HalfCarFilter& filter() const { return filter_; }

 private:
  struct Step {
    int64_t utime = 0;
    double dt_s = 0.0;
    HalfCarFilter::Input u0, u;  // the inputs at the previous step's instant and at this one
    HalfCarFilter::Inertial m;
    bool have_speed = false;
    double speed_mps = 0.0, speed_dt_s = 0.0;
    bool standing = false;  // between two GPS samples that read standing: zero velocity
    // Lasers fused at this step (update_road), for a replay.
    struct Road { int laser; double distance_m, map_m, slope, variance; };
    std::array<Road, 4> roads;
    int num_roads = 0;
    HalfCarFilter::Vec x;
    HalfCarFilter::Mat P;
    double output_distance_m = 0.0;  // the front axle's published distance
    // For the offline smoother: the prediction this step started from, and its transition.
    bool chain_start = false;
    HalfCarFilter::Vec x_prior;
    HalfCarFilter::Mat P_prior;
    HalfCarFilter::MovingMat transition;
  };
  // A road point waiting for the smoother: the causal point, and what it is computed from.
  struct Pending {
    ProfilePoint point;
    int64_t t = 0;          // the laser's instant on the inertial clock
    double range_m = 0.0;   // its reading
    bool smoothable = false;
  };
  void record_prior(Step* st) const;
  void retire(const Step& st);
  void drop_history();
  void release_smoothed(bool all);
  bool smoothed_state_at(int64_t t, HalfCarFilter::Vec* x, double* speed_var) const;
  void advance();
  void step(const ImuSample& imu, const CornerAccelSample* corner);
  bool corners_at(int64_t utime, CornerAccelSample* out) const;
  // The history's newest step at or before utime (history_.size() when there is none).
  size_t step_at_or_before(int64_t utime) const;
  // Fuses a GPS sample at its instant; false when the history does not reach it.
  bool fuse_speed(const SpeedSample& s);
  void emit_lasers();
  void fuse_road(const LaserSample& s);
  void learn_roughness(double x_m, double height_m);
  bool lasers_cover(int64_t utime) const;
  void fuse_lasers_at(int64_t utime);
  void emit(const LaserSample& s, bool inertial_missing);
  void point_from_state(const LaserMount& m, double range_m, const HalfCarFilter::Vec& x, double axle_distance_m,
                        double speed_var, ProfilePoint* p) const;
  // The filter's state at an instant, linear between its steps, and the published distance.
  struct StateAt {
    HalfCarFilter::Vec x;
    double speed_var = 0.0;
    double output_distance_m = 0.0;
    int64_t newest_step_utime = 0;  // the newest step it is taken from
  };
  bool state_at(int64_t utime, StateAt* out) const;
  // The published distance of step k (see the .cpp).
  void advance_output_distance(size_t k);
  int64_t output_published_utime_ = INT64_MIN;  // the newest step a point has its distance from
  // The map's height, slope and join error (between laser samples) at x_m.
  bool map_shape(double x_m, double speed_mps, double* height_m, double* slope, double* join_m) const;
  // The road under both wheels and the x accelerometer at an instant, the front axle at s_m.
  HalfCarFilter::Input input_at(double s_m, double speed_mps, double accel_x_mps2);
  // The road between two laser samples at this speed (at least a map cell).
  double sample_spacing_m(double speed_mps) const;
  // The map's own error: the variance of the front laser's road height from the filter's heave
  // and pitch now, which are as uncertain as those it mapped with a moment ago (or less).
  double map_own_variance() const;
  void restart(int64_t utime);
  bool monotonic(int64_t utime, int64_t* last, int* backwards_run);
  bool valid_state(double speed_var, double speed_mps) const;

  SystemConfig config_;
  HalfCarFilter filter_;
  std::vector<LaserMount> mounts_;
  std::vector<uint8_t> remeasures_;  // per laser: its footprint is behind another laser's
  std::vector<uint8_t> observe_only_;  // per laser: observe_only()
  int front_laser_ = 0;                 // the laser whose footprint is the front-most
  int64_t period_us_, window_us_, timeout_us_;
  RingBuffer<ImuSample> imu_;
  RingBuffer<CornerAccelSample> corners_;
  RingBuffer<SpeedSample> speeds_;
  std::vector<RingBuffer<LaserSample>> lasers_;
  RingBuffer<ProfilePoint> out_;
  std::unique_ptr<RtsSmoother> smoother_;  // offline only
  std::unique_ptr<RingBuffer<Pending>> pending_;
  RingBuffer<Step> history_;
  PreviewMap map_;
  // Per wheel (front, rear): the last road the map gave under it, from which the road it has not
  // mapped yet goes on. After a start or restart, the road under the wheel at that instant: the
  // heights' reference.
  struct KnownRoad { double x_m = 0.0, h_m = 0.0; bool have = false, mapped = false; };
  std::array<KnownRoad, 2> known_road_{};
  // The road is forgotten: the map and each wheel's last known road (a start, a restart of the
  // body, whose heave is the new reference).
  void forget_road();
  double unmapped_search_m_ = 0.0;  // how far ahead of a wheel the map may begin
  double front_range_m_ = 0.0;      // the front laser's range on a level road at rest
  HalfCarFilter::Input last_input_;
  // The road's roughness (m^2 of height step variance per metre of road), learnt by the lasers.
  double roughness_m2pm_ = 0.0, rough_last_x_m_ = 0.0, rough_last_h_m_ = 0.0;
  // Its last steps (the same per-metre squares), and their median: a roughness that one spike
  // does not move.
  std::array<double, 32> rough_steps_{};
  size_t rough_step_count_ = 0;
  double typical_roughness_m2pm_ = 0.0;
  bool rough_have_last_ = false;
  bool rough_have_slope_ = false;
  double rough_last_slope_ = 0.0, rough_last_d_m_ = 0.0;

  int64_t last_imu_utime_ = INT64_MIN, last_corner_utime_ = INT64_MIN, last_speed_utime_ = INT64_MIN;
  std::vector<int64_t> last_laser_utime_;
  int imu_backwards_ = 0, corner_backwards_ = 0, speed_backwards_ = 0;
  std::vector<int> laser_backwards_;
  int64_t last_step_utime_ = INT64_MIN;
  int64_t last_corner_used_utime_ = INT64_MIN;
  int64_t last_laser_ok_utime_ = INT64_MIN;
  int64_t last_gps_utime_ = INT64_MIN;
  int64_t last_speed_fused_utime_ = INT64_MIN;  // the last GPS sample the filter took
  static constexpr int64_t kSpeedResetUs = 1'000'000;
  bool last_gps_standing_ = false;  // the newest GPS sample read the car standing
  int64_t newest_utime_ = INT64_MIN;
  int64_t clock_reset_utime_ = INT64_MIN;
  int64_t gap_utime_ = INT64_MIN;
  bool have_speed_ = false;
  bool flushing_ = false;
};

}  // namespace roadprofile
