#pragma once
/// \file
/// OfflineSmoother<S>: orientation of a whole recording (not causal), for recorded
/// sessions. Same frames as RobustEskf (body -> global, z up, heading arbitrary).
///
/// What the whole recording gives that a streaming filter lacks (docs/robust-eskf.md,
/// "Offline smoother"):
///  1. The online filter (RobustEskf, same parameters) runs forward and, on the
///     time-reversed recording (gyro negated), backward: two offset trajectories with
///     their variances. The backward pass knows the offset at the *start* of each
///     motion from the rest after it; the forward pass knows it at the end.
///  2. Per sample the two offsets are fused by inverse variance; rest = rest in either
///     pass; the gyro scale/misalignment is the mean of the two passes' final estimates
///     (each learnt over the whole recording).
///  3. One strapdown with the fused offset and scale into frame I; accelerometer in I.
///  4. The gravity reference in I by a zero-phase smoother: RobustEskf's second-order
///     section (same delay and damping, same rest/motion gains) run forward, then
///     backward over its output. No lag, so the slow drift of I left by the remaining
///     gyro errors passes without the online filter's delay error, and the linear
///     acceleration is rejected twice.
/// Unusable samples (orientation_batch.hpp) are skipped by every pass: their rows are
/// NaN, the strapdown steps over them.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/orientation/orientation_batch.hpp"
#include "imujoint/orientation/robust_eskf.hpp"

namespace imujoint {

/// Parameters of OfflineSmoother: those of the online filter it runs in both
/// directions and whose reference it reuses (no constant of its own).
template <class Scalar>
struct OfflineSmootherParams {
  /// The forward and backward passes and the smoother's reference (tauAcc, tauAccRest,
  /// referenceDamping). Default: RobustEskfParams defaults.
  RobustEskfParams<Scalar> online{};
  void validate() const { online.validate(); }
};

template <class Scalar>
class OfflineSmoother {
public:
  using ScalarType = Scalar;
  using Params = OfflineSmootherParams<Scalar>;
  using Batch = OrientationBatch<Scalar>;

  /// ts: seconds between samples (finite, > 0).
  OfflineSmoother(const Params& params, Scalar ts) : params_(params), ts_(ts) {
    params_.validate();
    detail::checkSampleTime(ts, "OfflineSmoother: sample time");
  }
  static OfflineSmoother withRate(const Params& params, Scalar rateHz) {
    detail::checkSampleRate(rateHz, "OfflineSmoother");
    return OfflineSmoother(params, Scalar(1) / rateHz);
  }

