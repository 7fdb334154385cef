// Body heave and pitch estimators, one per mode. Each takes one inertial sample at a time.
#pragma once

#include "core/model/half_car_model.hpp"  // kGravityMps2

#include "core/braking_gain.hpp"
#include "core/params.hpp"
#include "core/pitch_filters.hpp"
#include "core/suspension_model.hpp"
#include "core/signal_filters.hpp"

namespace roadprofile {

// One fused inertial sample at the CG.
struct InertialInput {
  double dt_s = 0.0;
  double accel_x_mps2 = 0.0;   // specific force along body x (IMU)
  double accel_z_mps2 = 0.0;   // specific force along body z (IMU and corners fused)
  double accel_z_imu_mps2 = 0.0;  // the IMU's alone (mode paper uses only this)
  double pitch_rate_radps = 0.0;
  double speed_mps = 0.0;
  double long_accel_mps2 = 0.0;   // longitudinal acceleration estimate (bias removed)
  // Road under the wheels from the preview map (complementary mode), and whether it is known
  // (the last value is held over missing cells once it is).
  double road_front_m = 0.0, road_rear_m = 0.0;
  bool road_front_known = false, road_rear_known = false;
};

struct BodyMotion {
  double heave_m = 0.0;
  double pitch_rad = 0.0;          // for the profile (lever arm, beam angle)
  double low_freq_pitch_rad = 0.0;  // the estimate that is right at low frequencies: for
                                    // projecting gravity out of the vertical accelerometer and
                                    // for calibrating the beam angle (a constant)
  double speed_pitch_rad = 0.0;     // the pitch that projects gravity out of the x accelerometer
                                    // for the speed filter (see ComplementaryBodyMotion)
  double grade_speed_pitch_rad = 0.0;  // the same, following a slow grade (grade_model.hpp)
};

// The paper: z = Int(Int(f_z - g)), phi = Int(q), Int(s) = 1 / (s + beta), beta = 2 pi f (eq. 7).
class PaperBodyMotion {
 public:
  explicit PaperBodyMotion(const EstimatorParams& p);
  BodyMotion step(const InertialInput& in);

 private:
  LeakyIntegrator vel_, pos_, pitch_;
  double a_prev_ = 0.0, v_prev_ = 0.0, q_prev_ = 0.0;
  bool started_ = false;
};

// Default mode: complementary filters around the suspension model.
// Model: SuspensionModel driven by the road under the wheels (the lasers' own profile, its slow
// level removed so the road -> body -> road loop has no gain at DC), plus its response to the
// braking moment times a gain learnt from the gyro (braking_gain.hpp).
// Pitch: complementary filters (pitch_filters.hpp) with high frequencies from the gyro and low
// frequencies from the model (which holds a steady pitch under steady braking): a third-order one
// for the profile (the model's error at the pitch mode hardly leaks in) and a PI one, right at low
// frequencies, to project gravity and braking out of the vertical accelerometer. A second PI one
// projects gravity out of the x accelerometer for the speed filter, with only the braking part of
// the model as its reference. Why: the speed filter integrates g times the pitch error over its
// ~5 s memory, so only the pitch's slow error matters there, and at low frequencies the road
// model's pitch holds nothing but errors (its road has its level removed, so a true slow pitch
// of the road cannot be in it), e.g. 1-2 mrad for seconds after a bump, or while the gyro bias
// is being learnt: 0.015 m/s^2 into the speed, 5 cm over 10 m at 10 km/h. Nor can the braking
// reference know a grade: once the gyro bias is learnt, the speed's pitch (and the profile's)
// follows the gyro wherever the reference is more than a few mrad off (RobustReference).
// Heave: z = z_m + HPDI(a_z - a_m): the model's heave plus the double-integrated, third-order
// high-passed part of the measured vertical acceleration a_z = cos(theta) f_z - sin(theta) f_x - g
// that the model did not predict (a_m: the model's heave acceleration). The high-pass corner is
// scheduled on speed, f_c = v / wavelength, clamped, so that it cuts the same road wavelengths at
// every speed; its phase error acts only on the model's error, not on the body motion.
class ComplementaryBodyMotion {
 public:
  ComplementaryBodyMotion(const EstimatorParams& p, const VehicleParams& v, double nominal_dt_s);
  BodyMotion step(const InertialInput& in);
  // After an inertial gap: the body moved unseen, so its states (the model's, the pitch, the
  // heave integrators) start again, but the sensors' offsets (gyro bias, the accelerometers'
  // level) are what they were: kept, and not re-learnt from the moving body's first samples
  // (a fast re-learn mistakes body motion for bias, and the heave integrator turns that into a
  // slow transient of tens of centimetres).
  void restart_after_gap();
  double gyro_bias_radps() const { return projection_pitch_.bias_radps(); }
  double model_heave_m() const { return with_braking(model_.heave_m(), brake_model_.heave_m()); }
  double model_pitch_rad() const { return with_braking(model_.pitch_rad(), brake_model_.pitch_rad()); }
  double braking_gain() const { return braking_gain_.gain(); }
  double heave_corner_hz() const { return heave_.corner_radps() / (2 * M_PI); }
  // The start-up warm-up (not a warm restart after a gap, whose offsets are known) has not yet
  // decayed: kWarmupReportTimeConstants time constants of the heave's and the pitch bias's.
  bool warming_up() const;

