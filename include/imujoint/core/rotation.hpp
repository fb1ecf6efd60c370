#pragma once
/// \file
/// Small rotation kernels shared by the parts: sinc-based exponential maps that
/// stay exact at zero angle and lose no precision for tiny angles.
#include <cmath>
#include <limits>

#include "imujoint/core/types.hpp"

namespace imujoint::detail {

/// sin(x)/x, exact at 0 and accurate for tiny |x| (Taylor below eps^(1/4),
/// where the next term is below rounding).
template <class Scalar>
inline Scalar sinc(Scalar x) {
  using std::sqrt;
  static const Scalar kTaylorBelow = sqrt(sqrt(std::numeric_limits<Scalar>::epsilon()));
  if (std::abs(x) < kTaylorBelow) {
    const Scalar x2 = x * x;
    return Scalar(1) - x2 / Scalar(6) + x2 * x2 / Scalar(120);
  }
  return std::sin(x) / x;
}

/// Skew-symmetric matrix [v]x with [v]x·w = v × w.
template <class Scalar>
inline Mat3<Scalar> skew(const Vec3<Scalar>& v) {
  Mat3<Scalar> m;
  m << Scalar(0), -v.z(), v.y(), v.z(), Scalar(0), -v.x(), -v.y(), v.x(), Scalar(0);
  return m;
}

/// Rotation matrix of the rotation vector rv (axis rv/|rv|, angle |rv|):
/// Rodrigues' form c·I + s·[u]x + (1-c)·u·uᵀ, which is the paper's eq. 7.
/// Written with sinc so that no 0/0 appears: s·u = sinc(φ)·rv and
/// (1-c)·u·uᵀ = ½·sinc²(φ/2)·rv·rvᵀ (since 1-c = 2·sin²(φ/2)).
template <class Scalar>
inline Mat3<Scalar> expMatrix(const Vec3<Scalar>& rv) {
  const Scalar angle = rv.norm();
  const Scalar sincHalf = sinc(angle / Scalar(2));
  const Scalar a = sinc(angle);                              // sin φ / φ
  const Scalar b = Scalar(0.5) * sincHalf * sincHalf;        // (1 - cos φ) / φ²
  const Scalar c = Scalar(1) - b * angle * angle;            // cos φ, via 1 - 2 sin²(φ/2)
  Mat3<Scalar> r = b * (rv * rv.transpose());
  r.diagonal().array() += c;
  r(0, 1) -= a * rv.z();
  r(1, 0) += a * rv.z();
  r(0, 2) += a * rv.y();
  r(2, 0) -= a * rv.y();
  r(1, 2) -= a * rv.x();
  r(2, 1) += a * rv.x();
  return r;
}

/// Unit quaternion of the rotation vector rv: [cos(φ/2), ½·sinc(φ/2)·rv].
template <class Scalar>
inline Quat<Scalar> expQuaternion(const Vec3<Scalar>& rv) {
  const Scalar half = rv.norm() / Scalar(2);
  const Vec3<Scalar> v = (Scalar(0.5) * sinc(half)) * rv;
  return Quat<Scalar>(std::cos(half), v.x(), v.y(), v.z());
}

}  // namespace imujoint::detail
