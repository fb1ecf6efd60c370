// RobustEskf (the algorithm of ErrorStateKalman's robust mode) against
// independently known truth: synthetic IMU signals of analytic motions
// (gravity and angular velocity written down from the motion, not from the
// filter), with seeded white noise of a realistic MEMS level.
#include <imujoint/orientation/robust_eskf.hpp>

#include "support.hpp"
#include "swing_motion.hpp"

using namespace imujoint;
using test::tol;

namespace {

constexpr double kG = 9.81;

/// Angle (deg) between two directions.
template <class A, class B>
double angleDeg(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  const Eigen::Vector3d x = a.template cast<double>(), y = b.template cast<double>();
  return std::atan2(x.cross(y).norm(), x.dot(y)) * kDegPerRad;
}

/// "Up" in the body frame for a body -> global rotation.
Eigen::Vector3d upInBody(const Eigen::Quaterniond& q) { return q.conjugate() * Eigen::Vector3d::UnitZ(); }

/// Accelerometer reading (physical sign) of a body at rest or turning about its own origin.
Eigen::Vector3d gravityReading(const Eigen::Quaterniond& q) { return kG * upInBody(q); }

template <class S>
RobustEskf<S> makeFilter(double ts) {
  return RobustEskf<S>(RobustEskfParams<S>{}, S(ts));
}

}  // namespace

TEST_CASE_TEMPLATE("stationary, tilted, constant gyro offset: offset to 0.02 deg/s per axis, tilt to 0.05 deg in 60 s",
                   S, float, double) {
  // 100 Hz; gyro white noise 0.1 °/s per sample (0.01 °/s/√Hz, a common MEMS density), accelerometer
  // white noise 0.02 m/s² per sample (≈ 2 mg). Offset (0.5, -0.8, 1.2) °/s. Truth: the offset we add and
  // the fixed orientation (35° about a skew axis).
  const double ts = 0.01;
  const Eigen::Vector3d offset = Eigen::Vector3d(0.5, -0.8, 1.2) * kRadPerDeg;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(35 * kRadPerDeg, Eigen::Vector3d(1, 2, 0.5).normalized()));
  std::mt19937 rng(42);
  std::normal_distribution<double> gyroNoise(0.0, 0.1 * kRadPerDeg), accNoise(0.0, 0.02);
  auto f = makeFilter<S>(ts);
  for (int i = 0; i < 6000; ++i) {
    const Eigen::Vector3d gyro = offset + test::draw3(gyroNoise, rng);
    const Eigen::Vector3d acc = gravityReading(q) + test::draw3(accNoise, rng);
    f.update(gyro.cast<S>(), acc.cast<S>());
  }
  CHECK(f.rest());
  const Eigen::Vector3d bias = f.gyroOffset().template cast<double>();
  for (int axis = 0; axis < 3; ++axis) {
    CAPTURE(axis);
    CHECK(std::abs(bias(axis) - offset(axis)) * kDegPerRad <= 0.02);  // per axis
  }
  CHECK(angleDeg(f.up(), upInBody(q)) <= 0.05);
}

TEST_CASE_TEMPLATE("constant turn about the vertical: tilt kept, heading turns at the analytic rate", S, float, double) {
  // Body tilted 20° about x, then turning at 90 °/s about global z: q(t) = Rz(wt)·q0. The body-frame rate
  // q0⁻¹·(0,0,w) and the accelerometer q0⁻¹·(0,0,g) are constant. A turn of 90 °/s must not pass for rest.
  const double ts = 0.005, w = 90 * kRadPerDeg;
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(20 * kRadPerDeg, Eigen::Vector3d::UnitX()));
  const Eigen::Vector3d gyro = q0.conjugate() * Eigen::Vector3d(0, 0, w);
  const Eigen::Vector3d acc = gravityReading(q0);
  auto f = makeFilter<S>(ts);
  Quat<S> at1s = Quat<S>::Identity();
  const int n = 4000;  // 20 s
  for (int i = 0; i < n; ++i) {
    f.update(gyro.cast<S>(), acc.cast<S>());
    if (i == 200) at1s = f.orientation();
  }
  CHECK_FALSE(f.rest());
  CHECK(angleDeg(f.up(), upInBody(q0)) <= tol<S>(1e-6, 1e-3));
  IMUJOINT_CHECK_NEAR(f.gyroOffset().template cast<double>(), Eigen::Vector3d::Zero(), tol<S>(1e-9, 1e-6));
  // orientation(t2) · orientation(t1)⁻¹ is the global turn Rz(w·(t2 - t1)), t2 - t1 = (n - 1 - 200)·ts
  const Eigen::Quaterniond turn = (f.orientation() * at1s.conjugate()).template cast<double>();
  const Eigen::Quaterniond expected(Eigen::AngleAxisd(w * (n - 1 - 200) * ts, Eigen::Vector3d::UnitZ()));
  CHECK(turn.angularDistance(expected) * kDegPerRad <= tol<S>(1e-6, 0.05));
}

