#include <imujoint/orientation/sora_rotation.hpp>

#include "support.hpp"

using namespace imujoint;
using test::tol;

TEST_CASE_TEMPLATE("SORA is the identity, exactly, at zero rate", S, float, double) {
  const SoraRotation<S> r(Vec3<S>::Zero(), S(0.01));
  CHECK(r.matrix() == Mat3<S>::Identity());
  CHECK(r.quaternion().coeffs() == Quat<S>::Identity().coeffs());
  CHECK(r.angle() == S(0));
}

TEST_CASE_TEMPLATE("SORA matrix equals the axis-angle rotation of eq. 5-7", S, float, double) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> rate(0.0, 20.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d axis = test::randomUnitVector<double>(rng);
    const double omegaNorm = rate(rng);
    const double ts = 0.01;
    const Eigen::Vector3d omega = axis * omegaNorm;
    const SoraRotation<S> r(omega.cast<S>(), S(ts));
    const Eigen::Matrix3d expected = Eigen::AngleAxisd(omegaNorm * ts, axis).toRotationMatrix();
    IMUJOINT_CHECK_NEAR(r.matrix().template cast<double>(), expected, tol<S>(1e-12, 2e-6));
    const Eigen::Matrix3d fromQ = r.quaternion().template cast<double>().toRotationMatrix();
    IMUJOINT_CHECK_NEAR(fromQ, r.matrix().template cast<double>(), tol<S>(1e-14, 2e-6));
  }
}

TEST_CASE_TEMPLATE("SORA keeps tiny rotations: |w|Ts down to 1e-12", S, float, double) {
  for (double angle : {1e-3, 1e-6, 1e-9, 1e-12}) {
    const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 3).normalized();
    const SoraRotation<S> r((axis * angle).cast<S>(), S(1));
    // The skew part carries the rotation: (R - Rᵀ)/2 = sin φ·[u]x, relative error tiny.
    const Mat3<S> m = r.matrix();
    const Eigen::Vector3d recovered(double(m(2, 1) - m(1, 2)) / 2, double(m(0, 2) - m(2, 0)) / 2,
                                    double(m(1, 0) - m(0, 1)) / 2);
    CHECK((recovered - axis * std::sin(angle)).norm() <= tol<S>(1e-15, 1e-6) * angle);
    const Quat<S> q = r.quaternion();
    CHECK((q.vec().template cast<double>() - axis * std::sin(angle / 2)).norm() <= tol<S>(1e-15, 1e-6) * angle);
    CHECK(m.allFinite());
  }
}

TEST_CASE_TEMPLATE("SORA matrix is orthonormal to rounding", S, float, double) {
  std::mt19937 rng(11);
  for (int i = 0; i < 100; ++i) {
    const Vec3<S> omega = test::randomUnitVector<S>(rng) * S(5 * (i + 1));
    const Mat3<S> m = SoraRotation<S>(omega, S(0.01)).matrix();
    // "To rounding": each entry of R carries a handful of roundings (about 4 eps),
    // so each entry of R·Rᵀ (three products summed) is within ~2·3·4 = 24 eps of
    // the identity's; 20 eps on the whole (Frobenius) error is that bound.
    const double eps = std::numeric_limits<S>::epsilon();
    IMUJOINT_CHECK_NEAR(m * m.transpose(), Mat3<S>::Identity(), 20 * eps);
    CHECK(std::abs(double(m.determinant()) - 1.0) <= 20 * eps);
  }
}

TEST_CASE_TEMPLATE("N small SORA rotations about one axis compose to one rotation", S, float, double) {
  const Vec3<S> axis = Vec3<S>(S(0.3), S(-0.5), S(0.8)).normalized();
  const S rate = S(2.0), ts = S(0.01);
  const int n = 1000;
  Mat3<S> composed = Mat3<S>::Identity();
  Quat<S> composedQ = Quat<S>::Identity();
  const SoraRotation<S> step(axis * rate, ts);
  for (int i = 0; i < n; ++i) {
    composed = composed * step.matrix();
    composedQ = composedQ * step.quaternion();
  }
  const Mat3<S> once = SoraRotation<S>(axis * rate, ts * S(n)).matrix();
  IMUJOINT_CHECK_NEAR(composed, once, tol<S>(1e-12, 1e-4));
  IMUJOINT_CHECK_NEAR(composedQ.normalized().toRotationMatrix(), once, tol<S>(1e-12, 1e-4));
}

TEST_CASE("SORA rejects a bad sample time or a non-finite rate") {
  const Eigen::Vector3d w(0.1, 0.2, 0.3);
  CHECK_THROWS_WITH_AS(SoraRotationd(w, 0.0), doctest::Contains("Ts = 0"), Error);
  CHECK_THROWS_WITH_AS(SoraRotationd(w, -0.01), doctest::Contains("expected a finite sample time > 0"), Error);
  CHECK_THROWS_AS(SoraRotationd(w, std::nan("")), Error);
  CHECK_THROWS_WITH_AS(SoraRotationd(Eigen::Vector3d(0, std::nan(""), 0), 0.01),
                       doctest::Contains("not finite"), Error);
}
