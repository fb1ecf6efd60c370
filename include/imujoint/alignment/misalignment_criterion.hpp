#pragma once
/// \file
/// The eq. 14 criterion of the misalignment search (internal): written out, its
/// Gauss–Newton normal equations, and the same criterion as a fixed quartic in
/// the rotation's quaternion, which lets the brute force cost a few multiply–adds
/// per grid candidate.
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>

#include "imujoint/core/error.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint::detail {

/// Throws unless x is finite and a rotation: ‖XᵀX − I‖_F ≤ tol, det X > 0.
template <class Scalar>
inline void checkRotation(const Mat3<Scalar>& x, double tol, const char* name, std::size_t index) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      IMUJOINT_CHECK(std::isfinite(x(r, c)), name, "[", index, "]: non-finite entry ", x(r, c), " at (", r, ", ", c,
                     "); expected a rotation matrix");
  const double orth = static_cast<double>((x.transpose() * x - Mat3<Scalar>::Identity()).norm());
  const double det = static_cast<double>(x.determinant());
  IMUJOINT_CHECK(orth <= tol && det > 0.0, name, "[", index, "]: not a rotation matrix (|XᵀX − I| = ", orth,
                 ", det = ", det, "); expected |XᵀX − I| <= ", tol, " and det > 0");
}

/// Projection of a 3×3 matrix onto SO(3) (closest rotation in the Frobenius norm).
template <class Scalar>
inline Mat3<Scalar> projectToRotation(const Mat3<Scalar>& m) {
  const Eigen::JacobiSVD<Mat3<Scalar>> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3<Scalar> d = Mat3<Scalar>::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < Scalar(0) ? Scalar(-1) : Scalar(1);
  return svd.matrixU() * d * svd.matrixV().transpose();
}

/// The eq. 14 criterion Σ_s ‖R·B[s]·Rᵀ − A[s]‖_F², written out.
template <class Scalar>
inline Scalar misalignmentCriterion(const Mat3<Scalar>& r, const std::vector<Mat3<Scalar>>& a,
                                    const std::vector<Mat3<Scalar>>& b) {
  Scalar j = Scalar(0);
  for (std::size_t s = 0; s < a.size(); ++s) j += (r * b[s] * r.transpose() - a[s]).squaredNorm();
  return j;
}

/// Gauss–Newton pieces at R: normal matrix N and half-gradient g of the criterion under R ← exp(δ)·R;
/// returns the criterion itself (eq. 14) at R. With the model M_s = R·B[s]·Rᵀ, E_s = M_s − A[s] and
/// D_k = [e_k×, M_s]: g_k = Σ_s ⟨D_k, E_s⟩ = 2·vee(E_s·M_sᵀ − M_sᵀ·E_s)_k, and, M_s being a rotation
/// ([δ×, M] = (δ − Mδ)×·M), N = Σ_s ⟨D_k, D_l⟩ = Σ_s 2·(2I − M_s − M_sᵀ).
template <class Scalar>
inline Scalar misalignmentNormalEquations(const Mat3<Scalar>& r, const std::vector<Mat3<Scalar>>& a,
                                          const std::vector<Mat3<Scalar>>& b, Mat3<Scalar>& n, Vec3<Scalar>& g) {
  Mat3<Scalar> sum = Mat3<Scalar>::Zero();
  g.setZero();
  Scalar j = Scalar(0);
  for (std::size_t s = 0; s < a.size(); ++s) {
    const Mat3<Scalar> model = r * b[s] * r.transpose();
    const Mat3<Scalar> e = model - a[s];
    j += e.squaredNorm();
    g += Scalar(2) * vee(Mat3<Scalar>(e * model.transpose() - model.transpose() * e));
    sum += model;
  }
  n = Scalar(2) * (Scalar(2 * a.size()) * Mat3<Scalar>::Identity() - sum - sum.transpose());
  return j;
}

/// The homogeneous quadratic rotation matrix of a quaternion (w, x, y, z): |q|²·R(q/|q|).
inline Eigen::Matrix3d quaternionQuadratic(const Eigen::Vector4d& q) {
  const double w = q(0), x = q(1), y = q(2), z = q(3);
  Eigen::Matrix3d r;
  r << w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z;
  return r;
}

/// Q[3i + j] (4×4, symmetric) with R(q)_ij = qᵀ·Q[3i + j]·q, by polarisation of quaternionQuadratic.
inline const std::array<Eigen::Matrix4d, 9>& quaternionForms() {
  static const std::array<Eigen::Matrix4d, 9> forms = [] {
    std::array<Eigen::Matrix4d, 9> f;
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        const Eigen::Vector4d ea = Eigen::Vector4d::Unit(a), eb = Eigen::Vector4d::Unit(b);
        const Eigen::Matrix3d sum = quaternionQuadratic(ea + eb), ra = quaternionQuadratic(ea),
                              rb = quaternionQuadratic(eb);
        for (int m = 0; m < 9; ++m)
          f[static_cast<std::size_t>(m)](a, b) =
              a == b ? ra(m / 3, m % 3) : 0.5 * (sum(m / 3, m % 3) - ra(m / 3, m % 3) - rb(m / 3, m % 3));
      }
    return f;
  }();
  return forms;
}

