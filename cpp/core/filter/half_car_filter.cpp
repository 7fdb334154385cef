#include "core/filter/half_car_filter.hpp"

#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace roadprofile {

namespace {
constexpr double g = kGravityMps2;
}  // namespace

HalfCarFilter::HalfCarFilter(const SystemConfig& c) : c_(c), model_(c.vehicle) {
  const VehicleParams& v = c.vehicle;
  const SensorParams& sp = c.sensors;
  const EstimatorParams& e = c.estimator;
  for (int mode = 0; mode < 4; ++mode) {
    const bool front = (mode & 1) == 0, rear = (mode & 2) == 0;
    const HalfCarModel::StateMatrix a = model_.A(front, rear);
    const HalfCarModel::InputMatrix b = model_.B(front, rear);
    Mat& A = A_[mode];
    InputMatrix& B = B_[mode];
    A.setZero();
    B.setZero();
    A.block<8, 8>(0, 0) = a;
    B.block<8, 4>(0, 0) = b.block<8, 4>(0, 0);
    B.block<8, 1>(0, 5) = b.col(HalfCarModel::kConstant);
    B.block<8, 1>(0, 6) = b.col(HalfCarModel::kPitchMoment);  // M_k, in N m
    // The pitch moment of the longitudinal acceleration: M_x = -M h a_x, a_x = f_x - b_x + g theta.
    const Eigen::Matrix<double, 8, 1> bm = b.col(HalfCarModel::kPitchMoment) * (-v.body_mass_kg * v.cg_height_m);
    B.block<8, 1>(0, 4) += bm;
    A.block<8, 1>(0, kBx) -= bm;
    A.block<8, 1>(0, kTheta) += bm * g;
    B(kV, 4) = 1.0;
    A(kV, kBx) = -1.0;
    A(kV, kTheta) = g;
    A(kS, kV) = 1.0;
  }

  // Continuous process noise: the x accelerometer's noise drives the speed and the pitch moment;
  // the model's unexplained accelerations; the offsets' random walks.
  const double na = sp.accel_noise_density_mps2_per_rthz;
  const Eigen::Matrix<double, N, 1> gx = B_[0].col(4);
  Qc_ = gx * gx.transpose() * na * na;
  const double nm = e.model_accel_noise_mps2_per_rthz;
  const double radius_of_gyration_m = std::sqrt(v.pitch_inertia_kgm2 / v.body_mass_kg);
  Qc_(kDz, kDz) += nm * nm;
  Qc_(kDtheta, kDtheta) += nm * nm / (radius_of_gyration_m * radius_of_gyration_m);
  Qc_(kDzf, kDzf) += nm * nm;
  Qc_(kDzr, kDzr) += nm * nm;
  const double da = sp.accel_bias_drift_mps2_per_rts, dg = sp.gyro_bias_drift_radps_per_rts;
  Qc_(kBx, kBx) = da * da;  // the datasheet instability: the pitch is in the model, not in this offset
  Qc_(kBg, kBg) = dg * dg;
  Qc_(kBz, kBz) = da * da;
  for (int i : {kBcf, kBcr, kBwf, kBwr}) Qc_(i, i) = da * da / 2.0;  // pair means

  // Measurement noise per sample: a one-sided density N sampled at fs has variance N^2 fs / 2.
  const double fs = sp.rate_hz;
  r_accel_ = na * na * fs / 2.0;
  r_accel_pair_ = r_accel_ / 2.0;
  r_gyro_ = sp.gyro_noise_density_radps_per_rthz * sp.gyro_noise_density_radps_per_rthz * fs / 2.0;
  r_speed_ = e.gps_speed_sigma_mps * e.gps_speed_sigma_mps;
  r_standstill_ = na * na / sp.speed_rate_hz;

  nominal_dt_s_ = 1.0 / fs;
  // The offsets from kMoving on have no dynamics: what propagate_covariance relies on.
  for (int mode = 0; mode < 4; ++mode)
    if (A_[mode].rightCols<N - kMoving>().cwiseAbs().maxCoeff() != 0.0 ||
        A_[mode].bottomRows<N - kMoving>().cwiseAbs().maxCoeff() != 0.0)
      throw std::logic_error("HalfCarFilter: an offset state without dynamics has them");
  for (int mode = 0; mode < 4; ++mode) {
    discretise(nominal_dt_s_, mode, &nominal_[mode]);
    discretise(nominal_dt_s_ / kSubsteps, mode, &nominal_sub_[mode]);
  }
  reset();
}

