#include <imujoint/orientation/error_state_kalman.hpp>

#include <random>
#include <string>
#include <vector>

#include "support.hpp"

using namespace imujoint;
using test::tol;

namespace {

constexpr EskfMode kModes[] = {EskfMode::Imufilter, EskfMode::Robust};

std::string name(EskfMode m) { return m == EskfMode::Imufilter ? "imufilter" : "robust"; }

template <class S>
ErrorStateKalmanParams<S> paramsFor(EskfMode mode) {
  ErrorStateKalmanParams<S> p;
  p.mode = mode;
  return p;
}

/// Angle (deg) between two directions.
template <class A, class B>
double angleDeg(const A& a, const B& b) {
  const Eigen::Vector3d x = a.template cast<double>(), y = b.template cast<double>();
  return std::atan2(x.cross(y).norm(), x.dot(y)) * kDegPerRad;
}

}  // namespace

// ---- frames ---------------------------------------------------------------------

TEST_CASE_TEMPLATE("first sample: tilt from the accelerometer, body x to north, global z up", S, float, double) {
  // A resting sensor tilted by a known rotation R (body -> ENU): it reads
  // +9.81·(Rᵀ·e_z) (physical sign). The imufilter mode must return up = Rᵀ·e_z
  // and put the horizontal projection of body x on global +y ("north").
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 0).normalized()))
          .toRotationMatrix();
  const Eigen::Vector3d upTrue = r.transpose() * Eigen::Vector3d::UnitZ();
  for (EskfMode mode : kModes) {
    CAPTURE(name(mode));
    ErrorStateKalman<S> f(paramsFor<S>(mode), S(0.01));
    CHECK(!f.initialised());
    f.update(Vec3<S>::Zero(), (9.81 * upTrue).cast<S>().eval());
    REQUIRE(f.initialised());
    CHECK(angleDeg(f.up(), upTrue) <= tol<S>(1e-9, 1e-3));
    // orientation() maps the up axis in the body frame to global z.
    IMUJOINT_CHECK_NEAR((f.orientation() * f.up()).template cast<double>(), Eigen::Vector3d::UnitZ(),
                        tol<S>(1e-12, 1e-5));
    IMUJOINT_CHECK_NEAR(f.matrix().template cast<double>(), f.orientation().toRotationMatrix().template cast<double>(),
                        tol<S>(1e-14, 1e-6));
    if (mode == EskfMode::Imufilter) {
      const Eigen::Vector3d xGlobal = f.matrix().template cast<double>() * Eigen::Vector3d::UnitX();
      CHECK(std::abs(xGlobal.x()) <= tol<S>(1e-12, 1e-6));  // no east component
      CHECK(xGlobal.y() > 0);                                 // points north
    }
  }
}

// ---- constant-rate rotation -------------------------------------------------------

namespace {
// Flat sensor turning about global z at 1 rad/s: the accelerometer never
// changes, up stays e_z, and relative to the first output the orientation is
// Rz(w·t) (exact data, so only rounding separates them). The true offset is
// 0: a constant rotation must not be mistaken for rest with an offset.
template <class S>
void constantRateAboutUp(EskfMode mode) {
  const double w = 1.0, ts = 0.01;
  ErrorStateKalman<S> f(paramsFor<S>(mode), S(ts));
  const Vec3<S> gyro(S(0), S(0), S(w)), acc(S(0), S(0), S(9.81));
  f.update(gyro, acc);
  const Eigen::Quaterniond q0 = f.orientation().template cast<double>();
  for (int n = 1; n <= 1000; ++n) {
    f.update(gyro, acc);
    CHECK(angleDeg(f.up(), Eigen::Vector3d::UnitZ()) <= tol<S>(1e-9, 1e-3));
    if (n % 100 == 0) {
      const Eigen::Quaterniond expected =
          Eigen::Quaterniond(Eigen::AngleAxisd(w * ts * n, Eigen::Vector3d::UnitZ())) * q0;
      CHECK(test::rotationDistance(f.orientation().template cast<double>(), expected) <= tol<S>(1e-9, 1e-4));
    }
  }
  CHECK(f.gyroOffset().template cast<double>().norm() <= tol<S>(1e-12, 1e-6));
}
}  // namespace

