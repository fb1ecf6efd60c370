#pragma once
/// \file
/// Coarse time alignment (paper §2.5, paper-pipeline.md §6): the lag that
/// maximises the cross-correlation of two mean-removed signals, computed with
/// one real FFT per signal (Eigen's unsupported FFT module, kissfft inside) in
/// O(N log N) instead of the direct O(N·L) sum.
///
/// Convention: for a lag L,
///   c[L] = Σ_n (x[n] − x̄)·(y[n + L] − ȳ),   the sum over every n with 0 <= n < Nx, 0 <= n + L < Ny,
/// x̄ and ȳ the means of the whole x and y. A positive L means y lags x
/// (y[n + L] ≈ x[n]: y shows an event L samples later than x), so x[n] pairs
/// with y[n + L]. The lengths of x and y may differ.
#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include <Eigen/Core>
#include <unsupported/Eigen/FFT>

#include "imujoint/core/error.hpp"

namespace imujoint {

namespace detail {

/// Checks a 1-D, finite, non-constant signal and returns it as a mean-removed double vector.
template <class Derived>
std::vector<double> centredSignal(const Eigen::MatrixBase<Derived>& s, const char* name) {
  IMUJOINT_CHECK(s.rows() == 1 || s.cols() == 1, "crossCorrelation: ", name, " is ", s.rows(), "×", s.cols(),
                 "; expected a vector");
  const Eigen::Index n = s.size();
  IMUJOINT_CHECK(n >= 2, "crossCorrelation: ", name, " has ", n, " samples; expected at least 2");
  double mean = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double v = double(s(i));
    IMUJOINT_CHECK(std::isfinite(v), "crossCorrelation: ", name, ": non-finite value ", v, " at sample ", i,
                   "; expected finite numbers (fill gaps first)");
    mean += v;
  }
  mean /= double(n);
  std::vector<double> out(static_cast<std::size_t>(n));
  bool constant = true;
  for (Eigen::Index i = 0; i < n; ++i) {
    out[static_cast<std::size_t>(i)] = double(s(i)) - mean;
    constant = constant && s(i) == s(0);
  }
  IMUJOINT_CHECK(!constant, "crossCorrelation: ", name, " is constant (", double(s(0)),
                 " at every sample): its mean-removed correlation is 0 at every lag; expected a varying signal");
  return out;
}

/// Smallest 2^k >= n.
inline Eigen::Index nextPowerOfTwo(Eigen::Index n) {
  Eigen::Index p = 1;
  while (p < n) p *= 2;
  return p;
}

}  // namespace detail

/// c[L] for L = lo..hi (returned in that order, c(0) is lag lo), lo = max(−maxLag, −(Nx − 1)),
/// hi = min(maxLag, Ny − 1): the lags at which x and y overlap. `firstLag` receives lo.
///
/// Both mean-removed signals are zero-padded to M = 2^k >= max(Nx, Ny) + maxLag',
/// which is enough for the circular correlation to equal the linear one at every
/// |L| <= maxLag' (no wrapped product can land there), then
/// c = IFFT(conj(FFT x)·FFT y), in double whatever the input scalar.
/// Throws imujoint::Error (before any work) for maxLag < 0, a non-vector, fewer than 2
/// samples, a non-finite sample (named by index) or a constant signal.
template <class DX, class DY>
Eigen::VectorXd crossCorrelation(const Eigen::MatrixBase<DX>& x, const Eigen::MatrixBase<DY>& y, Eigen::Index maxLag,
                                 Eigen::Index* firstLag = nullptr) {
  IMUJOINT_CHECK(maxLag >= 0, "crossCorrelation: maxLag = ", maxLag, "; expected >= 0 samples");
  const std::vector<double> xc = detail::centredSignal(x, "x");
  const std::vector<double> yc = detail::centredSignal(y, "y");
  const Eigen::Index nx = x.size(), ny = y.size();
  const Eigen::Index lo = std::max(-maxLag, -(nx - 1));
  const Eigen::Index hi = std::min(maxLag, ny - 1);
  const Eigen::Index reach = std::max(-lo, hi);
  const Eigen::Index m = detail::nextPowerOfTwo(std::max(nx, ny) + reach);

  std::vector<double> xp(static_cast<std::size_t>(m), 0.0), yp(static_cast<std::size_t>(m), 0.0);
  std::copy(xc.begin(), xc.end(), xp.begin());
  std::copy(yc.begin(), yc.end(), yp.begin());
  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  fft.SetFlag(Eigen::FFT<double>::Unscaled);  // argmax only; the 1/M is applied below
  std::vector<std::complex<double>> fx, fy;
  fft.fwd(fx, xp);
  fft.fwd(fy, yp);
  for (std::size_t k = 0; k < fx.size(); ++k) fx[k] = std::conj(fx[k]) * fy[k];
  std::vector<double> circular;
  fft.inv(circular, fx, m);

  Eigen::VectorXd c(hi - lo + 1);
  const double scale = 1.0 / double(m);
  for (Eigen::Index lag = lo; lag <= hi; ++lag)
    c(lag - lo) = scale * circular[static_cast<std::size_t>((lag + m) % m)];
  if (firstLag != nullptr) *firstLag = lo;
  return c;
}

/// The lag L, |L| <= maxLag (and inside the overlap of x and y), that maximises
/// c[L] (see the file comment: y[n + L] pairs with x[n]). To align, drop the first
/// L samples of y when L > 0, or the first −L samples of x when L < 0. When two lags
/// reach the same value the smaller lag wins (equal to FFT rounding, i.e. only
/// for signals that really have two equal maxima). Throws as crossCorrelation.
template <class DX, class DY>
Eigen::Index crossCorrelationLag(const Eigen::MatrixBase<DX>& x, const Eigen::MatrixBase<DY>& y, Eigen::Index maxLag) {
  Eigen::Index lo = 0;
  const Eigen::VectorXd c = crossCorrelation(x, y, maxLag, &lo);
  Eigen::Index best = 0;
  c.maxCoeff(&best);
  return lo + best;
}

}  // namespace imujoint
