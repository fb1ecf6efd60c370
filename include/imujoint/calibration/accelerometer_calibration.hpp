#pragma once
/// \file
/// AccelerometerCalibration<S>: an accelerometer's offset and per-axis scale from a few
/// still poses whose rotations are known (docs/pipeline.md §5b): the multi-position
/// calibration, with the poses of the paper's alignment recording (state 0 and the three
/// holds) and their rotations from the gyro.
///
/// Why: a MEMS accelerometer's offset (BMI160: up to 40 mg per axis) reads as tilt: 0.02 g
/// perpendicular to gravity tilts the up axis by 1.1°, every orientation filter alike, and the
/// knee angle by the difference of the two sensors' tilts (up to 1.5° mean per-cycle error on
/// simulated sessions). In one pose the offset perpendicular to gravity cannot be told from a
/// tilt; in poses turned about different axes it can: at still pose s the specific force is
///   f_s = D·(A_sᵀ·g_0) + b,
/// with A_s the rotation of pose s relative to pose 0 in the body frame (gyro-integrated;
/// A_0 = I), g_0 gravity in the body frame at pose 0, b the offset and D = I + diag(k) the scale.
/// g_0 (3), b (3) and k (3) are found by Gauss–Newton on all poses, each residual weighted by
/// its own error, with a Gaussian prior on k (the sensitivity tolerance); 4 poses give 12
/// equations for the 9 unknowns. The scale common to the three axes is confounded with |g_0|:
/// it is tied to 0 and |g_0| takes it, so no value of local gravity is assumed.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/error.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint {

/// Parameters of estimateAccelerometerCalibration.
struct AccelerometerCalibrationParams {
  /// [1] prior standard deviation of each axis' scale error (MEMS sensitivity tolerance, BMI160 ±1 %).
  /// Default 0.01.
  double scalePriorSigma = 0.01;
  /// [m/s²] largest predicted standard deviation (per axis, RMS) of the offset for the estimate to be
  /// usable: above it the poses do not determine the offset (turns about one axis, too few poses) and
  /// the calibration is returned unusable. Default 0.05 (0.3° of tilt).
  double maxOffsetSigma = 0.05;
  /// [m/s²] largest plausible offset magnitude; a larger estimate means the poses were not still or the
  /// rotations are wrong, and the calibration is returned unusable. Default 2 (0.2 g).
  double maxOffset = 2.0;
  /// Gauss–Newton steps (the model is bilinear in g_0 and k; 3 reach rounding). Default 5.
  int iterations = 5;

  void validate() const {
    IMUJOINT_CHECK(std::isfinite(scalePriorSigma) && scalePriorSigma > 0.0, "AccelerometerCalibrationParams.scalePriorSigma = ",
                   scalePriorSigma, ", expected finite and > 0");
    IMUJOINT_CHECK(std::isfinite(maxOffsetSigma) && maxOffsetSigma > 0.0, "AccelerometerCalibrationParams.maxOffsetSigma = ",
                   maxOffsetSigma, " m/s^2, expected finite and > 0");
    IMUJOINT_CHECK(std::isfinite(maxOffset) && maxOffset > 0.0, "AccelerometerCalibrationParams.maxOffset = ", maxOffset,
                   " m/s^2, expected finite and > 0");
    IMUJOINT_CHECK(iterations >= 1 && iterations <= 100, "AccelerometerCalibrationParams.iterations = ", iterations,
                   ", expected 1..100");
  }
};

/// An accelerometer's calibration: corrected = (measured − offset) ./ scale, per axis, body frame.
/// The default is the identity (no correction).
template <class Scalar>
struct AccelerometerCalibration {
  Vec3<Scalar> offset = Vec3<Scalar>::Zero();  ///< [m/s²] b, body frame
  Vec3<Scalar> scale = Vec3<Scalar>::Ones();   ///< [1] 1 + k per axis (the part common to all three is left at 1)
  /// [m/s²] predicted RMS per axis of the offset's error (from the fit's normal matrix); 0 for a default
  /// (identity) calibration; a refused estimate keeps the value that refused it (infinite when undetermined).
  Scalar offsetSigma = Scalar(0);
  /// [m/s²] RMS of the weighted fit's residuals (as measured, not divided by their predicted errors).
  Scalar residual = Scalar(0);
  /// false when the estimate was refused (see note); it then is the identity.
  bool usable = true;
  std::string note;  ///< why it was refused (empty when usable)

