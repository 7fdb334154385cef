// The estimator core: a streaming, allocation-free (after construction) road-profile estimator.
// Feed every sample as it comes (any order across sensors; each sensor's own samples in time
// order); get a ProfilePoint per laser sample and a preview on demand. No I/O, no LCM: the process,
// the calibration tool and the Python module all run this same code.
//
// Modes paper and complementary fuse on a delayed horizon too (mode kalman's is its own): an IMU
// sample waits for the corner sample of its instant, a laser or GPS sample for the body state of
// its instant, each while what it waits for may still come (its channel delivered within the
// reorder window and not yet past that instant) and for at most the reorder window. So a laser
// sample that comes before the inertial data of its instant is not lost, and every mode's points
// come from next_point.
//
// Per laser sample (utime t, distance d):
//   body state at t  <- interpolated from the inertial-rate history (heave, pitch, distance)
//   road point       <- road_point_exact (default) or road_point_paper (mode paper)
//   distance_m       = front-axle distance s(t) + footprint ahead of the front axle
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/beam_geometry.hpp"
#include "core/body_history.hpp"
#include "core/body_motion.hpp"
#include "core/corner_resampler.hpp"
#include "core/fusion/ring_buffer.hpp"
#include "core/grade_model.hpp"
#include "core/kalman_estimator.hpp"
#include "core/params.hpp"
#include "core/preview_map.hpp"
#include "core/samples.hpp"
#include "core/speed_mixture.hpp"
#include "core/speed_smoother.hpp"

namespace roadprofile {

// What became of one input sample (the process counts these per channel).
enum class InputResult {
  kAccepted,
  kInvalid,    // flagged invalid by the sensor, non-finite, or out of range
  kRejected,   // time going backwards or a duplicate
  kLate,       // older than what the estimator can still use
};

// Fault bits of estimator_status_t.fault_flags.
namespace faults {
constexpr int32_t kNoImu = 1 << 0;
constexpr int32_t kNoSpeed = 1 << 1;
constexpr int32_t kNoLaser = 1 << 2;
constexpr int32_t kNoCornerAccel = 1 << 3;   // degraded: IMU-only heave
constexpr int32_t kInertialGap = 1 << 4;     // filters restarted after a gap, settling
constexpr int32_t kClockReset = 1 << 5;      // time went backwards for good: restarted
constexpr int32_t kStopped = 1 << 6;
// The body filters' start-up warm-up: their corners are still relaxing to the configured values
// (body_motion.hpp). Outputs are valid, but not yet at their steady accuracy.
constexpr int32_t kWarmingUp = 1 << 7;
}  // namespace faults

struct Preview {
  int64_t utime = 0;
  double front_axle_distance_m = 0.0;
  double speed_mps = 0.0;
  double spacing_m = 0.01;
  std::vector<double> height_m;  // preallocated, size fixed by the config
  std::vector<uint8_t> valid;
};

// The body's vertical specific force at the CG from the corner sensors' pair means: the pitch
// acceleration cancels in (l_r f_front + l_f f_rear) / wheelbase.
double corner_cg_accel_z_mps2(const VehicleParams& v, const CornerAccelSample& corner);

class Estimator {
 public:
  explicit Estimator(const SystemConfig& config);

  // The IMU's readings in its own axes; sensors.imu_pitch_deg turns them into the body's.
  InputResult add_imu(const ImuSample& s);
  InputResult add_corner_accel(const CornerAccelSample& s);
  InputResult add_speed(const SpeedSample& s);
  // Its point comes from next_point, at once or when the inertial data of its instant are in
  // (valid = false when the point cannot be estimated). Every sample of a configured laser with a
  // sane clock gets one, a late or invalid one too; a rejected one (its clock going back, a
  // duplicate) none.
  InputResult add_laser(const LaserSample& s);
  // The road points that are ready, oldest first, each laser's in its own order.
  bool next_point(ProfilePoint* out);
  // The input has stopped or gone quiet: what waits for other channels' messages is processed
  // with what there is (its points then come from next_point).
  void flush();
  // The input has ended: flush(), and mode kalman offline smooths what is left.
  void finish();
  // Mode kalman offline: the road points from the filter's RTS smoother, each smoothed with at
  // least lag_s of later data (KalmanEstimator::smooth_offline). Before the first input.
  void smooth_offline(double lag_s) { if (kalman_) kalman_->smooth_offline(lag_s); }
  // Mode kalman: this laser's samples only get the body's state at their instant (calibration).
  void observe_only(int laser) { if (kalman_) kalman_->observe_only(laser); }

  // Offline (two passes over a log): the first records what the speed filter sees into
  // `recorder`; the second reports positions (profile points, preview) from the smoothed
  // `track`. Everything else (body motion, the road map under the wheels, validity) keeps the
  // causal filter, so heights are exactly the default mode's. Both pointers must outlive the
  // estimator; nullptr turns either off.
  void record_travel(SpeedSmoother* recorder) { recorder_ = recorder; }
  void use_travel(const TravelTrack* track) { track_ = track; track_segment_ = 0; track_cursor_ = 0; }
  // Calibration: profile points on the pitch that is right at low frequencies (the PI filter's,
  // body_motion.hpp) instead of the third-order filter's. The beam angle it solves is a constant,
  // so the pitch it is solved against must hold its level; both lasers' views use the same one.
  void use_low_freq_pitch_for_profile(bool on) { low_freq_pitch_profile_ = on; }

  // The preview at the newest body state. Returns a reference to an internal, preallocated buffer.
  const Preview& preview();