void HalfCarFilter::discretise(double dt, int mode, Discrete* d) const {
  const Mat& A = A_[mode];
  // Inputs linear over the step, u = u0 + w t: exp([A B 0; 0 0 I; 0 0 0] dt) holds phi, gamma0
  // (multiplying u0) and gamma1 (multiplying w = (u1 - u0) / dt).
  constexpr int M = N + 2 * kInputs;
  Eigen::Matrix<double, M, M> aug = Eigen::Matrix<double, M, M>::Zero();
  aug.block<N, N>(0, 0) = A * dt;
  aug.block<N, kInputs>(0, N) = B_[mode] * dt;
  aug.block<kInputs, kInputs>(N, N + kInputs) = Eigen::Matrix<double, kInputs, kInputs>::Identity() * dt;
  const Eigen::Matrix<double, M, M> e = aug.exp();
  d->phi = e.block<N, N>(0, 0);
  d->gamma0 = e.block<N, kInputs>(0, N);
  d->gamma1 = e.block<N, kInputs>(0, N + kInputs) / dt;
  // Van Loan: exp([-A Qc; 0 A^T] dt) = [. phi^-1 Q; 0 phi^T].
  Eigen::Matrix<double, 2 * N, 2 * N> vl = Eigen::Matrix<double, 2 * N, 2 * N>::Zero();
  vl.block<N, N>(0, 0) = -A * dt;
  vl.block<N, N>(0, N) = Qc_ * dt;
  vl.block<N, N>(N, N) = A.transpose() * dt;
  const Eigen::Matrix<double, 2 * N, 2 * N> ev = vl.exp();
  const Mat phi_t = ev.block<N, N>(N, N);
  d->q = phi_t.transpose() * ev.block<N, N>(0, N);
  d->q = 0.5 * (d->q + d->q.transpose());
}

void HalfCarFilter::reset() {
  const SensorParams& sp = c_.sensors;
  const EstimatorParams& e = c_.estimator;
  x_.setZero();
  x_(kBx) = e.accel_x_offset_mps2;
  P_.setZero();
  restart_body(0.0);
  // The speed is unknown until the first GPS sample; the distance counts from here.
  P_(kV, kV) = 30.0 * 30.0;
  P_(kBx, kBx) = x_offset_prior_var();
  P_(kBg, kBg) = sp.gyro_bias_sigma_radps * sp.gyro_bias_sigma_radps;
  const double ba = sp.accel_bias_sigma_mps2 * sp.accel_bias_sigma_mps2;
  P_(kBz, kBz) = ba;
  for (int i : {kBcf, kBcr, kBwf, kBwr}) P_(i, i) = ba / 2.0;
  // The pitch moment's relative error: how well the CG height is known (the mass the suspension
  // carries is known better).
  const double k_sigma = c_.vehicle.cg_height_sigma_m / c_.vehicle.cg_height_m;
  P_(kKm, kKm) = k_sigma * k_sigma;
  moment_inhibited_ = true;  // until a step has seen a firm acceleration
}

void HalfCarFilter::restart_body(double unseen_s) {
  // The body at static equilibrium on the road under its wheels, which is where the road's
  // heights are counted from: a millimetre of heave, a milliradian of pitch, a little motion.
  for (int i = 0; i < 8; ++i) {
    x_(i) = 0.0;
    for (int j = 0; j < N; ++j) P_(i, j) = P_(j, i) = 0.0;
  }
  P_(kZ, kZ) = P_(kZf, kZf) = P_(kZr, kZr) = 0.001 * 0.001;
  P_(kTheta, kTheta) = 0.001 * 0.001;
  P_(kDz, kDz) = P_(kDzf, kDzf) = P_(kDzr, kDzr) = 0.01 * 0.01;
  P_(kDtheta, kDtheta) = 0.01 * 0.01;
  // Unseen time: the speed may have changed by up to 3 m/s^2 over it.
  P_(kV, kV) += std::pow(3.0 * unseen_s, 2);
}