TEST_CASE_TEMPLATE("constant turn about a horizontal axis: up follows the analytic rotation", S, float, double) {
  // q(t) = Ry(30°)·Rx(w t), w = 60 °/s, turning about the sensor's own origin (no centripetal
  // acceleration). Body-frame rate (w, 0, 0); a sample is the mean over the interval that ends at its
  // stamp, and the mean of g·q(t)⁻¹·z over (t - ts, t] is its value at t - ts/2 scaled by
  // sinc(w·ts/2) (a vector turning about a fixed axis averages to the middle of its arc).
  const double ts = 0.005, w = 60 * kRadPerDeg;
  const double sinc = std::sin(w * ts / 2) / (w * ts / 2);
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(30 * kRadPerDeg, Eigen::Vector3d::UnitY()));
  auto at = [&](double t) { return tilt * Eigen::Quaterniond(Eigen::AngleAxisd(w * t, Eigen::Vector3d::UnitX())); };
  auto f = makeFilter<S>(ts);
  double worst = 0;
  for (int i = 0; i < 6000; ++i) {  // 30 s, five turns
    const Eigen::Quaterniond q = at(i * ts);
    const Eigen::Vector3d accMean = sinc * gravityReading(at((i - 0.5) * ts));
    f.update(Eigen::Vector3d(w, 0, 0).cast<S>(), accMean.cast<S>());
    worst = std::max(worst, angleDeg(f.up(), upInBody(q)));
  }
  // the strapdown step is exact for a constant rate and gravity is then constant in the quasi-inertial
  // frame, so only rounding remains
  CHECK(worst <= tol<S>(1e-6, 0.01));
  CHECK_FALSE(f.rest());
}

TEST_CASE_TEMPLATE("a 2 g jerk while stationary moves the tilt by less than 0.5 deg", S, float, double) {
  // 30 s at rest (level), then a horizontal jerk a(t) = 2g·sin(2πt/T), T = 0.5 s, along global x: the
  // velocity rises to 2gT/π ≈ 3.1 m/s and returns to 0, the sensor moves by D = gT²/π ≈ 0.78 m and stops.
  // An accelerometer-only tilt would swing by atan(2) ≈ 63°. The reference low-passes a_lin = dv/dt in an
  // inertial frame, so its error is D·h'(t) with h the three-stage impulse response (stage time
  // constant tau = tauAcc/3 = 2 s): |h'| <= 0.23/tau² = 0.058/s², i.e. <= 0.045 m/s² or 0.26° of tilt at the
  // steady motion gain (the gain is lower right after rest). 0.5° leaves room for the drift loop.
  const double ts = 0.005, period = 0.5;
  const Eigen::Vector3d offset = Eigen::Vector3d(0.3, 0.2, -0.4) * kRadPerDeg;
  std::mt19937 rng(3);
  std::normal_distribution<double> gyroNoise(0.0, 0.1 * kRadPerDeg), accNoise(0.0, 0.02);
  auto f = makeFilter<S>(ts);
  double worst = 0;
  for (int i = 0; i < 12000; ++i) {  // 30 s rest, the jerk, then 29.5 s rest
    const double t = i * ts - 30.0;
    Eigen::Vector3d acc(0, 0, kG);
    if (t >= 0 && t < period) acc.x() += 2 * kG * std::sin(2 * kPi * t / period);
    acc += test::draw3(accNoise, rng);
    const Eigen::Vector3d gyro = offset + test::draw3(gyroNoise, rng);
    f.update(gyro.cast<S>(), acc.cast<S>());
    if (t >= 0) worst = std::max(worst, angleDeg(f.up(), Eigen::Vector3d::UnitZ()));
  }
  CHECK(worst <= 0.5);
  // the jerk is not learnt as gyro offset
  CHECK((f.gyroOffset().template cast<double>() - offset).norm() * kDegPerRad <= 0.05);
}

