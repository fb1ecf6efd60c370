#pragma once
/// \file
/// Crank angle from the pedal marker (paper §2.6, eq. 16; paper-pipeline.md §7):
///   ψ[n] = atan2(x[n] − x₀, z[n] − z₀)
/// in the lab frame (x forward, z up, crank axis along y through (x₀, ·, z₀)):
/// 0 = pedal at the top, +π/2 = forward; pedalling forward makes ψ increase.
/// The paper takes the crank-axis offsets (x₀, z₀) as known; here they are
/// estimated from the marker path when not given: an algebraic (Kåsa) circle fit
/// in the x–z plane, refined by a geometric (orthogonal-distance) Gauss–Newton
/// fit, skipping occluded (NaN) frames. The paper's figures plot
/// 360° − wrap360(ψ) (figureCrankAngleDeg).
#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Dense>

#include "imujoint/core/angles.hpp"
#include "imujoint/core/error.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint {

/// Circle fitted to the pedal-marker path in the x–z plane.
template <class Scalar>
struct CrankCircle {
  Eigen::Matrix<Scalar, 2, 1> centre = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< [m] (x₀, z₀), lab
  Scalar radius = Scalar(0);       ///< [m] crank radius seen by the marker
  Scalar rmsResidual = Scalar(0);  ///< [m] RMS of |p − centre| − radius over the frames used
  Eigen::Index frames = 0;         ///< frames used (finite x and z)
};

namespace detail {

template <class Derived>
void checkPedalPath(const Eigen::MatrixBase<Derived>& pedal, const char* name) {
  IMUJOINT_CHECK(pedal.cols() == 3, name, ": pedal marker has ", pedal.cols(), " columns; expected 3 (x, y, z)");
  for (Eigen::Index i = 0; i < pedal.rows(); ++i)
    for (Eigen::Index c = 0; c < 3; ++c)
      IMUJOINT_CHECK(!std::isinf(pedal(i, c)), name, ": pedal marker has an infinite value at frame ", i,
                     ", column ", c, "; expected finite coordinates or NaN (occluded)");
}

}  // namespace detail

/// Fits the crank circle to the finite frames of an N×3 pedal-marker path (m, lab).
///
/// 1. Algebraic fit (Kåsa): with u, v the x, z coordinates centred on their mean
///    and scaled by their RMS distance s, least squares of u² + v² + D·u + E·v + F = 0
///    (a 3×3 normal system; centre (−D/2, −E/2), r² = (D² + E²)/4 − F).
/// 2. Geometric fit: Gauss–Newton on the residuals |p_i − c| − r from there, each
///    step halved until the sum of squares decreases, stopping when the step is
///    below 1e-12·s (at most 100 iterations). The Kåsa fit is biased towards small
///    circles on short noisy arcs; the geometric fit is the maximum-likelihood
///    circle for isotropic Gaussian noise.
/// Throws imujoint::Error (naming the cause) for a column count other than 3, ±Inf,
/// fewer than 3 finite frames, or a (nearly) collinear path.
template <class Derived>
CrankCircle<typename Derived::Scalar> fitCrankCircle(const Eigen::MatrixBase<Derived>& pedal) {
  using Scalar = typename Derived::Scalar;
  detail::checkPedalPath(pedal, "fitCrankCircle");
  const auto usable = [&](Eigen::Index i) { return std::isfinite(pedal(i, 0)) && std::isfinite(pedal(i, 2)); };
  Eigen::Index count = 0;
  double mx = 0.0, mz = 0.0;
  for (Eigen::Index i = 0; i < pedal.rows(); ++i)
    if (usable(i)) {
      mx += double(pedal(i, 0));
      mz += double(pedal(i, 2));
      ++count;
    }
  IMUJOINT_CHECK(count >= 3, "fitCrankCircle: ", count, " frames with finite x and z; expected at least 3");
  mx /= double(count);
  mz /= double(count);
  double s2 = 0.0;
  for (Eigen::Index i = 0; i < pedal.rows(); ++i)
    if (usable(i)) s2 += std::pow(double(pedal(i, 0)) - mx, 2) + std::pow(double(pedal(i, 2)) - mz, 2);
  const double s = std::sqrt(s2 / double(count));
  IMUJOINT_CHECK(s > 0.0, "fitCrankCircle: every finite frame is at the same point; expected a circular path");

  // 1. Kåsa, in the centred and scaled coordinates.
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < pedal.rows(); ++i) {
    if (!usable(i)) continue;
    const double u = (double(pedal(i, 0)) - mx) / s, v = (double(pedal(i, 2)) - mz) / s;
    const Eigen::Vector3d row(u, v, 1.0);
    a += row * row.transpose();
    b -= row * (u * u + v * v);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(a);
  IMUJOINT_CHECK(eig.eigenvalues()(0) > 1e-10 * eig.eigenvalues()(2),
                 "fitCrankCircle: the pedal path is (nearly) collinear in the x-z plane; expected a circular path");
  const Eigen::Vector3d def = a.ldlt().solve(b);
  Eigen::Vector3d p(-def(0) / 2.0, -def(1) / 2.0, 0.0);  // centre (u, v) and radius, scaled
  p(2) = std::sqrt(std::max(0.0, p(0) * p(0) + p(1) * p(1) - def(2)));

  // 2. Geometric Gauss–Newton.
  const auto cost = [&](const Eigen::Vector3d& q) {
    double sum = 0.0;
    for (Eigen::Index i = 0; i < pedal.rows(); ++i) {
      if (!usable(i)) continue;
      const double u = (double(pedal(i, 0)) - mx) / s - q(0), v = (double(pedal(i, 2)) - mz) / s - q(1);
      const double r = std::hypot(u, v) - q(2);
      sum += r * r;
    }
    return sum;
  };
  double current = cost(p);
  for (int iteration = 0; iteration < 100; ++iteration) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
    for (Eigen::Index i = 0; i < pedal.rows(); ++i) {
      if (!usable(i)) continue;
      const double u = (double(pedal(i, 0)) - mx) / s - p(0), v = (double(pedal(i, 2)) - mz) / s - p(1);
      const double d = std::hypot(u, v);
      if (d == 0.0) continue;  // a frame at the centre has no radial direction
      const Eigen::Vector3d j(-u / d, -v / d, -1.0);
      jtj += j * j.transpose();
      jtr += j * (d - p(2));
    }
    Eigen::Vector3d step = -jtj.ldlt().solve(jtr);
    if (!step.allFinite()) break;
    bool improved = false;
    for (int halving = 0; halving < 30; ++halving, step /= 2.0) {
      const double next = cost(p + step);
      if (next <= current) {
        p += step;
        current = next;
        improved = true;
        break;
      }
    }
    if (!improved || step.norm() < 1e-12) break;
  }

  CrankCircle<Scalar> out;
  out.centre = Eigen::Matrix<Scalar, 2, 1>(Scalar(mx + s * p(0)), Scalar(mz + s * p(1)));
  out.radius = Scalar(s * p(2));
  out.rmsResidual = Scalar(s * std::sqrt(current / double(count)));
  out.frames = count;
  return out;
}