void HalfCarFilter::reset_speed(double speed_mps) {
  x_(kV) = speed_mps;
  for (int i : {kV, kBx}) {
    P_.row(i).setZero();
    P_.col(i).setZero();
  }
  P_(kV, kV) = r_speed_;
  P_(kBx, kBx) = x_offset_prior_var();
}

double HalfCarFilter::x_offset_prior_var() const {
  // The narrow prior widened by the chance of an IMU mounted off in pitch.
  const EstimatorParams& e = c_.estimator;
  return e.accel_bias_sigma_mps2 * e.accel_bias_sigma_mps2 +
         e.accel_bias_outlier_probability * e.accel_bias_outlier_sigma_mps2 * e.accel_bias_outlier_sigma_mps2;
}

Eigen::Matrix<double, HalfCarFilter::kInputs, 1> HalfCarFilter::input_vector(const Input& u, double m) const {
  Eigen::Matrix<double, kInputs, 1> v;
  v << u.road_front_m, u.road_front_rate_mps, u.road_rear_m, u.road_rear_rate_mps, u.accel_x_mps2, 1.0,
      m * x_(kKm);
  return v;
}

double HalfCarFilter::moment_per_k(const Input& u) const {
  // -M h a_x, a_x = f_x - b_x + g theta (row kV of the model, the same in every contact mode).
  const double ax = A_[0].row(kV).dot(x_) + u.accel_x_mps2;
  return -c_.vehicle.body_mass_kg * c_.vehicle.cg_height_m * ax;
}

HalfCarFilter::Row HalfCarFilter::acceleration_jacobian(int row, const Input& u) const {
  Row r = A_[mode_].row(row);
  if (!moment_inhibited_) r(kKm) += B_[mode_](row, 6) * moment_per_k(u);
  return r;
}

void HalfCarFilter::inhibit_moment(bool inhibit) {
  // Held, k keeps its estimate and its variance, uncorrelated with the rest: its column is left
  // out of the step and of the measurements, so nothing moves it and it moves nothing.
  moment_inhibited_ = inhibit;
  if (!inhibit) return;
  const double var = P_(kKm, kKm);
  P_.row(kKm).setZero();
  P_.col(kKm).setZero();
  P_(kKm, kKm) = var;
}

void HalfCarFilter::with_moment_column(const Discrete& d, double m0, double m1, Mat* phi) const {
  *phi = d.phi;
  if (moment_inhibited_) return;
  phi->col(kKm) = d.gamma0.col(6) * m0 + d.gamma1.col(6) * (m1 - m0);
  (*phi)(kKm, kKm) = 1.0;
}

int HalfCarFilter::contact_mode(const Vec& x, const Input& u) const {
  // In contact while the tyre pushes on the road: static load plus the tyre's spring and damper.
  const double kt = c_.vehicle.tyre_stiffness_npm, ct = c_.vehicle.tyre_damping_nspm;
  const double df = u.road_front_m - x(kZf), ddf = u.road_front_rate_mps - x(kDzf);
  const double dr = u.road_rear_m - x(kZr), ddr = u.road_rear_rate_mps - x(kDzr);
  const double wf = model_.front_static_load_n(), wr = model_.rear_static_load_n();
  const bool front = wf + kt * df > 0.0 && wf + kt * df + ct * ddf > 0.0;
  const bool rear = wr + kt * dr > 0.0 && wr + kt * dr + ct * ddr > 0.0;
  return (front ? 0 : 1) + (rear ? 0 : 2);
}

