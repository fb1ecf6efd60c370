#pragma once
/// \file
/// Small rotation kernels shared by the parts: sinc-based exponential maps that
/// stay exact at zero angle and lose no precision for tiny angles.
#include <cmath>
#include <cstddef>
#include <type_traits>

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

/// Skew-symmetric matrix [v]x with [v]x·w = v × w.
template <class Scalar>
inline Mat3<Scalar> skew(const Vec3<Scalar>& v) {
  Mat3<Scalar> m;
  m << Scalar(0), -v.z(), v.y(), v.z(), Scalar(0), -v.x(), -v.y(), v.x(), Scalar(0);
  return m;
}

/// Rotation matrix of the rotation vector rv (axis rv/|rv|, angle |rv|):
/// Rodrigues' form c·I + s·[u]x + (1-c)·u·uᵀ, which is the paper's eq. 7.
/// Written with the half angle so that no 0/0 appears and small angles keep
/// full precision: s·u = a·rv with a = sin φ/φ = sinc(φ/2)·cos(φ/2), and
/// (1-c)·u·uᵀ = b·rv·rvᵀ with b = (1-cos φ)/φ² = ½·sinc²(φ/2).
template <class Scalar>
inline Mat3<Scalar> expMatrix(const Vec3<Scalar>& rv) {
  const SoraHalfAngle<Scalar> h(rv);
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
template <class Scalar>
inline Quat<Scalar> expQuaternion(const Vec3<Scalar>& rv) {
  const SoraHalfAngle<Scalar> h(rv);
  const Vec3<Scalar> v = (Scalar(0.5) * h.sincHalf) * rv;
  return Quat<Scalar>(h.cosHalf, v.x(), v.y(), v.z());
}

}  // namespace imujoint::detail