TEST_CASE_TEMPLATE("reset and state round trip", S, float, double) {
  const double ts = 0.01;
  auto f = makeFilter<S>(ts);
  CHECK_FALSE(f.initialised());
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  auto sample = [&] {
    return std::make_pair(test::draw3(n, rng).cast<S>().eval(),
                          (test::draw3(n, rng) + Eigen::Vector3d(0, 0, kG)).cast<S>().eval());
  };
  for (int i = 0; i < 300; ++i) {
    const auto [g, a] = sample();
    f.update(g, a);
  }
  CHECK(f.initialised());
  auto copy = makeFilter<S>(ts);
  copy.setState(f.state());
  for (int i = 0; i < 300; ++i) {
    const auto [g, a] = sample();
    f.update(g, a);
    copy.update(g, a);
  }
  CHECK(f.orientation().coeffs() == copy.orientation().coeffs());
  CHECK(f.up().norm() == doctest::Approx(1.0).epsilon(tol<S>(1e-12, 1e-5)));
  f.reset();
  CHECK_FALSE(f.initialised());
  // first sample after reset: orientation from the accelerometer alone (tilt of this sample)
  const Eigen::Quaterniond q(Eigen::AngleAxisd(50 * kRadPerDeg, Eigen::Vector3d(0.3, -1, 0.2).normalized()));
  f.update(Vec3<S>::Zero(), gravityReading(q).cast<S>());
  CHECK(angleDeg(f.up(), upInBody(q)) <= tol<S>(1e-9, 1e-3));
}

TEST_CASE("RobustEskfParams: a non-finite value is rejected") {
  RobustEskfParams<double> p;
  p.tauAcc = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS(p.validate(), doctest::Contains("RobustEskfParams.tauAcc = nan"), imujoint::Error);
}

TEST_CASE("RobustEskfParams: a negative value is rejected") {
  RobustEskfParams<double> p;
  p.tauDrift = -1;
  CHECK_THROWS_WITH_AS(p.validate(), doctest::Contains("RobustEskfParams.tauDrift = -1 s, expected finite and >= 0"),
                       imujoint::Error);
}

TEST_CASE("RobustEskfParams: zero where a positive value is needed is rejected") {
  RobustEskfParams<float> p;
  p.scaleRate = 0;
  CHECK_THROWS_WITH_AS(RobustEskf<float>(p, 0.01f), doctest::Contains("RobustEskfParams.scaleRate = 0 rad/s, expected finite and > 0"),
                       imujoint::Error);
}

TEST_CASE("RobustEskf: an invalid sample time is rejected") {
  CHECK_THROWS_WITH_AS(RobustEskf<double>({}, 0.0), doctest::Contains("RobustEskf: sample time = 0"),
                       imujoint::Error);
  CHECK_THROWS_WITH_AS(RobustEskf<double>({}, std::numeric_limits<double>::infinity()),
                       doctest::Contains("expected a finite sample time > 0"), imujoint::Error);
}

TEST_CASE_TEMPLATE("free fall after the first sample: the gyro alone carries the orientation, state stays finite", S,
                   float, double) {
  // A zero accelerometer gives no new gravity information; a constant 30 °/s turn about x must then be
  // integrated exactly. The first sample (a zero first accelerometer cannot start a filter: it is skipped)
  // reads gravity along +z: a sample is the mean over the interval that ends at its stamp, so that is the
  // orientation half a step before the stamp, and 200 steps later the orientation is Rx(w·(200 + 1/2)·ts).
  const double ts = 0.01, w = 30 * kRadPerDeg;
  auto f = makeFilter<S>(ts);
  CHECK(!f.update(Vec3<S>::Zero(), Vec3<S>::Zero()));
  CHECK(f.update(Vec3<S>(S(w), S(0), S(0)), Vec3<S>(S(0), S(0), S(9.81))));
  for (int i = 1; i <= 200; ++i) f.update(Vec3<S>(S(w), S(0), S(0)), Vec3<S>::Zero());
  REQUIRE(f.orientation().coeffs().allFinite());
  const Eigen::Quaterniond expected(Eigen::AngleAxisd(w * 200.5 * ts, Eigen::Vector3d::UnitX()));
  CHECK(f.orientation().template cast<double>().angularDistance(expected) * kDegPerRad <= tol<S>(1e-9, 1e-3));
}

