#include <imujoint/orientation/gravity_tracker.hpp>
#include <imujoint/orientation/sora_rotation.hpp>

#include "support.hpp"

using namespace imujoint;
using test::tol;

namespace {

template <class S>
GravityTracker<S> makeTracker(RotationForm form, S ts, const Vec3<S>& g0, const Vec3<S>& offset = Vec3<S>::Zero()) {
  GravityTrackerParams<S> p;
  p.form = form;
  p.gyroOffset = offset;
  GravityTracker<S> t(p, ts);
  t.reset(g0);
  return t;
}

template <class S>
Samples3<S> randomGyro(std::mt19937& rng, Eigen::Index n, double sigma) {
  std::normal_distribution<double> d(0.0, sigma);
  Samples3<S> w(n, 3);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) w(i, a) = S(d(rng));
  return w;
}

constexpr RotationForm kForms[] = {RotationForm::Matrix, RotationForm::Quaternion};

}  // namespace

TEST_CASE_TEMPLATE("one step is eq. 4 with the SORA matrix of eq. 7 (row vector times R)", S, float, double) {
  std::mt19937 rng(3);
  // Up to 80 rad/s: φ/2 up to 0.4 rad, both sides of the kernel's polynomial/libm switch at 0.25.
  std::uniform_real_distribution<double> rate(0.0, 80.0);
  for (int i = 0; i < 1000; ++i) {
    const Vec3<S> omega = test::randomUnitVector<S>(rng) * S(rate(rng) * (i % 3 == 0 ? 1e-6 : 1.0));
    const Vec3<S> g0 = test::randomUnitVector<S>(rng) * S(9.81);
    const S ts = S(0.01);
    const SoraRotation<S> sora(omega, ts);
    // Eq. 4 literally: the 1×3 row vector times the 3×3 matrix.
    const Eigen::Matrix<S, 1, 3> expectedRow = g0.transpose() * sora.matrix();
    auto m = makeTracker(RotationForm::Matrix, ts, g0);
    m.update(omega);
    IMUJOINT_CHECK_NEAR(m.gravity(), expectedRow.transpose(), tol<S>(1e-14, 1e-6));
    // Quaternion form: g rotated by the conjugate of the SORA quaternion.
    auto q = makeTracker(RotationForm::Quaternion, ts, g0);
    q.update(omega);
    const Vec3<S> expectedQ = sora.quaternion().conjugate() * g0;
    IMUJOINT_CHECK_NEAR(q.gravity(), expectedQ, tol<S>(1e-14, 1e-6));
  }
}

TEST_CASE_TEMPLATE("one step is exact on both sides of φ/2 = 0.25 (polynomial vs sin/cos)", S, float, double) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.4, -0.1, 0.9).normalized();
  const Eigen::Vector3d g0 = Eigen::Vector3d(1.0, 9.0, -3.0);
  for (double half : {1e-300, 1e-20, 1e-8, 1e-3, 0.1, 0.2499999, 0.25, 0.2500001, 0.3, 1.0, 3.0}) {
    CAPTURE(half);
    const double ts = 0.01;
    const Vec3<S> omega = (axis * (2.0 * half / ts)).cast<S>();
    // Independent truth: Eigen's AngleAxis in double, about the rounded ω actually passed.
    const Eigen::Vector3d w = omega.template cast<double>();
    const Eigen::Vector3d expected = Eigen::AngleAxisd(-w.norm() * double(S(ts)), w.normalized()) * g0;
    for (RotationForm form : kForms) {
      auto t = makeTracker<S>(form, S(ts), g0.cast<S>());
      t.update(omega);
      // A few roundings (~8 eps) of |g|: the terms of eq. 7 reach |g| in size at large angles.
      IMUJOINT_CHECK_NEAR(t.gravity().template cast<double>(), expected, tol<S>(2e-15, 1e-6));
    }
  }
}

TEST_CASE_TEMPLATE("zero rate leaves g unchanged, exactly", S, float, double) {
  const Vec3<S> g0(S(1.5), S(-9.0), S(3.25));
  for (RotationForm form : kForms) {
    auto t = makeTracker(form, S(0.01), g0);
    for (int i = 0; i < 100; ++i) t.update(Vec3<S>::Zero());
    CHECK(t.gravity() == g0);
  }
}

