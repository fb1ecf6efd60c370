#pragma once
/// \file
/// The BROAD inclination metric (Laidig et al., Data 2021; docs/eskf-evaluation.md):
/// the inclination error is the angle between the estimated and the true "up"
/// axis in the body frame (up = q⁻¹·e_z for q sensor -> global, z up); the
/// figure of a trial is its RMSE over the samples in motion whose optical
/// quaternion is finite. Heading never enters, so filters without a
/// magnetometer are comparable.
#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint {

/// Angle (rad, in [0, π]) between two up axes (any non-zero length), via atan2
/// of |a×b| and a·b: accurate at every angle.
template <class Scalar>
inline Scalar inclinationError(const Vec3<Scalar>& upEstimate, const Vec3<Scalar>& upTrue) {
  return std::atan2(upEstimate.cross(upTrue).norm(), upEstimate.dot(upTrue));
}

/// Inclination RMSE in degrees of N×3 estimated up axes against N×5 truth rows
/// (opt_qw, opt_qx, opt_qy, opt_qz sensor -> global; movement). A sample counts
/// when movement == 1, its optical quaternion is finite and its estimate is
/// finite (a row before a filter started is NaN: counted in `skipped`, if given).
/// NaN when no sample counts.
template <class DU, class DT>
double inclinationRmseDeg(const Eigen::MatrixBase<DU>& up, const Eigen::MatrixBase<DT>& truth,
                          Eigen::Index* counted = nullptr, Eigen::Index* skipped = nullptr) {
  detail::checkCols(up, 3, "inclinationRmseDeg: up");
  detail::checkCols(truth, 5, "inclinationRmseDeg: truth (opt_qw, opt_qx, opt_qy, opt_qz, movement)");
  IMUJOINT_CHECK(up.rows() == truth.rows(), "inclinationRmseDeg: ", up.rows(), " estimates but ", truth.rows(),
                 " truth rows; expected the same number");
  double sum = 0;
  Eigen::Index n = 0, notStarted = 0;
  for (Eigen::Index i = 0; i < up.rows(); ++i) {
    if (truth(i, 4) != 1.0 || !truth.row(i).template head<4>().allFinite()) continue;
    const Eigen::Vector3d e = up.row(i).transpose().template cast<double>();
    if (!e.allFinite()) {
      ++notStarted;
      continue;
    }
    const Eigen::Quaterniond qOpt(double(truth(i, 0)), double(truth(i, 1)), double(truth(i, 2)), double(truth(i, 3)));
    const double angle = inclinationError<double>(e, qOpt.normalized().conjugate() * Eigen::Vector3d::UnitZ());
    sum += angle * angle;
    ++n;
  }
  if (counted) *counted = n;
  if (skipped) *skipped = notStarted;
  return n > 0 ? std::sqrt(sum / double(n)) * kDegPerRad : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace imujoint