  bool isIdentity() const { return offset.isZero(0) && scale.isOnes(0); }
  /// Throws imujoint::Error, naming `what` and the values, unless the offset is finite and below 20 m/s²
  /// (2 g) and every scale within (0.5, 2).
  void validate(const char* what) const {
    IMUJOINT_CHECK(offset.allFinite() && offset.norm() <= Scalar(20) && scale.allFinite() && (scale.array() > Scalar(0.5)).all() &&
                       (scale.array() < Scalar(2)).all(),
                   what, ": offset (", offset.x(), ", ", offset.y(), ", ", offset.z(), ") m/s^2 and scale (", scale.x(), ", ",
                   scale.y(), ", ", scale.z(), "); expected a finite offset below 20 m/s^2 and each scale within (0.5, 2)");
  }
  /// The same calibration in another scalar type.
  template <class T>
  AccelerometerCalibration<T> cast() const {
    AccelerometerCalibration<T> c;
    c.offset = offset.template cast<T>();
    c.scale = scale.template cast<T>();
    c.offsetSigma = T(offsetSigma);
    c.residual = T(residual);
    c.usable = usable;
    c.note = note;
    return c;
  }
  /// The corrected specific force of one sample (a 3-vector of any scalar type, row or column).
  template <class D>
  Vec3<Scalar> apply(const Eigen::MatrixBase<D>& measured) const {
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(D, 3)
    const Vec3<Scalar> v = measured.template cast<Scalar>();
    return (v - offset).cwiseQuotient(scale);
  }
  /// Every row of an N×3 series (m/s²) corrected.
  template <class D>
  Samples3<Scalar> applyAll(const Eigen::MatrixBase<D>& measured) const {
    detail::checkCols(measured, 3, "AccelerometerCalibration::applyAll");
    Samples3<Scalar> out(measured.rows(), 3);
    for (Eigen::Index i = 0; i < measured.rows(); ++i) out.row(i) = apply(measured.row(i).transpose()).transpose();
    return out;
  }
};