  /// Orientation and up axis of every row of N×3 gyro (rad/s) and acc (m/s²).
  template <class DG, class DA>
  Batch smooth(const Eigen::MatrixBase<DG>& gyroIn, const Eigen::MatrixBase<DA>& accIn) const {
    detail::checkCols(gyroIn, 3, "OfflineSmoother::smooth: gyro");
    detail::checkCols(accIn, 3, "OfflineSmoother::smooth: acc");
    IMUJOINT_CHECK(gyroIn.rows() == accIn.rows(), "OfflineSmoother::smooth: gyro has ", gyroIn.rows(),
                   " samples but acc has ", accIn.rows(), "; expected the same number");
    using V = Vec3<Scalar>;
    const Eigen::Index n = gyroIn.rows();
    auto gyroAt = [&](Eigen::Index i) { return V(gyroIn.row(i).transpose().template cast<Scalar>()); };
    auto accAt = [&](Eigen::Index i) { return V(accIn.row(i).transpose().template cast<Scalar>()); };
    const RobustEskfParams<Scalar>& op = params_.online;
    std::vector<char> usable(static_cast<std::size_t>(n), 0);
    for (Eigen::Index i = 0; i < n; ++i) usable[std::size_t(i)] = detail::usableImuSample(gyroAt(i), accAt(i));

    // 1-2. forward pass: offset, its variance, rest; backward pass: its offset fused at once by inverse
    // variance into the forward one (offset holds the fused offset afterwards)
    Samples3<Scalar> offset(n, 3);
    std::vector<Scalar> varF(std::size_t(n), Scalar(0));
    std::vector<char> rest(std::size_t(n), 0);
    Mat3<Scalar> scale = Mat3<Scalar>::Zero();
    {
      RobustEskf<Scalar> f(op, ts_);
      for (Eigen::Index i = 0; i < n; ++i) {
        f.update(gyroAt(i), accAt(i));
        offset.row(i) = f.gyroOffset().transpose();
        varF[std::size_t(i)] = f.state().offsetVariance;
        rest[std::size_t(i)] = f.rest();
      }
      scale += f.gyroScale();
    }
    {
      RobustEskf<Scalar> b(op, ts_);
      for (Eigen::Index i = n; i-- > 0;) {
        // reversed time: the step that ends at sample i spans (t_i, t_i+1], which the forward convention
        // gives to sample i+1 (gyro and accelerometer are both means over it)
        const Eigen::Index g = i + 1 < n && usable[std::size_t(i + 1)] ? i + 1 : i;
        b.update(-gyroAt(g), accAt(g));
        const Scalar wf = Scalar(1) / std::max(varF[std::size_t(i)], std::numeric_limits<Scalar>::min());
        const Scalar wb = Scalar(1) / std::max(b.state().offsetVariance, std::numeric_limits<Scalar>::min());
        offset.row(i) = (wf * offset.row(i) - wb * b.gyroOffset().transpose()) / (wf + wb);
        rest[std::size_t(i)] = rest[std::size_t(i)] || b.rest();
      }
      scale += b.gyroScale();
    }
    scale /= Scalar(2);

    // 3. strapdown with the fused offset and scale; q_I goes into out.quaternions for now
    Batch out;
    out.quaternions.setConstant(n, 4, std::numeric_limits<Scalar>::quiet_NaN());
    out.up.setConstant(n, 3, std::numeric_limits<Scalar>::quiet_NaN());
    Samples3<Scalar> accI(n, 3);
    const Scalar rMotion = op.tauAcc * op.tauAcc / ts_, rRest = op.tauAccRest * op.tauAccRest / ts_;
    Eigen::Index first = 0;
    while (first < n && !(usable[std::size_t(first)] && accAt(first).squaredNorm() > Scalar(0))) ++first;
    if (first == n) return out;
    Quat<Scalar> q = detail::tiltToUp<Scalar>(accAt(first).normalized());
    V prevInc = V::Zero();
    for (Eigen::Index i = first; i < n; ++i) {
      if (!usable[std::size_t(i)]) continue;
      if (i > first) {
        const V unscaled = gyroAt(i) - offset.row(i).transpose();
        const V inc = (unscaled + scale * unscaled) * ts_;
        q = q * expQuaternion(inc + prevInc.cross(inc) / Scalar(12));
        prevInc = inc;
        detail::renormalise(q);
      }
      out.quaternions.row(i) << q.w(), q.x(), q.y(), q.z();
      // the accelerometer sample describes the middle of the step (RobustEskf, step 2)
      accI.row(i) = (q * (expQuaternion(V(prevInc * Scalar(-0.5))) * accAt(i))).transpose();
    }

    // 4. zero-phase reference: the online reference section forward (into offset, no longer needed), then
    // backward over its output (into accI)
    referencePass(accI, offset, usable, rest, first, rMotion, rRest, true);
    referencePass(offset, accI, usable, rest, first, rMotion, rRest, false);
    for (Eigen::Index i = first; i < n; ++i) {
      if (!usable[std::size_t(i)]) continue;
      const V g = accI.row(i).transpose();
      const Scalar gn = g.norm();
      const Quat<Scalar> qE = gn > Scalar(0) ? detail::tiltToUp<Scalar>(g / gn) : Quat<Scalar>::Identity();
      const auto row = out.quaternions.row(i);
      // normalised: tiltToUp loses |q| = 1 by |u|²−1 over 4·(1+u_z)/2, which in float reaches 1e-4 when the
      // reference points nearly straight down
      const Quat<Scalar> qi = (qE * Quat<Scalar>(row(0), row(1), row(2), row(3))).normalized();
      out.quaternions.row(i) << qi.w(), qi.x(), qi.y(), qi.z();
      out.up.row(i) = (qi.conjugate() * V::UnitZ()).transpose();
    }
    return out;
  }

  const Params& params() const { return params_; }
  Scalar sampleTime() const { return ts_; }

private:
  /// RobustEskf's reference section over the usable rows of x (forward or backward), with its gain
  /// schedule: a running mean while the Kalman gain is above the start-up limit, then the second-order
  /// section; tauAccRest at rest, tauAcc in motion.
  void referencePass(const Samples3<Scalar>& x, Samples3<Scalar>& y, const std::vector<char>& usable,
                     const std::vector<char>& rest, Eigen::Index first, Scalar rMotion, Scalar rRest,
                     bool forward) const {
    using V = Vec3<Scalar>;
    const Eigen::Index n = x.rows();
    const Scalar zeta = params_.online.referenceDamping;
    const Scalar fourZeta2 = Scalar(4) * zeta * zeta;
    Scalar var = Scalar(1e6) * ts_;
    bool started = false;
    V value = V::Zero(), step = V::Zero();
    for (Eigen::Index j = 0; j < n - first; ++j) {
      const Eigen::Index i = forward ? first + j : n - 1 - j;
      if (!usable[std::size_t(i)]) continue;
      const V xi = x.row(i).transpose();
      if (!started) {
        value = xi;
        started = true;
      } else {
        var += ts_;
        const Scalar k = var / (var + (rest[std::size_t(i)] ? rRest : rMotion));
        var *= Scalar(1) - k;
        if (k > Scalar(RobustEskf<Scalar>::kStartupGain)) {
          value += k * (xi - value);
          step.setZero();
        } else {
          const Scalar c2 = fourZeta2 * k;
          step += c2 * k * (xi - value) - c2 * step;
          value += step;
        }
      }
      y.row(i) = value.transpose();
    }
  }

  Params params_;
  Scalar ts_;
};

using OfflineSmootherf = OfflineSmoother<float>;
using OfflineSmootherd = OfflineSmoother<double>;

}  // namespace imujoint
