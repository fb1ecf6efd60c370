#pragma once
/// \file
/// Fine time alignment by the longest common subsequence (LCSS, paper §2.5 and
/// ref. [51], paper-pipeline.md §6): the largest set of index pairs (i, j),
/// strictly increasing in both, with
///   |x[i] − y[j]| < ε   and   |i − j| < δ   (both strict, i and j counted from the window start).
/// The matched pairs select the samples kept from each series; dropping the rest
/// removes the slow clock drift between the IMU and the optical system.
///
/// Banded dynamic programme. With L(i, j) the LCSS of x[0, i) and y[0, j):
///   L(i, j) = L(i−1, j−1) + 1                  if x[i−1], y[j−1] match,
///           = max(L(i−1, j), L(i, j−1))        otherwise,
/// the standard recurrence (a match is always taken: L(i, j) <= L(i−1, j−1) + 1).
/// A pair (a, b) can only match when |a − b| <= δ − 1, hence outside the band
/// |i − j| <= δ − 1 the table is constant along rows and columns:
///   L(i, j) = L(i, i + δ − 1) for j >= i + δ − 1,  L(i, j) = L(j + δ − 1, j) for i >= j + δ − 1,
/// and the two neighbours that leave the band of row i are read from row i − 1:
/// L(i − 1, i + δ − 1) = L(i − 1, i + δ − 2) and L(i, i − δ) = L(i − 1, i − δ).
/// So only the 2δ − 1 band cells of each row are computed, from the previous
/// row: O(N·δ) time, two int32 rows of lengths, and two bits of direction per
/// band cell for the path (one 32-bit word per row up to δ = 8: 124,000 rows = 0.5 MB). The traceback follows
/// the stored directions (leaving the band moves diagonally, by the same
/// identities) and returns one maximum-length matching.
///
/// Windows (the paper's mode): LCSS on x[a, a + W) and y[b, b + W), starting at
/// (a, b) = (0, 0); the next window starts right after the last matched pair,
/// (a, b) = (i_last + 1, j_last + 1), so the band |i − j| < δ is re-centred on
/// the last match and follows the drift. A window without any pair is skipped
/// whole (a += its x length, b += its y length). It stops when a or b passes the
/// end of its series. window = 0 runs the whole signal as one window: the
/// banded table makes that cheap, and the band then stays centred on i = j.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "imujoint/core/error.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint {

/// One window of a match: where it started, its extent, and how many pairs it added.
struct LcssWindow {
  Eigen::Index xStart = 0, yStart = 0;    ///< first sample of x and y in the window
  Eigen::Index xLength = 0, yLength = 0;  ///< samples of x and y in the window
  Eigen::Index pairs = 0;                 ///< pairs matched in the window (its LCSS length)
};

/// The result of LcssAligner::match.
struct LcssMatch {
  /// Matched (i, j) index pairs into x and y, strictly increasing in both.
  std::vector<std::pair<Eigen::Index, Eigen::Index>> pairs;
  /// The windows run, in order (one for window = 0).
  std::vector<LcssWindow> windows;
};

template <class Scalar>
class LcssAligner {
public:
  struct Params {
    /// [signal units; rad for the library's angles] strict |x[i] − y[j]| < ε; > 0.
    /// Default the paper's 6° in rad (0.1047); set 6 for signals in degrees.
    Scalar epsilon = Scalar(6 * kRadPerDeg);
    /// [samples] strict |i − j| < δ, i and j counted from the window start; >= 1. Default 6 (paper).
    Eigen::Index delta = 6;
    /// [samples] window length W; 0 = the whole signal as one window. Default 5000 (paper).
    Eigen::Index window = 5000;
  };

  /// Throws imujoint::Error for ε not finite or <= 0, δ < 1, window < 0.
  explicit LcssAligner(const Params& params = Params()) : params_(checked(params)) {}

  const Params& params() const { return params_; }

  /// Matches two 1-D series (lengths may differ; either may be empty). Throws
  /// imujoint::Error for a non-vector or a non-finite sample (named by index), before any work.
  template <class DX, class DY>
  LcssMatch match(const Eigen::MatrixBase<DX>& x, const Eigen::MatrixBase<DY>& y) {
    checkSeries(x, "x");
    checkSeries(y, "y");
    const Eigen::Ref<const Series<Scalar>> xs(x.derived());
    const Eigen::Ref<const Series<Scalar>> ys(y.derived());
    const Eigen::Index nx = xs.size(), ny = ys.size();
    LcssMatch out;
    out.pairs.reserve(static_cast<std::size_t>(std::min(nx, ny)));  // the most pairs there can be: no regrowth
    if (params_.window == 0) {
      if (nx > 0 && ny > 0) runWindow(xs.data(), nx, ys.data(), ny, 0, 0, out);
      return out;
    }
    Eigen::Index a = 0, b = 0;
    while (a < nx && b < ny) {
      const Eigen::Index wx = std::min(params_.window, nx - a), wy = std::min(params_.window, ny - b);
      const Eigen::Index found = runWindow(xs.data() + a, wx, ys.data() + b, wy, a, b, out);
      if (found == 0) {
        a += wx;
        b += wy;
      } else {
        a = out.pairs.back().first + 1;
        b = out.pairs.back().second + 1;
      }
    }
    return out;
  }

