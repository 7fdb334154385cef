// Online estimate of how strongly the body pitches under braking (and accelerating), relative to
// the suspension model's prediction.
//
// Why: the model's braking moment M h_cg a_x and its pitch stiffness set the steady pitch under
// braking, which the pitch filters take as their low-frequency reference. A 10 % error in that
// product (a CG height off by 5 cm, the unsprung masses' share of the load transfer, anti-dive
// geometry) left 1.7 mm RMS in the profile while braking at 3 m/s^2 (the plant with its CG 10 %
// higher than the config's; 0.3 mm with this fit). The gyro measures every pitch
// change exactly, so the gain is observable at each change of longitudinal acceleration.
//
// Model: pitch = pitch_road + g * pitch_brake, where pitch_brake is the model's response to the
// braking moment at gain 1. In pitch rates, through the same first-order high-pass H (it removes
// the gyro's bias exactly, so the fit needs no bias estimate): H(q_gyro) - H(q_road) =
// g H(q_brake) + e. g is the least-squares fit over the drive, from the prior g = 1 with the weight
// of a small braking event, clamped to [kMinGain, kMaxGain]. Only changes of the longitudinal
// acceleration inform it (q_brake is zero under steady braking); the road's pitching is noise to it.
#pragma once

namespace roadprofile {

class BrakingGainEstimator {
 public:
  static constexpr double kMinGain = 0.5, kMaxGain = 2.0;
  // Corner of the high-pass (rad/s): below the braking onset's pitch-rate pulse (0.3-1 s long).
  static constexpr double kHighpassRadps = 0.5;
  // The prior's weight: a pitch rate of 5 mrad/s for 1 s (the onset of 3 m/s^2 braking is about
  // twenty times that).
  static constexpr double kPriorWeightRad2PerS = 2.5e-5;
  // Only samples where the braking model pitches faster than this inform the fit: the
  // longitudinal acceleration's noise would otherwise fit the road's pitching.
  static constexpr double kMinBrakeRateRadps = 0.002;

  // After a gap: the signals start again, what was learnt of the gain is kept.
  void restart_signals() { gyro_ = road_ = brake_ = HighPass(); }
  // gyro_rate: the measured pitch rate; road_rate and unit_brake_rate: the model's pitch rates in
  // response to the road and to the braking moment at gain 1. Returns the gain.
  double step(double gyro_rate_radps, double road_rate_radps, double unit_brake_rate_radps, double dt_s);
  double gain() const { return gain_; }

 private:
  struct HighPass {
    double mean = 0.0;
    bool started = false;
    double step(double x, double k) {
      if (!started) { mean = x; started = true; }
      mean += (x - mean) * k;
      return x - mean;
    }
  };
  HighPass gyro_, road_, brake_;
  double sxx_ = 0.0, sxy_ = 0.0, gain_ = 1.0;
};

}  // namespace roadprofile
