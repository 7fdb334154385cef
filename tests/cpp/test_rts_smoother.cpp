// The offline smoother (core/filter/rts_smoother.hpp) against the closed form: on a linear
// Gaussian model the Rauch-Tung-Striebel smoother is the batch least-squares solution over the
// whole interval (the mean) and the inverse of its information matrix (the covariance).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "core/filter/rts_smoother.hpp"

namespace roadprofile {
namespace {

using F = HalfCarFilter;
constexpr int N = F::N, M = F::kMoving;

TEST(RtsSmoother, IsTheBatchLeastSquaresSolutionOfALinearModel) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  constexpr int T = 40, Y = 6;
  // A transition of the smoother's shape: dynamics on the first M states, the identity on the
  // offsets; Q, P0 and R positive definite; y = H x + noise.
  F::MovingMat f = F::MovingMat::Identity();
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < M; ++j) f(i, j) += 0.05 * n01(rng);
  F::Mat phi = F::Mat::Identity();
  phi.topLeftCorner<M, M>() = f;
  F::Mat a = F::Mat::Zero();
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) a(i, j) = 0.1 * n01(rng);
  const F::Mat Q = a * a.transpose() * 0.1 + F::Mat::Identity() * 1e-3;
  const F::Mat P0 = a * a.transpose() + F::Mat::Identity();
  Eigen::Matrix<double, Y, N> H;
  for (int i = 0; i < Y; ++i)
    for (int j = 0; j < N; ++j) H(i, j) = n01(rng);
  const Eigen::Matrix<double, Y, Y> R = Eigen::Matrix<double, Y, Y>::Identity() * 0.04;
  F::Vec m0;
  for (int i = 0; i < N; ++i) m0(i) = n01(rng);

  // A trajectory of the model and its measurements.
  std::vector<Eigen::Matrix<double, Y, 1>> y(T);
  F::Vec x = m0;
  for (int k = 0; k < T; ++k) {
    if (k > 0) {
      F::Vec w;
      for (int i = 0; i < N; ++i) w(i) = n01(rng);
      x = phi * x + Q.llt().matrixL() * w;
    }
    for (int i = 0; i < Y; ++i) y[k](i) = H.row(i).dot(x) + 0.2 * n01(rng);
  }

  // The forward Kalman filter, each step handed to the smoother.
  RtsSmoother sm(T);
  F::Vec xp = m0;
  F::Mat Pp = P0;
  for (int k = 0; k < T; ++k) {
    if (k > 0) {
      const RtsSmoother::Step& prev = sm[static_cast<size_t>(k - 1)];
      xp = phi * prev.x_post;
      Pp = phi * prev.P_post * phi.transpose() + Q;
    }
    RtsSmoother::Step& s = sm.push();
    s.utime = k;
    s.chain_start = k == 0;
    s.x_prior = xp;
    s.P_prior = Pp;
    s.transition = f;
    const Eigen::Matrix<double, Y, Y> S = H * Pp * H.transpose() + R;
    const Eigen::Matrix<double, N, Y> K = Pp * H.transpose() * S.inverse();
    s.x_post = xp + K * (y[k] - H * xp);
    s.P_post = (F::Mat::Identity() - K * H) * Pp;
    s.P_post = 0.5 * (s.P_post + s.P_post.transpose());
  }
  sm.smooth();

  // The batch solution: the information matrix of the prior, the dynamics and the measurements
  // over all T states at once.
  const int D = N * T;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(D, D);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(D);
  const F::Mat P0i = P0.inverse(), Qi = Q.inverse();
  const Eigen::Matrix<double, Y, Y> Ri = R.inverse();
  J.block<N, N>(0, 0) += P0i;
  b.segment<N>(0) += P0i * m0;
  for (int k = 0; k < T; ++k) {
    J.block<N, N>(N * k, N * k) += H.transpose() * Ri * H;
    b.segment<N>(N * k) += H.transpose() * Ri * y[k];
    if (k + 1 < T) {
      J.block<N, N>(N * k, N * k) += phi.transpose() * Qi * phi;
      J.block<N, N>(N * k, N * (k + 1)) -= phi.transpose() * Qi;
      J.block<N, N>(N * (k + 1), N * k) -= Qi * phi;
      J.block<N, N>(N * (k + 1), N * (k + 1)) += Qi;
    }
  }
  const Eigen::VectorXd xb = J.ldlt().solve(b);
  const Eigen::MatrixXd cov = J.inverse();

  double worst_mean = 0.0, worst_var = 0.0, moved = 0.0;
  for (int k = 0; k < T; ++k) {
    const RtsSmoother::Step& s = sm[static_cast<size_t>(k)];
    worst_mean = std::max(worst_mean, (s.xs - xb.segment<N>(N * k)).cwiseAbs().maxCoeff());
    moved = std::max(moved, (s.xs - s.x_post).cwiseAbs().maxCoeff());
    worst_var = std::max(worst_var, std::abs(s.heave_var - cov(N * k + F::kZ, N * k + F::kZ)) / cov(N * k + F::kZ, N * k + F::kZ));
    worst_var = std::max(worst_var, std::abs(s.speed_var - cov(N * k + F::kV, N * k + F::kV)) / cov(N * k + F::kV, N * k + F::kV));
  }
  // To rounding (the batch system has 680 unknowns and a condition number near 1e6).
  EXPECT_LT(worst_mean, 1e-7 * (1.0 + xb.cwiseAbs().maxCoeff()));
  EXPECT_LT(worst_var, 1e-7);
  // And the smoother did something: the filtered states are not the batch solution.
  EXPECT_GT(moved, 1e-3);
  // The newest step has no later data: smoothed and filtered are the same.
  EXPECT_EQ(sm[T - 1].xs, sm[T - 1].x_post);
}

TEST(RtsSmoother, ARestartStartsTheChainAgain) {
  // Across a chain start the later data says nothing of the steps before it.
  RtsSmoother sm(3);
  for (int k = 0; k < 3; ++k) {
    RtsSmoother::Step& s = sm.push();
    s.utime = k;
    s.chain_start = k != 1;
    s.x_prior = s.x_post = F::Vec::Constant(k);
    s.P_prior = s.P_post = F::Mat::Identity();
    s.transition = F::MovingMat::Identity();
  }
  sm.smooth();
  EXPECT_EQ(sm[1].xs, sm[1].x_post);  // step 2 starts a new chain
  EXPECT_EQ(sm[2].xs, sm[2].x_post);
}

}  // namespace
}  // namespace roadprofile