/// ψ[n] = atan2(x[n] − x₀, z[n] − z₀) (rad, (−π, π]) of an N×3 pedal path (m, lab)
/// about the crank axis at centre = (x₀, z₀) (eq. 16). A frame with NaN in x or z
/// (occluded) gives NaN. Throws imujoint::Error for a column count other than 3,
/// ±Inf in the path, or a non-finite centre.
template <class Derived>
Series<typename Derived::Scalar> crankAngle(const Eigen::MatrixBase<Derived>& pedal,
                                            const Eigen::Matrix<typename Derived::Scalar, 2, 1>& centre) {
  using Scalar = typename Derived::Scalar;
  detail::checkPedalPath(pedal, "crankAngle");
  IMUJOINT_CHECK(centre.allFinite(), "crankAngle: crank centre (", centre(0), ", ", centre(1),
                 ") is not finite; expected the crank axis position (x0, z0) in m");
  Series<Scalar> psi(pedal.rows());
  for (Eigen::Index i = 0; i < pedal.rows(); ++i)
    psi(i) = std::atan2(pedal(i, 0) - centre(0), pedal(i, 2) - centre(1));  // NaN propagates
  return psi;
}

/// crankAngle about the centre fitted by fitCrankCircle (same errors as both).
template <class Derived>
Series<typename Derived::Scalar> crankAngle(const Eigen::MatrixBase<Derived>& pedal) {
  return crankAngle(pedal, fitCrankCircle(pedal).centre);
}

/// The figures' form of a crank angle ψ (rad): 360° − wrap360(ψ in degrees), in
/// (0°, 360°] (ψ = 0 gives 360°). NaN stays NaN.
template <class Scalar>
inline Scalar figureCrankAngleDeg(Scalar psi) {
  return Scalar(360) - wrap360(psi * Scalar(kDegPerRad));
}

/// figureCrankAngleDeg for every sample of a series.
template <class Derived>
Series<typename Derived::Scalar> figureCrankAnglesDeg(const Eigen::MatrixBase<Derived>& psi) {
  Series<typename Derived::Scalar> out(psi.size());
  for (Eigen::Index i = 0; i < psi.size(); ++i) out(i) = figureCrankAngleDeg(psi(i));
  return out;
}

}  // namespace imujoint