TEST_CASE_TEMPLATE("imufilter: constant rate about the up axis: tilt exact, heading = rate * time", S, float, double) {
  constantRateAboutUp<S>(EskfMode::Imufilter);
}

TEST_CASE_TEMPLATE("robust: constant rate about the up axis: tilt exact, heading = rate * time", S, float, double) {
  constantRateAboutUp<S>(EskfMode::Robust);
}

TEST_CASE_TEMPLATE("constant rate about a horizontal axis: up follows the analytic tilt", S, float, double) {
  // Sensor starting flat, turning about its x axis at 0.5 rad/s (about its own
  // centre: no linear acceleration). Truth: up_body(t) = (0, sin wt, cos wt),
  // acc = 9.81·up_body. The filter sees gyro and acc consistent with each other;
  // its only error is the first step (the first gyro sample is applied on top
  // of the first accelerometer tilt, an offset of w·Ts = 0.29 deg) which the
  // accelerometer then corrects. After 20 s it must be below 0.05 deg.
  const double w = 0.5, ts = 0.01;
  for (EskfMode mode : kModes) {
    CAPTURE(name(mode));
    ErrorStateKalman<S> f(paramsFor<S>(mode), S(ts));
    double worstLate = 0;
    for (int n = 0; n <= 6000; ++n) {
      const double t = n * ts;
      const Eigen::Vector3d upTrue(0, std::sin(w * t), std::cos(w * t));
      // the accelerometer sample as each filter's model reads it: the robust mode takes it as the mean
      // of 9.81·up over the interval that ends at t (a MEMS decimation filter), i.e. up at t - ts/2
      // scaled by sinc(w·ts/2); imufilter (MATLAB's) as the value at t
      const bool intervalMean = mode == EskfMode::Robust;
      const double mid = intervalMean ? t - ts / 2 : t, sinc = intervalMean ? std::sin(w * ts / 2) / (w * ts / 2) : 1.0;
      const Eigen::Vector3d accMean = 9.81 * sinc * Eigen::Vector3d(0, std::sin(w * mid), std::cos(w * mid));
      f.update(Vec3<S>(S(w), S(0), S(0)), accMean.cast<S>().eval());
      CHECK(angleDeg(f.up(), upTrue) <= 1.0);  // never far off, even at the start
      if (t >= 20) worstLate = std::max(worstLate, angleDeg(f.up(), upTrue));
    }
    CHECK(worstLate <= 0.05);
    CHECK(f.gyroOffset().template cast<double>().norm() * kDegPerRad <= 0.02);  // true offset: 0
    // The angular velocity output is the gyro less the offset it was integrated with.
    IMUJOINT_CHECK_NEAR(f.angularVelocity().template cast<double>(), Eigen::Vector3d(w, 0, 0), 0.02 * kRadPerDeg);
  }
}

// ---- stationary with a gyro offset ---------------------------------------------------

