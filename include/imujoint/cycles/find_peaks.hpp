#pragma once
/// \file
/// Peaks (local maxima) and valleys with their topographic prominence, with the
/// semantics of MATLAB's findpeaks(x, 'MinPeakProminence', p) that the paper
/// uses to cut the reference knee angle into crank cycles (paper §4, Figure 5;
/// paper-pipeline.md §7):
///  - a peak is a sample higher than its left neighbour and higher than the
///    first differing sample to its right; on a plateau the peak is its FIRST
///    sample (scipy.signal.find_peaks reports the middle one instead);
///  - the first and last samples are never peaks;
///  - NaN acts as a border: the signal is cut at every NaN into finite runs, and
///    each run is treated as a signal of its own (a sample next to a NaN is an
///    endpoint; a prominence never reaches across a NaN). NaN is the only
///    non-finite value allowed; ±Inf is rejected;
///  - prominence: from the peak go left and right until the signal is strictly
///    higher than the peak (or the run ends); on each side take the minimum over
///    that stretch; prominence = peak − the higher of the two minima. Peaks with
///    prominence >= the threshold are kept.
/// On data without plateaus the peaks and prominences equal scipy's.
///
/// All prominences in O(N), in one forward scan with two monotonic stacks over
/// the turning points (see detail::findExtrema), not by scanning outwards from
/// each peak. Every turning point is pushed and popped once per stack.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "imujoint/core/error.hpp"