 private:
  // The model's response: to the road, plus the braking gain times its response to braking.
  double with_braking(double road_part, double unit_brake_part) const {
    return road_part + braking_gain_.gain() * unit_brake_part;
  }

  EstimatorParams p_;
  SuspensionModel model_;        // driven by the road under the wheels
  SuspensionModel brake_model_;  // driven by the braking moment at gain 1 (braking_gain.hpp)
  BrakingGainEstimator braking_gain_;
  double road_level_m_ = 0.0, road_level_rear_m_ = 0.0, road_front_prev_ = 0.0, road_rear_prev_ = 0.0;
  bool have_level_front_ = false, have_level_rear_ = false;
  HighPassDoubleIntegrator heave_;
  ThirdOrderPitchFilter profile_pitch_;
  PiPitchFilter projection_pitch_;
  PiPitchFilter speed_pitch_;
  PiPitchFilter grade_speed_pitch_;
  double q_prev_ = 0.0;
  double elapsed_s_ = 0.0;
  bool started_ = false;
  bool offsets_known_ = false;  // warm restart: only the states warm up
};

// Start-up: a filter with a 0.02 Hz corner would take a minute to forget that it started from one
// noisy sample (as the accelerometer bias) and an unknown gyro bias. So the corners start at
// kWarmupHeaveCornerHz and kWarmupPitchRateRadps and relax to their configured values.
// The heave's two parts relax at different rates. The tracker of the vertical accelerometer's
// offset (the high-pass's mean) averages, and an average needs time: it relaxes with
// kWarmupOffsetTimeConstantS. The double integrators' corner, and with it the road-level
// high-pass on the model's input (kRoadLevelCornerRatio times it), relaxes with the shorter
// kWarmupTimeConstantS. Why: while the road-level corner is fast it also removes the road's
// body-mode waves (1-1.5 Hz) from the model's input, so the model misses the body's response and
// the heave takes it from the fast-cornered integrators, with their phase error; one slow time
// constant for both leaves that error in the first seconds of a rough road. Both parts fast
// instead put the offset's start-up error (an average of few samples) into the heave, where a
// bump early in the drive shows it as a height error.
constexpr double kWarmupTimeConstantS = 0.3;
constexpr double kWarmupOffsetTimeConstantS = 0.9;
// The gyro bias takes longer to learn than the accelerometers' start level: its own warm-up.
constexpr double kWarmupPitchTimeConstantS = 2.0;
constexpr double kWarmupHeaveCornerHz = 1.0;
constexpr double kWarmupPitchRateRadps = 2.0;
// warming_up() holds for this many of the offset tracker's warm-up time constants (its corner
// within 1 % of its nominal distance from the start value): 4.5 s.
constexpr double kWarmupReportTimeConstants = 5.0;
// The speed's and the profile's pitch filters are robust to a grade (RobustReference) from
// kGradeTrustAfterS after the start (5 pitch warm-up time constants: the gyro bias is learnt).
// Why these values: on a flat road the reference and the gyro agree to 1-2 mrad; a 1 % grade is
// 10 mrad. A gyro bias drifts about 2e-5 rad/s per root second (YRS3 class), so 1e-5 rad/s^2
// leaves it ten times the room it needs and a hill almost none. A hill takes seconds to tens of
// seconds to drive over: after 60 s of distrust the reference is trusted again (for 30 s: ten
// time constants of the filters' 1/3 rad/s).
constexpr RobustReference kGradeRobustness{0.005, 1e-5, 60.0, 30.0, 0.005};
// The speed's filter learns its bias only within 1.5 mrad of its reference (the flat road's
// agreement), so that a slow grade is not learnt as bias: the filter then leaves its reference
// for grade rates down to k1 x trust = 2.3 mrad/s instead of 3.6 (the PI filter's pull peaks at
// about 0.46 rate / w while its bias follows a ramp). The profile's filter keeps the plain band:
// its heights do not depend on the speed's pitch.
constexpr RobustReference kSpeedGradeRobustness{0.005, 1e-5, 60.0, 30.0, 0.0015};
constexpr double kGradeTrustAfterS = 5.0 * kWarmupPitchTimeConstantS;
// The grade model's speed pitch (grade_model.hpp): after the warm-up its reference's corner is a
// tenth of the flat-road one (0.03 rad/s, a time constant of 33 s: a hill's grade is followed by
// the gyro), its bias moves only at the gyro's drift rate (bias band 0: a grade's rate is not
// learnt as bias), and it never returns to the plain filter (a 30 s pull to level in the middle
// of a long hill left a step of its grade in the pitch).
constexpr double kGradePitchRateRadps = 0.03;
constexpr RobustReference kGradeModelRobustness{0.005, 1e-5, 1e12, 30.0, 0.0};
// Corner of the road-level high-pass on the model's road input, relative to the heave corner.
constexpr double kRoadLevelCornerRatio = 3.0;

}  // namespace roadprofile