// Closed form: a constant ω (axis u, rate r) makes every SORA matrix R the same
// rotation Rot(u, r·Ts); the column-vector recursion g[n+1] = Rᵀ·g[n] gives
// g[n] = (Rᵀ)ⁿ·g[0] = Rot(u, -r·n·Ts)·g[0].
TEST_CASE_TEMPLATE("constant-rate rotation integrates to the analytic orientation", S, float, double) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Vector3d axis = test::randomUnitVector<double>(rng);
    const double rate = 0.5 + 2.0 * trial;  // rad/s
    const double ts = 0.01;
    const Eigen::Vector3d g0 = test::randomUnitVector<double>(rng) * 9.81;
    for (RotationForm form : kForms) {
      auto t = makeTracker<S>(form, S(ts), g0.cast<S>());
      const Vec3<S> omega = (axis * rate).cast<S>();
      for (int n = 1; n <= 1000; ++n) {
        t.update(omega);
        if (n % 250 == 0) {
          const Eigen::Vector3d expected = Eigen::AngleAxisd(-rate * n * ts, axis) * g0;
          // float: ~n roundings of 6e-8 relative each; double: ~n·1e-16.
          IMUJOINT_CHECK_NEAR(t.gravity().template cast<double>(), expected, tol<S>(1e-12, 1e-4));
        }
      }
    }
  }
}

TEST_CASE_TEMPLATE("closed rotation loops return g to g[0]", S, float, double) {
  std::mt19937 rng(9);
  const S ts = S(0.01);
  const Vec3<S> g0 = Vec3<S>(S(0.3), S(-9.7), S(1.2));
  SUBCASE("+θ then -θ about one axis") {
    for (RotationForm form : kForms) {
      const Vec3<S> omega = test::randomUnitVector<S>(rng) * S(4.0);
      auto t = makeTracker(form, ts, g0);
      for (int i = 0; i < 500; ++i) t.update(omega);
      CHECK((t.gravity() - g0).norm() > S(1));  // it really moved (20 rad about a random axis)
      for (int i = 0; i < 500; ++i) t.update(Vec3<S>(-omega));
      IMUJOINT_CHECK_NEAR(t.gravity(), g0, tol<S>(1e-12, 1e-4));
    }
  }
  SUBCASE("a full 360° turn") {
    for (RotationForm form : kForms) {
      const int n = 1000;
      const Eigen::Vector3d axis = test::randomUnitVector<double>(rng);
      const Vec3<S> omega = (axis * (2.0 * kPi / (n * double(ts)))).cast<S>();
      auto t = makeTracker(form, ts, g0);
      for (int i = 0; i < n / 2; ++i) t.update(omega);
      // Halfway: a rotation by π about the axis, g -> 2(u·g)u - g.
      const Eigen::Vector3d gd = g0.template cast<double>();
      IMUJOINT_CHECK_NEAR(t.gravity().template cast<double>(), (2.0 * axis.dot(gd) * axis - gd).eval(),
                          tol<S>(1e-12, 1e-4));
      for (int i = n / 2; i < n; ++i) t.update(omega);
      IMUJOINT_CHECK_NEAR(t.gravity(), g0, tol<S>(1e-12, 1e-4));
    }
  }
  SUBCASE("a random sequence followed by its inverse (reversed, negated)") {
    for (RotationForm form : kForms) {
      const Samples3<S> w = randomGyro<S>(rng, 2000, 3.0);
      auto t = makeTracker(form, ts, g0);
      for (Eigen::Index i = 0; i < w.rows(); ++i) t.update(w.row(i).transpose());
      CHECK((t.gravity() - g0).norm() > S(1));
      for (Eigen::Index i = w.rows() - 1; i >= 0; --i) t.update(Vec3<S>(-w.row(i).transpose()));
      IMUJOINT_CHECK_NEAR(t.gravity(), g0, tol<S>(1e-11, 1e-3));
    }
  }
}