  /// Bytes of dynamic-programme storage held (direction table and the two length
  /// rows), as allocated by the largest window so far. The pairs are extra:
  /// 2·sizeof(Eigen::Index) per pair.
  std::size_t workspaceBytes() const {
    return directions_.capacity() * sizeof(std::uint32_t) + lengths_.capacity() * sizeof(std::int32_t);
  }

  /// Frees the workspace.
  void reset() {
    std::vector<std::uint32_t>().swap(directions_);
    std::vector<std::int32_t>().swap(lengths_);
  }

private:
  enum : std::uint32_t { kMatch = 1, kUp = 2, kLeft = 3 };  // from (i−1, j−1), (i−1, j), (i, j−1)
  static constexpr std::size_t kCellsPerWord = 16;             // 2 bits per band cell

  static Params checked(const Params& p) {
    IMUJOINT_CHECK(std::isfinite(p.epsilon) && p.epsilon > Scalar(0), "LcssAligner: epsilon = ", p.epsilon,
                   "; expected a finite tolerance > 0");
    IMUJOINT_CHECK(p.delta >= 1, "LcssAligner: delta = ", p.delta, " samples; expected >= 1");
    IMUJOINT_CHECK(p.window >= 0, "LcssAligner: window = ", p.window, " samples; expected >= 0 (0 = whole signal)");
    return p;
  }

  template <class D>
  static void checkSeries(const Eigen::MatrixBase<D>& s, const char* name) {
    IMUJOINT_CHECK(s.rows() == 1 || s.cols() == 1 || s.size() == 0, "LcssAligner::match: ", name, " is ", s.rows(),
                   "×", s.cols(), "; expected a vector");
    for (Eigen::Index i = 0; i < s.size(); ++i)
      IMUJOINT_CHECK(std::isfinite(s(i)), "LcssAligner::match: ", name, ": non-finite value ", s(i), " at sample ", i,
                     "; expected finite numbers (fill gaps first)");
  }

