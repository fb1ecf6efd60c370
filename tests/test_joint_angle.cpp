#include <imujoint/joint.hpp>

#include <vector>

#include "support.hpp"

using namespace imujoint;
using test::tol;

namespace {

// Rotation by `angle` about the unit `axis`, built in double (Eigen's own
// AngleAxis, independent of the code under test), then rounded to S.
template <class S>
Mat3<S> rotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix().cast<S>();
}

template <class S>
Eigen::Matrix3d randomRotation(std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(0.0, kPi);
  return Eigen::AngleAxisd(angle(rng), test::randomUnitVector<double>(rng)).toRotationMatrix();
}

constexpr AngleFormula kFormulas[] = {AngleFormula::Robust, AngleFormula::Paper};

}  // namespace

// ---- segment angles and α (eqs. 1-3) ------------------------------------------

TEST_CASE_TEMPLATE("segment angles and α on gravity vectors of known angle", S, float, double) {
  for (double t1 : {-1.4, -0.7, -0.1, 0.0, 0.3, 1.0, 1.5}) {
    for (double t2 : {-1.2, -0.4, 0.0, 0.2, 0.9, 1.45}) {
      CAPTURE(t1);
      CAPTURE(t2);
      // Gravity projection at angle t from the x axis, with some z and magnitude 9.81.
      const Vec3<S> g1 = (Eigen::Vector3d(std::cos(t1), std::sin(t1), 0.4).normalized() * 9.81).cast<S>();
      const Vec3<S> g2 = (Eigen::Vector3d(std::cos(t2), std::sin(t2), -0.2).normalized() * 9.81).cast<S>();
      CHECK(std::abs(double(thighAngle(g1)) - std::abs(t1)) <= tol<S>(1e-15, 1e-6));
      CHECK(std::abs(double(shankAngle(g2)) - t2) <= tol<S>(1e-15, 1e-6));
      CHECK(std::abs(double(jointAngle(g1, g2)) - (kPi - std::abs(t1) - t2)) <= tol<S>(4e-15, 2e-6));
      // atan of the ratio: flipping both x and y (the opposite direction) gives the same angle.
      CHECK(std::abs(double(shankAngle(Vec3<S>(-g2.x(), -g2.y(), g2.z()))) - t2) <= tol<S>(1e-15, 1e-6));
    }
  }
}

TEST_CASE_TEMPLATE("segment angles use atan, not atan2, as the paper", S, float, double) {
  // x < 0, y > 0: atan(y/x) = -π/4 where atan2 would give 3π/4.
  CHECK(double(shankAngle(Vec3<S>(S(-1), S(1), S(0)))) == doctest::Approx(-kPi / 4).epsilon(tol<S>(1e-15, 1e-6)));
  CHECK(double(thighAngle(Vec3<S>(S(-1), S(1), S(0)))) == doctest::Approx(kPi / 4).epsilon(tol<S>(1e-15, 1e-6)));
  // Along x: zero, exactly; along y: ±π/2 (y/0 = ±inf).
  CHECK(shankAngle(Vec3<S>(S(9.81), S(0), S(1))) == S(0));
  CHECK(jointAngle(Vec3<S>(S(9.81), S(0), S(0)), Vec3<S>(S(-9.81), S(0), S(0))) == S(kPi));
  CHECK(double(shankAngle(Vec3<S>(S(0), S(2), S(0)))) == doctest::Approx(kPi / 2).epsilon(tol<S>(1e-15, 1e-6)));
}