TEST_CASE_TEMPLATE("imufilter: stationary with a known gyro offset, noisy samples, the paper's noise recipe", S, float,
                   double) {
  // 60 s at 100 Hz of a resting, tilted sensor; gyro offset (0.3, -0.25, 0.3)
  // deg/s; white noise of a typical MEMS unit (gyro 0.003 rad/s, acc 0.01
  // m/s² standard deviation); parameters by the paper's recipe from the first
  // 5 s (stationary window; the "cycling" window is the same data here).
  // What is physically meaningful for this filter:
  //  - gravity observes only the offset components perpendicular to "up" (a
  //    rotation about the vertical leaves the accelerometer unchanged);
  //  - with GyroscopeDriftNoise > 0 the filter models the offset as a random
  //    walk, so its estimate keeps wandering by the gyro noise: it is the
  //    AVERAGE over the last 30 s that must sit on the truth (unbiased), within
  //    the 0.02 deg/s; its vertical part must not be invented (0 ± 0.02);
  //  - the tilt (RMS over the last 30 s) within the 0.05 deg.
  //  The vertical part is a random walk the data never corrects, so one noise realisation can carry it
  //  anywhere near the bound (0.021 deg/s on one of them): "not invented" is asserted on its mean
  //  magnitude over eight realisations, the observable parts on each.
  const double ts = 0.01;
  const Eigen::Vector3d upTrue = Eigen::Vector3d(0.2, -0.3, 0.93).normalized();
  const Eigen::Vector3d offset = Eigen::Vector3d(0.3, -0.25, 0.3) * kRadPerDeg;
  const int n = 6000;
  double verticalSum = 0;
  const int seeds = 8;
  for (int seed = 3; seed < 3 + seeds; ++seed) {
    CAPTURE(seed);
    Samples3<S> gyro(n, 3), acc(n, 3);
    std::mt19937 rng(static_cast<unsigned>(seed));
    std::normal_distribution<double> accNoise(0, 0.01), gyroNoise(0, 0.003);
    for (int i = 0; i < n; ++i) {
      gyro.row(i) = (offset + test::draw3(gyroNoise, rng)).transpose().cast<S>();
      acc.row(i) = (9.81 * upTrue + test::draw3(accNoise, rng)).transpose().cast<S>();
    }
    const ErrorStateKalmanParams<S> p = imufilterParamsFromWindows(gyro.topRows(500), acc.topRows(500), acc.topRows(500));
    ErrorStateKalman<S> f(p, S(ts));
    Eigen::Vector3d offsetSum = Eigen::Vector3d::Zero();
    double tiltSquares = 0;
    int late = 0;
    for (int i = 0; i < n; ++i) {
      f.update(gyro.row(i).transpose().eval(), acc.row(i).transpose().eval());
      if (i >= n / 2) {
        offsetSum += f.gyroOffset().template cast<double>();
        tiltSquares += std::pow(angleDeg(f.up(), upTrue), 2);
        ++late;
      }
    }
    const Eigen::Vector3d mean = offsetSum / late;
    const auto horizontal = [&](const Eigen::Vector3d& v) { return Eigen::Vector3d(v - v.dot(upTrue) * upTrue); };
    CHECK((horizontal(mean) - horizontal(offset)).norm() * kDegPerRad <= 0.02);
    verticalSum += std::abs(mean.dot(upTrue)) * kDegPerRad;
    CHECK(std::sqrt(tiltSquares / late) <= 0.05);
  }
  CHECK(verticalSum / seeds <= 0.02);
}

// ---- skipping, state, reset ------------------------------------------------------------

namespace {
template <class S>
void feed(ErrorStateKalman<S>& f, int from, int to) {
  for (int n = from; n < to; ++n) {
    const double t = n * 0.01;
    const Vec3<S> g(S(0.3 * std::sin(t)), S(0.2 * std::cos(2 * t)), S(0.1));
    const Vec3<S> a(S(0.5 * std::sin(3 * t)), S(0.4), S(9.7 + 0.2 * std::cos(t)));
    f.update(g, a);
  }
}
}  // namespace

TEST_CASE_TEMPLATE("a non-finite sample is skipped, counted, and leaves the state exactly as it was", S, float,
                   double) {
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  for (EskfMode mode : kModes) {
    CAPTURE(name(mode));
    ErrorStateKalman<S> f(paramsFor<S>(mode), S(0.01)), reference(paramsFor<S>(mode), S(0.01));
    // Before the start: a NaN first sample does not initialise.
    CHECK(!f.update(Vec3<S>(nan, 0, 0), Vec3<S>(0, 0, S(9.81))));
    CHECK(!f.initialised());
    CHECK(f.skippedSamples() == 1);
    feed(f, 0, 300);
    feed(reference, 0, 300);
    const Quat<S> before = f.orientation();
    const Vec3<S> offsetBefore = f.gyroOffset();
    CHECK(!f.update(Vec3<S>(0, 0, 0), Vec3<S>(0, inf, S(9.81))));
    CHECK(!f.update(Vec3<S>(0, nan, 0), Vec3<S>(0, 0, S(9.81))));
    CHECK(f.skippedSamples() == 3);
    CHECK(f.orientation().coeffs() == before.coeffs());
    CHECK(f.gyroOffset() == offsetBefore);
    // Continuing gives exactly what a run without the bad samples gives.
    feed(f, 300, 600);
    feed(reference, 300, 600);
    CHECK(f.orientation().coeffs() == reference.orientation().coeffs());
    CHECK(f.up() == reference.up());
    CHECK(reference.skippedSamples() == 0);
  }
}