TEST_CASE_TEMPLATE("a gyro offset given to the tracker leaves the result unchanged", S, float, double) {
  std::mt19937 rng(13);
  const Samples3<S> w = randomGyro<S>(rng, 3000, 2.0);
  const Vec3<S> offset(S(0.02), S(-0.035), S(0.011));  // rad/s, typical MEMS offsets
  const Samples3<S> biased = w.rowwise() + offset.transpose();
  const Vec3<S> g0(S(0.5), S(9.6), S(-1.0));
  for (RotationForm form : kForms) {
    auto plain = makeTracker(form, S(0.01), g0);
    auto compensated = makeTracker(form, S(0.01), g0, offset);
    const Samples3<S> a = plain.track(w);
    const Samples3<S> b = compensated.track(biased);
    IMUJOINT_CHECK_NEAR(b, a, tol<S>(1e-12, 1e-4));
    IMUJOINT_CHECK_NEAR(compensated.gravity(), plain.gravity(), tol<S>(1e-12, 1e-4));
    // And without telling the tracker, the offset does change the result.
    auto uncompensated = makeTracker(form, S(0.01), g0);
    uncompensated.track(biased);
    CHECK((uncompensated.gravity() - plain.gravity()).norm() > S(0.1));
  }
}

TEST_CASE_TEMPLATE("matrix and quaternion forms agree over a long random series", S, float, double) {
  std::mt19937 rng(17);
  const Samples3<S> w = randomGyro<S>(rng, 100000, 3.0);
  const Vec3<S> g0(S(0.2), S(-9.8), S(0.4));
  auto m = makeTracker(RotationForm::Matrix, S(0.01), g0);
  auto q = makeTracker(RotationForm::Quaternion, S(0.01), g0);
  const Samples3<S> gm = m.track(w);
  const Samples3<S> gq = q.track(w);
  // Both apply exact rotations; they differ by rounding only, a random walk of
  // ~sqrt(N)·eps per component (N = 1e5: ~3e2·eps).
  double worst = 0.0;
  for (Eigen::Index i = 0; i < w.rows(); ++i)
    worst = std::max(worst, double((gm.row(i) - gq.row(i)).norm()) / 9.81);
  CHECK(worst <= tol<S>(1e-11, 1e-3));
  // And the norm is kept (rotations only).
  CHECK(std::abs(double(m.gravity().norm()) - double(g0.norm())) <= tol<S>(1e-11, 1e-3) * 9.81);
  CHECK(std::abs(double(q.gravity().norm()) - double(g0.norm())) <= tol<S>(1e-11, 1e-3) * 9.81);
}

TEST_CASE_TEMPLATE("batch track: row n is g[n] before ω[n]; the state ends at g[N]", S, float, double) {
  std::mt19937 rng(19);
  const Samples3<S> w = randomGyro<S>(rng, 50, 1.0);
  const Vec3<S> g0(S(0), S(0), S(9.81));
  for (RotationForm form : kForms) {
    auto batch = makeTracker(form, S(0.01), g0);
    auto single = makeTracker(form, S(0.01), g0);
    const Samples3<S> out = batch.track(w);
    REQUIRE(out.rows() == w.rows());
    CHECK(out.row(0).transpose() == g0);
    for (Eigen::Index n = 0; n < w.rows(); ++n) {
      CHECK(out.row(n).transpose() == single.gravity());
      single.update(w.row(n).transpose());
    }
    CHECK(batch.gravity() == single.gravity());
    // Chained batches equal one batch.
    auto chained = makeTracker(form, S(0.01), g0);
    chained.track(w.topRows(20));
    const Samples3<S> rest = chained.track(w.bottomRows(30));
    CHECK(rest == out.bottomRows(30));
  }
}

TEST_CASE_TEMPLATE("state: readable, resettable, starts from a window mean", S, float, double) {
  GravityTracker<S> t(S(0.01));
  CHECK_FALSE(t.initialised());
  CHECK(t.sampleTime() == S(0.01));
  CHECK(t.params().form == RotationForm::Matrix);
  Samples3<S> acc(6, 3);
  acc << 0, 0, 100, 1, 2, 9, 3, 4, 10, 5, 6, 11, 0, 0, 0, 0, 0, 0;
  t.initialiseFromWindow(acc, 1, 3);
  CHECK(t.initialised());
  IMUJOINT_CHECK_NEAR(t.gravity(), Vec3<S>(S(3), S(4), S(10)), tol<S>(1e-15, 1e-6));
  const auto saved = t.state();
  t.update(Vec3<S>(S(1), S(2), S(3)));
  CHECK(t.gravity() != saved.gravity);
  t.setState(saved);
  CHECK(t.gravity() == saved.gravity);
  t.reset();
  CHECK_FALSE(t.initialised());
  CHECK(t.gravity() == Vec3<S>::Zero());
}