namespace {
/// Free fall (no gravity reference: the gyro alone carries the orientation) through the coning motion
/// q(t) = Rz(a t)·Rx(b t), a = 360 °/s, b = 540 °/s, for 1 s at `hz`, the gyro giving the exact mean body rate
/// over each sample interval (as an integrating IMU does). Body rate ω(t) = (b, a sin bt, a cos bt), whose
/// axis turns, so the per-sample rotations do not commute. Returns the orientation error at 1 s in degrees.
template <class S>
double coningErrorDeg(double hz) {
  const double ts = 1 / hz, a = 2 * kPi, b = 3 * kPi;
  const int n = static_cast<int>(std::lround(hz));
  auto f = makeFilter<S>(ts);
  f.update(Vec3<S>::Zero(), Vec3<S>(S(0), S(0), S(9.81)));  // t = 0: identity, like the truth; then free fall
  for (int i = 1; i <= n; ++i) {
    const double t0 = (i - 1) * ts, t1 = i * ts;
    const Eigen::Vector3d mean(b, a * (std::cos(b * t0) - std::cos(b * t1)) / (b * ts),
                               a * (std::sin(b * t1) - std::sin(b * t0)) / (b * ts));
    f.update(mean.cast<S>(), Vec3<S>::Zero());
  }
  const Eigen::Quaterniond truth = Eigen::Quaterniond(Eigen::AngleAxisd(a * n * ts, Eigen::Vector3d::UnitZ())) *
                                   Eigen::AngleAxisd(b * n * ts, Eigen::Vector3d::UnitX());
  return f.orientation().template cast<double>().angularDistance(truth) * kDegPerRad;
}
}  // namespace

TEST_CASE_TEMPLATE("coning motion: the strapdown error falls at least like Ts^3 (two-sample coning correction)", S,
                   float, double) {
  // Integrating each interval's mean rate as one rotation vector leaves a non-commutativity error of second
  // order in Ts (halving Ts divides it by 4). The two-sample coning term θ_prev × θ / 12 removes the leading
  // part, leaving third order (÷ 8). Asking for more than ÷ 6 tells the two apart.
  const double e100 = coningErrorDeg<S>(100), e200 = coningErrorDeg<S>(200);
  CAPTURE(e100);
  CAPTURE(e200);
  CHECK(e100 / e200 >= 6.0);
}

namespace {
/// q(t) = Ry(30°)·Rx(w t): a steady turn at w about body x, which points along (cos30°, 0, -sin30°) in the
/// global frame; body y and z turn about it. Gyro offset (0.5, 0.3, -0.4) °/s, never seen at rest (there is
/// no rest). Returns the largest tilt error (deg) over the last `tail` seconds; `bias` gets the error of the
/// corrected rate at the end (offset and scale together: in a steady turn about one axis an offset along it
/// and a scale error of that axis give the same rate error, so only their sum is observable).
template <class S>
double steadyTurn(double wDegPerS, double seconds, double tail, Eigen::Vector3d& bias, bool& rest) {
  const double ts = 0.005, w = wDegPerS * kRadPerDeg;
  const Eigen::Vector3d offset = Eigen::Vector3d(0.5, 0.3, -0.4) * kRadPerDeg;
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(30 * kRadPerDeg, Eigen::Vector3d::UnitY()));
  auto f = makeFilter<S>(ts);
  const int n = static_cast<int>(std::lround(seconds / ts));
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q = tilt * Eigen::Quaterniond(Eigen::AngleAxisd(w * i * ts, Eigen::Vector3d::UnitX()));
    f.update((Eigen::Vector3d(w, 0, 0) + offset).cast<S>(), gravityReading(q).cast<S>());
    if (i * ts >= seconds - tail) worst = std::max(worst, angleDeg(f.up(), upInBody(q)));
  }
  bias = f.angularVelocity().template cast<double>() - Eigen::Vector3d(w, 0, 0);  // the error of the corrected rate
  rest = f.rest();
  return worst;
}
}  // namespace

TEST_CASE_TEMPLATE("slow steady turn with an offset never seen at rest: all three components learnt in motion", S,
                   float, double) {
  // At 5 °/s every body-frame component of the offset has a horizontal part that changes slowly enough for
  // the reference to follow, so all three are observable from gravity. Without the drift estimate the
  // reference would lag the drifting frame by about tauAcc · |offset| (several degrees); with it the offset,
  // and hence the lag, go to zero.
  Eigen::Vector3d err;
  bool rest = true;
  const double worst = steadyTurn<S>(5, 300, 60, err, rest);
  CHECK_FALSE(rest);
  for (int axis = 0; axis < 3; ++axis) {
    CAPTURE(axis);
    CHECK(std::abs(err(axis)) * kDegPerRad <= 0.01);
  }
  CHECK(worst <= 0.05);
}