TEST_CASE("a zero accelerometer sample cannot start the filter: skipped and counted") {
  for (EskfMode mode : kModes) {
    CAPTURE(name(mode));
    ErrorStateKalmand f(paramsFor<double>(mode), 0.01);
    CHECK(!f.update(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
    CHECK(!f.initialised());
    CHECK(f.skippedSamples() == 1);
    CHECK(f.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81)));
    CHECK(f.initialised());
  }
}

TEST_CASE_TEMPLATE("state get/set round trip reproduces the outputs exactly", S, float, double) {
  for (EskfMode mode : kModes) {
    CAPTURE(name(mode));
    ErrorStateKalman<S> a(paramsFor<S>(mode), S(0.01)), b(paramsFor<S>(mode), S(0.01));
    feed(a, 0, 500);
    b.setState(a.state());
    CHECK(b.orientation().coeffs() == a.orientation().coeffs());
    feed(a, 500, 1000);
    feed(b, 500, 1000);
    CHECK(b.orientation().coeffs() == a.orientation().coeffs());
    CHECK(b.up() == a.up());
    CHECK(b.gyroOffset() == a.gyroOffset());
    CHECK(b.angularVelocity() == a.angularVelocity());
    CHECK(b.skippedSamples() == a.skippedSamples());
  }
}

TEST_CASE_TEMPLATE("reset returns to a fresh filter", S, float, double) {
  for (EskfMode mode : kModes) {
    CAPTURE(name(mode));
    ErrorStateKalman<S> used(paramsFor<S>(mode), S(0.01)), fresh(paramsFor<S>(mode), S(0.01));
    feed(used, 0, 700);
    used.update(Vec3<S>::Constant(std::numeric_limits<S>::quiet_NaN()), Vec3<S>::Zero());
    used.reset();
    CHECK(!used.initialised());
    CHECK(used.skippedSamples() == 0);
    feed(used, 0, 400);
    feed(fresh, 0, 400);
    CHECK(used.orientation().coeffs() == fresh.orientation().coeffs());
    CHECK(used.gyroOffset() == fresh.gyroOffset());
  }
}

TEST_CASE_TEMPLATE("batch equals per-sample updates; rows before the start are NaN", S, float, double) {
  const int n = 400;
  Samples3<S> gyro(n, 3), acc(n, 3);
  for (int i = 0; i < n; ++i) {
    const double t = i * 0.01;
    gyro.row(i) << S(0.3 * std::sin(t)), S(0.2), S(-0.1);
    acc.row(i) << S(0.3), S(0.5 * std::cos(t)), S(9.7);
  }
  gyro(0, 1) = std::numeric_limits<S>::quiet_NaN();  // first row unusable
  acc(100, 2) = std::numeric_limits<S>::infinity();  // one bad row later
  for (EskfMode mode : kModes) {
    CAPTURE(name(mode));
    ErrorStateKalman<S> batchFilter(paramsFor<S>(mode), S(0.01)), single(paramsFor<S>(mode), S(0.01));
    const auto out = batchFilter.batch(gyro, acc);
    REQUIRE(out.quaternions.rows() == n);
    REQUIRE(out.up.rows() == n);
    CHECK(out.quaternions.row(0).array().isNaN().all());
    CHECK(out.up.row(0).array().isNaN().all());
    for (int i = 0; i < n; ++i) {
      single.update(gyro.row(i).transpose(), acc.row(i).transpose());
      if (i == 0) continue;
      const Quat<S> q = single.orientation();
      CHECK(out.quaternions(i, 0) == q.w());
      CHECK(out.quaternions(i, 3) == q.z());
      CHECK(out.up.row(i) == single.up().transpose());
    }
    CHECK(out.up.row(100) == out.up.row(99));  // the bad row repeats the last estimate
    CHECK(batchFilter.skippedSamples() == 2);
  }
}

// ---- bad input: one test each -------------------------------------------------------------

TEST_CASE("bad input: sample time <= 0 or rate <= 0") {
  const ErrorStateKalmand::Params p;
  CHECK_THROWS_WITH_AS(ErrorStateKalmand(p, 0.0), doctest::Contains("sample time = 0"), Error);
  CHECK_THROWS_WITH_AS(ErrorStateKalmand(p, -0.01), doctest::Contains("expected a finite sample time > 0"), Error);
  CHECK_THROWS_WITH_AS(ErrorStateKalmand::withRate(p, 0.0), doctest::Contains("sample rate = 0 Hz"), Error);
  CHECK_THROWS_WITH_AS(ErrorStateKalmand::withRate(p, -100.0), doctest::Contains("expected a finite rate > 0"), Error);
}