const HalfCarFilter::Discrete& HalfCarFilter::discrete(double dt, int mode, int substeps) {
  if (substeps == 1 && std::abs(dt - nominal_dt_s_) < 1e-7) return nominal_[mode];
  if (substeps == kSubsteps && std::abs(dt - nominal_dt_s_) < 1e-7) return nominal_sub_[mode];
  Cache& c = other_[mode][substeps == 1 ? 0 : 1];
  if (std::abs(dt - c.dt_s) > 1e-7) {
    discretise(dt / substeps, mode, &c.d);
    c.dt_s = dt;
  }
  return c.d;
}

void HalfCarFilter::predict(double dt, const Input& u0, const Input& u1) {
  const double m0 = moment_per_k(u0), m1 = moment_per_k(u1);
  const Eigen::Matrix<double, kInputs, 1> v0 = input_vector(u0, m0), v1 = input_vector(u1, m1);
  inhibit_moment(std::abs(m1) < kMinLearningAccelMps2 * c_.vehicle.body_mass_kg * c_.vehicle.cg_height_m);
  const Vec x0 = x_;
  Mat phi;
  mode_ = contact_mode(x0, u0);
  const Discrete* d = &discrete(dt, mode_, 1);
  x_ = d->phi * x0 + d->gamma0 * v0 + d->gamma1 * (v1 - v0);
  const InputMatrix* road_gamma = &d->gamma0;
  if (contact_mode(x_, u1) == mode_) {
    with_moment_column(*d, m0, m1, &phi);
    propagate_covariance(phi, d->q);
    transition_ = phi.topLeftCorner<kMoving, kMoving>();
  } else {
    // A tyre leaves or meets the road within the step: sub-steps, each in its own mode (the
    // plant's discretisation, coarser).
    x_ = x0;
    const Eigen::Matrix<double, kInputs, 1> w = (v1 - v0) / kSubsteps;
    transition_.setIdentity();
    for (int k = 0; k < kSubsteps; ++k) {
      const Eigen::Matrix<double, kInputs, 1> a = v0 + w * k;
      Input uk = u0;
      uk.road_front_m = a(0); uk.road_front_rate_mps = a(1); uk.road_rear_m = a(2); uk.road_rear_rate_mps = a(3);
      mode_ = contact_mode(x_, uk);
      const Discrete& ds = discrete(dt, mode_, kSubsteps);
      x_ = ds.phi * x_ + ds.gamma0 * a + ds.gamma1 * w;
      const double mk = m0 + (m1 - m0) * k / kSubsteps, mw = (m1 - m0) / kSubsteps;
      with_moment_column(ds, mk, mk + mw, &phi);
      propagate_covariance(phi, ds.q);
      transition_ = phi.topLeftCorner<kMoving, kMoving>() * transition_;
    }
    mode_ = contact_mode(x_, u1);
  }
  // The road under the wheels is the lasers' measurement, with their noise: its error over the
  // step moves the state by gamma's road columns.
  if (u1.road_sigma_m[0] > 0.0 || u1.road_sigma_m[1] > 0.0) {
    // Only the states with dynamics are moved by it.
    Eigen::Matrix<double, kMoving, 4> G;
    for (int k = 0; k < 4; ++k)
      G.col(k) = road_gamma->col(k).head<kMoving>() * ((k % 2 == 0) ? u1.road_sigma_m[k / 2] : u1.road_rate_sigma_mps[k / 2]);
    P_.topLeftCorner<kMoving, kMoving>().noalias() += G.lazyProduct(G.transpose());
  }
}

void HalfCarFilter::propagate_covariance(const Mat& phi, const Mat& q) {
  // P = phi P phi' + q, where only the first kMoving states move: the offsets after them have no
  // dynamics (phi is the identity on them and has no coupling to them).
  constexpr int M = kMoving, R = N - kMoving;
  const Eigen::Matrix<double, M, M> f = phi.topLeftCorner<M, M>();
  Eigen::Matrix<double, M, M> fp;
  // Coefficient-based products: at these small fixed sizes faster than the blocked kernel.
  fp.noalias() = f.lazyProduct(P_.topLeftCorner<M, M>());
  P_.topLeftCorner<M, M>().noalias() = fp.lazyProduct(f.transpose());
  Eigen::Matrix<double, M, R> cross;
  cross.noalias() = f.lazyProduct(P_.topRightCorner<M, R>());
  P_.topRightCorner<M, R>() = cross;
  P_.bottomLeftCorner<R, M>() = cross.transpose();
  P_ += q;
  symmetric();  // (f P) f' rounds its two triangles differently
}

