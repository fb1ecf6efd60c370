#pragma once
/// \file
/// First-degree detrending of the tracked gravity components (paper §2.2,
/// paper-pipeline.md §3, method 1): remove the least-squares straight line over
/// the sample index, then shift back so that the start level is unchanged.
#include <Eigen/Core>

#include "imujoint/core/checks.hpp"

namespace imujoint {

/// Default number of leading samples whose mean the detrend keeps (paper-pipeline.md §3).
inline constexpr Eigen::Index kDetrendLevelSamples = 200;

/// Detrends every column of an N×k series x[n], n = 0..N-1 (N >= 2).
///
/// With the least-squares line a + b·n of a column, the detrended column is
/// x[n] - a - b·n; shifting it so that its mean over the first L samples equals
/// the mean of x over the first L samples adds back a + b·n̄_L, n̄_L = (L-1)/2.
/// Together:  y[n] = x[n] - b·(n - (L-1)/2),
/// so the intercept never needs to be formed. The slope is
/// b = Σ(n - n̄)(x[n] - x̄) / Σ(n - n̄)², n̄ = (N-1)/2, Σ(n - n̄)² = N(N²-1)/12,
/// accumulated in double with x̄ subtracted first (no cancellation for long series).
///
/// levelSamples: L, 1 <= L <= N. Default 200.
template <class Derived>
typename Derived::PlainObject detrend(const Eigen::MatrixBase<Derived>& x,
                                      Eigen::Index levelSamples = kDetrendLevelSamples) {
  using Scalar = typename Derived::Scalar;
  const Eigen::Index n = x.rows();
  IMUJOINT_CHECK(x.cols() >= 1, "detrend: input has ", x.cols(), " columns, expected at least 1");
  detail::checkRows(x, 2, "detrend: input");
  IMUJOINT_CHECK(levelSamples >= 1 && levelSamples <= n, "detrend: level window of ", levelSamples,
                 " samples does not fit in ", n, " samples; expected 1 <= levelSamples <= samples");
  detail::checkFinite(x, "detrend: input");

  const double centre = double(n - 1) / 2.0;
  const double nd = double(n);
  const double sxx = nd * (nd * nd - 1.0) / 12.0;  // Σ(n - n̄)², exact for integer n
  const double levelCentre = double(levelSamples - 1) / 2.0;
  typename Derived::PlainObject y(n, x.cols());
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    double mean = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) mean += double(x(i, c));
    mean /= nd;
    double sxy = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) sxy += (double(i) - centre) * (double(x(i, c)) - mean);
    const double slope = sxy / sxx;
    for (Eigen::Index i = 0; i < n; ++i)
      y(i, c) = static_cast<Scalar>(double(x(i, c)) - slope * (double(i) - levelCentre));
  }
  return y;
}

}  // namespace imujoint
