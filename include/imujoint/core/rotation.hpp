#pragma once
/// \file
/// The SO(3) kernel shared by every part: skew/vee, the exponential map (matrix
/// and quaternion), the logarithm (rotation vector) and the rotation angle.
/// Each is exact at zero angle, loses no precision for tiny angles and never
/// returns NaN for finite input.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <type_traits>

#include "imujoint/core/angles.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint::detail {

/// Horner evaluation of c[0] + c[1]·x + ... + c[N-1]·x^(N-1).
template <class Scalar, std::size_t N>
inline Scalar horner(const double (&c)[N], Scalar x) {
  Scalar r = Scalar(c[N - 1]);
  for (std::size_t k = N - 1; k-- > 0;) r = r * x + Scalar(c[k]);
  return r;
}

/// The half-angle cosine of the rotation vector rv and the factor
/// sinc(φ/2) = sin(φ/2)/(φ/2), shared by both forms (and by eq. 7 through
/// sin φ = 2·sin(φ/2)·cos(φ/2), 1 - cos φ = 2·sin²(φ/2)).
///
/// Why a polynomial: per gyro sample φ/2 = |ω|·Ts/2 is small (0.1 rad at
/// 20 rad/s and 100 Hz), and for |φ/2| <= 0.25 the Taylor series of sinc and
/// cos in h² = (φ/2)², cut where the first dropped term is below half an ulp
/// (double: h¹⁰ for sinc, h¹² for cos; float: h⁶ and h⁸), give the same values as
/// std::sin/std::cos to rounding at a fraction of the cost of a sincos call, exactly
/// 1 at ω = 0 and with no 0/0. Larger angles use std::sin/std::cos.
template <class Scalar>
struct SoraHalfAngle {
  Scalar halfSquared;  ///< (φ/2)²
  Scalar cosHalf;      ///< cos(φ/2)
  Scalar sincHalf;     ///< sin(φ/2)/(φ/2); sin²(φ/2) = halfSquared·sincHalf²

  explicit SoraHalfAngle(const Vec3<Scalar>& rv) {
    // 1/(2k+1)! and 1/(2k)! with alternating signs.
    static constexpr double kSincD[] = {1.0, -1.0 / 6, 1.0 / 120, -1.0 / 5040, 1.0 / 362880, -1.0 / 39916800};
    static constexpr double kCosD[] = {1.0,          -1.0 / 2,       1.0 / 24,         -1.0 / 720,
                                       1.0 / 40320, -1.0 / 3628800, 1.0 / 479001600};
    static constexpr double kSincF[] = {1.0, -1.0 / 6, 1.0 / 120, -1.0 / 5040};
    static constexpr double kCosF[] = {1.0, -1.0 / 2, 1.0 / 24, -1.0 / 720, 1.0 / 40320};
    // The polynomial needs only (φ/2)² = |rv|²/4: no square root on the common path.
    halfSquared = Scalar(0.25) * rv.squaredNorm();
    if (halfSquared <= Scalar(0.0625)) {  // φ/2 <= 0.25
      if constexpr (std::is_same_v<Scalar, float>) {
        sincHalf = horner(kSincF, halfSquared);
        cosHalf = horner(kCosF, halfSquared);
      } else {
        sincHalf = horner(kSincD, halfSquared);
        cosHalf = horner(kCosD, halfSquared);
      }
    } else {
      const Scalar half = Scalar(0.5) * rv.norm();
      cosHalf = std::cos(half);
      sincHalf = std::sin(half) / half;
    }
  }
};

/// sin(x)/x, exact at 0 and accurate to rounding for tiny |x|.
template <class Scalar>
inline Scalar sinc(Scalar x) {
  static constexpr double kSinc[] = {1.0, -1.0 / 6, 1.0 / 120, -1.0 / 5040, 1.0 / 362880, -1.0 / 39916800};
  const Scalar x2 = x * x;
  return x2 <= Scalar(0.0625) ? horner(kSinc, x2) : std::sin(x) / x;
}

}  // namespace imujoint::detail