double HalfCarFilter::acceleration(int row, const Input& u) const {
  return A_[mode_].row(row).dot(x_) + B_[mode_].row(row).dot(input_vector(u, moment_per_k(u)));
}


bool HalfCarFilter::scalar_update(const Row& H, double innovation, double variance) {
  // P is kept whole: at this size the plain products vectorise, where the self-adjoint kernels
  // do not.
  // Most rows touch a few states (the gyro's two): only their columns of P are summed.
  Eigen::Matrix<double, N, 1> PHt = Eigen::Matrix<double, N, 1>::Zero();
  for (int j = 0; j < N; ++j)
    if (H(j) != 0.0) PHt.noalias() += P_.col(j) * H(j);
  const double S = H.dot(PHt) + variance;
  if (innov_index_ < 7) {
    innov_[innov_index_] = innovation;
    innov_sigma_[innov_index_] = std::sqrt(std::max(0.0, S));
    ++innov_index_;
  }
  if (!(S > 0.0) || !std::isfinite(innovation)) return false;
  if (innovation * innovation > gate_sigma_ * gate_sigma_ * S) return false;  // an outlier
  const Eigen::Matrix<double, N, 1> K = PHt / S;
  x_.noalias() += K * innovation;
  const Row Kt = PHt.transpose() / S;
  P_.noalias() -= PHt * Kt;  // column by column; symmetric() evens out the rounding
  return true;
}

void HalfCarFilter::symmetric() { P_.triangularView<Eigen::StrictlyUpper>() = P_.transpose(); }

HalfCarFilter::Used HalfCarFilter::update_inertial(const Input& u, const Inertial& m) {
  Used used;
  innov_index_ = 0;
  innov_.fill(0.0);
  innov_sigma_.fill(0.0);
  auto take = [&used](bool ok) { ok ? ++used.used : ++used.rejected; };
  // Gyro.
  {
    Row H = Row::Zero();
    H(kDtheta) = 1.0;
    H(kBg) = 1.0;
    take(scalar_update(H, m.gyro_pitch_radps - x_(kDtheta) - x_(kBg), r_gyro_));
  }
  // The specific force along body z at the CG (without offset), and its Jacobian.
  auto specific_force_z = [&](Row* H) {
    const double th = x_(kTheta), ct = std::cos(th), st = std::sin(th);
    const double ax = acceleration(kV, u), zdd = acceleration(kDz, u);
    *H = st * A_[mode_].row(kV) + ct * A_[mode_].row(kDz);
    (*H)(kTheta) += ax * ct - (g + zdd) * st;
    return ax * st + (g + zdd) * ct;
  };
  {
    Row H;
    const double h = specific_force_z(&H) + x_(kBz);
    H(kBz) += 1.0;
    take(scalar_update(H, m.accel_z_mps2 - h, r_accel_));
  }
  if (m.have_corners) {
    const double lf = c_.vehicle.cg_to_front_axle_m, lr = c_.vehicle.cg_to_rear_axle_m();
    struct Corner { double reading; int bias; double lever; int accel_row; };
    // Body sensors above the axles: f_z - l_f ddtheta (front), f_z + l_r ddtheta (rear).
    const Corner body[2] = {{m.body_front_mps2, kBcf, -lf, kDtheta}, {m.body_rear_mps2, kBcr, lr, kDtheta}};
    for (const Corner& k : body) {
      Row H;
      const double h = specific_force_z(&H) + k.lever * acceleration(k.accel_row, u) + x_(k.bias);
      H += k.lever * acceleration_jacobian(k.accel_row, u);
      H(k.bias) += 1.0;
      take(scalar_update(H, k.reading - h, r_accel_pair_));
    }
    // Wheel sensors: the unsprung masses' vertical specific force, and what the road the map
    // cannot resolve does to them through the tyre.
    const Corner wheel[2] = {{m.wheel_front_mps2, kBwf, 1.0, kDzf}, {m.wheel_rear_mps2, kBwr, 1.0, kDzr}};
    const double kt = c_.vehicle.tyre_stiffness_npm, ct = c_.vehicle.tyre_damping_nspm;
    auto tyre_n2 = [&](int w) {
      return std::pow(kt * u.unmapped_road_sigma_m[w], 2) + std::pow(ct * u.unmapped_road_rate_sigma_mps[w], 2);
    };
    const double unmapped[2] = {tyre_n2(0) / std::pow(c_.vehicle.front_unsprung_mass_kg, 2),
                                tyre_n2(1) / std::pow(c_.vehicle.rear_unsprung_mass_kg, 2)};
    int wi = 0;
    for (const Corner& k : wheel) {
      const double r_unmapped = unmapped[wi++];
      Row H = acceleration_jacobian(k.accel_row, u);
      H(k.bias) += 1.0;
      const double h = acceleration(k.accel_row, u) + g + x_(k.bias);
      take(scalar_update(H, k.reading - h, r_accel_pair_ + r_unmapped));
    }
  }
  symmetric();
  return used;
}