TEST_CASE_TEMPLATE("batch segment angles and α equal the per-sample ones", S, float, double) {
  std::mt19937 rng(41);
  Samples3<S> g1(100, 3), g2(100, 3);
  for (Eigen::Index i = 0; i < 100; ++i) {
    g1.row(i) = test::randomUnitVector<S>(rng).transpose() * S(9.81);
    g2.row(i) = test::randomUnitVector<S>(rng).transpose() * S(9.81);
  }
  const Series<S> a = jointAngles(g1, g2), b = thighAngles(g1), c = shankAngles(g2);
  REQUIRE(a.size() == 100);
  for (Eigen::Index i = 0; i < 100; ++i) {
    CHECK(b(i) == thighAngle<S>(g1.row(i).transpose()));
    CHECK(c(i) == shankAngle<S>(g2.row(i).transpose()));
    CHECK(a(i) == jointAngle<S>(g1.row(i).transpose(), g2.row(i).transpose()));
  }
}

// ---- rotation angle and reference knee angle (eqs. 8-10) ---------------------

TEST_CASE_TEMPLATE("eqs. 8-10: 0°, 90° and 180° exactly", S, float, double) {
  for (AngleFormula f : kFormulas) {
    CAPTURE(static_cast<int>(f));
    CHECK(rotationAngle(Mat3<S>::Identity().eval(), f) == S(0));
    CHECK(referenceKneeAngle(Mat3<S>::Identity().eval(), Mat3<S>::Identity().eval(), f) == S(kPi));
    // 180° about x: diag(1, -1, -1), trace -1 exactly.
    const Mat3<S> half = Eigen::Vector3d(1, -1, -1).cast<S>().asDiagonal();
    CHECK(rotationAngle(half, f) == S(kPi));
    CHECK(referenceKneeAngle(Mat3<S>::Identity().eval(), half, f) == S(0));
    for (const Eigen::Vector3d& axis : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0.2, -0.5, 0.8)}) {
      CHECK(std::abs(double(rotationAngle(rotation<S>(axis, kPi / 2), f)) - kPi / 2) <= tol<S>(2e-16, 1e-7));
    }
  }
  // 180° about an oblique axis, 2uuᵀ - I (symmetric: vee = 0 exactly): the
  // robust angle is π exactly; acos of a trace one rounding off -1 is not.
  const Eigen::Vector3d u = Eigen::Vector3d(0.2, -0.5, 0.8).normalized();
  const Mat3<S> flip = (2.0 * u * u.transpose() - Eigen::Matrix3d::Identity()).cast<S>();
  CHECK(rotationAngle(flip) == S(kPi));
  CHECK(std::abs(double(rotationAngle(flip, AngleFormula::Paper)) - kPi) <=
        4.0 * std::sqrt(double(std::numeric_limits<S>::epsilon())));
}

TEST_CASE_TEMPLATE("eqs. 8-10 near 0 (1e-7 rad) and near 180° (π - 1e-7)", S, float, double) {
  const double eps = double(std::numeric_limits<S>::epsilon());
  std::mt19937 rng(43);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d axis = test::randomUnitVector<double>(rng);
    for (double angle : {1e-7, kPi - 1e-7}) {
      CAPTURE(angle);
      const Mat3<S> r = rotation<S>(axis, angle);
      // Robust: absolute error a few roundings of the entries.
      CHECK(std::abs(double(rotationAngle(r)) - angle) <= 8.0 * eps);
      // Paper (acos): only ~sqrt(eps) near the ends; never NaN.
      const double paper = double(rotationAngle(r, AngleFormula::Paper));
      CHECK(std::isfinite(paper));
      CHECK(std::abs(paper - angle) <= 4.0 * std::sqrt(eps));
    }
  }
  // In double at 1e-7 the robust formula is ~1e9 times better than acos: relative error ~1e-9 or better.
  if constexpr (std::is_same_v<S, double>) {
    const Mat3<S> r = rotation<S>(Eigen::Vector3d(0.3, 0.4, -0.5), 1e-7);
    CHECK(std::abs(rotationAngle(r) - 1e-7) <= 1e-7 * 1e-8);
  }
}

