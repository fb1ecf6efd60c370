#pragma once
/// \file
/// Segment angles and the IMU knee angle from the two tracked gravity vectors
/// (paper eqs. 1-3). All angles in rad. The reference angle from the optical
/// rotations (eqs. 8-10) is in joint/reference_angle.hpp.
#include <cmath>
#include <string>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint {

// ---------------------------------------------------------------------------
// Segment angles and α (eqs. 1-3). The IMU x axis lies along the segment
// (paper Figure 1); the angles are those of gravity's projection on the x-y plane.
// atan of the ratio, not atan2, exactly as the paper: the result lies in
// (-π/2, π/2], independent of the sign of g_x. gx = 0 gives ±π/2 (IEEE ±inf);
// gx = gy = 0 (the x-y plane horizontal, angle undefined) gives NaN.

/// β = |atan(g1y/g1x)|, the thigh angle (eq. 2).
template <class Scalar>
inline Scalar thighAngle(const Vec3<Scalar>& g1) {
  return std::abs(std::atan(g1.y() / g1.x()));
}

/// γ = atan(g2y/g2x), the shank angle (eq. 3).
template <class Scalar>
inline Scalar shankAngle(const Vec3<Scalar>& g2) {
  return std::atan(g2.y() / g2.x());
}

/// α = π - β - γ, the knee angle from the IMUs (eq. 1).
template <class Scalar>
inline Scalar jointAngle(const Vec3<Scalar>& g1, const Vec3<Scalar>& g2) {
  return Scalar(kPi) - thighAngle(g1) - shankAngle(g2);
}

namespace detail {
template <class D1, class D2>
void checkGravityPair(const Eigen::MatrixBase<D1>& g1, const Eigen::MatrixBase<D2>& g2, const char* name) {
  const std::string prefix(name);
  const std::string thigh = prefix + ": thigh gravity g1", shank = prefix + ": shank gravity g2";
  checkCols(g1, 3, thigh.c_str());
  checkCols(g2, 3, shank.c_str());
  checkRows(g1, 1, thigh.c_str());
  IMUJOINT_CHECK(g1.rows() == g2.rows(), name, ": thigh gravity has ", g1.rows(), " samples, shank gravity ",
                 g2.rows(), "; expected the same number");
  checkFinite(g1, thigh.c_str());
  checkFinite(g2, shank.c_str());
}
}  // namespace detail

namespace detail {
/// One segment angle per row of an N×3 gravity series, after checking it.
template <class Derived, class SegmentAngle>
Series<typename Derived::Scalar> segmentAngles(const Eigen::MatrixBase<Derived>& g, const char* name,
                                               SegmentAngle angleOf) {
  using Scalar = typename Derived::Scalar;
  checkCols(g, 3, name);
  checkRows(g, 1, name);
  checkFinite(g, name);
  Series<Scalar> out(g.rows());
  for (Eigen::Index n = 0; n < g.rows(); ++n) out(n) = angleOf(Vec3<Scalar>(g.row(n).transpose()));
  return out;
}
}  // namespace detail

/// β per sample of an N×3 thigh gravity series (eq. 2).
template <class Derived>
Series<typename Derived::Scalar> thighAngles(const Eigen::MatrixBase<Derived>& g1) {
  return detail::segmentAngles(g1, "thighAngles: thigh gravity g1", thighAngle<typename Derived::Scalar>);
}

/// γ per sample of an N×3 shank gravity series (eq. 3).
template <class Derived>
Series<typename Derived::Scalar> shankAngles(const Eigen::MatrixBase<Derived>& g2) {
  return detail::segmentAngles(g2, "shankAngles: shank gravity g2", shankAngle<typename Derived::Scalar>);
}

/// α per sample from N×3 thigh and shank gravity series (eq. 1).
template <class D1, class D2>
Series<typename D1::Scalar> jointAngles(const Eigen::MatrixBase<D1>& g1, const Eigen::MatrixBase<D2>& g2) {
  using Scalar = typename D1::Scalar;
  detail::checkGravityPair(g1, g2, "jointAngles");
  Series<Scalar> out(g1.rows());
  for (Eigen::Index n = 0; n < g1.rows(); ++n)
    out(n) = jointAngle<Scalar>(g1.row(n).transpose(), g2.row(n).transpose().template cast<Scalar>());
  return out;
}

}  // namespace imujoint