namespace imujoint {

template <class Scalar>
struct Peak {
  Eigen::Index index = 0;   ///< sample index (first sample of a plateau)
  Scalar value = Scalar(0);  ///< the signal at index
  Scalar prominence = Scalar(0);  ///< >= 0, in the signal's units
};

namespace detail {

/// Peaks of Sign·x (Sign = +1 peaks, −1 valleys); values and prominences are
/// reported for x itself (a valley's prominence is positive).
///
/// One forward scan per finite run [s, e) visits its turning points T: s, every
/// local maximum and minimum (first sample of a plateau, as for peaks) and e − 1.
/// Both bases of a peak are attained on T, and the nearest strictly higher sample
/// on each side may be replaced by the nearest strictly higher turning point
/// (between a sample <= the peak and a higher sample lies a local maximum above
/// the peak), so two monotonic stacks fed with T give every base:
///  - left stack, popping entries <= v: the popped stretches plus v give the
///    minimum back to the nearest strictly higher point, known when a peak arrives;
///  - right stack, popping entries < v: an entry is popped by its first strictly
///    higher successor, and its running minimum (stretches folded in from above)
///    is then its right base; entries left at the run end take the minimum to the end.
/// A candidate whose left drop is already below the threshold cannot qualify
/// (prominence <= peak − left base) and is not kept.
template <int Sign, class Derived>
std::vector<Peak<typename Derived::Scalar>> findExtrema(const Eigen::MatrixBase<Derived>& signal,
                                                        typename Derived::Scalar minProminence, const char* name) {
  using Scalar = typename Derived::Scalar;
  IMUJOINT_CHECK(signal.rows() == 1 || signal.cols() == 1 || signal.size() == 0, name, ": signal is ", signal.rows(),
                 "×", signal.cols(), "; expected a vector");
  IMUJOINT_CHECK(std::isfinite(minProminence) && minProminence >= Scalar(0), name, ": minProminence = ",
                 minProminence, "; expected a finite value >= 0");
  const auto& x = signal.derived();
  const Eigen::Index n = x.size();
  bool hasNan = false;
  if (!x.allFinite())  // one vectorised pass in the common all-finite case
    for (Eigen::Index i = 0; i < n; ++i) {
      IMUJOINT_CHECK(!std::isinf(x(i)), name, ": infinite value ", x(i), " at sample ", i,
                     "; expected finite numbers or NaN (a border)");
      hasNan = hasNan || std::isnan(x(i));
    }
  const auto at = [&x](Eigen::Index i) -> Scalar {
    if constexpr (Sign > 0) return x(i);
    else return -x(i);
  };

  struct LeftEntry {
    Scalar value, min;  // min over the stretch from the entry below (exclusive) to this one
  };
  struct RightEntry {
    Scalar value, min;  // min over this entry and everything after it folded in so far
    std::ptrdiff_t slot;  // candidate in `peaks`, or −1
  };
  std::vector<Peak<Scalar>> peaks;  // candidates in index order; prominence filled at the right pop
  std::vector<Scalar> rightBase;
  std::vector<LeftEntry> left;
  std::vector<RightEntry> right;
  const auto popRight = [&]() {
    const RightEntry t = right.back();
    right.pop_back();
    if (t.slot >= 0) rightBase[static_cast<std::size_t>(t.slot)] = t.min;
    if (!right.empty()) right.back().min = std::min(right.back().min, t.min);
  };
  const auto visit = [&](Eigen::Index q, bool isPeak) {
    const Scalar v = at(q);
    Scalar m = v;
    while (!left.empty() && left.back().value <= v) {
      m = std::min(m, left.back().min);
      left.pop_back();
    }
    left.push_back(LeftEntry{v, m});
    std::ptrdiff_t slot = -1;
    if (isPeak && v - m >= minProminence) {
      slot = static_cast<std::ptrdiff_t>(peaks.size());
      peaks.push_back(Peak<Scalar>{q, x(q), m});  // prominence holds the left base for now
      rightBase.push_back(Scalar(0));
    }
    while (!right.empty() && right.back().value < v) popRight();
    right.push_back(RightEntry{v, v, slot});
  };

  Eigen::Index runStart = 0;
  while (runStart < n) {
    if (hasNan)
      while (runStart < n && std::isnan(x(runStart))) ++runStart;
    Eigen::Index runEnd = hasNan ? runStart : n;
    if (hasNan)
      while (runEnd < n && !std::isnan(x(runEnd))) ++runEnd;
    if (runEnd - runStart >= 3) {  // else no interior sample
      left.clear();
      right.clear();
      visit(runStart, false);
      for (Eigen::Index i = runStart + 1; i + 1 < runEnd;) {
        const Scalar v = at(i), u = at(i - 1);
        if (v == u) {  // only at the run start: a plateau from an endpoint
          ++i;
          continue;
        }
        Eigen::Index k = i;
        while (k + 1 < runEnd && at(k + 1) == v) ++k;
        if (k + 1 < runEnd) {
          const Scalar w = at(k + 1);
          if (v > u && w < v) visit(i, true);
          else if (v < u && w > v) visit(i, false);
        }
        i = k + 1;
      }
      visit(runEnd - 1, false);
      while (!right.empty()) popRight();
    }
    runStart = runEnd;
  }

  // prominence = peak − max(left base, right base); keep >= threshold, in order.
  std::size_t kept = 0;
  for (std::size_t p = 0; p < peaks.size(); ++p) {
    Peak<Scalar> peak = peaks[p];
    const Scalar value = Sign > 0 ? peak.value : -peak.value;
    peak.prominence = value - std::max(peak.prominence, rightBase[p]);
    if (peak.prominence >= minProminence) peaks[kept++] = peak;
  }
  peaks.resize(kept);
  return peaks;
}

}  // namespace detail

/// Local maxima with prominence >= minProminence (MATLAB findpeaks semantics, see
/// the file comment), in index order. signal: a vector (NaN allowed as a border).
/// Throws imujoint::Error for a non-vector, ±Inf (named by index) or
/// minProminence < 0 / not finite.
template <class Derived>
std::vector<Peak<typename Derived::Scalar>> findPeaks(const Eigen::MatrixBase<Derived>& signal,
                                                      typename Derived::Scalar minProminence) {
  return detail::findExtrema<+1>(signal, minProminence, "findPeaks");
}

/// Local minima with prominence >= minProminence: the peaks of −signal, reported
/// with the signal's own value and a positive prominence (depth below the lower
/// of the two neighbouring "passes"). Same rules and errors as findPeaks.
template <class Derived>
std::vector<Peak<typename Derived::Scalar>> findValleys(const Eigen::MatrixBase<Derived>& signal,
                                                        typename Derived::Scalar minProminence) {
  return detail::findExtrema<-1>(signal, minProminence, "findValleys");
}

}  // namespace imujoint