/// The calibration from S >= 3 still poses: meanForce[s] the mean accelerometer reading at pose s
/// (m/s², body frame), rotation[s] the rotation of pose s relative to pose 0 in the body frame
/// (A_s: a vector v of pose s's body frame is A_s·v in pose 0's; rotation[0] = I), forceSigma[s] the
/// error of meanForce[s] per axis (m/s²: the reading's spread over √count, and the rotation's error
/// times g). Throws imujoint::Error for bad input (sizes, non-finite values, a matrix that is not a
/// rotation, a sigma that is not > 0); returns an unusable identity, with a note, when the poses do
/// not determine the offset (maxOffsetSigma) or the offset is implausible (maxOffset).
template <class Scalar>
AccelerometerCalibration<Scalar> estimateAccelerometerCalibration(const std::vector<Vec3<Scalar>>& meanForce,
                                                                   const std::vector<Mat3<Scalar>>& rotation,
                                                                   const std::vector<Scalar>& forceSigma,
                                                                   const AccelerometerCalibrationParams& p = {}) {
  p.validate();
  const std::size_t poses = meanForce.size();
  IMUJOINT_CHECK(poses >= 3, "estimateAccelerometerCalibration: ", poses,
                 " poses; expected at least 3 (9 unknowns: 3 poses give 9 equations, 4 give 12; the scale prior helps)");
  IMUJOINT_CHECK(rotation.size() == poses && forceSigma.size() == poses, "estimateAccelerometerCalibration: ", poses,
                 " forces, ", rotation.size(), " rotations and ", forceSigma.size(), " sigmas; expected one of each per pose");
  for (std::size_t s = 0; s < poses; ++s) {
    IMUJOINT_CHECK(meanForce[s].allFinite(), "estimateAccelerometerCalibration: force of pose ", s, " is not finite");
    IMUJOINT_CHECK(std::isfinite(double(forceSigma[s])) && forceSigma[s] > Scalar(0),
                   "estimateAccelerometerCalibration: sigma of pose ", s, " = ", forceSigma[s], "; expected finite and > 0");
    const Mat3<Scalar>& a = rotation[s];
    IMUJOINT_CHECK(a.allFinite() && (a.transpose() * a - Mat3<Scalar>::Identity()).norm() <= Scalar(1e-3) &&
                       a.determinant() > Scalar(0),
                   "estimateAccelerometerCalibration: rotation of pose ", s, " is not a rotation matrix");
  }
  using V9 = Eigen::Matrix<double, 9, 1>;
  using M9 = Eigen::Matrix<double, 9, 9>;
  V9 x = V9::Zero();  // g_0, b, k
  x.head<3>() = meanForce[0].template cast<double>();
  const double prior = 1.0 / (p.scalePriorSigma * p.scalePriorSigma);
  M9 normal = M9::Zero();
  for (int it = 0; it < p.iterations; ++it) {
    normal.setZero();
    V9 rhs = V9::Zero();
    for (std::size_t s = 0; s < poses; ++s) {
      const Mat3<double> at = rotation[s].template cast<double>().transpose();
      const Vec3<double> gs = at * Vec3<double>(x.head<3>());
      const Vec3<double> k = x.tail<3>();
      Eigen::Matrix<double, 3, 9> j;
      j.leftCols<3>() = (Vec3<double>::Ones() + k).asDiagonal() * at;
      j.middleCols<3>(3).setIdentity();
      j.rightCols<3>() = gs.asDiagonal();
      const Vec3<double> r = meanForce[s].template cast<double>() - (gs + k.cwiseProduct(gs) + Vec3<double>(x.segment<3>(3)));
      const double w = 1.0 / (double(forceSigma[s]) * double(forceSigma[s]));
      normal += w * j.transpose() * j;
      rhs += w * j.transpose() * r;
    }
    normal.bottomRightCorner<3, 3>() += prior * Mat3<double>::Identity();
    rhs.tail<3>() -= prior * x.tail<3>();
    // The scale common to all axes and |g_0| are one unknown: the data are flat along it. Tie the mean of k
    // to 0 with the weight the data give a scale (the g_0 block's weight times |g_0|², the force a scale
    // change moves), so that the direction is as well determined as the others and a very precise
    // recording does not read as an undetermined one.
    const Vec3<double> third = Vec3<double>::Constant(1.0 / 3.0);
    const double tie = normal.diagonal().head<3>().maxCoeff() * Vec3<double>(x.head<3>()).squaredNorm();
    normal.bottomRightCorner<3, 3>() += tie * third * third.transpose();
    rhs.tail<3>() -= tie * third * third.dot(x.tail<3>());
    x += normal.ldlt().solve(rhs);
  }
  AccelerometerCalibration<Scalar> out;
  // covariance from the eigenvalues: a direction the poses do not determine has a (near) zero eigenvalue,
  // where a Cholesky solve would return rounding
  const Eigen::SelfAdjointEigenSolver<M9> eig(normal);
  const V9 lambda = eig.eigenvalues();
  double offsetSigma = std::numeric_limits<double>::infinity();
  if (eig.info() == Eigen::Success && lambda.minCoeff() > 1e-12 * lambda.maxCoeff()) {
    const M9 covariance = eig.eigenvectors() * lambda.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
    offsetSigma = std::sqrt(std::max(0.0, covariance.block<3, 3>(3, 3).trace() / 3.0));
  }
  double residual = 0;
  for (std::size_t s = 0; s < poses; ++s) {
    const Vec3<double> gs = rotation[s].template cast<double>().transpose() * Vec3<double>(x.head<3>());
    const Vec3<double> pred = gs + Vec3<double>(x.tail<3>()).cwiseProduct(gs) + Vec3<double>(x.segment<3>(3));
    residual += (meanForce[s].template cast<double>() - pred).squaredNorm();
  }
  out.residual = Scalar(std::sqrt(residual / double(3 * poses)));
  out.offsetSigma = Scalar(offsetSigma);
  const Vec3<double> offset = x.segment<3>(3);
  if (!x.allFinite() || !(offsetSigma <= p.maxOffsetSigma)) {
    out = AccelerometerCalibration<Scalar>{};
    out.usable = false;
    out.offsetSigma = Scalar(offsetSigma);
    out.note = "the poses do not determine the accelerometer offset (predicted error " + std::to_string(offsetSigma) +
               " m/s^2 per axis, more than " + std::to_string(p.maxOffsetSigma) + "): turns about different axes are needed";
    return out;
  }
  if (!(offset.norm() <= p.maxOffset)) {
    out = AccelerometerCalibration<Scalar>{};
    out.usable = false;
    out.offsetSigma = Scalar(offsetSigma);
    out.note = "implausible accelerometer offset " + std::to_string(offset.norm()) + " m/s^2 (more than " +
               std::to_string(p.maxOffset) + "): the poses were not still, or their rotations are wrong";
    return out;
  }
  out.offset = offset.template cast<Scalar>();
  out.scale = (Vec3<double>::Ones() + Vec3<double>(x.tail<3>())).template cast<Scalar>();
  return out;
}

using AccelerometerCalibrationf = AccelerometerCalibration<float>;
using AccelerometerCalibrationd = AccelerometerCalibration<double>;

}  // namespace imujoint