TEST_CASE_TEMPLATE("fast steady turn: the drift estimate stays bounded (no wrong-phase feedback) for 10 min", S, float,
                   double) {
  // At 60 °/s the offset's components along body y and z turn with the body once per 6 s, faster than the
  // reference (6 s) follows: the frame error they cause circles with radius |b_yz|/w = 0.48° and does not
  // grow, so they are nearly unobservable and the estimate must not make them worse. The component along
  // the turn axis (body x) keeps a fixed horizontal part and is observable. Truth: |b_yz| = 0.5 °/s, so a
  // bounded estimate has an error <= 0.5 °/s on y and z and a tilt error <= 0.48° plus the x residual.
  // (Mapping the corrections with the current instead of the low-passed rotation feeds these components
  // back with ≈ 190° phase: the error grew to 20 °/s and the tilt to 22° in 10 min.)
  Eigen::Vector3d err;
  bool rest = true;
  const double worst = steadyTurn<S>(60, 600, 60, err, rest);
  CHECK_FALSE(rest);
  CHECK(std::abs(err.x()) * kDegPerRad <= 0.01);
  CHECK(err.tail<2>().norm() * kDegPerRad <= 0.5);
  CHECK(worst <= 0.5);
}

TEST_CASE_TEMPLATE("still before rest is declared: the still window's mean already corrects the strapdown", S, float,
                   double) {
  // Stationary, tilted 35°, offset (0.5, -0.8, 1.2) °/s never seen before, noise as above. Before rest is declared
  // (restMinTime), the reference is a running mean of the accelerometer in a frame that drifts by the offset's
  // part perpendicular to up, w_perp: uncorrected, the tilt lags by w_perp·t/2. The still window's mean measures
  // the offset from the first samples, so the error must stay below half of that lag from 0.5 s on.
  const double ts = 0.01;
  const Eigen::Vector3d offset = Eigen::Vector3d(0.5, -0.8, 1.2) * kRadPerDeg;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(35 * kRadPerDeg, Eigen::Vector3d(1, 2, 0.5).normalized()));
  const Eigen::Vector3d up = upInBody(q);
  const double perp = (offset - offset.dot(up) * up).norm() * kDegPerRad;
  std::mt19937 rng(43);
  std::normal_distribution<double> gyroNoise(0.0, 0.1 * kRadPerDeg), accNoise(0.0, 0.02);
  auto f = makeFilter<S>(ts);
  int checked = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d gyro = offset + test::draw3(gyroNoise, rng);
    const Eigen::Vector3d acc = gravityReading(q) + test::draw3(accNoise, rng);
    f.update(gyro.cast<S>(), acc.cast<S>());
    const double t = i * ts;
    if (t < 0.5 || f.rest()) continue;
    CAPTURE(t);
    CHECK(angleDeg(f.up(), up) <= 0.5 * perp * t / 2);
    ++checked;
  }
  CHECK(checked >= 40);  // 0.5 s to restMinTime (1 s) at least
}

namespace {

/// 8 s at 100 Hz: 5 s at rest with the offset (0.5, -0.8, 1.2) °/s, then in `duration` s a minimum-jerk turn of
/// `turnDeg` about the horizontal body axis (1, 1, 0)/√2 and a minimum-jerk displacement of `distance` m along
/// global x, then rest; noise as in the stationary test. `check(filter, t, trueOffset)` runs after every update.
template <class S, class Check>
void restThenMove(unsigned seed, double turnDeg, double distance, double duration, Check check) {
  const double ts = 0.01;
  const Eigen::Vector3d offset = Eigen::Vector3d(0.5, -0.8, 1.2) * kRadPerDeg;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 1, 0).normalized();
  std::mt19937 rng(seed);
  std::normal_distribution<double> gyroNoise(0.0, 0.1 * kRadPerDeg), accNoise(0.0, 0.02);
  auto f = makeFilter<S>(ts);
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const double turn = turnDeg * kRadPerDeg;
  for (int i = 0; i < 800; ++i) {
    const double t = i * ts;
    double rate = 0, a = 0;
    if (t > 5 && t < 5 + duration) {
      const double u = (t - 5) / duration;
      rate = turn / duration * 30 * u * u * (1 - u) * (1 - u);                       // minimum-jerk angle rate
      a = distance / (duration * duration) * (60 * u - 180 * u * u + 120 * u * u * u);  // and acceleration
    }
    q = q * Eigen::Quaterniond(Eigen::AngleAxisd(rate * ts, axis));
    const Eigen::Vector3d gyro = rate * axis + offset + test::draw3(gyroNoise, rng);
    const Eigen::Vector3d acc = q.conjugate() * Eigen::Vector3d(a, 0, kG) + test::draw3(accNoise, rng);
    f.update(gyro.cast<S>(), acc.cast<S>());
    check(f, t, offset);
  }
}

}  // namespace