// ---- bad input: one test per case ------------------------------------------

TEST_CASE("GravityTracker rejects Ts <= 0") {
  CHECK_THROWS_WITH_AS(GravityTrackerd(0.0), doctest::Contains("GravityTracker: Ts = 0"), Error);
  CHECK_THROWS_WITH_AS(GravityTrackerd(-0.01), doctest::Contains("expected a finite sample time > 0"), Error);
}

TEST_CASE("GravityTracker rejects a non-finite Ts") {
  CHECK_THROWS_WITH_AS(GravityTrackerd(std::nan("")), doctest::Contains("GravityTracker: Ts"), Error);
  CHECK_THROWS_WITH_AS(GravityTrackerf{std::numeric_limits<float>::infinity()},
                       doctest::Contains("expected a finite sample time > 0"), Error);
}

TEST_CASE("GravityTracker rejects a non-finite gyro offset or an unknown form") {
  GravityTrackerParams<double> p;
  p.gyroOffset = Eigen::Vector3d(0, std::nan(""), 0);
  CHECK_THROWS_WITH_AS(GravityTrackerd(p, 0.01), doctest::Contains("gyroOffset"), Error);
  GravityTrackerParams<double> f;
  f.form = static_cast<RotationForm>(7);
  CHECK_THROWS_WITH_AS(GravityTrackerd(f, 0.01), doctest::Contains("expected Matrix or Quaternion"), Error);
}

TEST_CASE("GravityTracker::track names the index of a non-finite gyro sample and keeps its state") {
  GravityTrackerd t(0.01);
  t.reset(Eigen::Vector3d(0, 0, 9.81));
  Samples3<double> w = Samples3<double>::Constant(10, 3, 0.5);
  w(7, 2) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(t.track(w), doctest::Contains("at sample 7, column 2"), Error);
  CHECK(t.gravity() == Eigen::Vector3d(0, 0, 9.81));
}

TEST_CASE("GravityTracker::track rejects an empty series") {
  GravityTrackerd t(0.01);
  t.reset(Eigen::Vector3d(0, 0, 9.81));
  CHECK_THROWS_WITH_AS(t.track(Samples3<double>(0, 3)), doctest::Contains("0 samples, expected at least 1"), Error);
}

TEST_CASE("GravityTracker::track rejects a series without 3 columns") {
  GravityTrackerd t(0.01);
  t.reset(Eigen::Vector3d(0, 0, 9.81));
  CHECK_THROWS_WITH_AS(t.track(Eigen::MatrixXd::Zero(5, 4)), doctest::Contains("4 columns, expected 3"), Error);
}

TEST_CASE("GravityTracker::track before a start vector is an error") {
  GravityTrackerd t(0.01);
  CHECK_THROWS_WITH_AS(t.track(Samples3<double>::Zero(5, 3)), doctest::Contains("not initialised"), Error);
}

TEST_CASE("GravityTracker rejects a zero or non-finite start vector") {
  GravityTrackerd t(0.01);
  CHECK_THROWS_WITH_AS(t.reset(Eigen::Vector3d::Zero()), doctest::Contains("expected finite and non-zero"), Error);
  CHECK_THROWS_WITH_AS(t.reset(Eigen::Vector3d(1, std::nan(""), 0)), doctest::Contains("start vector g0"), Error);
}

TEST_CASE("GravityTracker::initialiseFromWindow rejects a window outside the data") {
  GravityTrackerd t(0.01);
  const Samples3<double> acc = Samples3<double>::Constant(10, 3, 1.0);
  CHECK_THROWS_WITH_AS(t.initialiseFromWindow(acc, 5, 6), doctest::Contains("window [5, 11) does not fit in 10"), Error);
  CHECK_THROWS_WITH_AS(t.initialiseFromWindow(acc, -1, 3), doctest::Contains("does not fit"), Error);
  CHECK_FALSE(t.initialised());
}

TEST_CASE("GravityTracker::initialiseFromWindow names a non-finite accelerometer sample") {
  GravityTrackerd t(0.01);
  Samples3<double> acc = Samples3<double>::Constant(10, 3, 1.0);
  acc(4, 1) = std::nan("");
  CHECK_THROWS_WITH_AS(t.initialiseFromWindow(acc, 2, 5), doctest::Contains("at sample 4, column 1"), Error);
}
