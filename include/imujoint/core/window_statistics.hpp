#pragma once
/// \file
/// Per-axis mean and variance over a window of an N×3 series: the gyro offset
/// (Nc) and g[0] (Ns) of paper §2.1-2.2, and the noise variances of the Kalman
/// filter (§2.2), the one Window type of consecutive rows, and a least-squares line
/// against time (fitLine: a hold's motion, a clock's drift). In core so that the parts
/// can use them without one part including another.
#include <limits>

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

/// A least-squares line through points (t_k, x_k), per column of x: x ≈ mean + slope·(t − centre), with the
/// squared standard errors of mean and slope from the scatter about the line (rss/(n − 2)).
struct LineFit {
  double centre = 0.0;           ///< mean of t
  Eigen::ArrayXd mean, slope;    ///< per column; slope per unit of t
  Eigen::ArrayXd meanVariance;   ///< infinite with fewer than 3 points
  Eigen::ArrayXd slopeVariance;  ///< infinite with fewer than 3 points or t without spread (then slope 0)
};

/// fitLine over the n points: t a vector of n, x n×d (any real scalar; computed in double).
template <class DT, class DX>
LineFit fitLine(const Eigen::MatrixBase<DT>& t, const Eigen::MatrixBase<DX>& x) {
  const Eigen::Index n = x.rows(), d = x.cols();
  LineFit f;
  f.mean = Eigen::ArrayXd::Zero(d);
  f.slope = Eigen::ArrayXd::Zero(d);
  f.meanVariance = f.slopeVariance = Eigen::ArrayXd::Constant(d, std::numeric_limits<double>::infinity());
  if (n == 0) return f;
  const Eigen::ArrayXd tc = t.template cast<double>().array();
  const Eigen::ArrayXXd xc = x.template cast<double>().array();
  f.centre = tc.mean();
  f.mean = xc.colwise().mean().transpose();
  const Eigen::ArrayXd dt = tc - f.centre;
  const double stt = dt.square().sum();
  if (stt > 0.0) f.slope = ((xc.rowwise() - f.mean.transpose()).colwise() * dt).colwise().sum().transpose() / stt;
  if (n < 3) return f;
  const Eigen::ArrayXd rss =
      ((xc.rowwise() - f.mean.transpose()) - (dt.matrix() * f.slope.matrix().transpose()).array()).square().colwise().sum().transpose();
  const Eigen::ArrayXd s2 = rss / double(n - 2);
  f.meanVariance = s2 / double(n);
  if (stt > 0.0) f.slopeVariance = s2 / stt;
  return f;
}

}  // namespace imujoint
