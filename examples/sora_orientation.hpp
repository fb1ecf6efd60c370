#pragma once
// Gyro-only orientation by SORA integration (eqs. 5-7): the baseline that
// `imujoint orient --method sora` writes and evaluate_broad compares against.
// Shared by both programs so that they measure the same thing.
#include <cmath>

#include <imujoint/core/types.hpp>
#include <imujoint/error_state_kalman.hpp>
#include <imujoint/sora_rotation.hpp>

namespace imujoint::examples {

/// Starts at the first sample with a finite, non-zero accelerometer reading
/// (tilt from it, heading arbitrary), then turns by each finite gyro sample;
/// a non-finite gyro sample holds the orientation. Rows before the start are NaN,
/// as in ErrorStateKalman::batch. gyro rad/s, acc m/s² (N×3 each), ts > 0 s.
inline ErrorStateKalmand::Batch soraOrientation(const Samples3<double>& gyro, const Samples3<double>& acc, double ts) {
  const Eigen::Index n = gyro.rows();
  ErrorStateKalmand::Batch out;
  out.quaternions.setConstant(n, 4, std::nan(""));
  out.up.setConstant(n, 3, std::nan(""));
  Quat<double> q = Quat<double>::Identity();
  bool started = false;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d g = gyro.row(i).transpose(), a = acc.row(i).transpose();
    if (!started && a.allFinite() && a.squaredNorm() > 0) {
      q = Quat<double>::FromTwoVectors(a, Eigen::Vector3d::UnitZ());
      started = true;
    } else if (started && g.allFinite()) {
      q = (q * SoraRotation<double>(g, ts).quaternion()).normalized();
    }
    if (!started) continue;
    out.quaternions.row(i) << q.w(), q.x(), q.y(), q.z();
    out.up.row(i) = (q.conjugate() * Eigen::Vector3d::UnitZ()).transpose();
  }
  return out;
}

}  // namespace imujoint::examples