TEST_CASE_TEMPLATE("a rest that ends in a slow turn keeps the offset it measured before the turn began", S, float,
                   double) {
  // A minimum-jerk turn of 30° in 3 s after the rest: its rate starts from zero, so the rest detector ends rest
  // only after the first turn (1-4 °/s) has passed through its filters. The offset right after rest ends must be
  // the one measured at rest, within three standard deviations of the filter's own variance (without the
  // rollback to the checkpoint the first turn leaves about 0.05 °/s, four of them).
  bool wasRest = false, checked = false;
  restThenMove<S>(44, 30, 0, 3, [&](const RobustEskf<S>& f, double t, const Eigen::Vector3d& offset) {
    if (wasRest && !f.rest() && t > 5) {
      const double sigma = std::sqrt(double(f.state().offsetVariance)) * kDegPerRad;
      const Eigen::Vector3d err = (f.gyroOffset().template cast<double>() - offset) * kDegPerRad;
      CAPTURE(err.transpose());
      CAPTURE(sigma);
      CHECK(err.cwiseAbs().maxCoeff() <= 3 * sigma);
      checked = true;
    }
    wasRest = f.rest();
  });
  CHECK(checked);
}

TEST_CASE_TEMPLATE("a hand-held movement right after rest is not learnt as gyro drift", S, float, double) {
  // In 2 s a minimum-jerk turn of 30° and a displacement of 0.3 m after the rest. The tilt corrections during the
  // movement are mostly its linear acceleration (up to 0.43 m/s², 2.5° of apparent tilt), not offset: the offset
  // just measured at rest must stay within three standard deviations of the filter's own variance through the
  // movement (while rest lasts into the turn, see the test above).
  double worst = 0;
  restThenMove<S>(45, 30, 0.3, 2, [&](const RobustEskf<S>& f, double t, const Eigen::Vector3d& offset) {
    if (t > 5 && t < 7.5 && !f.rest()) {
      const double sigma = std::sqrt(double(f.state().offsetVariance)) * kDegPerRad;
      worst = std::max(worst, (f.gyroOffset().template cast<double>() - offset).cwiseAbs().maxCoeff() * kDegPerRad /
                                  (3 * sigma));
    }
  });
  CHECK(worst <= 1.0);
}

namespace {

/// 11 s at 100 Hz: 5 s at rest (offset (0.5, -0.8, 1.2) °/s), in 2 s a minimum-jerk turn of 30° about the
/// horizontal body axis (1, 1, 0)/√2 with a minimum-jerk displacement `displacement` (global, m), then a hold;
/// noise as in the stationary test. Each sample is the mean over the interval that ends at its stamp (the
/// sample convention): the accelerometer's linear part is (v(t_k) - v(t_k-1))/Ts, exact, so the movement's
/// mean acceleration is exactly zero. After each sample, onSample(filter, t, true up in the body frame, true
/// displacement so far in m); it returns false to stop.
template <class S, class F>
void restMoveHold(const RobustEskfParams<S>& params, const Eigen::Vector3d& displacement, F&& onSample) {
  const double ts = 0.01, duration = 2, turn = 30 * kRadPerDeg;
  const Eigen::Vector3d offset = Eigen::Vector3d(0.5, -0.8, 1.2) * kRadPerDeg;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 1, 0).normalized();
  std::mt19937 rng(46);
  std::normal_distribution<double> gyroNoise(0.0, 0.1 * kRadPerDeg), accNoise(0.0, 0.02);
  RobustEskf<S> f(params, S(ts));
  auto phase = [&](double t) { return std::clamp((t - 5) / duration, 0.0, 1.0); };
  auto shape = [](double u) { return u * u * u * (10 - 15 * u + 6 * u * u); };          // minimum jerk, 0..1
  auto shapeRate = [](double u) { return 30 * u * u * (1 - u) * (1 - u); };            // its derivative
  Eigen::Vector3d velocityBefore = Eigen::Vector3d::Zero();
  for (int i = 0; i < 1100; ++i) {
    const double t = i * ts;
    // truth: the angle is turn·shape, so the interval's mean rate is the angle step over ts
    const double anglePrev = turn * shape(phase(t - ts)), angle = turn * shape(phase(t));
    const Eigen::Quaterniond q(Eigen::AngleAxisd(angle, axis)), qMid(Eigen::AngleAxisd((angle + anglePrev) / 2, axis));
    const Eigen::Vector3d velocity = displacement * shapeRate(phase(t)) / duration;
    const Eigen::Vector3d linear = (velocity - velocityBefore) / ts;
    velocityBefore = velocity;
    const Eigen::Vector3d gyro = (angle - anglePrev) / ts * axis + offset + test::draw3(gyroNoise, rng);
    const Eigen::Vector3d acc = qMid.conjugate() * (linear + Eigen::Vector3d(0, 0, kG)) + test::draw3(accNoise, rng);
    f.update(gyro.cast<S>(), acc.cast<S>());
    if (!onSample(f, t, upInBody(q), Eigen::Vector3d(displacement * shape(phase(t))))) return;
  }
}