TEST_CASE_TEMPLATE("eqs. 8-10 on random axes and angles, in a random global orientation of the pair", S, float,
                   double) {
  std::mt19937 rng(47);
  std::uniform_real_distribution<double> angle(0.0, kPi);
  for (int i = 0; i < 500; ++i) {
    const double theta = angle(rng);
    const Eigen::Vector3d axis = test::randomUnitVector<double>(rng);
    CAPTURE(theta);
    // Single matrix, both formulas (acos only away from its ill-conditioned ends).
    const Mat3<S> r = rotation<S>(axis, theta);
    CHECK(std::abs(double(rotationAngle(r)) - theta) <= tol<S>(2e-15, 1e-6));
    if (theta > 0.05 && theta < kPi - 0.05)
      CHECK(std::abs(double(rotationAngle(r, AngleFormula::Paper)) - theta) <= tol<S>(1e-13, 1e-5));
    // The pair: thigh = G, shank = G·Rot(axis, θ) for a random global G: R_conn = Rot(axis, θ).
    const Eigen::Matrix3d g = randomRotation<S>(rng);
    const Mat3<S> thigh = g.cast<S>();
    const Mat3<S> shank = (g * Eigen::AngleAxisd(theta, axis).toRotationMatrix()).cast<S>();
    CHECK(std::abs(double(referenceKneeAngle(thigh, shank)) - (kPi - theta)) <= tol<S>(1e-14, 2e-6));
    CHECK(std::abs(double(relativeRotationAngle(thigh, shank)) - theta) <= tol<S>(1e-14, 2e-6));
  }
}

TEST_CASE_TEMPLATE("eq. 10 fallback: trace pushed past 3 or below -1 by rounding", S, float, double) {
  const S scale = S(1) + S(8) * std::numeric_limits<S>::epsilon();  // e.g. 1 + 1.8e-15 in double
  const Eigen::Vector3d axis = Eigen::Vector3d(0.6, -0.2, 0.7).normalized();
  struct Case {
    double angle;
    double expected;
  };
  for (const Case& c : {Case{0.0, 0.0}, Case{1e-9, 1e-9}, Case{kPi, kPi}, Case{kPi - 1e-9, kPi - 1e-9}}) {
    CAPTURE(c.angle);
    const Mat3<S> r = (rotation<S>(axis, c.angle) * scale).eval();
    const S cosArgument = (r.trace() - S(1)) / S(2);
    REQUIRE(std::abs(cosArgument) > S(1));  // the acos of eq. 9 would be NaN: eq. 10 is used
    const S paper = rotationAngle(r, AngleFormula::Paper);
    const S robust = rotationAngle(r, AngleFormula::Robust);
    CHECK(std::isfinite(paper));
    CHECK(std::isfinite(robust));
    // asin(|vee|/2) with |vee|/2 = scale·sin θ: error a few eps.
    CHECK(std::abs(double(paper) - c.expected) <= 16.0 * double(std::numeric_limits<S>::epsilon()));
    CHECK(std::abs(double(robust) - c.expected) <= 16.0 * double(std::numeric_limits<S>::epsilon()));
  }
}

TEST_CASE_TEMPLATE("batch reference knee angles: std::vector and N×9 rows agree with per sample", S, float, double) {
  std::mt19937 rng(53);
  std::vector<Mat3<S>> thigh, shank;
  Eigen::Matrix<S, Eigen::Dynamic, 9, Eigen::RowMajor> t9(50, 9), s9(50, 9);
  for (int i = 0; i < 50; ++i) {
    thigh.push_back(randomRotation<S>(rng).template cast<S>());
    shank.push_back(randomRotation<S>(rng).template cast<S>());
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        t9(i, 3 * r + c) = thigh.back()(r, c);
        s9(i, 3 * r + c) = shank.back()(r, c);
      }
  }
  for (AngleFormula f : kFormulas) {
    const Series<S> a = referenceKneeAngles(thigh, shank, f);
    const Series<S> b = referenceKneeAngles(t9, s9, f);
    REQUIRE(a.size() == 50);
    for (int i = 0; i < 50; ++i) {
      CHECK(a(i) == referenceKneeAngle(thigh[std::size_t(i)], shank[std::size_t(i)], f));
      CHECK(b(i) == a(i));
    }
  }
}