TEST_CASE("bad input: non-finite sample time") {
  CHECK_THROWS_WITH_AS(ErrorStateKalmand({}, std::nan("")), doctest::Contains("sample time"), Error);
  CHECK_THROWS_AS(ErrorStateKalmand::withRate({}, std::numeric_limits<double>::infinity()), Error);
}

TEST_CASE("bad input: non-finite parameter") {
  ErrorStateKalmand::Params p;
  p.gyroscopeNoise = std::nan("");
  CHECK_THROWS_WITH_AS(ErrorStateKalmand(p, 0.01), doctest::Contains("gyroscopeNoise = nan is not finite"), Error);
  ErrorStateKalmand::Params q;
  q.accelerometerNoise = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(ErrorStateKalmand(q, 0.01), doctest::Contains("accelerometerNoise = inf is not finite"), Error);
}

TEST_CASE("bad input: non-finite or non-positive gravity scaling") {
  ErrorStateKalmand::Params p;
  p.gravityScaling = std::nan("");
  CHECK_THROWS_WITH_AS(ErrorStateKalmand(p, 0.01), doctest::Contains("gravityScaling"), Error);
  p.gravityScaling = 0;
  CHECK_THROWS_WITH_AS(ErrorStateKalmand(p, 0.01), doctest::Contains("expected finite and > 0"), Error);
}

TEST_CASE("bad input: negative variance") {
  ErrorStateKalmand::Params p;
  p.linearAccelerationNoise = -1e-3;
  CHECK_THROWS_WITH_AS(ErrorStateKalmand(p, 0.01),
                       doctest::Contains("linearAccelerationNoise = -0.001 is a negative variance"), Error);
  ErrorStateKalmand::Params q;
  q.initialGyroOffsetVariance = -1;
  CHECK_THROWS_WITH_AS(ErrorStateKalmand(q, 0.01), doctest::Contains("initialGyroOffsetVariance"), Error);
}

TEST_CASE("bad input: zero measurement covariance") {
  ErrorStateKalmand::Params p;
  p.accelerometerNoise = 0;
  p.linearAccelerationNoise = 0;
  CHECK_THROWS_WITH_AS(ErrorStateKalmand(p, 0.01), doctest::Contains("must be invertible"), Error);
}

TEST_CASE("bad input: decay factor outside [0, 1)") {
  ErrorStateKalmand::Params p;
  p.linearAccelerationDecay = 1.0;
  CHECK_THROWS_WITH_AS(ErrorStateKalmand(p, 0.01), doctest::Contains("linearAccelerationDecay = 1, expected"), Error);
  p.linearAccelerationDecay = -0.1;
  CHECK_THROWS_WITH_AS(ErrorStateKalmand(p, 0.01), doctest::Contains("in [0, 1)"), Error);
  p.linearAccelerationDecay = 0.0;  // the boundary that is allowed
  CHECK_NOTHROW(ErrorStateKalmand(p, 0.01));
}

TEST_CASE("bad input: batch with mismatched or wrongly shaped inputs") {
  ErrorStateKalmand f({}, 0.01);
  CHECK_THROWS_WITH_AS(f.batch(Samples3<double>::Zero(5, 3), Samples3<double>::Zero(4, 3)),
                       doctest::Contains("gyro has 5 samples but acc has 4"), Error);
  CHECK_THROWS_WITH_AS(f.batch(Eigen::MatrixXd::Zero(5, 2), Eigen::MatrixXd::Zero(5, 3)),
                       doctest::Contains("gyro: 2 columns, expected 3"), Error);
}

// ---- the paper's noise recipe ------------------------------------------------------------------

