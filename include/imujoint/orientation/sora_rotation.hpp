#pragma once
/// \file
/// SORA: the rotation of one gyroscope sample (paper eqs. 5-7).
///
/// The three angular rates of one sample are taken as simultaneous: one rotation
/// about the axis u = ω/|ω| (eq. 5) by the angle φ = |ω|·Ts (eq. 6). The result
/// turns the sensor frame at sample n into the frame at n+1, expressed in the
/// frame at n, so an orientation (body → global) advances as R[n+1] = R[n]·R_sora.
#include <cmath>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint {

template <class Scalar>
class SoraRotation {
public:
  /// omega: angular velocity (rad/s, sensor frame); ts: sample time (s, > 0).
  template <class Derived>
  SoraRotation(const Eigen::MatrixBase<Derived>& omega, Scalar ts) {
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 3)
    detail::checkSampleTime(ts);
    IMUJOINT_CHECK(omega.allFinite(), "SoraRotation: angular velocity (", omega(0), ", ", omega(1), ", ",
                   omega(2), ") rad/s is not finite; expected finite rates");
    rotationVector_ = omega.template cast<Scalar>() * ts;
  }

  /// Rotation vector φ·u (rad).
  const Vec3<Scalar>& rotationVector() const { return rotationVector_; }
  /// φ = |ω|·Ts (eq. 6), rad.
  Scalar angle() const { return rotationVector_.norm(); }
  /// u = ω/|ω| (eq. 5); the x axis when ω = 0 (any axis is exact there).
  Vec3<Scalar> axis() const {
    const Scalar n = angle();
    return n > Scalar(0) ? Vec3<Scalar>(rotationVector_ / n) : Vec3<Scalar>::UnitX();
  }
  /// The rotation matrix of eq. 7.
  Mat3<Scalar> matrix() const { return expMatrix(rotationVector_); }
  /// The same rotation as a unit quaternion (Hamilton, w first).
  Quat<Scalar> quaternion() const { return expQuaternion(rotationVector_); }

private:
  Vec3<Scalar> rotationVector_;
};

using SoraRotationf = SoraRotation<float>;
using SoraRotationd = SoraRotation<double>;

}  // namespace imujoint
