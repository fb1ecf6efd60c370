#pragma once
/// \file
/// The reference knee angle from two optical rotation series (paper eqs. 8-10):
/// θ of R_conn = R_thigh⁻¹·R_shank and the knee angle π - θ. All angles in rad.
#include <vector>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint {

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
