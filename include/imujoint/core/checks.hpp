#pragma once
/// \file
/// Reusable always-on checks of user input (each throws imujoint::Error).
#include <cmath>
#include <cstddef>

#include <Eigen/Core>

#include "imujoint/core/error.hpp"

namespace imujoint::detail {

/// Sample time: finite and > 0.
template <class Scalar>
inline void checkSampleTime(Scalar ts, const char* name = "Ts") {
  IMUJOINT_CHECK(std::isfinite(ts) && ts > Scalar(0), name, " = ", ts,
                 " s: expected a finite sample time > 0");
}

/// Sample rate in Hz: finite and > 0 (`name` is the part that takes it).
template <class Scalar>
inline void checkSampleRate(Scalar rateHz, const char* name) {
  IMUJOINT_CHECK(std::isfinite(rateHz) && rateHz > Scalar(0), name, ": sample rate = ", rateHz,
                 " Hz, expected a finite rate > 0");
}

/// Every entry finite; names the first bad row (sample index) and column.
template <class Derived>
inline void checkFinite(const Eigen::MatrixBase<Derived>& m, const char* name) {
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      IMUJOINT_CHECK(std::isfinite(m(r, c)), name, ": non-finite value ", m(r, c), " at sample ", r,
                     ", column ", c, "; expected finite numbers");
}

/// At least `minRows` samples.
template <class Derived>
inline void checkRows(const Eigen::MatrixBase<Derived>& m, Eigen::Index minRows, const char* name) {
  IMUJOINT_CHECK(m.rows() >= minRows, name, ": ", m.rows(), " samples, expected at least ", minRows);
}

/// Exactly `cols` columns (a run-time sized input).
template <class Derived>
inline void checkCols(const Eigen::MatrixBase<Derived>& m, Eigen::Index cols, const char* name) {
  IMUJOINT_CHECK(m.cols() == cols, name, ": ", m.cols(), " columns, expected ", cols);
}

/// Rows [start, start + length) lie inside the series and length >= 1.
template <class Derived>
inline void checkWindow(const Eigen::MatrixBase<Derived>& samples, Eigen::Index start, Eigen::Index length,
                        const char* name) {
  IMUJOINT_CHECK(length >= 1, name, ": window length ", length, ", expected >= 1");
  IMUJOINT_CHECK(start >= 0 && start + length <= samples.rows(), name, ": window [", start, ", ",
                 start + length, ") does not fit in ", samples.rows(), " samples; expected 0 <= start and start + length <= samples");
}

/// Every entry of rows [begin, end) finite; names the absolute sample index.
template <class Derived>
inline void checkFiniteRows(const Eigen::MatrixBase<Derived>& m, Eigen::Index begin, Eigen::Index end,
                            const char* name) {
  for (Eigen::Index r = begin; r < end; ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      IMUJOINT_CHECK(std::isfinite(m(r, c)), name, ": non-finite value ", m(r, c), " at sample ", r, ", column ", c,
                     "; expected finite numbers");
}

}  // namespace imujoint::detail