// ---- bad input: one test per case -------------------------------------------

TEST_CASE("referenceKneeAngles rejects rotation series of different lengths") {
  const std::vector<Eigen::Matrix3d> a(5, Eigen::Matrix3d::Identity()), b(4, Eigen::Matrix3d::Identity());
  CHECK_THROWS_WITH_AS(referenceKneeAngles(a, b), doctest::Contains("thigh has 5 rotation matrices, shank 4"), Error);
  CHECK_THROWS_WITH_AS(referenceKneeAngles(Eigen::MatrixXd::Zero(5, 9), Eigen::MatrixXd::Zero(6, 9)),
                       doctest::Contains("thigh has 5 rotation matrices, shank 6"), Error);
}

TEST_CASE("referenceKneeAngles names the index of a non-finite matrix") {
  std::vector<Eigen::Matrix3d> a(5, Eigen::Matrix3d::Identity()), b(5, Eigen::Matrix3d::Identity());
  b[3](1, 2) = std::nan("");
  CHECK_THROWS_WITH_AS(referenceKneeAngles(a, b), doctest::Contains("shank rotation matrix at index 3"), Error);
  Eigen::MatrixXd t9 = Eigen::MatrixXd::Zero(5, 9);
  t9(2, 4) = std::nan("");
  CHECK_THROWS_WITH_AS(referenceKneeAngles(t9, Eigen::MatrixXd::Zero(5, 9)), doctest::Contains("at sample 2, column 4"),
                       Error);
}

TEST_CASE("referenceKneeAngles rejects empty series") {
  const std::vector<Eigen::Matrix3d> none;
  CHECK_THROWS_WITH_AS(referenceKneeAngles(none, none), doctest::Contains("series is empty"), Error);
  CHECK_THROWS_WITH_AS(referenceKneeAngles(Eigen::MatrixXd(0, 9), Eigen::MatrixXd(0, 9)),
                       doctest::Contains("0 samples, expected at least 1"), Error);
}

TEST_CASE("referenceKneeAngles rejects N×9 series with the wrong number of columns") {
  CHECK_THROWS_WITH_AS(referenceKneeAngles(Eigen::MatrixXd::Zero(5, 8), Eigen::MatrixXd::Zero(5, 9)),
                       doctest::Contains("8 columns, expected 9"), Error);
}

TEST_CASE("jointAngles rejects series of different lengths") {
  CHECK_THROWS_WITH_AS(jointAngles(Samples3<double>::Ones(5, 3), Samples3<double>::Ones(6, 3)),
                       doctest::Contains("thigh gravity has 5 samples, shank gravity 6"), Error);
}

TEST_CASE("jointAngles rejects gravity series without 3 columns") {
  CHECK_THROWS_WITH_AS(jointAngles(Eigen::MatrixXd::Ones(5, 2), Samples3<double>::Ones(5, 3)),
                       doctest::Contains("2 columns, expected 3"), Error);
  CHECK_THROWS_WITH_AS(thighAngles(Eigen::MatrixXd::Ones(5, 4)), doctest::Contains("4 columns, expected 3"), Error);
}

TEST_CASE("jointAngles rejects empty series") {
  CHECK_THROWS_WITH_AS(jointAngles(Samples3<double>(0, 3), Samples3<double>(0, 3)),
                       doctest::Contains("0 samples, expected at least 1"), Error);
  CHECK_THROWS_WITH_AS(shankAngles(Samples3<double>(0, 3)), doctest::Contains("0 samples"), Error);
}

TEST_CASE("jointAngles names a non-finite sample") {
  Samples3<double> g = Samples3<double>::Ones(10, 3);
  g(6, 0) = std::nan("");
  CHECK_THROWS_WITH_AS(jointAngles(Samples3<double>::Ones(10, 3), g), doctest::Contains("at sample 6, column 0"), Error);
}
