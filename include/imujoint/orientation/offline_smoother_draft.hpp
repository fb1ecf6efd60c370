#pragma once
/// \file
/// RESEARCH DRAFT (phase 1 of issue 11): the offline smoother. Becomes OfflineSmoother<S>.
///
///  1. The online filter forward and, on the time-reversed recording (gyro negated), backward:
///     two offset trajectories with their variances (rest information of both directions:
///     the backward pass knows the offset at the *start* of each motion from the rest after it).
///  2. Offsets fused per sample by inverse variance; rest = rest in either pass.
///  3. One strapdown with the fused offset into frame I; accelerometer in I.
///  4. Gravity reference in I by a zero-phase smoother: the three-stage low-pass run forward and
///     then backward over its output, with the same (Kalman) gain schedule. No lag, so a slow
///     drift of I passes without the online filter's delay error.
///  5. Optionally (iterations > 0): the remaining drift of the smoothed reference in I is the
///     offset error seen through the smoothed rotation; a local least-squares estimate of it
///     (window tauDriftSmooth) corrects the offset, then 3-4 again.
#include <cmath>
#include <vector>
#include <cstdio>
#include <cstdlib>

#include "imujoint/orientation/robust_online_draft.hpp"

namespace imujoint::detail {

template <class Scalar>
struct OfflineDraftParams {
  Scalar tauSmooth = Scalar(6);      ///< [s] reference time constant in motion (each direction)
  Scalar tauSmoothRest = Scalar(1);  ///< [s] at rest
  Scalar rateRef = Scalar(5);        ///< [rad/s]
  Scalar iterations = Scalar(0);     ///< offset refinements
  Scalar tauDriftSmooth = Scalar(10);  ///< [s] window of the offset refinement
  int mode = 0;                      ///< 0: cascade forward-backward, 1: mean of forward and backward
  Scalar zeta2 = Scalar(0.6);
  Scalar tau2 = Scalar(3);
  int useScale = 1;                  ///< 1: the passes' final scale estimates (mean) in the smoothing strapdown
  int fitScale = 0;                  ///< 1: fit a constant gyro scale/misalignment matrix and offset (12 values)
};

template <class Scalar>
Samples3<Scalar> offlineDraftUp(const Samples3<Scalar>& gyro, const Samples3<Scalar>& acc, Scalar ts,
                                const OnlineDraftParams<Scalar>& op, const OfflineDraftParams<Scalar>& p) {
  using V = Vec3<Scalar>;
  const Eigen::Index n = gyro.rows();
  Samples3<Scalar> bF(n, 3), bB(n, 3), upF(n, 3), upB(n, 3);
  std::vector<Scalar> vF(n), vB(n);
  std::vector<char> rest(n, 0);
  Mat3<Scalar> Ef = Mat3<Scalar>::Zero(), Eb = Mat3<Scalar>::Zero();
  {
    OnlineDraft<Scalar> f(op, ts);
    for (Eigen::Index i = 0; i < n; ++i) {
      f.update(gyro.row(i).transpose(), acc.row(i).transpose());
      bF.row(i) = f.gyroBias().transpose();
      vF[i] = f.state().biasVariance;
      rest[i] = f.rest();
      upF.row(i) = f.up().transpose();
    }
    Ef = f.state().E;
  }
  {
    OnlineDraft<Scalar> f(op, ts);
    for (Eigen::Index i = n; i-- > 0;) {
      // reversed time: the step that ends at sample i spans (t_i, t_i+1], which the forward convention gives to gyro i+1
      f.update(-gyro.row(i + 1 < n ? i + 1 : i).transpose(), acc.row(i).transpose());
      bB.row(i) = -f.gyroBias().transpose();
      vB[i] = f.state().biasVariance;
      rest[i] = rest[i] || f.rest();
      upB.row(i) = f.up().transpose();
    }
    Eb = f.state().E;
  }
  if (p.mode == 2) {
    Samples3<Scalar> up(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) up.row(i) = (upF.row(i) + upB.row(i)).normalized();
    return up;
  }
  Mat3<Scalar> scaleErr = p.useScale ? Mat3<Scalar>((Ef + Eb) / 2) : Mat3<Scalar>::Zero();
  Samples3<Scalar> bias(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Scalar wf = 1 / std::max(vF[i], Scalar(1e-30)), wb = 1 / std::max(vB[i], Scalar(1e-30));
    bias.row(i) = (wf * bF.row(i) + wb * bB.row(i)) / (wf + wb);
  }

  const Scalar sm = p.tauSmooth / 3, sr = p.tauSmoothRest / 3;
  const Scalar rM = sm * sm / ts, rR = sr * sr / ts;
  const Scalar rM2 = p.tau2 * p.tau2 / ts, rR2 = p.tauSmoothRest * p.tauSmoothRest / ts;
  std::vector<Quat<Scalar>> qI(n);
  Samples3<Scalar> aI(n, 3), g(n, 3), up(n, 3);
  std::vector<Scalar> k(n);
  for (int it = 0; it <= int(p.iterations); ++it) {
    // 3. strapdown
    Quat<Scalar> q = tiltToUp<Scalar>(V(acc.row(0).transpose()).normalized());
    V prev = V::Zero();
    Scalar var = Scalar(1e6) * ts;
    for (Eigen::Index i = 0; i < n; ++i) {
      const V rate = (Mat3<Scalar>::Identity() + scaleErr) * (gyro.row(i).transpose() - bias.row(i).transpose());
      if (i > 0) {
        const V inc = rate * ts;
        q = q * expQuaternion(inc + prev.cross(inc) / Scalar(12));
        prev = inc;
        renormalise(q);
      }
      qI[i] = q;
      aI.row(i) = (q * V(acc.row(i).transpose())).transpose();
      var += ts * (1 + rate.norm() / p.rateRef);
      k[i] = var / (var + (rest[i] ? rR : rM));
      var *= 1 - k[i];
    }
    // 4. zero-phase reference
    auto forward = [&](const Samples3<Scalar>& x, Samples3<Scalar>& y) {
      V s1 = x.row(0).transpose(), s2 = s1, s3 = s1;
      for (Eigen::Index i = 0; i < n; ++i) {
        const V xi = x.row(i).transpose();
        s1 += k[i] * (xi - s1);
        s2 += k[i] * (s1 - s2);
        s3 += k[i] * (s2 - s3);
        y.row(i) = s3.transpose();
      }
    };
    auto backward = [&](const Samples3<Scalar>& x, Samples3<Scalar>& y) {
      V s1 = x.row(n - 1).transpose(), s2 = s1, s3 = s1;
      Scalar vb = Scalar(1e6) * ts;
      for (Eigen::Index i = n; i-- > 0;) {
        const V xi = x.row(i).transpose();
        // the backward gain schedule: its own Kalman variance in reversed time
        const V rate = gyro.row(i).transpose() - bias.row(i).transpose();
        vb += ts * (1 + rate.norm() / p.rateRef);
        const Scalar kb = vb / (vb + (rest[i] ? rR : rM));
        vb *= 1 - kb;
        s1 += kb * (xi - s1);
        s2 += kb * (s1 - s2);
        s3 += kb * (s2 - s3);
        y.row(i) = s3.transpose();
      }
    };
    auto second = [&](const Samples3<Scalar>& x, Samples3<Scalar>& y, bool fwd) {
      // 2nd-order low-pass (damping zeta2, DC delay tau2 at rest/motion as the Kalman gains give)
      V pos = x.row(fwd ? 0 : n - 1).transpose(), vel = V::Zero();
      Scalar var = Scalar(1e6) * ts;
      for (Eigen::Index j = 0; j < n; ++j) {
        const Eigen::Index i = fwd ? j : n - 1 - j;
        var += ts;
        const Scalar kk = var / (var + (rest[i] ? rR2 : rM2));
        var *= 1 - kk;
        const Scalar z2 = p.zeta2 * p.zeta2;
        vel += 4 * z2 * kk * kk * (V(x.row(i).transpose()) - pos) - 4 * z2 * kk * vel;
        pos += vel;
        y.row(i) = pos.transpose();
      }
    };
    if (p.mode == 3) {
      Samples3<Scalar> tmp(n, 3);
      second(aI, tmp, true);
      second(tmp, g, false);
    } else if (p.mode == 0) {
      Samples3<Scalar> tmp(n, 3);
      forward(aI, tmp);
      backward(tmp, g);
    } else {
      Samples3<Scalar> f(n, 3), b(n, 3);
      forward(aI, f);
      backward(aI, b);
      g = (f + b) / Scalar(2);
    }
    if (it == int(p.iterations)) break;
    if (p.fitScale) {
      // regressors X(i) = [R_I, w1 R_I, w2 R_I, w3 R_I] (3x12), smoothed like the reference
      using MX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
      MX X(n, 36), Xs(n, 36), tmpX(n, 36);
      for (Eigen::Index i = 0; i < n; ++i) {
        const Mat3<Scalar> R = qI[i].toRotationMatrix();
        const V w = gyro.row(i).transpose() - bias.row(i).transpose();
        for (int j = 0; j < 4; ++j) {
          const Scalar u = j == 0 ? Scalar(1) : w(j - 1);
          for (int c = 0; c < 9; ++c) X(i, 9 * j + c) = u * R.data()[c];
        }
      }
      auto smoothX = [&](const MX& x, MX& y) {
        Eigen::Matrix<Scalar, 1, Eigen::Dynamic> s1 = x.row(0), s2 = s1, s3 = s1;
        for (Eigen::Index i = 0; i < n; ++i) {
          s1 += k[i] * (x.row(i) - s1); s2 += k[i] * (s1 - s2); s3 += k[i] * (s2 - s3); tmpX.row(i) = s3;
        }
        s1 = tmpX.row(n - 1); s2 = s1; s3 = s1;
        Scalar vb = Scalar(1e6) * ts;
        for (Eigen::Index i = n; i-- > 0;) {
          const V rate = gyro.row(i).transpose() - bias.row(i).transpose();
          vb += ts * (1 + rate.norm() / p.rateRef);
          const Scalar kb = vb / (vb + (rest[i] ? rR : rM));
          vb *= 1 - kb;
          s1 += kb * (tmpX.row(i) - s1); s2 += kb * (s1 - s2); s3 += kb * (s2 - s3); y.row(i) = s3;
        }
      };
      smoothX(X, Xs);
      Eigen::Matrix<Scalar, 12, 12> N = Eigen::Matrix<Scalar, 12, 12>::Zero();
      Eigen::Matrix<Scalar, 12, 1> r = Eigen::Matrix<Scalar, 12, 1>::Zero();
      for (Eigen::Index i = 1; i + 1 < n; ++i) {
        if (rest[i]) continue;
        const V g0 = g.row(i - 1).transpose().normalized(), g1 = g.row(i + 1).transpose().normalized();
        const V gh = g.row(i).transpose().normalized();
        const V wobs = g0.cross(g1) / (2 * ts);  // = -(drift of I)_perp
        const Mat3<Scalar> Pp = Mat3<Scalar>::Identity() - gh * gh.transpose();
        Eigen::Matrix<Scalar, 3, 12> A;
        // unknown theta = [e (3), vec(E) (9)], drift of I = R e + R E w  -> smoothed: sum_j Xs_j * theta_j
        for (int j = 0; j < 4; ++j) {
          const Mat3<Scalar> Rj = Eigen::Map<const Mat3<Scalar>>(Xs.row(i).data() + 0, 3, 3);
          (void)Rj;
        }
        Mat3<Scalar> Rs[4];
        for (int j = 0; j < 4; ++j)
          for (int c = 0; c < 9; ++c) Rs[j].data()[c] = Xs(i, 9 * j + c);
        A.template leftCols<3>() = Pp * Rs[0];
        // R E w = sum_j w_j R E(:,j): column block j of E multiplies w_j R
        for (int j = 0; j < 3; ++j) A.template middleCols<3>(3 + 3 * j) = Pp * Rs[1 + j];
        N += A.transpose() * A;
        r += A.transpose() * (-wobs);
      }
      const Eigen::Matrix<Scalar, 12, 1> th = (N + Scalar(1e-6) * Eigen::Matrix<Scalar, 12, 12>::Identity()).ldlt().solve(r);
      for (int j = 0; j < 3; ++j) scaleErr.col(j) += th.template segment<3>(3 + 3 * j);
      // the offset part: a constant in the body frame, before scaling
      for (Eigen::Index i = 0; i < n; ++i) bias.row(i) -= th.template head<3>().transpose();
      if (std::getenv("SCALEDIAG")) {
        std::fprintf(stderr, "E(permille)=\n");
        for (int a = 0; a < 3; ++a) std::fprintf(stderr, "  %7.2f %7.2f %7.2f\n", 1e3 * scaleErr(a, 0), 1e3 * scaleErr(a, 1), 1e3 * scaleErr(a, 2));
        std::fprintf(stderr, "e(deg/s)= %.3f %.3f %.3f\n", th(0) * 57.3, th(1) * 57.3, th(2) * 57.3);
      }
      continue;
    }
    // 5. offset refinement (window tauDriftSmooth, exponential forward-backward sums)
    // observed drift rate of the reference in I: w = gHat x dgHat/dt = -(R_I e)_perp
    // regressor: A = P_perp R_I; normal equations summed over the window
    const Scalar kw = 1 - std::exp(-ts / p.tauDriftSmooth);
    std::vector<Mat3<Scalar>> N(n);
    Samples3<Scalar> rhs(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index a = i > 0 ? i - 1 : i, b = i + 1 < n ? i + 1 : i;
      const V g0 = g.row(a).transpose().normalized(), g1 = g.row(b).transpose().normalized();
      const V gh = g.row(i).transpose().normalized();
      const V w = g0.cross(g1) / (ts * Scalar(b - a));
      const Mat3<Scalar> Pp = Mat3<Scalar>::Identity() - gh * gh.transpose();
      const Mat3<Scalar> A = Pp * qI[i].toRotationMatrix();
      N[i] = A.transpose() * A;
      rhs.row(i) = (-A.transpose() * w).transpose();
    }
    // forward-backward exponential window
    Mat3<Scalar> Ns = N[0];
    V rs = rhs.row(0).transpose();
    std::vector<Mat3<Scalar>> Nf(n);
    Samples3<Scalar> rf(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) {
      Ns += kw * (N[i] - Ns);
      rs += kw * (rhs.row(i).transpose() - rs);
      Nf[i] = Ns;
      rf.row(i) = rs.transpose();
    }
    Ns = N[n - 1];
    rs = rhs.row(n - 1).transpose();
    for (Eigen::Index i = n; i-- > 0;) {
      Ns += kw * (N[i] - Ns);
      rs += kw * (rhs.row(i).transpose() - rs);
      const Mat3<Scalar> Nt = Nf[i] + Ns + Scalar(1e-3) * Mat3<Scalar>::Identity();
      const V e = Nt.ldlt().solve(rf.row(i).transpose() + rs);
      if (!rest[i]) bias.row(i) += e.transpose();
    }
  }
  for (Eigen::Index i = 0; i < n; ++i)
    up.row(i) = (qI[i].conjugate() * V(g.row(i).transpose())).normalized().transpose();
  return up;
}

}  // namespace imujoint::detail