/// The tilt error (deg) at the first sample of the rest after restMoveHold's movement (NaN if rest never
/// returns).
template <class S>
double tiltWhenRestReturns(const RobustEskfParams<S>& params, const Eigen::Vector3d& displacement) {
  double tilt = std::numeric_limits<double>::quiet_NaN();
  bool moved = false, wasRest = false;
  restMoveHold<S>(params, displacement, [&](const RobustEskf<S>& f, double t, const Eigen::Vector3d& up,
                                            const Eigen::Vector3d&) {
    const bool returned = moved && f.rest() && !wasRest;
    if (t > 5) moved = moved || !f.rest();
    wasRest = f.rest();
    if (returned) tilt = angleDeg(f.up(), up);
    return !returned;
  });
  return tilt;
}

}  // namespace

TEST_CASE_TEMPLATE("the rest after a movement restarts the reference from its still window: the low-pass's leak is gone",
                   S, float, double) {
  // A brisk hand-held movement of 30° and (0.6, 0.4, 0) m in 2 s between two rests. The reference's low-pass lets
  // part of the movement's linear acceleration through (at its rest gain until rest ends, about 0.3 s into the
  // turn, then at its motion gain), and without the restart that fades only at tauAccRest once rest is declared
  // again. The still window's mean accelerometer has no linear acceleration, so at the first sample of the new
  // rest the tilt keeps only the window's own error, whatever the displacement: the drift of I by the offset's
  // error since the first rest (0.1 °/s / sqrt(400) = 0.005 °/s over 4-5 s) and the accelerometer noise over the
  // window (0.02 m/s² / sqrt(100) / g = 0.012°), 0.03° together; bound 0.1°. (Since the reference's rates are
  // dropped when rest ends, the leak left without the restart is about 0.35° per metre; it was 3° per metre.)
  const Eigen::Vector3d displacement(0.6, 0.4, 0);
  RobustEskfParams<S> params;
  const double restarted = tiltWhenRestReturns<S>(params, displacement);
  params.restRestart = false;
  const double lowPassOnly = tiltWhenRestReturns<S>(params, displacement);
  CAPTURE(restarted);
  MESSAGE("tilt error when rest returns: ", restarted, " deg restarted, ", lowPassOnly, " deg without the restart");
  CHECK(restarted <= 0.1);
  CHECK(lowPassOnly > 0.1);  // the restart is what keeps the bound
}


TEST_CASE_TEMPLATE("when rest ends the reference drops its rates: a movement's onset is not carried on at the motion gain",
                   S, float, double) {
  // The same movement, (0.3, 0.2, 0) m in 2 s. Rest ends 0.2-0.5 s into it (the detector's filters), so the
  // reference has taken in the onset at its rest gain. Its second-order section, of natural frequency
  // w = 2·zeta/tau, responds to a linear acceleration D'' (D the displacement, monotone here) with
  // w²·(D − G*D), G = (2·zeta·w·s + w²)/(s² + 2·zeta·w·s + w²), so by at most w²·|G|₁·max|D|, |G|₁ = 1.434 for
  // zeta = 1/√2 (the L1 norm of its impulse response). The onset moves the reference by at most
  // w_rest²·|G|₁·D_on (D_on: the displacement when rest ends), the rest of the movement by at most
  // w_motion²·|G|₁·|D| (the motion gain never exceeds its steady value), plus 0.1° for the noise and the
  // offset's drift. Were the rest gain's rate carried into motion, where the damping is three times weaker,
  // the tilt would reach 1.1° against this bound of 0.9°.
  const Eigen::Vector3d displacement(0.3, 0.2, 0);
  const RobustEskfParams<S> params;
  const double zeta = double(params.referenceDamping), normG = 1.434;
  const double wRest = 2 * zeta / double(params.tauAccRest), wMotion = 2 * zeta / double(params.tauAcc);
  double worst = 0, onset = -1;
  bool wasRest = false, moved = false, ratesDropped = false;
  restMoveHold<S>(params, displacement, [&](const RobustEskf<S>& f, double t, const Eigen::Vector3d& up,
                                            const Eigen::Vector3d& d) {
    if (t > 5 && wasRest && !f.rest() && onset < 0) {
      onset = d.norm();
      ratesDropped = f.state().gravityStep.isZero(0) && f.state().rotStep.isZero(0);
    }
    const bool returned = moved && f.rest() && !wasRest;
    if (t > 5) moved = moved || !f.rest();
    wasRest = f.rest();
    if (t > 5 && !returned) worst = std::max(worst, angleDeg(f.up(), up));
    return !returned;
  });
  REQUIRE(onset >= 0);
  const double bound =
      (wRest * wRest * onset + wMotion * wMotion * displacement.norm()) * normG / kG * kDegPerRad + 0.1;
  MESSAGE("largest tilt error from the movement's start until rest returns: ", worst, " deg (bound ", bound,
          " deg; displacement when rest ended ", onset, " m)");
  CHECK(ratesDropped);
  CHECK(worst <= bound);
}