/// Exponents (of u_x, u_y, u_z) of the monomials of degree p = 0..4, in a fixed order.
struct QuarticMonomials {
  std::array<std::vector<std::array<int, 3>>, 5> exponents;
  QuarticMonomials() {
    for (int p = 0; p <= 4; ++p)
      for (int ex = p; ex >= 0; --ex)
        for (int ey = p - ex; ey >= 0; --ey) exponents[static_cast<std::size_t>(p)].push_back({ex, ey, p - ex - ey});
  }
  std::size_t index(int p, const std::array<int, 3>& e) const {
    const auto& list = exponents[static_cast<std::size_t>(p)];
    return static_cast<std::size_t>(std::find(list.begin(), list.end(), e) - list.begin());
  }
  static const QuarticMonomials& get() {
    static const QuarticMonomials m;
    return m;
  }
};

/// The eq. 14 criterion as a quartic in the unit quaternion q = (c, s·u):
/// J = Σ_p c^(4−p)·s^p·h_p(u), h_p(u) = Σ_m coef[p][m]·u^exponents[p][m] (|u| = 1).
struct MisalignmentQuartic {
  std::array<std::vector<double>, 5> coef;

  MisalignmentQuartic(const std::vector<Eigen::Matrix3d>& a, const std::vector<Eigen::Matrix3d>& b) {
    // Σ_s tr(Aᵀ·R·B·Rᵀ) = Σ_{ijkl} K(3i+k, 3j+l)·R_ik·R_jl with K(3i+k, 3j+l) = Σ_s A_ij·B_kl.
    Eigen::Matrix<double, 9, 9> k = Eigen::Matrix<double, 9, 9>::Zero();
    double c = 0.0;  // Σ_s ‖A‖² + ‖B‖²
    for (std::size_t s = 0; s < a.size(); ++s) {
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          for (int kk = 0; kk < 3; ++kk)
            for (int l = 0; l < 3; ++l) k(3 * i + kk, 3 * j + l) += a[s](i, j) * b[s](kk, l);
      c += a[s].squaredNorm() + b[s].squaredNorm();
    }
    // f(q) = Σ T(4a+b, 4c+d)·q_a·q_b·q_c·q_d with T = V·K·Vᵀ, V = [vec Q_0 … vec Q_8] (16×9).
    const auto& forms = quaternionForms();
    Eigen::Matrix<double, 16, 9> v;
    for (int m = 0; m < 9; ++m)
      v.col(m) = Eigen::Map<const Eigen::Matrix<double, 16, 1>>(forms[static_cast<std::size_t>(m)].data());
    const Eigen::Matrix<double, 16, 16> t = v * k * v.transpose();
    const QuarticMonomials& mono = QuarticMonomials::get();
    for (int p = 0; p <= 4; ++p) coef[static_cast<std::size_t>(p)].assign(mono.exponents[static_cast<std::size_t>(p)].size(), 0.0);
    // Column-major 4×4 maps: vec index 4·col + row, symmetric anyway.
    for (int i0 = 0; i0 < 4; ++i0)
      for (int i1 = 0; i1 < 4; ++i1)
        for (int i2 = 0; i2 < 4; ++i2)
          for (int i3 = 0; i3 < 4; ++i3) {
            std::array<int, 3> e{0, 0, 0};
            int p = 0;
            for (int idx : {i0, i1, i2, i3})
              if (idx > 0) {
                ++e[static_cast<std::size_t>(idx - 1)];
                ++p;
              }
            coef[static_cast<std::size_t>(p)][mono.index(p, e)] += -2.0 * t(4 * i1 + i0, 4 * i3 + i2);
          }
    // + C·|q|⁴ = C·(c⁴ + 2c²s² + s⁴) for |u| = 1.
    coef[0][0] += c;
    coef[2][mono.index(2, {2, 0, 0})] += 2.0 * c;  // 2C·u_x² … kept homogeneous: 2C·|u|²
    coef[2][mono.index(2, {0, 2, 0})] += 2.0 * c;
    coef[2][mono.index(2, {0, 0, 2})] += 2.0 * c;
    coef[4][mono.index(4, {4, 0, 0})] += c;  // C·|u|⁴ = C·(x²+y²+z²)²
    coef[4][mono.index(4, {0, 4, 0})] += c;
    coef[4][mono.index(4, {0, 0, 4})] += c;
    coef[4][mono.index(4, {2, 2, 0})] += 2.0 * c;
    coef[4][mono.index(4, {2, 0, 2})] += 2.0 * c;
    coef[4][mono.index(4, {0, 2, 2})] += 2.0 * c;
  }
};

}  // namespace imujoint::detail