namespace imujoint {

/// Skew-symmetric matrix [v]x with [v]x·w = v × w.
template <class Derived>
inline Mat3<typename Derived::Scalar> skew(const Eigen::MatrixBase<Derived>& v) {
  using Scalar = typename Derived::Scalar;
  Mat3<Scalar> m;
  m << Scalar(0), -v.z(), v.y(), v.z(), Scalar(0), -v.x(), -v.y(), v.x(), Scalar(0);
  return m;
}

/// Rotation matrix of the rotation vector rv (axis rv/|rv|, angle |rv|):
/// Rodrigues' form c·I + s·[u]x + (1-c)·u·uᵀ, which is the paper's eq. 7.
/// Written with the half angle so that no 0/0 appears and small angles keep
/// full precision: s·u = a·rv with a = sin φ/φ = sinc(φ/2)·cos(φ/2), and
/// (1-c)·u·uᵀ = b·rv·rvᵀ with b = (1-cos φ)/φ² = ½·sinc²(φ/2).
template <class Derived>
inline Mat3<typename Derived::Scalar> expMatrix(const Eigen::MatrixBase<Derived>& rvIn) {
  using Scalar = typename Derived::Scalar;
  const Vec3<Scalar> rv = rvIn;
  const detail::SoraHalfAngle<Scalar> h(rv);
  const Scalar a = h.sincHalf * h.cosHalf;
  const Scalar b = Scalar(0.5) * h.sincHalf * h.sincHalf;
  const Scalar c = Scalar(1) - Scalar(4) * h.halfSquared * b;  // cos φ = 1 - 2·sin²(φ/2)
  const Scalar x = rv.x(), y = rv.y(), z = rv.z();
  Mat3<Scalar> r;
  r << c + b * x * x, b * x * y - a * z, b * x * z + a * y,  //
      b * x * y + a * z, c + b * y * y, b * y * z - a * x,   //
      b * x * z - a * y, b * y * z + a * x, c + b * z * z;
  return r;
}

/// Unit quaternion of the rotation vector rv: [cos(φ/2), ½·sinc(φ/2)·rv].
template <class Derived>
inline Quat<typename Derived::Scalar> expQuaternion(const Eigen::MatrixBase<Derived>& rvIn) {
  using Scalar = typename Derived::Scalar;
  const Vec3<Scalar> rv = rvIn;
  const detail::SoraHalfAngle<Scalar> h(rv);
  const Vec3<Scalar> v = (Scalar(0.5) * h.sincHalf) * rv;
  return Quat<Scalar>(h.cosHalf, v.x(), v.y(), v.z());
}


/// vee of the antisymmetric part of m: vee((m - mᵀ)/2), so vee(skew(v)) = v.
/// For a rotation by θ about u it is sin θ·u.
template <class Derived>
inline Vec3<typename Derived::Scalar> vee(const Eigen::MatrixBase<Derived>& m) {
  using Scalar = typename Derived::Scalar;
  return Scalar(0.5) * Vec3<Scalar>(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
}

/// Rotation vector (axis · angle, angle in [0, π]) of a unit quaternion, the
/// inverse of expQuaternion: 2·atan2(|v|, w)/|v| · v with the sign of q chosen
/// so that w >= 0 (the short way round). atan2 keeps full precision at every
/// angle; below |v| = 1e-6 the series 2/w·(1 - |v|²/(3w²))·v is used (no 0/0).
template <class Scalar>
inline Vec3<Scalar> logQuaternion(const Quat<Scalar>& q) {
  static_assert(std::is_floating_point_v<Scalar>, "logQuaternion: floating-point scalar");
  const Scalar sign = q.w() < Scalar(0) ? Scalar(-1) : Scalar(1);
  const Vec3<Scalar> v = sign * q.vec();
  const Scalar w = sign * q.w();
  const Scalar n2 = v.squaredNorm();
  if (n2 < Scalar(1e-12)) return (Scalar(2) / w * (Scalar(1) - n2 / (Scalar(3) * w * w))) * v;
  const Scalar n = std::sqrt(n2);
  return (Scalar(2) * std::atan2(n, w) / n) * v;
}

/// Rotation vector of a rotation matrix, the inverse of expMatrix. Goes through
/// Eigen's quaternion conversion, which picks the largest diagonal pivot and so
/// stays accurate near π, where the vee of the matrix vanishes.
template <class Derived>
inline Vec3<typename Derived::Scalar> logMatrix(const Eigen::MatrixBase<Derived>& r) {
  using Scalar = typename Derived::Scalar;
  return logQuaternion(Quat<Scalar>(Mat3<Scalar>(r)));
}

/// Which formula turns a rotation matrix into its rotation angle θ.
enum class AngleFormula {
  /// Default. θ = atan2(|vee|/2, (tr - 1)/2): absolute error of a few eps at
  /// every angle, exact at 0 and π, never NaN. Equal to eqs. 9-10 to rounding
  /// wherever those are accurate.
  Robust,
  /// The paper exactly as written: θ = acos((tr - 1)/2) (eq. 9), eq. 10 when the
  /// argument leaves [-1, 1]. Its angle error grows to ~sqrt(eps) (1e-8 rad in
  /// double, 3e-4 rad in float) near 0 and π, where acos is ill-conditioned.
  Paper
};

/// Rotation angle θ ∈ [0, π] of a 3×3 rotation matrix (eqs. 9-10 of the paper
/// with AngleFormula::Paper).
template <class Derived>
inline typename Derived::Scalar rotationAngle(const Eigen::MatrixBase<Derived>& rIn,
                                              AngleFormula formula = AngleFormula::Robust) {
  const Mat3<typename Derived::Scalar> r = rIn;
  return formula == AngleFormula::Robust ? detail::rotationAngleAtan2(r) : detail::rotationAnglePaper(r);
}

/// Rotation angle θ ∈ [0, π] of a unit quaternion (either sign).
template <class Scalar>
inline Scalar rotationAngle(const Quat<Scalar>& q) {
  static_assert(std::is_floating_point_v<Scalar>, "rotationAngle: floating-point scalar");
  return Scalar(2) * std::atan2(q.vec().norm(), std::abs(q.w()));
}

}  // namespace imujoint
