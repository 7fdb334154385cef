#include "core/filter/rts_smoother.hpp"

#include <Eigen/Cholesky>

namespace roadprofile {

void RtsSmoother::smooth() {
  using F = HalfCarFilter;
  constexpr int N = F::N, M = F::kMoving;
  if (buffer_.empty()) return;
  Step* next = &buffer_[buffer_.size() - 1];
  next->xs = next->x_post;
  Mat Ps = next->P_post;
  next->heave_var = Ps(F::kZ, F::kZ);
  next->speed_var = Ps(F::kV, F::kV);
  for (size_t k = buffer_.size() - 1; k-- > 0;) {
    Step& s = buffer_[k];
    bool ok = !next->chain_start;
    if (ok) {
      // C' = P(k+1|k)^-1 F P(k|k), where F is the transition on the states with dynamics and
      // the identity on the offsets.
      Mat FP = s.P_post;
      FP.topRows<M>() = next->transition * s.P_post.topRows<M>();
      // Scaled to unit diagonal first: the variances span some twenty orders of magnitude
      // (the distance's square metres, the gyro offset's (rad/s)^2).
      const Vec d = next->P_prior.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
      const Eigen::LDLT<Mat> ldlt(d.asDiagonal() * next->P_prior * d.asDiagonal());
      ok = ldlt.info() == Eigen::Success;
      if (ok) {
        const Mat Ct = d.asDiagonal() * ldlt.solve(d.asDiagonal() * FP);
        const Mat C = Ct.transpose();
        s.xs = s.x_post + C * (next->xs - next->x_prior);
        Mat P = s.P_post + C * (Ps - next->P_prior) * Ct;
        Ps = 0.5 * (P + P.transpose());
        ok = s.xs.allFinite() && Ps.allFinite();
      }
    }
    if (!ok) {
      // A restart between the two steps (or a prior that is not positive definite): the chain
      // starts again from this step's filtered state.
      s.xs = s.x_post;
      Ps = s.P_post;
    }
    s.heave_var = Ps(F::kZ, F::kZ);
    s.speed_var = std::max(0.0, Ps(F::kV, F::kV));
    next = &s;
  }
  (void)N;
}

}  // namespace roadprofile
