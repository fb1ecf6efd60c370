#pragma once
/// \file
/// Inverse-trigonometric helpers that never return NaN for arguments pushed
/// just outside their domain by rounding, and the accurate rotation angle of a
/// rotation matrix (used by the reference angle, eqs. 9-10).
#include <algorithm>
#include <cmath>

#include "imujoint/core/types.hpp"

namespace imujoint::detail {

/// acos with its argument clamped to [-1, 1]: a cosine computed as
/// (tr - 1)/2 can land at 1 + 1e-16, where std::acos would return NaN.
/// Still only as accurate as acos is near ±1 (error ~ sqrt(eps) in the angle).
template <class Scalar>
inline Scalar clampedAcos(Scalar x) {
  return std::acos(std::clamp(x, Scalar(-1), Scalar(1)));
}

/// asin with its argument clamped to [-1, 1] (same reason as clampedAcos).
template <class Scalar>
inline Scalar clampedAsin(Scalar x) {
  return std::asin(std::clamp(x, Scalar(-1), Scalar(1)));
}

/// The vee of the skew part of m: (m32 - m23, m13 - m31, m21 - m12) in the
/// paper's 1-based indices (eq. 10). For a rotation by θ about u it is 2·sinθ·u.
template <class Scalar>
inline Vec3<Scalar> skewVee(const Mat3<Scalar>& m) {
  return Vec3<Scalar>(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
}

/// Rotation angle θ ∈ [0, π] of a rotation matrix as atan2(sin θ, cos θ) with
/// sin θ = |vee|/2 and cos θ = (tr - 1)/2. Both parts carry an absolute error of
/// a few eps, and atan2 turns that into an absolute angle error of a few eps
/// everywhere, including θ → 0 and θ → π where acos (eq. 9) and asin (eq. 10)
/// alone lose half the digits. Never NaN for finite input.
template <class Scalar>
inline Scalar rotationAngleAtan2(const Mat3<Scalar>& m) {
  const Scalar sinTheta = skewVee(m).norm() / Scalar(2);
  const Scalar cosTheta = (m.trace() - Scalar(1)) / Scalar(2);
  return std::atan2(sinTheta, cosTheta);
}

/// The paper's rotation angle exactly as written: eq. 9, θ = acos((tr - 1)/2),
/// and, when that argument leaves [-1, 1] by rounding, eq. 10:
/// θ = kπ + (-1)^k·|asin(|vee|/2)|, k = 1 if the acos argument is negative.
/// (The asin argument is clamped to [-1, 1] so that a non-rotation input
/// cannot produce NaN; for a rotation it is ≈ 0 whenever eq. 10 is used.)
template <class Scalar>
inline Scalar rotationAnglePaper(const Mat3<Scalar>& m) {
  const Scalar cosTheta = (m.trace() - Scalar(1)) / Scalar(2);
  if (std::abs(cosTheta) <= Scalar(1)) return std::acos(cosTheta);  // eq. 9
  const Scalar asinPart = std::abs(clampedAsin(skewVee(m).norm() / Scalar(2)));
  const Scalar pi = Scalar(kPi);
  return cosTheta < Scalar(0) ? pi - asinPart : asinPart;  // eq. 10, k = 1 / k = 0
}

}  // namespace imujoint::detail

namespace imujoint {

/// An angle in degrees wrapped to [0, 360).
template <class Scalar>
inline Scalar wrap360(Scalar deg) {
  Scalar w = std::fmod(deg, Scalar(360));
  if (w < Scalar(0)) w += Scalar(360);
  return w >= Scalar(360) ? Scalar(0) : w;  // -1e-20 + 360 rounds to 360
}

}  // namespace imujoint
