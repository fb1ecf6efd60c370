#pragma once
/// \file
/// Per-axis mean and variance over a window of an N×3 series: the gyro offset
/// (Nc) and g[0] (Ns) of paper §2.1-2.2, and the noise variances of the Kalman
/// filter (§2.2). In core so that both calibration.hpp and
/// error_state_kalman.hpp can use them without one part including another.
#include <Eigen/Core>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint {

/// Per-axis mean over rows [start, start+length) of an N×3 series: the gyro
/// offset over Nc, or g[0] over Ns (paper §2.1-2.2).
template <class Derived>
Vec3<typename Derived::Scalar> windowMean(const Eigen::MatrixBase<Derived>& samples, Eigen::Index start,
                                          Eigen::Index length) {
  detail::checkCols(samples, 3, "windowMean: samples");
  detail::checkWindow(samples, start, length, "windowMean");
  detail::checkFiniteRows(samples, start, start + length, "windowMean: samples");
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
  detail::checkFiniteRows(samples, start, start + length, "windowVariance: samples");
  if (length < 2) return Vec3<Scalar>::Zero();
  const auto window = samples.middleRows(start, length);
  const Eigen::Matrix<Scalar, 1, 3> mean = window.colwise().mean();
  return ((window.rowwise() - mean).array().square().colwise().sum() / Scalar(length - 1)).transpose();
}

}  // namespace imujoint
