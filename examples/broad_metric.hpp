#pragma once
// The BROAD inclination metric, shared by evaluate_broad and evaluate_robust so
// that both programs score the same thing (docs/eskf-evaluation.md,
// docs/robust-eskf.md).
//
// Inclination error = angle between the estimated and the optical "up" axis in
// the body frame (up = q⁻¹·e_z for q sensor -> ENU); RMSE over samples with
// movement == 1 and a finite optical quaternion.
#include <cmath>

#include <Eigen/Dense>
#include <imujoint/core/types.hpp>

namespace imujoint::examples {

/// up: N×3 estimated up axes (body frame, any length > 0); truth: N×5 columns
/// opt_qw, opt_qx, opt_qy, opt_qz, movement. Returns degrees (NaN if no sample counts).
inline double inclinationRmse(const Samples3<double>& up, const Eigen::MatrixXd& truth) {
  double sum = 0;
  long n = 0;
  for (Eigen::Index i = 0; i < up.rows(); ++i) {
    if (truth(i, 4) != 1.0 || !truth.row(i).head<4>().allFinite()) continue;
    const Quat<double> qOpt(truth(i, 0), truth(i, 1), truth(i, 2), truth(i, 3));
    const Eigen::Vector3d upOpt = qOpt.normalized().conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d e = up.row(i).transpose();
    const double angle = std::atan2(e.cross(upOpt).norm(), e.dot(upOpt));
    sum += angle * angle;
    ++n;
  }
  return n > 0 ? std::sqrt(sum / double(n)) * kDegPerRad : std::nan("");
}

}  // namespace imujoint::examples