  /// Banded LCSS of x[0, nx) and y[0, ny) (nx, ny >= 1); appends the pairs
  /// (offset by xOff, yOff) and the window record; returns the number of pairs.
  Eigen::Index runWindow(const Scalar* x, Eigen::Index nx, const Scalar* y, Eigen::Index ny, Eigen::Index xOff,
                         Eigen::Index yOff, LcssMatch& out) {
    const Eigen::Index delta = params_.delta;
    const Eigen::Index c = delta - 1;      // band index k = j − i + c
    const Eigen::Index w = 2 * delta - 1;  // band width
    // Rows beyond ny + δ − 1 (columns beyond nx + δ − 1) cannot add a pair.
    const Eigen::Index rows = std::min(nx, ny + c), cols = std::min(ny, nx + c);
    const std::size_t stride = (static_cast<std::size_t>(w) + kCellsPerWord - 1) / kCellsPerWord;  // words per row
    const std::size_t words = static_cast<std::size_t>(rows) * stride;
    if (directions_.size() < words) directions_.resize(words);
    if (lengths_.size() < static_cast<std::size_t>(2 * w)) lengths_.resize(static_cast<std::size_t>(2 * w));
    std::int32_t* prev = lengths_.data();
    std::int32_t* cur = lengths_.data() + w;
    std::fill(prev, prev + w, 0);  // row 0: L(0, j) = 0
    const Scalar eps = params_.epsilon;

    for (Eigen::Index i = 1; i <= rows; ++i) {
      std::uint32_t* dir = directions_.data() + static_cast<std::size_t>(i - 1) * stride;
      std::fill(dir, dir + stride, 0u);
      const Eigen::Index kmin = std::max<Eigen::Index>(0, c + 1 - i);  // column j >= 1
      const Eigen::Index kmax = std::min(w - 1, cols - i + c);          // column j <= cols
      for (Eigen::Index k = 0; k < kmin; ++k) cur[k] = 0;              // L(i, j <= 0) = 0
      const Scalar xi = x[i - 1];
      std::uint32_t word = 0;
      const Eigen::Index jBase = i - 1 - c;  // y[jBase + k] = y[j − 1]; >= 0 for k >= kmin
      // L(i, j−1), carried in a register: 0 left of column 1, and at the band's left
      // edge (k = 0) the out-of-band L(i, i − δ) = L(i − 1, i − δ) = prev[0].
      std::int32_t left = kmin > 0 ? 0 : prev[0];
      for (Eigen::Index k = kmin; k <= kmax; ++k) {
        const std::int32_t up = prev[k + 1 < w ? k + 1 : w - 1];  // L(i−1, j), clamped at the band edge
        const bool isMatch = std::abs(xi - y[jBase + k]) < eps;
        const std::int32_t best = up >= left ? up : left;
        const std::int32_t value = isMatch ? prev[k] + 1 : best;
        const std::uint32_t code = isMatch ? kMatch : (up >= left ? kUp : kLeft);
        const auto cell = static_cast<std::size_t>(k);  // unsigned: / and % by 16 are shifts and masks
        word |= code << (2 * (cell % kCellsPerWord));   // in a register, stored once per 16 cells
        if (cell % kCellsPerWord == kCellsPerWord - 1) {
          dir[cell / kCellsPerWord] = word;
          word = 0;
        }
        cur[k] = value;
        left = value;
      }
      if (static_cast<std::size_t>(kmax) % kCellsPerWord != kCellsPerWord - 1)
        dir[static_cast<std::size_t>(kmax) / kCellsPerWord] = word;
      for (Eigen::Index k = kmax + 1; k < w; ++k) cur[k] = 0;  // beyond the last column: never read
      std::swap(prev, cur);
    }

    // L(nx, ny) = L(rows, cols), and (rows, cols) lies inside the band.
    Eigen::Index i = rows, j = cols, k = cols - rows + c;
    IMUJOINT_ASSERT(k >= 0 && k < w);
    const Eigen::Index length = prev[k];
    const std::size_t first = out.pairs.size();
    out.pairs.resize(first + static_cast<std::size_t>(length));
    Eigen::Index slot = length;
    while (slot > 0) {
      IMUJOINT_ASSERT(i >= 1 && j >= 1);
      const auto cell = static_cast<std::size_t>(k);
      const std::uint32_t packed = directions_[static_cast<std::size_t>(i - 1) * stride + cell / kCellsPerWord];
      const std::uint32_t d = (packed >> (2 * (cell % kCellsPerWord))) & 3u;
      if (d == kMatch) {
        out.pairs[first + static_cast<std::size_t>(--slot)] = {xOff + i - 1, yOff + j - 1};
        --i, --j;
      } else if (d == kUp) {
        if (k + 1 < w) --i, ++k;  // to (i−1, j)
        else --i, --j;            // (i−1, j) is outside row i−1's band: its value is at (i−1, j−1)
      } else {
        if (k > 0) --j, --k;  // to (i, j−1)
        else --i, --j;        // (i, j−1) is outside row i's band: its value is at (i−1, j−1)
      }
    }
    out.windows.push_back(LcssWindow{xOff, yOff, nx, ny, length});
    return length;
  }

  Params params_;
  std::vector<std::uint32_t> directions_;  // rows × ⌈(2δ − 1)/16⌉ words, 2 direction bits per band cell
  std::vector<std::int32_t> lengths_;     // two rows of band lengths
};

namespace detail {

template <bool First, class Derived>
typename Derived::PlainObject lcssSelect(const Eigen::MatrixBase<Derived>& series, const LcssMatch& match,
                                         const char* name) {
  const Eigen::Index need = match.pairs.empty() ? 0
                                                : 1 + (First ? match.pairs.back().first : match.pairs.back().second);
  IMUJOINT_CHECK(series.rows() >= need, name, ": series has ", series.rows(), " rows, the match uses row ", need - 1,
                 "; expected the series the match was computed on (or one as long)");
  typename Derived::PlainObject out(static_cast<Eigen::Index>(match.pairs.size()), series.cols());
  for (std::size_t k = 0; k < match.pairs.size(); ++k)
    out.row(static_cast<Eigen::Index>(k)) =
        series.row(First ? match.pairs[k].first : match.pairs[k].second);
  return out;
}

}  // namespace detail

/// The rows of a series kept by a match on its x side: row pairs[k].first for
/// every k (paper-pipeline.md §6: the IMU methods follow the first series'
/// indices). Works on any N×k series sampled like x. Throws imujoint::Error when
/// the series is too short for the match.
template <class Derived>
typename Derived::PlainObject keepMatchedX(const Eigen::MatrixBase<Derived>& series, const LcssMatch& match) {
  return detail::lcssSelect<true>(series, match, "keepMatchedX");
}

/// The rows kept on the y side: row pairs[k].second (the reference and the pedal
/// marker follow the second series' indices). Throws as keepMatchedX.
template <class Derived>
typename Derived::PlainObject keepMatchedY(const Eigen::MatrixBase<Derived>& series, const LcssMatch& match) {
  return detail::lcssSelect<false>(series, match, "keepMatchedY");
}

using LcssAlignerf = LcssAligner<float>;
using LcssAlignerd = LcssAligner<double>;

}  // namespace imujoint
