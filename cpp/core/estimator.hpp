// The estimator core: a streaming, allocation-free (after construction) road-profile estimator.
// Feed every sample as it comes (any order across sensors; each sensor's own samples in time
// order); get a ProfilePoint per laser sample and a preview on demand. No I/O, no LCM: the process,
// the calibration tool and the Python module all run this same code.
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
  // Modes paper and complementary: always fills *out (valid = false when the point cannot be
  // estimated). Mode kalman: the point comes later, from next_point (deferred_output()).
  InputResult add_laser(const LaserSample& s, ProfilePoint* out);
  // Mode kalman: the road points that are ready, oldest first (every laser sample gives one).
  bool next_point(ProfilePoint* out) { return kalman_ && kalman_->next_point(out); }
  bool deferred_output() const { return kalman_ != nullptr; }
  // Mode kalman: the input has stopped or gone quiet; points that wait for other channels'
  // messages are made with what there is (then come from next_point).
  void flush() { if (kalman_) kalman_->flush(); }
  // The input has ended: flush(), and mode kalman offline smooths what is left.
  void finish() { if (kalman_) kalman_->finish(); }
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
  void flush_pending_imu();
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

  bool have_pending_imu_ = false;
  ImuSample pending_imu_;
  CornerResampler corners_;
  // The newest inertial step, when it had to go without corners (a laser or GPS sample, or the
  // next IMU sample, needed it before the corner sample of its instant came): what it takes to
  // step again with them once that sample comes (retake_with_corners).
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
