#pragma once
/// \file
/// Calibration helpers (paper §2.2, §3.4; paper-pipeline.md §2): window means
/// (gyro offset, initial gravity) and per-axis variances (Kalman noise tuning).
#include <Eigen/Core>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint {

namespace detail {
template <class Derived>
inline void checkWindow(const Eigen::MatrixBase<Derived>& samples, Eigen::Index start, Eigen::Index length,
                        const char* name) {
  IMUJOINT_CHECK(length >= 1, name, ": window length ", length, ", expected >= 1");
  IMUJOINT_CHECK(start >= 0 && start + length <= samples.rows(), name, ": window [", start, ", ",
                 start + length, ") does not fit in ", samples.rows(), " samples; expected 0 <= start and start + length <= samples");
}
}  // namespace detail

/// Per-axis mean over rows [start, start+length) of an N×3 series: the gyro
/// offset over Nc, or g[0] over Ns (paper §2.1-2.2).
template <class Derived>
Vec3<typename Derived::Scalar> windowMean(const Eigen::MatrixBase<Derived>& samples, Eigen::Index start,
                                          Eigen::Index length) {
  detail::checkCols(samples, 3, "windowMean: samples");
  detail::checkWindow(samples, start, length, "windowMean");
  return samples.middleRows(start, length).colwise().mean().transpose();
}

/// Per-axis variance over rows [start, start+length), normalised by N-1 as
/// MATLAB's var (the paper's noise parameters come from it); 0 for one sample.
template <class Derived>
Vec3<typename Derived::Scalar> windowVariance(const Eigen::MatrixBase<Derived>& samples, Eigen::Index start,
                                              Eigen::Index length) {
  using Scalar = typename Derived::Scalar;
  detail::checkCols(samples, 3, "windowVariance: samples");
  detail::checkWindow(samples, start, length, "windowVariance");
  if (length < 2) return Vec3<Scalar>::Zero();
  const auto window = samples.middleRows(start, length);
  const Eigen::Matrix<Scalar, 1, 3> mean = window.colwise().mean();
  return ((window.rowwise() - mean).array().square().colwise().sum() / Scalar(length - 1)).transpose();
}

}  // namespace imujoint
