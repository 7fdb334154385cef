// One Kalman filter for the whole car: the half-car model (core/model) with the longitudinal
// motion and the sensors' offsets in the same state.
//
// State (18): the half-car's [z, theta, z_wf, z_wr, dz, dtheta, dz_wf, dz_wr], the speed v and
// the distance s of the front axle along the path, the x accelerometer's offset b_x, the relative
// error k of the pitch moment of a longitudinal acceleration (the car's CG height and load are
// never the config's), the pitch gyro's bias b_g, the IMU z accelerometer's offset b_z and the
// offsets of the corner accelerometers' front and rear pair means (body b_cf, b_cr; wheel b_wf,
// b_wr).
//
// Process: the half-car driven by the road under each wheel (from the road map the lasers made)
// and by the pitch moment of the longitudinal acceleration, which comes from the x accelerometer
// as in a strapdown navigator:
//   a_x = f_x - b_x + g theta   (f_x = a_x cos(theta) - (g + ddz) sin(theta), small angles)
//   dv/dt = a_x,  ds/dt = v,  M_x = -M h_cg a_x (1 + k),  offsets: random walks, k constant.
// So the x accelerometer sees the pitch through gravity, and the GPS speed, which measures the
// integral of a_x, makes the pitch absolute at low frequencies.
// Measurements (each with its own model, noise from the sensor's datasheet figures):
//   gyro           q = dtheta + b_g
//   IMU z (CG)     f_z = a_x sin(theta) + (g + ddz) cos(theta) + b_z
//   corner bodies  f_z - l_f ddtheta + b_cf,   f_z + l_r ddtheta + b_cr   (pair means)
//   corner wheels  ddz_wf + g + b_wf,          ddz_wr + g + b_wr
//   GPS speed      v
// where the accelerations ddz, ddtheta, ddz_w are the model's (A x + B u). Linear but for the
// IMU's gravity and a_x terms, linearised about the estimate (an extended Kalman filter), and
// for the tyres: a tyre cannot pull the road, so over a bump a wheel flies. Each step takes the
// contact mode of each tyre from the predicted tyre force (the model's four modes, as the
// plant's), and its measurements the same mode's accelerations.
// Fixed-size matrices: no allocation.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "core/beam_geometry.hpp"
#include "core/model/half_car_model.hpp"
#include "core/params.hpp"

namespace roadprofile {

class HalfCarFilter {
 public:
  static constexpr int N = 18;
  static constexpr int kInputs = 7;
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  using Row = Eigen::Matrix<double, 1, N>;
  enum State { kZ = 0, kTheta, kZf, kZr, kDz, kDtheta, kDzf, kDzr, kV, kS, kBx, kKm, kBg, kBz, kBcf, kBcr, kBwf, kBwr };
  static constexpr int kMoving = kBg;  // the states with dynamics; the offsets after them hold
  using MovingMat = Eigen::Matrix<double, kMoving, kMoving>;

  // What drives the model at one instant; over a step it goes linearly from the inputs at its
  // start to those at its end (a first-order hold, as the plant integrates it).
  struct Input {
    double road_front_m = 0.0, road_front_rate_mps = 0.0;
    double road_rear_m = 0.0, road_rear_rate_mps = 0.0;
    // 1-sigma error of the road heights under the wheels (front, rear) and of their rates.
    double road_sigma_m[2] = {0.0, 0.0};
    double road_rate_sigma_mps[2] = {0.0, 0.0};
    double accel_x_mps2 = 0.0;      // x accelerometer (specific force along body x)
    // The road the map cannot resolve (between laser samples), 1 sigma: it moves the wheels in
    // ways the model cannot predict, and so adds to their accelerometers' noise.
    double unmapped_road_sigma_m[2] = {0.0, 0.0}, unmapped_road_rate_sigma_mps[2] = {0.0, 0.0};
  };
  // The inertial readings of one instant.
  struct Inertial {
    double gyro_pitch_radps = 0.0;
    double accel_z_mps2 = 0.0;      // IMU at the CG
    bool have_corners = false;
    double body_front_mps2 = 0.0, body_rear_mps2 = 0.0;    // pair means
    double wheel_front_mps2 = 0.0, wheel_rear_mps2 = 0.0;
  };
  // Which measurements of an instant were used (the others failed their innovation gate).
  struct Used {
    int used = 0, rejected = 0;
  };

  HalfCarFilter(const SystemConfig& config);

  // Starts over: the body at rest at static equilibrium within the initial covariance; the speed
  // unknown. The offsets take their priors from the config.
  void reset();
  // The body's state is lost (an inertial gap): its states restart from their initial
  // covariance; speed, distance and the sensors' offsets are kept, the speed less certain.
  void restart_body(double unseen_s);
  // The GPS has been an outlier for too long to be the receiver's fault: the speed is the GPS
  // sample's (its variance the receiver's, uncorrelated with the rest), and the x offset, which
  // carried the speed away, is unknown again (its prior).
  void reset_speed(double speed_mps);