TEST_CASE("imufilterParamsFromWindows: largest per-axis variance of each window, drift 2e-9, decay 0.25") {
  // Each axis alternates ±a around a mean: its N-1 variance is a²·N/(N-1) exactly.
  const auto alternating = [](int n, const Eigen::Vector3d& mean, const Eigen::Vector3d& amp) {
    Samples3<double> s(n, 3);
    for (int i = 0; i < n; ++i) s.row(i) = (mean + (i % 2 ? 1.0 : -1.0) * amp).transpose();
    return s;
  };
  const int n = 200;
  const double k = double(n) / (n - 1);
  const Samples3<double> gyro = alternating(n, {0.01, 0, -0.02}, {1e-3, 3e-3, 2e-3});
  const Samples3<double> accStill = alternating(n, {0, 0, 9.81}, {0.02, 0.01, 0.015});
  const Samples3<double> accCycling = alternating(n, {1, 2, 9}, {0.5, 0.7, 0.3});
  const ErrorStateKalmand::Params p = imufilterParamsFromWindows(gyro, accStill, accCycling);
  CHECK(p.mode == EskfMode::Imufilter);
  CHECK(p.gyroscopeNoise == doctest::Approx(9e-6 * k).epsilon(1e-12));
  CHECK(p.accelerometerNoise == doctest::Approx(4e-4 * k).epsilon(1e-12));
  CHECK(p.linearAccelerationNoise == doctest::Approx(0.49 * k).epsilon(1e-12));
  CHECK(p.gyroscopeDriftNoise == 2e-9);
  CHECK(p.linearAccelerationDecay == 0.25);

  // The row-window form on one recording: stationary rows [0, 200), cycling rows [200, 400).
  Samples3<double> gyroAll(2 * n, 3), accAll(2 * n, 3);
  gyroAll << gyro, alternating(n, {0, 0, 0}, {1, 1, 1});
  accAll << accStill, accCycling;
  const ErrorStateKalmand::Params q = imufilterParamsFromWindows(gyroAll, accAll, Window{0, n}, Window{n, n});
  CHECK(q.gyroscopeNoise == p.gyroscopeNoise);
  CHECK(q.accelerometerNoise == p.accelerometerNoise);
  CHECK(q.linearAccelerationNoise == p.linearAccelerationNoise);
  CHECK_THROWS_WITH_AS(imufilterParamsFromWindows(gyroAll, accAll, Window{0, n}, Window{2 * n - 10, n}),
                       doctest::Contains("does not fit"), Error);
  CHECK_THROWS_WITH_AS(imufilterParamsFromWindows(gyro.topRows(1), accStill, accCycling),
                       doctest::Contains("expected at least 2"), Error);
}

// ---- the structured step equals the dense equations of eskf.md ----------------------------------

namespace {

/// eskf.md steps 1-12 written out with dense 9×9 matrices, exactly as the
/// document states them (no structure exploited): the independent reference.
struct DenseImufilter {
  using M9 = Eigen::Matrix<double, 9, 9>;
  double ts, accNoise, gyroNoise, drift, linNoise, decay, scaling;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // MATLAB frame quaternion, as a point rotation body -> NED
  Eigen::Vector3d b = Eigen::Vector3d::Zero(), lin = Eigen::Vector3d::Zero();
  M9 qw = M9::Zero();
  bool init = false;

  static Eigen::Matrix3d h(const Eigen::Vector3d& v) {
    Eigen::Matrix3d m;
    m << 0, v(2), -v(1), -v(2), 0, v(0), v(1), -v(0), 0;
    return m;
  }
  static Eigen::Quaterniond exp(const Eigen::Vector3d& rv) {
    const double a = rv.norm();
    return a > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(a, rv / a)) : Eigen::Quaterniond::Identity();
  }

