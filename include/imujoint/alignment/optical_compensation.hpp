#pragma once
/// \file
/// Removing the misalignment M = R_miss from optical orientations (paper eq. 15
/// and docs/pipeline.md §5): with R_rb = R_imu·M the IMU's orientation is
/// R_rb·Mᵀ (the default); the paper's similarity form M·R_rb·Mᵀ (eq. 15) is kept
/// for reproducing its figures only — it leaves almost all of the error in the
/// thigh–shank angle.
#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "imujoint/core/types.hpp"

namespace imujoint {

/// How compensateOptical() removes the misalignment from an optical orientation.
enum class Compensation {
  RightMultiply,  ///< Default. R_ref·R_missᵀ: the IMU's orientation (R_rb = R_imu·R_miss). Exact.
  PaperEq15       ///< The paper's eq. 15, R_miss·R_ref·R_missᵀ (reproduction only; leaves most of the error)
};

/// One optical orientation (body → lab) with the misalignment removed. No checks (per frame);
/// NaN frames stay NaN.
template <class DerivedRef, class DerivedMiss>
inline Mat3<typename DerivedRef::Scalar> compensateOptical(const Eigen::MatrixBase<DerivedRef>& rRef,
                                                           const Eigen::MatrixBase<DerivedMiss>& rMiss,
                                                           Compensation how = Compensation::RightMultiply) {
  using Scalar = typename DerivedRef::Scalar;
  const Mat3<Scalar> m = rMiss;
  const Mat3<Scalar> r = rRef;
  return how == Compensation::RightMultiply ? Mat3<Scalar>(r * m.transpose()) : Mat3<Scalar>(m * r * m.transpose());
}

/// A whole optical series with the misalignment removed (compensateOptical per frame). Occluded (NaN)
/// frames stay NaN. Throws imujoint::Error, writing nothing, when rMiss is not a rotation.
template <class Scalar>
inline std::vector<Mat3<Scalar>> compensateOpticalSeries(const std::vector<Mat3<Scalar>>& rRef, const Mat3<Scalar>& rMiss,
                                                         Compensation how = Compensation::RightMultiply,
                                                         double rotationTolerance = 1e-3) {
  detail::checkRotation(rMiss, rotationTolerance, "compensateOpticalSeries: rMiss", 0);
  std::vector<Mat3<Scalar>> out(rRef.size());
  for (std::size_t n = 0; n < rRef.size(); ++n) out[n] = compensateOptical(rRef[n], rMiss, how);
  return out;
}

}  // namespace imujoint