  void predict(double dt_s, const Input& u0, const Input& u1);
  Used update_inertial(const Input& u, const Inertial& m);
  // A GPS speed sample for the state's instant plus dt_s (within a step), u that step's input.
  bool update_speed(double speed_mps, double dt_s, const Input& u);
  // A car standing still: its speed is zero, to what the x accelerometer's noise lets a speed
  // wander over one GPS period (the GPS tells that it stands).
  bool update_standstill();
  // A laser that sees road another laser mapped a moment before (its footprint on the map at
  // height map_m, slope map_slope): the road has not moved, so the map minus what this laser
  // sees is zero, up to variance. It measures the heave and the pitch against the heave and
  // pitch of that moment (the lasers' baseline), and the distance on a sloped road.
  bool update_road(const LaserMount& mount, double distance_m, double map_m, double map_slope, double variance);

  // The variance of the road height a laser at range_m reads, from the heave's and the pitch's.
  double road_height_variance(const LaserMount& mount, double range_m) const;

  const Vec& x() const { return x_; }
  const Mat& P() const { return P_; }
  void set(const Vec& x, const Mat& P) { x_ = x; P_ = P; }
  double sigma(int i) const { return std::sqrt(std::max(0.0, P_(i, i))); }
  // The model's accelerations for the current state and input: rows kDz..kDzr of A x + B u.
  double acceleration(int row, const Input& u) const;
  int contact() const { return mode_; }
  // How many predicted sigmas an innovation may be before the measurement is an outlier.
  double gate_sigma() const { return gate_sigma_; }
  // The last predict's state transition on the states with dynamics (the identity on the
  // offsets), its sub-steps' product when it had them: what a smoother needs of the step.
  const MovingMat& transition() const { return transition_; }
  // The last inertial update's innovations and their predicted 1-sigma (gyro, IMU z, corner
  // bodies front/rear, corner wheels front/rear), for diagnostics.
  const std::array<double, 7>& innovations() const { return innov_; }
  const std::array<double, 7>& innovation_sigmas() const { return innov_sigma_; }  // 0: both tyres on the road; +1 front, +2 rear airborne

 private:
  bool scalar_update(const Row& H, double innovation, double variance);
  double x_offset_prior_var() const;
  void footprint_sensitivity(const LaserMount& m, double range_m, double* dh_dtheta, double* dx_dtheta) const;
  void symmetric();
  // The model's inputs for u at the current state, moment_per_k(u) given.
  Eigen::Matrix<double, kInputs, 1> input_vector(const Input& u, double moment_per_k) const;
  int contact_mode(const Vec& x, const Input& u) const;

  SystemConfig c_;
  HalfCarModel model_;
  using InputMatrix = Eigen::Matrix<double, N, kInputs>;
  // Continuous-time model per contact mode (index: 1 front airborne + 2 rear airborne).
  std::array<Mat, 4> A_;
  std::array<InputMatrix, 4> B_;       // inputs [w_f, dw_f, w_r, dw_r, f_x, 1, M_k]
  // M_k = -M h a_x k: the pitch moment the config's car does not have. Its Jacobian in k is the
  // model's response to -M h a_x (N m): linear in the state but for this product.
  double moment_per_k(const Input& u) const;
  // k is learnt only while the car brakes or accelerates at least this firmly. At a steady speed
  // its Jacobian, -M h a_x, is the x offset's and the pitch's small errors, not a load transfer:
  // k would take up what they leave (as PX4's EKF2 inhibits an accelerometer bias whose axis is
  // not excited).
  static constexpr double kMinLearningAccelMps2 = 1.0;
  void inhibit_moment(bool inhibit);
  bool moment_inhibited_ = false;
  // Row `row` of the model's accelerations' Jacobian, with its k column.
  Row acceleration_jacobian(int row, const Input& u) const;
  Mat Qc_;                             // continuous process noise (sensors, model)
  int mode_ = 0;                       // the contact mode of the last step
  // Discretisation at the nominal step per mode, and the last other step asked for.
  double nominal_dt_s_;
  struct Discrete { Mat phi, q; InputMatrix gamma0, gamma1; };
  // A step's transition with its k column: the state's response to the step's -M h a_x.
  void with_moment_column(const Discrete& d, double m0, double m1, Mat* phi) const;
  static constexpr int kSubsteps = 10;  // when a tyre's contact changes within a step
  std::array<Discrete, 4> nominal_, nominal_sub_;
  struct Cache { double dt_s = -1.0; Discrete d; };
  std::array<std::array<Cache, 2>, 4> other_;  // other step lengths, whole and sub-steps
  void discretise(double dt_s, int mode, Discrete* d) const;
  void propagate_covariance(const Mat& phi, const Mat& q);
  const Discrete& discrete(double dt_s, int mode, int substeps);
  double r_accel_, r_accel_pair_, r_gyro_, r_speed_;
  double gate_sigma_ = 5.0;
  std::array<double, 7> innov_{}, innov_sigma_{};
  int innov_index_ = 0;
  double r_standstill_ = 0.0;
  MovingMat transition_ = MovingMat::Identity();
  Vec x_;
  Mat P_;
};

}  // namespace roadprofile