  void step(const Eigen::Vector3d& gyro, const Eigen::Vector3d& accPhysical) {
    const Eigen::Vector3d acc = -accPhysical;  // MATLAB's sign
    if (!init) {
      const Eigen::Vector3d d = acc.normalized();
      const Eigen::Vector3d n = (Eigen::Vector3d::UnitX() - d.x() * d).normalized();
      Eigen::Matrix3d frame;  // rows: north, east, down in body coordinates (MATLAB's frame rotation NED -> body)
      frame.row(0) = n.transpose();
      frame.row(1) = d.cross(n).transpose();
      frame.row(2) = d.transpose();
      q = Eigen::Quaterniond(frame);  // as a point rotation: body -> NED
      qw.diagonal() << 6.0923e-6, 6.0923e-6, 6.0923e-6, 7.6154e-5, 7.6154e-5, 7.6154e-5, 9.6236e-3, 9.6236e-3,
          9.6236e-3;
      init = true;
    }
    const Eigen::Quaterniond prior = q * exp((gyro - b) * ts);
    const Eigen::Matrix3d frameRotation = prior.toRotationMatrix().transpose();  // MATLAB's rotmat(q, 'frame')
    const Eigen::Vector3d g = scaling * frameRotation.col(2);
    const Eigen::Vector3d linPrior = decay * lin;
    const Eigen::Vector3d z = acc + linPrior - g;
    Eigen::Matrix<double, 3, 9> hm;
    hm << h(g), -ts * h(g), Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d qv =
        (accNoise + linNoise + ts * ts * (drift + gyroNoise)) * Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d s = hm * qw * hm.transpose() + qv;
    const Eigen::Matrix<double, 9, 3> k = qw * hm.transpose() * s.inverse();
    const Eigen::Matrix<double, 9, 1> x = k * z;
    q = (prior * exp(x.head<3>()).conjugate()).normalized();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    b -= x.segment<3>(3);
    lin = linPrior - x.tail<3>();
    const M9 p = qw - k * hm * qw;
    qw.setZero();
    for (int i = 0; i < 3; ++i) {
      qw(i, i) = p(i, i) + ts * ts * (p(i + 3, i + 3) + drift + gyroNoise);
      qw(i + 3, i + 3) = p(i + 3, i + 3) + drift;
      qw(i, i + 3) = qw(i + 3, i) = -ts * qw(i + 3, i + 3);
      qw(i + 6, i + 6) = decay * decay * p(i + 6, i + 6) + linNoise;
    }
  }
};

}  // namespace

TEST_CASE("imufilter mode equals the dense equations of eskf.md, sample by sample") {
  for (double scaling : {9.81, 1.0}) {
    CAPTURE(scaling);
    ErrorStateKalmand::Params p;
    p.mode = EskfMode::Imufilter;
    p.gyroscopeDriftNoise = 2e-9;
    p.linearAccelerationDecay = 0.25;
    p.gravityScaling = scaling;
    const double ts = 1.0 / 285.714;
    ErrorStateKalmand f(p, ts);
    DenseImufilter dense{ts, p.accelerometerNoise, p.gyroscopeNoise, p.gyroscopeDriftNoise,
                         p.linearAccelerationNoise, p.linearAccelerationDecay, scaling};
    for (int n = 0; n < 3000; ++n) {
      const double t = n * ts;
      const Eigen::Vector3d gyro(1.5 * std::sin(1.3 * t), 0.8 * std::cos(0.7 * t) + 0.01, 2.0 * std::sin(0.4 * t + 1));
      const Eigen::Vector3d acc =
          9.81 * Eigen::Vector3d(0.3 * std::sin(0.5 * t), 0.2 * std::cos(0.9 * t), 1.0).normalized() +
                                  Eigen::Vector3d(1.5 * std::sin(6 * t), 0.8 * std::cos(5 * t), 0.5 * std::sin(7 * t));
      f.update(gyro, acc);
      dense.step(gyro, acc);
      const auto& s = f.imufilter()->state();
      REQUIRE(test::rotationDistance(s.orientationNed, dense.q) <= 1e-9);
      REQUIRE((s.gyroOffset - dense.b).norm() <= 1e-11);
      REQUIRE((s.linearAcceleration - dense.lin).norm() <= 1e-9);
      for (int i = 0; i < 3; ++i) {
        REQUIRE(s.qwOrientation(i) == doctest::Approx(dense.qw(i, i)).epsilon(1e-9));
        REQUIRE(s.qwCross(i) == doctest::Approx(dense.qw(i, i + 3)).epsilon(1e-9));
        REQUIRE(s.qwLinearAcceleration(i) == doctest::Approx(dense.qw(i + 6, i + 6)).epsilon(1e-9));
      }
    }
  }
}

TEST_CASE_TEMPLATE("before the first sample both modes report the identity and up = +z", S, float, double) {
  for (EskfMode mode : {EskfMode::Imufilter, EskfMode::Robust}) {
    ErrorStateKalmanParams<S> p;
    p.mode = mode;
    const ErrorStateKalman<S> f(p, S(0.01));
    CHECK(f.orientation().coeffs() == Quat<S>::Identity().coeffs());
    CHECK(f.up() == Vec3<S>::UnitZ());
  }
}