TEST_CASE_TEMPLATE("a swinging segment, ideal sensors: the scale estimate does not creep (10 min)", S, float, double) {
  // The swing's linear acceleration is in step with its rate, and the reference lets a little of it
  // through at the swing's frequency (Swing::referenceLeakDeg: 0.18° with the defaults). Correlated with
  // the rate regressor at that frequency it used to teach the scale a bias without bound (-0.07 % per minute
  // on a simulated pedalling thigh). Truth: scale 0. Bounds: the scale within 0.05 %, which on this ±20°
  // swing is ±0.01° of tilt; the tilt within the leak and 0.07° more; and the drift within the 0.07° it
  // may add over tauAcc (its estimate grows like √t here: about 0.01 °/s after 10 min).
  const test::Swing sw;
  auto f = makeFilter<S>(sw.ts);
  const double tau = double(f.params().tauAcc), zeta = double(f.params().referenceDamping);
  const int n = static_cast<int>((sw.t0 + 600) / sw.ts);
  double worstTilt = 0;
  for (int k = 1; k <= n; ++k) {
    f.update(sw.gyro(k).cast<S>(), sw.acc(k).cast<S>());
    if (k * sw.ts > sw.t0 + 60) worstTilt = std::max(worstTilt, angleDeg(f.up(), sw.up(k)));
  }
  CHECK_FALSE(f.rest());
  CHECK(f.gyroScale().template cast<double>().cwiseAbs().maxCoeff() <= 0.0005);
  CHECK(f.gyroOffset().template cast<double>().norm() * kDegPerRad <= 0.07 / tau);
  CHECK(worstTilt <= sw.referenceLeakDeg(tau, zeta) + 0.07);
}

TEST_CASE_TEMPLATE("started mid-swing: the reference's start-up is not learnt as gyro error", S, float, double) {
  // No rest: the first accelerometer sample holds up to 12 m/s² of linear acceleration, so the reference
  // starts tens of degrees off and converges over several tauAcc. Those corrections are not gyro errors
  // (ideal gyro); learnt, they taught the drift 2-14 °/s and the scale the 2 % limit. Bounds after 90 s as
  // in the test above; the tilt from 60 s on (past the start-up's 19 s).
  const test::Swing sw;
  auto f = makeFilter<S>(sw.ts);
  const double tau = double(f.params().tauAcc), zeta = double(f.params().referenceDamping);
  const int first = static_cast<int>((sw.t0 + 30.13) / sw.ts), n = first + static_cast<int>(90 / sw.ts);
  double worstTilt = 0;
  for (int k = first; k <= n; ++k) {
    f.update(sw.gyro(k).cast<S>(), sw.acc(k).cast<S>());
    if ((k - first) * sw.ts > 60) worstTilt = std::max(worstTilt, angleDeg(f.up(), sw.up(k)));
  }
  CHECK_FALSE(f.state().restSeen);
  CHECK(f.gyroScale().template cast<double>().cwiseAbs().maxCoeff() <= 0.0005);
  CHECK(f.gyroOffset().template cast<double>().norm() * kDegPerRad <= 0.07 / tau);
  CHECK(worstTilt <= sw.referenceLeakDeg(tau, zeta) + 0.07);
}