bool HalfCarFilter::update_speed(double speed_mps, double dt, const Input& u) {
  // v(t + dt) = v + a_x dt.
  innov_index_ = 7;
  Row H = Row::Zero();
  H(kV) = 1.0;
  H += dt * A_[mode_].row(kV);
  const double predicted = x_(kV) + dt * acceleration(kV, u);
  const bool ok = scalar_update(H, speed_mps - predicted, r_speed_);
  symmetric();
  return ok;
}

bool HalfCarFilter::update_standstill() {
  innov_index_ = 7;
  Row H = Row::Zero();
  H(kV) = 1.0;
  const bool ok = scalar_update(H, -x_(kV), r_standstill_);
  symmetric();
  return ok;
}

void HalfCarFilter::footprint_sensitivity(const LaserMount& m, double d, double* dh_dtheta, double* dx_dtheta) const {
  // road_point_exact's geometry: the footprint's height and its place ahead of the front axle,
  // differentiated in the pitch (the heave moves the height one for one).
  const double th = x_(kTheta), c = std::cos(th), sn = std::sin(th), beam = m.beam_angle_rad - th;
  *dh_dtheta = -m.ahead_of_cg_m * c - m.above_cg_m * sn - d * std::sin(beam);
  *dx_dtheta = -m.ahead_of_cg_m * sn + m.above_cg_m * c - d * std::cos(beam);
}

double HalfCarFilter::road_height_variance(const LaserMount& m, double d) const {
  double dh, dx;
  footprint_sensitivity(m, d, &dh, &dx);
  return P_(kZ, kZ) + 2.0 * dh * P_(kZ, kTheta) + dh * dh * P_(kTheta, kTheta);
}

bool HalfCarFilter::update_road(const LaserMount& m, double d, double map_m, double map_slope, double variance) {
  innov_index_ = 7;
  const double th = x_(kTheta);
  const RoadPoint p = road_point_exact(m, c_.vehicle.cg_height_m, c_.vehicle.cg_to_front_axle_m, d, x_(kZ), th);
  double dh_dtheta, dx_dtheta;
  footprint_sensitivity(m, d, &dh_dtheta, &dx_dtheta);
  (void)p.footprint_ahead_of_axle_m;
  Row H = Row::Zero();  // of (laser's height - map's height at the footprint)
  H(kZ) = 1.0;
  H(kTheta) = dh_dtheta - map_slope * dx_dtheta;
  (void)map_slope;  // the distance through the slope: not modelled (see docs/kalman.md)
  const bool ok = scalar_update(H, map_m - p.height_m, variance);
  symmetric();
  return ok;
}

}  // namespace roadprofile
