#pragma once
/// \file
/// Joint-angle helpers: the IMU knee angle from the two tracked gravity
/// vectors (paper eqs. 1-3) and the reference angle from two optical rotation
/// matrices (eqs. 8-10). All angles in rad.
#include <cmath>
#include <vector>

#include "imujoint/core/rotation.hpp"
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
  checkCols(g1, 3, "jointAngles: thigh gravity g1");
  checkCols(g2, 3, "jointAngles: shank gravity g2");
  checkRows(g1, 1, "jointAngles: thigh gravity g1");
  IMUJOINT_CHECK(g1.rows() == g2.rows(), name, ": thigh gravity has ", g1.rows(), " samples, shank gravity ",
                 g2.rows(), "; expected the same number");
  checkFinite(g1, "jointAngles: thigh gravity g1");
  checkFinite(g2, "jointAngles: shank gravity g2");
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

// ---------------------------------------------------------------------------
// Reference angle from the optical system (eqs. 8-10).

/// θ of R_conn = R1⁻¹·R2 (eq. 8), R1⁻¹ taken as R1ᵀ (R1 a rotation, body → lab).
template <class Scalar>
inline Scalar relativeRotationAngle(const Mat3<Scalar>& r1, const Mat3<Scalar>& r2,
                                    AngleFormula formula = AngleFormula::Robust) {
  const Mat3<Scalar> conn = r1.transpose() * r2;
  return rotationAngle(conn, formula);
}

/// Reference knee angle π - θ (paper-pipeline.md §5; "180° - θ"), θ of eqs. 8-10.
template <class Scalar>
inline Scalar referenceKneeAngle(const Mat3<Scalar>& thigh, const Mat3<Scalar>& shank,
                                 AngleFormula formula = AngleFormula::Robust) {
  return Scalar(kPi) - relativeRotationAngle(thigh, shank, formula);
}

/// referenceKneeAngle per sample of two equally long rotation series.
template <class Scalar>
Series<Scalar> referenceKneeAngles(const std::vector<Mat3<Scalar>>& thigh, const std::vector<Mat3<Scalar>>& shank,
                                   AngleFormula formula = AngleFormula::Robust) {
  IMUJOINT_CHECK(!thigh.empty(), "referenceKneeAngles: thigh rotation series is empty; expected at least 1 matrix");
  IMUJOINT_CHECK(thigh.size() == shank.size(), "referenceKneeAngles: thigh has ", thigh.size(),
                 " rotation matrices, shank ", shank.size(), "; expected the same number");
  for (std::size_t i = 0; i < thigh.size(); ++i) {
    IMUJOINT_CHECK(thigh[i].allFinite(), "referenceKneeAngles: thigh rotation matrix at index ", i,
                   " has a non-finite entry; expected finite matrices (fill optical gaps first)");
    IMUJOINT_CHECK(shank[i].allFinite(), "referenceKneeAngles: shank rotation matrix at index ", i,
                   " has a non-finite entry; expected finite matrices (fill optical gaps first)");
  }
  Series<Scalar> out(static_cast<Eigen::Index>(thigh.size()));
  for (std::size_t i = 0; i < thigh.size(); ++i)
    out(static_cast<Eigen::Index>(i)) = referenceKneeAngle(thigh[i], shank[i], formula);
  return out;
}

/// The same for N×9 series, one matrix per row in row-major order
/// (r11 r12 r13 r21 ... r33, as in reference.csv).
template <class D1, class D2>
Series<typename D1::Scalar> referenceKneeAngles(const Eigen::MatrixBase<D1>& thigh, const Eigen::MatrixBase<D2>& shank,
                                                AngleFormula formula = AngleFormula::Robust) {
  using Scalar = typename D1::Scalar;
  detail::checkCols(thigh, 9, "referenceKneeAngles: thigh rotation series (N×9, row-major matrices)");
  detail::checkCols(shank, 9, "referenceKneeAngles: shank rotation series (N×9, row-major matrices)");
  detail::checkRows(thigh, 1, "referenceKneeAngles: thigh rotation series");
  IMUJOINT_CHECK(thigh.rows() == shank.rows(), "referenceKneeAngles: thigh has ", thigh.rows(),
                 " rotation matrices, shank ", shank.rows(), "; expected the same number");
  detail::checkFinite(thigh, "referenceKneeAngles: thigh rotation series");
  detail::checkFinite(shank, "referenceKneeAngles: shank rotation series");
  auto matrixAt = [](const auto& rows, Eigen::Index n) {
    Mat3<Scalar> m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m(i, j) = static_cast<Scalar>(rows(n, 3 * i + j));
    return m;
  };
  Series<Scalar> out(thigh.rows());
  for (Eigen::Index n = 0; n < thigh.rows(); ++n)
    out(n) = referenceKneeAngle(matrixAt(thigh, n), matrixAt(shank, n), formula);
  return out;
}

}  // namespace imujoint