  int32_t fault_flags(int64_t now_utime) const;
  int64_t newest_utime() const { return kalman_ ? kalman_->newest_utime() : newest_utime_; }
  const SystemConfig& config() const { return config_; }
  const std::vector<LaserMount>& mounts() const { return mounts_; }
  // Body state at utime (for tools and tests); false outside the history.
  bool body_state_at(int64_t utime, BodyState* out) const;
  double gyro_bias_radps() const { return kalman_ ? kalman_->gyro_bias_radps() : complementary_.gyro_bias_radps(); }
  // The x accelerometer's offset the speed filter has learnt; false while it knows nothing yet.
  bool accel_x_offset_mps2(double* out) const;
  const KalmanEstimator* kalman() const { return kalman_.get(); }
  // Internals for tools and tests (complementary mode).
  const ComplementaryBodyMotion& complementary_motion() const { return complementary_; }
  const SpeedMixture& speed_estimator() const { return speed_; }

 private:
  void process_inertial(const ImuSample& imu, const CornerAccelSample* corner);
  // The fused vertical specific force at the CG from the IMU's and the corners' (eq. in the ctor).
  double fused_accel_z_mps2(double imu_accel_z_mps2, const CornerAccelSample& corner) const;
  void retake_with_corners(const CornerAccelSample& corner);
  // Processes, in order, what waits and can go (all of it when `all`).
  void release(bool all);
  // The body of add_laser once the sample's inertial data are in: its point into *out.
  void make_point(const LaserSample& s, ProfilePoint* out);
  void take_speed(const SpeedSample& s);
  // Whether a channel last delivered within the reorder window of the newest input, and whether
  // an input has waited that long.
  bool live(int64_t last_utime) const { return last_utime != INT64_MIN && newest_utime_ - last_utime < window_us_; }
  bool waited_out(int64_t utime) const { return newest_utime_ - utime >= window_us_; }
  // Whether the body state of instant t may still come: an IMU sample waits, or the IMU delivers
  // and has not reached t.
  bool body_state_may_come(int64_t t) const;
  void restart(int64_t utime);
  bool monotonic(int64_t utime, int64_t* last, int* backwards_run);

  SystemConfig config_;
  std::unique_ptr<KalmanEstimator> kalman_;
  bool paper_;
  // The IMU's mounting pitch (sensors.imu_pitch_deg) as a rotation of its accelerations.
  double imu_cos_ = 1.0, imu_sin_ = 0.0;
  int64_t period_us_;
  std::vector<LaserMount> mounts_;
  double corner_weight_;  // weight of the corners' CG estimate against the IMU's (equal sensors)
  SpeedMixture speed_;
  GradeModelSelector grade_model_;  // complementary mode: the distance on a slow grade
  PaperBodyMotion paper_motion_;
  ComplementaryBodyMotion complementary_;
  BodyHistory history_;
  PreviewMap map_;
  Preview preview_;

  int64_t window_us_;  // estimator.reorder_window_s
  int64_t laser_offset_us_;  // the lasers' clock against the IMU's (sensors.laser_time_offset_s, a calibration result)
  // What waits (the delayed horizon): IMU samples for their corners, laser and GPS samples for
  // the body state of their instant; and the points made, until next_point hands them on.
  RingBuffer<ImuSample> imu_wait_;
  RingBuffer<LaserSample> laser_wait_;
  // A GPS sample also goes after the IMU samples that came before it (their instant is
  // `after_utime`): the speed filters take it at the same place of the inertial stream whenever
  // the corner samples come.
  struct WaitingSpeed { SpeedSample s; int64_t after_utime; };
  RingBuffer<WaitingSpeed> speed_wait_;
  RingBuffer<ProfilePoint> ready_;
  CornerResampler corners_;
  // The newest inertial step, when it had to go without corners (their sample for its instant
  // was lost, or did not come within the reorder window): what it takes to step again with them
  // if that sample comes before the next step (retake_with_corners).
  struct ProvisionalStep {
    bool active = false;
    InertialInput in;
    BodyState state;
  } provisional_;
  ComplementaryBodyMotion before_provisional_;  // the body filter's state before that step
  int64_t last_imu_utime_ = INT64_MIN, last_corner_utime_ = INT64_MIN, last_speed_utime_ = INT64_MIN;
  std::vector<int64_t> last_laser_utime_;
  int imu_backwards_ = 0, corner_backwards_ = 0, speed_backwards_ = 0;
  std::vector<int> laser_backwards_;
  int64_t last_inertial_utime_ = INT64_MIN;
  int64_t settle_until_utime_ = INT64_MIN;
  int64_t last_corner_used_utime_ = INT64_MIN;
  int64_t last_laser_ok_utime_ = INT64_MIN;
  int64_t last_gps_utime_ = INT64_MIN;
  int64_t newest_utime_ = INT64_MIN;
  int64_t clock_reset_utime_ = INT64_MIN;
  double speed_pitch_rad_ = 0.0;  // the previous step's pitch for the x accelerometer (speed)
  double grade_speed_pitch_rad_ = 0.0;  // the same for the grade model
  bool low_freq_pitch_profile_ = false;
  double road_front_m_ = 0.0, road_rear_m_ = 0.0;
  bool road_front_known_ = false, road_rear_known_ = false;
  SpeedSmoother* recorder_ = nullptr;
  const TravelTrack* track_ = nullptr;
  size_t track_segment_ = 0, track_cursor_ = 0;
};

}  // namespace roadprofile
