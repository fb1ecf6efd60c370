#pragma once
/// \file
/// Per-axis mean and variance over a window of an N×3 series: the gyro offset
/// (Nc) and g[0] (Ns) of paper §2.1-2.2, and the noise variances of the Kalman
/// filter (§2.2), and the one Window type of consecutive rows. In core so that
/// both calibration/ and orientation/ can use them without one part including another.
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

/// A window of consecutive samples: rows [start, start + length).
struct Window {
  Eigen::Index start = 0;
  Eigen::Index length = 0;
  Eigen::Index end() const { return start + length; }
  bool operator==(const Window& o) const { return start == o.start && length == o.length; }
  bool operator!=(const Window& o) const { return !(*this == o); }
};

/// `end` argument meaning "up to the last sample".
inline constexpr Eigen::Index kToEnd = -1;

/// windowMean over a Window.
template <class Derived>
Vec3<typename Derived::Scalar> windowMean(const Eigen::MatrixBase<Derived>& samples, const Window& w) {
  return windowMean(samples, w.start, w.length);
}

/// windowVariance over a Window.
template <class Derived>
Vec3<typename Derived::Scalar> windowVariance(const Eigen::MatrixBase<Derived>& samples, const Window& w) {
  return windowVariance(samples, w.start, w.length);
}

/// The largest per-axis variance (N-1 normalised) over a window: the paper's
/// noise parameters are "the maximum variance of the readings while stationary" (§2.2).
template <class Derived>
typename Derived::Scalar maxAxisVariance(const Eigen::MatrixBase<Derived>& samples, Eigen::Index start,
                                         Eigen::Index length) {
  return windowVariance(samples, start, length).maxCoeff();
}

}  // namespace imujoint
