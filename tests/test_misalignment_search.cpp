// MisalignmentSearch (eqs. 11–14), the held-state helpers and compensateOptical (eq. 15).
#include "imujoint/alignment/held_states.hpp"
#include "imujoint/alignment/misalignment_search.hpp"

#include <atomic>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include <imujoint/sim.hpp>

#include "support.hpp"

using namespace imujoint;

namespace {

template <class S>
Mat3<S> randomRotation(std::mt19937& rng, double minDeg, double maxDeg) {
  std::uniform_real_distribution<double> angle(minDeg * kRadPerDeg, maxDeg * kRadPerDeg);
  const Eigen::Vector3d axis = test::randomUnitVector<double>(rng);
  return expMatrix(Eigen::Vector3d(angle(rng) * axis)).cast<S>();
}

/// Angle (deg) between two rotation matrices, computed in double.
template <class S>
double distanceDeg(const Mat3<S>& a, const Mat3<S>& b) {
  return rotationAngle(Eigen::Matrix3d(a.template cast<double>().transpose() * b.template cast<double>())) * kDegPerRad;
}

/// Noise-free held states: B random, A = M·B·Mᵀ (computed in double, then cast).
template <class S>
void makeStates(const Eigen::Matrix3d& m, const std::vector<Eigen::Matrix3d>& b, std::vector<Mat3<S>>& aOut,
                std::vector<Mat3<S>>& bOut) {
  aOut.clear();
  bOut.clear();
  for (const Eigen::Matrix3d& bs : b) {
    aOut.push_back((m * bs * m.transpose()).cast<S>());
    bOut.push_back(bs.cast<S>());
  }
}

std::vector<Eigen::Matrix3d> randomStates(std::mt19937& rng, int count, double minDeg = 40.0, double maxDeg = 90.0) {
  std::vector<Eigen::Matrix3d> b;
  for (int s = 0; s < count; ++s) b.push_back(randomRotation<double>(rng, minDeg, maxDeg));
  return b;
}

/// The paper's grid value of a rotation: angle k·0.05°, axis (i, j, l)·0.05 − 1.
Eigen::Matrix3d gridRotation(int k, int i, int j, int l) {
  const Eigen::Vector3d axis((i - 20) / 20.0, (j - 20) / 20.0, (l - 20) / 20.0);
  return expMatrix(Eigen::Vector3d(k * 0.05 * kRadPerDeg * axis.normalized()));
}

}  // namespace

// ----------------------------------------------------------------------------- the quartic form

TEST_CASE("quaternion quadratic forms reproduce the rotation matrix of a unit quaternion") {
  std::mt19937 rng(1);
  const auto& forms = detail::quaternionForms();
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
    const Eigen::Vector4d v(q.w(), q.x(), q.y(), q.z());
    const Eigen::Matrix3d r = q.toRotationMatrix();
    for (int m = 0; m < 9; ++m) CHECK(std::abs(v.dot(forms[static_cast<std::size_t>(m)] * v) - r(m / 3, m % 3)) < 1e-14);
  }
}

TEST_CASE("the quartic in the quaternion equals the eq. 14 criterion written out") {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    // Arbitrary (also non-matching) rotations: the identity is algebraic, it needs no A = M·B·Mᵀ.
    const std::vector<Eigen::Matrix3d> a = randomStates(rng, 3, 0.0, 180.0), b = randomStates(rng, 3, 0.0, 180.0);
    const detail::MisalignmentQuartic quartic(a, b);
    const auto& mono = detail::QuarticMonomials::get();
    std::uniform_real_distribution<double> angle(0.0, kPi);
    const double theta = angle(rng);
    const Eigen::Vector3d u = test::randomUnitVector<double>(rng);
    const double c = std::cos(theta / 2), s = std::sin(theta / 2);
    double j = 0.0;
    for (int p = 0; p <= 4; ++p) {
      double h = 0.0;
      for (std::size_t t = 0; t < mono.exponents[static_cast<std::size_t>(p)].size(); ++t) {
        const auto& e = mono.exponents[static_cast<std::size_t>(p)][t];
        h += quartic.coef[static_cast<std::size_t>(p)][t] * std::pow(u.x(), e[0]) * std::pow(u.y(), e[1]) *
             std::pow(u.z(), e[2]);
      }
      j += std::pow(c, 4 - p) * std::pow(s, p) * h;
    }
    const Eigen::Matrix3d r = expMatrix(Eigen::Vector3d(theta * u));
    CHECK(std::abs(j - detail::misalignmentCriterion(r, a, b)) < 1e-12);
  }
}

// ----------------------------------------------------------------------------- brute force

TEST_CASE_TEMPLATE("bruteForce recovers a misalignment on the paper's grid exactly", S, float, double) {
  std::mt19937 rng(3);
  const MisalignmentSearch<S> ms;
  CHECK(ms.gridSize() == 101u * 68920u);
  // Grid points away from the degenerate small angles, where neighbouring candidates are far apart.
  const int cases[][4] = {{60, 26, 10, 36}, {100, 0, 40, 20}, {37, 33, 21, 5}};
  for (const auto& cs : cases) {
    const Eigen::Matrix3d m = gridRotation(cs[0], cs[1], cs[2], cs[3]);
    std::vector<Mat3<S>> a, b;
    makeStates<S>(m, randomStates(rng, 3), a, b);
    const MisalignmentResult<S> r = ms.bruteForce(a, b);
    CAPTURE(cs[0]);
    CHECK_FALSE(r.cancelled);
    CHECK(r.candidates == ms.gridSize());
    CHECK(r.gridAngleDeg == doctest::Approx(cs[0] * 0.05).epsilon(1e-6));
    const Eigen::Vector3d axis =
        Eigen::Vector3d((cs[1] - 20) / 20.0, (cs[2] - 20) / 20.0, (cs[3] - 20) / 20.0).normalized();
    // Exact: the very candidate (an axis that is a multiple of it, e.g. (0.3,0,0.8) and (0.15,0,0.4), is the same).
    IMUJOINT_CHECK_NEAR(r.gridAxis, axis.cast<S>(), test::tol<S>(1e-12, 1e-6));
    IMUJOINT_CHECK_NEAR(r.rotation, m.cast<S>(), test::tol<S>(1e-12, 1e-6));
    CHECK(static_cast<double>(r.residual) < test::tol<S>(1e-24, 1e-9) * 1e12);  // rounding only
    CHECK(r.warning.empty());
  }
}

TEST_CASE("bruteForce equals a plain first-minimum loop over a small grid (off-grid, noisy states)") {
  std::mt19937 rng(4);
  MisalignmentSearchParams p;
  p.maxAngleDeg = 4.0;
  p.angleStepDeg = 0.5;
  p.axisStep = 0.25;
  const MisalignmentSearchd ms(p);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Matrix3d m = randomRotation<double>(rng, 1.0, 4.0);
    std::vector<Eigen::Matrix3d> a, b;
    makeStates<double>(m, randomStates(rng, 3), a, b);
    for (auto& as : a) as = as * randomRotation<double>(rng, 0.0, 0.3);  // noise: no exact minimum anywhere
    // The paper's loop: angle outermost, then x, y, z; strict < keeps the first minimum.
    double best = std::numeric_limits<double>::infinity();
    Eigen::Matrix3d bestR = Eigen::Matrix3d::Identity();
    for (int k = 0; k <= 8; ++k)
      for (int i = 0; i <= 8; ++i)
        for (int j = 0; j <= 8; ++j)
          for (int l = 0; l <= 8; ++l) {
            if (i == 4 && j == 4 && l == 4) continue;
            const Eigen::Vector3d u = Eigen::Vector3d((i - 4) / 4.0, (j - 4) / 4.0, (l - 4) / 4.0).normalized();
            const Eigen::Matrix3d r = Eigen::AngleAxisd(k * 0.5 * kRadPerDeg, u).toRotationMatrix();
            double crit = 0.0;
            for (std::size_t s = 0; s < a.size(); ++s) crit += (a[s] - r * b[s] * r.transpose()).squaredNorm();
            if (crit < best) {
              best = crit;
              bestR = r;
            }
          }
    const MisalignmentResultd r = ms.bruteForce(a, b);
    CHECK(r.candidates == 9u * (9u * 9u * 9u - 1u));
    CHECK(r.residual == doctest::Approx(best).epsilon(1e-12));
    // Duplicate rotations (u and 2u) may tie to rounding; the rotation is the same.
    IMUJOINT_CHECK_NEAR(r.rotation, bestR, 1e-12);
  }
}

TEST_CASE("bruteForce: the first minimum in loop order wins an exact tie, on any number of threads") {
  // M = I: the minimum is at angle 0, where all 68,920 axes give exactly the identity and the same criterion
  // (the angle-0 terms of the quartic are multiplied by sin 0 = 0 exactly). The first of them in the loop order
  // (angle, x, y, z) is the axis (−1, −1, −1)/√3.
  std::mt19937 rng(5);
  std::vector<Eigen::Matrix3d> a, b;
  makeStates<double>(Eigen::Matrix3d::Identity(), randomStates(rng, 3), a, b);
  for (unsigned threads : {1u, 2u, 3u, 7u}) {
    MisalignmentSearchParams p;
    p.threads = threads;
    const MisalignmentResultd r = MisalignmentSearchd(p).bruteForce(a, b);
    CAPTURE(threads);
    CHECK(r.gridAngleDeg == 0.0);
    IMUJOINT_CHECK_NEAR(r.gridAxis, Eigen::Vector3d(-1, -1, -1).normalized(), 1e-15);
    CHECK(r.rotation == Eigen::Matrix3d::Identity());
  }
}

TEST_CASE("bruteForce gives the same candidate on 1, 2 and 5 threads (noisy states)") {
  std::mt19937 rng(6);
  std::vector<Eigen::Matrix3d> a, b;
  makeStates<double>(randomRotation<double>(rng, 1.0, 4.0), randomStates(rng, 3), a, b);
  for (auto& as : a) as = as * randomRotation<double>(rng, 0.0, 0.5);
  MisalignmentSearchParams p;
  p.threads = 1;
  const MisalignmentResultd one = MisalignmentSearchd(p).bruteForce(a, b);
  for (unsigned threads : {2u, 5u}) {
    p.threads = threads;
    const MisalignmentResultd r = MisalignmentSearchd(p).bruteForce(a, b);
    CHECK(r.rotation == one.rotation);
    CHECK(r.residual == one.residual);
    CHECK(r.gridAngleDeg == one.gridAngleDeg);
  }
}

// ----------------------------------------------------------------------------- closed form

TEST_CASE_TEMPLATE("closedForm recovers any misalignment from noise-free states", S, float, double) {
  std::mt19937 rng(7);
  const MisalignmentSearch<S> ms;
  const double eps = std::numeric_limits<S>::epsilon();
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const int states = 2 + trial % 4;
    const Eigen::Matrix3d m = randomRotation<double>(rng, 0.0, trial % 10 == 0 ? 179.0 : 30.0);
    std::vector<Mat3<S>> a, b;
    makeStates<S>(m, randomStates(rng, states, 20.0, 170.0), a, b);
    const MisalignmentResult<S> r = ms.closedForm(a, b);
    const double err = distanceDeg(r.rotation, Mat3<S>(m.cast<S>()));
    CAPTURE(trial);
    CAPTURE(r.conditioning);
    CHECK(err <= 0.01);  // the target
    // Rounding: casting A, B to S moves each state's model residual by ≤ 3·eps (9 entries ≤ eps/2 each, for A
    // and for B), and evaluating R·B·Rᵀ − A in S adds ≤ ~7·eps: √J(M) ≤ 10·eps·√states. With J(R) ≤ J(M) and
    // √J(R) ≥ √(δᵀNδ) − √J(M):  |δ| ≤ 2·10·eps·√states / √λ_min.
    if (r.conditioning > S(0.1)) {
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(r.normalMatrix.template cast<double>());
      const double bound = 2.0 * 10.0 * eps * std::sqrt(static_cast<double>(states)) / std::sqrt(eig.eigenvalues()(0));
      CHECK(err * kRadPerDeg <= bound);
      worst = std::max(worst, err);
    }
    CHECK(r.warning.empty() == (r.conditioning >= S(0.1)));
  }
  MESSAGE("closed form, noise-free, worst error " << worst << " deg");
}

TEST_CASE("closedForm handles a held state turned by almost 180°") {
  std::mt19937 rng(8);
  const MisalignmentSearchd ms;
  for (double angle : {179.0, 179.9, 180.0}) {
    const Eigen::Matrix3d m = randomRotation<double>(rng, 2.0, 4.0);
    std::vector<Eigen::Matrix3d> b = randomStates(rng, 2);
    b.push_back(expMatrix(Eigen::Vector3d(angle * kRadPerDeg * test::randomUnitVector<double>(rng))));
    std::vector<Eigen::Matrix3d> a, bb;
    makeStates<double>(m, b, a, bb);
    CAPTURE(angle);
    CHECK(distanceDeg(ms.closedForm(a, bb).rotation, m) <= 1e-9);
  }
}

TEST_CASE("closedForm is at least as good as the grid; both recover the truth within the noise bound") {
  std::mt19937 rng(9);
  const MisalignmentSearchd ms;
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::Matrix3d m = randomRotation<double>(rng, 1.0, 4.0);
    std::vector<Eigen::Matrix3d> a, b;
    makeStates<double>(m, randomStates(rng, 3), a, b);
    for (auto& as : a) as = as * randomRotation<double>(rng, 0.05, 0.2);
    const MisalignmentResultd c = ms.closedForm(a, b), g = ms.bruteForce(a, b);
    // The closed form minimises the same criterion over all rotations, the grid over a subset.
    CHECK(c.residual <= g.residual + 1e-12);
    // Truth: J(M) is the noise; J(R) ≤ J(M) and √J(R) ≥ √(δᵀNδ) − √J(M) give |δ| ≤ 2·√(J(M)/λ_min)
    // to first order (10 % slack for the second-order terms at these sub-degree δ).
    const double jm = detail::misalignmentCriterion(m, a, b);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c.normalMatrix);
    const double bound = 1.1 * 2.0 * std::sqrt(jm / eig.eigenvalues()(0)) * kDegPerRad;
    CHECK(distanceDeg(c.rotation, m) <= bound);
    // The grid adds at most its spacing d (0.025° in angle + 4°·0.0354 in axis), seen through λ_max/λ_min.
    const double d = (0.025 + 4.0 * 0.0354 * kDegPerRad * kRadPerDeg) * kRadPerDeg;
    const double gridBound =
        1.1 * (2.0 * std::sqrt(jm) + std::sqrt(eig.eigenvalues()(2)) * d) / std::sqrt(eig.eigenvalues()(0)) * kDegPerRad;
    CHECK(distanceDeg(g.rotation, m) <= gridBound);
  }
}

TEST_CASE("conditioning: sin(φ/2) for two axes at φ, 1 for three perpendicular axes, warning when parallel") {
  const MisalignmentSearchd ms;
  const Eigen::Matrix3d m = gridRotation(60, 26, 10, 36);  // on the grid: both solvers reach J = 0
  auto states = [&](const std::vector<Eigen::Vector3d>& axes, double angleDeg) {
    std::vector<Eigen::Matrix3d> b, a, bb;
    for (const auto& ax : axes) b.push_back(expMatrix(Eigen::Vector3d(angleDeg * kRadPerDeg * ax.normalized())));
    makeStates<double>(m, b, a, bb);
    return std::make_pair(a, bb);
  };
  for (double phi : {60.0, 30.0, 5.0, 0.0}) {
    const Eigen::Vector3d a1(1, 0, 0), a2(std::cos(phi * kRadPerDeg), std::sin(phi * kRadPerDeg), 0);
    const auto [a, b] = states({a1, a2}, 50.0);
    for (const MisalignmentResultd& r : {ms.closedForm(a, b), ms.bruteForce(a, b)}) {
      CAPTURE(phi);
      // sqrt of a rounded λ_min: absolute error up to sqrt(eps·λ_max/λ_max) ≈ 1.5e-8 near 0.
      CHECK(std::abs(r.conditioning - std::sin(phi / 2 * kRadPerDeg)) <= 1e-7);
      CHECK(r.warning.empty() == (std::sin(phi / 2 * kRadPerDeg) >= 0.1));
      if (!r.warning.empty()) CHECK(r.warning.find("nearly parallel") != std::string::npos);
      CHECK(r.residual <= 1e-20);  // still a minimiser (rounding only), only not unique
    }
  }
  const auto [a, b] = states({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, 70.0);
  CHECK(ms.closedForm(a, b).conditioning == doctest::Approx(1.0).epsilon(1e-9));
}

// ----------------------------------------------------------------------------- bad input

TEST_CASE_TEMPLATE("bad input raises a clear imujoint::Error and changes nothing", S, float, double) {
  std::mt19937 rng(10);
  const MisalignmentSearch<S> ms;
  std::vector<Mat3<S>> a, b;
  makeStates<S>(randomRotation<double>(rng, 1.0, 4.0), randomStates(rng, 3), a, b);
  const auto a0 = a, b0 = b;
  auto both = [&](const std::vector<Mat3<S>>& x, const std::vector<Mat3<S>>& y, const char* msg) {
    CHECK_THROWS_WITH_AS(ms.closedForm(x, y), doctest::Contains(msg), Error);
    CHECK_THROWS_WITH_AS(ms.bruteForce(x, y), doctest::Contains(msg), Error);
  };
  both({a[0]}, {b[0]}, "1 held states, expected at least 2");
  both({}, {}, "0 held states, expected at least 2");
  both(a, {b[0], b[1]}, "A has 3 states and B has 2");
  auto scaled = a;
  scaled[1] *= S(1.01);
  both(scaled, b, "A[1]: not a rotation matrix");
  auto reflected = b;
  reflected[0].col(2) *= S(-1);
  both(a, reflected, "B[0]: not a rotation matrix");
  auto withNan = a;
  withNan[2](1, 0) = std::numeric_limits<S>::quiet_NaN();
  both(withNan, b, "A[2]: non-finite entry");
  CHECK(a == a0);
  CHECK(b == b0);
  MisalignmentSearchParams p;
  p.axisStep = 0.03;
  CHECK_THROWS_WITH_AS(MisalignmentSearch<S>{p}, doctest::Contains("axisStep"), Error);
  p = {};
  p.angleStepDeg = 0.0;
  CHECK_THROWS_WITH_AS(MisalignmentSearch<S>{p}, doctest::Contains("angleStepDeg"), Error);
  CHECK_THROWS_WITH_AS(compensateOpticalSeries(b, Mat3<S>(scaled[1])), doctest::Contains("rMiss[0]: not a rotation"),
                       Error);
}

// ----------------------------------------------------------------------------- progress, cancellation

TEST_CASE("bruteForce reports progress from the calling thread and can be cancelled") {
  std::mt19937 rng(11);
  std::vector<Eigen::Matrix3d> a, b;
  makeStates<double>(randomRotation<double>(rng, 1.0, 4.0), randomStates(rng, 3), a, b);
  const std::thread::id caller = std::this_thread::get_id();
  std::vector<double> fractions;
  bool otherThread = false;
  MisalignmentSearchParams p;
  p.threads = 2;
  p.progressIntervalSeconds = 0.0;
  p.progress = [&](double f) {
    otherThread = otherThread || std::this_thread::get_id() != caller;
    fractions.push_back(f);
    return true;
  };
  const MisalignmentSearchd ms(p);
  const MisalignmentResultd full = ms.bruteForce(a, b);
  CHECK_FALSE(full.cancelled);
  CHECK_FALSE(otherThread);
  REQUIRE(fractions.size() >= 2);
  CHECK(fractions.back() == 1.0);
  for (std::size_t i = 1; i < fractions.size(); ++i) CHECK(fractions[i] >= fractions[i - 1]);
  CHECK(fractions.front() > 0.0);

  // Cancel at the first call: the search stops early and says so.
  p.progress = [](double) { return false; };
  const MisalignmentResultd stopped = MisalignmentSearchd(p).bruteForce(a, b);
  CHECK(stopped.cancelled);
  CHECK(stopped.candidates < ms.gridSize());
  CHECK((stopped.rotation.transpose() * stopped.rotation - Eigen::Matrix3d::Identity()).norm() < 1e-12);

  // A throwing callback: the exception reaches the caller, the workers are joined.
  p.progress = [](double) -> bool { throw std::runtime_error("stop here"); };
  CHECK_THROWS_WITH_AS(MisalignmentSearchd(p).bruteForce(a, b), "stop here", std::runtime_error);
}

// ----------------------------------------------------------------------------- compensation (eq. 15)

TEST_CASE("compensateOptical: right multiplication removes the knee-angle error, eq. 15 leaves all of it") {
  // Random poses: thigh IMU R_t Haar-uniform, knee rotation X about a uniform axis by 20–160°, R_s = R_t·X;
  // rigid bodies O = R·M with random offsets M of 1–4°. Knee angle 180° − angle(R_tᵀ·R_s).
  //
  // What to expect (derived): uncorrected, angle(O_tᵀ·O_s) = angle(X·F) with F = M_s·M_tᵀ; with eq. 15,
  // angle((M_t·R_t)ᵀ·(M_s·R_s)) = angle(Y·E) with Y = R_t·X·R_tᵀ, E = M_tᵀ·M_s. X and Y have the same angle
  // and uniformly distributed axes independent of the offsets, and E, F have the same angle, so by rotational
  // symmetry the two errors have the same distribution: eq. 15 removes nothing on average. Right multiplication
  // gives O·Mᵀ = R exactly (error = rounding).
  std::mt19937 rng(12);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int n = 2000;
  std::vector<double> eU, e15, eR;
  for (int i = 0; i < n; ++i) {
    const Eigen::Matrix3d rt =
        Eigen::Quaterniond(Eigen::Vector4d(normal(rng), normal(rng), normal(rng), normal(rng)).normalized())
            .toRotationMatrix();
    const Eigen::Matrix3d x = randomRotation<double>(rng, 20.0, 160.0);
    const Eigen::Matrix3d rs = rt * x;
    const Eigen::Matrix3d mt = randomRotation<double>(rng, 1.0, 4.0), ms = randomRotation<double>(rng, 1.0, 4.0);
    const Eigen::Matrix3d ot = rt * mt, os = rs * ms;
    const double truth = 180.0 - rotationAngle(x) * kDegPerRad;
    auto knee = [](const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
      return 180.0 - rotationAngle(Eigen::Matrix3d(a.transpose() * b)) * kDegPerRad;
    };
    eU.push_back(std::abs(knee(ot, os) - truth));
    e15.push_back(std::abs(knee(compensateOptical(ot, mt, Compensation::PaperEq15),
                                compensateOptical(os, ms, Compensation::PaperEq15)) - truth));
    eR.push_back(std::abs(knee(compensateOptical(ot, mt), compensateOptical(os, ms)) - truth));
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  auto variance = [&](const std::vector<double>& v) {
    const double m = mean(v);
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return s / static_cast<double>(v.size() - 1);
  };
  const double mU = mean(eU), m15 = mean(e15), mR = mean(eR);
  MESSAGE("knee-angle error, mean over " << n << " poses: uncorrected " << mU << " deg, eq. 15 " << m15
                                         << " deg, right-multiplied " << mR << " deg");
  CHECK(*std::max_element(eR.begin(), eR.end()) <= 1e-9);  // rounding of a few eps rad
  // Same distribution: the means agree within 5 standard errors of their difference (conservative: the
  // variances add).
  CHECK(std::abs(m15 - mU) <= 5.0 * std::sqrt((variance(e15) + variance(eU)) / n));
  CHECK(m15 > 0.5);  // and that error is degrees, not rounding: E ≈ E|d|/2 with |d| the 1–4° + 1–4° offsets
}

TEST_CASE("compensateOpticalSeries keeps occluded frames NaN") {
  std::mt19937 rng(13);
  const Eigen::Matrix3d m = randomRotation<double>(rng, 1.0, 4.0);
  std::vector<Eigen::Matrix3d> series = randomStates(rng, 3);
  series[1].setConstant(std::numeric_limits<double>::quiet_NaN());
  const auto out = compensateOpticalSeries(series, m);
  REQUIRE(out.size() == 3);
  CHECK(out[1].hasNaN());
  IMUJOINT_CHECK_NEAR(out[0], Eigen::Matrix3d(series[0] * m.transpose()), 1e-15);
  IMUJOINT_CHECK_NEAR(compensateOpticalSeries(series, m, Compensation::PaperEq15)[2],
                      Eigen::Matrix3d(m * series[2] * m.transpose()), 1e-15);
}

// ----------------------------------------------------------------------------- held states, simulator

namespace {

sim::SessionParams shortSession() {
  sim::SessionParams p;
  p.protocol.pedallingMinutes = 0.05;  // only the alignment recording matters here
  return p;
}

/// IMU clock (s since the recording start) from the device's epochs.
std::vector<double> imuSeconds(const sim::ImuStream& g, std::int64_t startEpochMs) {
  std::vector<double> t;
  for (std::int64_t e : g.epochMs) t.push_back(static_cast<double>(e - startEpochMs) / 1000.0);
  return t;
}

/// Optical clock mapped onto the IMU clock by the caller: the reference starts alignmentDelaySeconds after
/// the IMUs (a protocol setting, not the truth; the 56 ppm drift, 2 ms over the recording, is ignored).
std::vector<double> opticalSeconds(const sim::OpticalStream& o, double delay) {
  std::vector<double> t;
  for (double c : o.clockTime) t.push_back(c + delay);
  return t;
}

}  // namespace

TEST_CASE("scenario: the simulated misalignment is recovered from the simulated alignment recording") {
  for (int variant = 0; variant < 2; ++variant) {
    sim::SessionParams p = shortSession();
    if (variant == 1) {  // ideal sensors, noise-free optics: only the integration is left
      p.thigh = sim::ImuParams::ideal();
      p.shank = sim::ImuParams::ideal();
      p.optical.orientationNoiseDeg = 0.0;
    }
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const sim::Session s = sim::simulate(p, seed);
      const sim::Recording& al = s.alignment;
      for (int body = 0; body < 2; ++body) {
        const sim::ImuStream& g = body == 0 ? al.thigh.gyro : al.shank.gyro;
        const std::vector<Eigen::Matrix3d>& o = body == 0 ? al.reference.thigh : al.reference.shank;
        const Eigen::Matrix3d m = body == 0 ? s.truth.thigh.misalignment : s.truth.shank.misalignment;
        const HeldStates<double> hs = findHeldStates(imuSeconds(g, al.startEpochMs), g.values,
                                                     opticalSeconds(al.reference, p.optical.alignmentDelaySeconds), o);
        CAPTURE(variant);
        CAPTURE(seed);
        CAPTURE(body);
        // Four holds, each averaging window inside the true hold.
        REQUIRE(hs.holds.first.size() == 4);
        REQUIRE(hs.imu.size() == 3);
        for (std::size_t h = 0; h < 4; ++h) {
          CHECK(hs.holds.start[h] >= s.truth.holdStart[h]);
          CHECK(hs.holds.end[h] <= s.truth.holdEnd[h]);
          CHECK(hs.opticalFrames[h] > 0);
        }
        const MisalignmentSearchd ms;
        const MisalignmentResultd c = ms.closedForm(hs.imu, hs.optical), b = ms.bruteForce(hs.imu, hs.optical);
        CHECK(c.warning.empty());
        // Error bound from the states' own error at the true M (see the closed-form test above).
        const double jm = detail::misalignmentCriterion(m, hs.imu, hs.optical);
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c.normalMatrix);
        const double bound = 1.1 * 2.0 * std::sqrt(jm / eig.eigenvalues()(0)) * kDegPerRad;
        const double d = (0.025 + 4.0 * 0.0354) * kRadPerDeg;
        const double gridBound =
            1.1 * (2.0 * std::sqrt(jm) + std::sqrt(eig.eigenvalues()(2)) * d) / std::sqrt(eig.eigenvalues()(0)) *
            kDegPerRad;
        const double errC = distanceDeg(c.rotation, m), errB = distanceDeg(b.rotation, m);
        MESSAGE(std::string(variant == 0 ? "default sim" : "ideal sim") << " seed " << seed << (body == 0 ? " thigh" : " shank")
                << ": |M| " << rotationAngle(m) * kDegPerRad << " deg, closed-form error " << errC
                << " deg (bound " << bound << "), brute-force error " << errB << " deg (bound " << gridBound << ")");
        CHECK(errC <= bound);
        CHECK(errB <= gridBound);
        CHECK(c.residual <= b.residual + 1e-12);
        // Ideal sensors: the holds are exact up to the averaging windows and the optical clock mapping.
        if (variant == 1) CHECK(errC <= 0.01);
      }
    }
  }
}

TEST_CASE("findHeldStates: bad input raises imujoint::Error naming it") {
  const sim::Session s = sim::simulate(shortSession(), 4);
  const sim::Recording& al = s.alignment;
  const std::vector<double> tg = imuSeconds(al.thigh.gyro, al.startEpochMs);
  const std::vector<double> to = opticalSeconds(al.reference, 0.5);
  const Samples3<double>& w = al.thigh.gyro.values;
  const std::vector<Eigen::Matrix3d>& o = al.reference.thigh;
  CHECK_NOTHROW(findHeldStates(tg, w, to, o));
  std::vector<double> shortTime(tg.begin(), tg.end() - 1);
  CHECK_THROWS_WITH_AS(findHeldStates(shortTime, w, to, o), doctest::Contains("expected one time per sample"), Error);
  CHECK_THROWS_WITH_AS(findHeldStates(tg, w, std::vector<double>(to.begin(), to.end() - 1), o),
                       doctest::Contains("expected one time per frame"), Error);
  Samples3<double> nan = w;
  nan(17, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS(findHeldStates(tg, nan, to, o), doctest::Contains("gyro: non-finite value nan at sample 17"),
                       Error);
  std::vector<double> back = tg;
  std::swap(back[5], back[6]);
  CHECK_THROWS_WITH_AS(findHeldStates(back, w, to, o), doctest::Contains("gyroTime: time goes backwards"), Error);
  // Moving from the first sample: no state 0.
  Samples3<double> spinning = w;
  spinning.col(2).array() += 1.0;
  spinning.topRows(50).col(0).array() += 2.0;
  CHECK_THROWS_WITH_AS(findHeldStates(tg, spinning, to, o), doctest::Contains("does not start still"), Error);
  // The optical clock mapped wrongly (20 s late): holds without optical frames.
  std::vector<double> late = to;
  for (double& t : late) t += 20.0;
  CHECK_THROWS_WITH_AS(findHeldStates(tg, w, late, o), doctest::Contains("has no usable optical frame"), Error);
  HeldStateParams p;
  p.expectedStates = 5;
  CHECK_THROWS_WITH_AS(findHeldStates(tg, w, to, o, p), doctest::Contains("found 4 holds, expected"), Error);
  p = {};
  p.minHoldSeconds = 0.5;
  CHECK_THROWS_WITH_AS(findHeldStates(tg, w, to, o, p), doctest::Contains("minHoldSeconds"), Error);
  std::vector<Eigen::Matrix3d> bad = o;
  for (std::size_t f = 0; f < bad.size(); ++f)
    if (to[f] > 3.0 && bad[f].allFinite()) {
      bad[f] *= 1.1;
      break;
    }
  CHECK_THROWS_WITH_AS(findHeldStates(tg, w, to, bad, p = {}), doctest::Contains("not a rotation matrix"), Error);
}

TEST_CASE("scenario: alignment recording → misalignment → compensated trial reference knee angle") {
  sim::SessionParams p = shortSession();
  p.protocol.pedallingMinutes = 0.2;
  p.optical.orientationNoiseDeg = 0.0;  // isolate the misalignment
  const sim::Session s = sim::simulate(p, 5);
  const sim::TruthModel truth(s);
  const sim::Recording& al = s.alignment;
  const MisalignmentSearchd ms;
  const std::vector<double> to = opticalSeconds(al.reference, p.optical.alignmentDelaySeconds);
  auto estimate = [&](const sim::ImuRecording& imu, const std::vector<Eigen::Matrix3d>& optical) {
    const HeldStates<double> hs = findHeldStates(imuSeconds(imu.gyro, al.startEpochMs), imu.gyro.values, to, optical);
    return Eigen::Matrix3d(ms.closedForm(hs.imu, hs.optical).rotation);
  };
  const Eigen::Matrix3d mt = estimate(al.thigh, al.reference.thigh), msh = estimate(al.shank, al.reference.shank);
  const double errT = distanceDeg(mt, s.truth.thigh.misalignment), errS = distanceDeg(msh, s.truth.shank.misalignment);

  const sim::OpticalStream& ref = s.trial.reference;
  double maxTrue = 0, maxEst = 0, sumU = 0, sum15 = 0, sumEst = 0;
  int frames = 0;
  auto knee = [](const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
    return 180.0 - rotationAngle(Eigen::Matrix3d(a.transpose() * b)) * kDegPerRad;
  };
  for (std::size_t f = 0; f < ref.time.size(); ++f) {
    if (!ref.thigh[f].allFinite() || !ref.shank[f].allFinite()) continue;
    const double k = truth.kneeImuDeg(ref.time[f]);  // the angle between the IMU frames
    const Eigen::Matrix3d &ot = ref.thigh[f], &os = ref.shank[f];
    const double eTrue = std::abs(knee(compensateOptical(ot, s.truth.thigh.misalignment),
                                       compensateOptical(os, s.truth.shank.misalignment)) - k);
    const double eEst = std::abs(knee(compensateOptical(ot, mt), compensateOptical(os, msh)) - k);
    const double e15 = std::abs(knee(compensateOptical(ot, mt, Compensation::PaperEq15),
                                     compensateOptical(os, msh, Compensation::PaperEq15)) - k);
    maxTrue = std::max(maxTrue, eTrue);
    maxEst = std::max(maxEst, eEst);
    sumU += std::abs(knee(ot, os) - k);
    sum15 += e15;
    sumEst += eEst;
    ++frames;
  }
  REQUIRE(frames > 1000);
  MESSAGE("trial reference knee-angle error, mean over " << frames << " frames: uncorrected " << sumU / frames
                                                         << " deg, eq. 15 (estimated M) " << sum15 / frames
                                                         << " deg, right-multiplied (estimated M) " << sumEst / frames
                                                         << " deg; misalignment estimate errors " << errT << ", "
                                                         << errS << " deg");
  CHECK(maxTrue <= 1e-9);  // the true M removes the error exactly (rounding)
  // With the estimated M the knee angle is off by at most the two estimate errors (triangle inequality on SO(3)).
  CHECK(maxEst <= errT + errS + 1e-9);
}

TEST_CASE_TEMPLATE("findHeldStates in float agrees with double to the float integration's rounding", S, float, double) {
  sim::SessionParams p = shortSession();
  p.thigh = sim::ImuParams::ideal();
  p.optical.orientationNoiseDeg = 0.0;
  const sim::Session s = sim::simulate(p, 6);
  const sim::Recording& al = s.alignment;
  const std::vector<double> tg = imuSeconds(al.thigh.gyro, al.startEpochMs);
  const std::vector<double> to = opticalSeconds(al.reference, p.optical.alignmentDelaySeconds);
  std::vector<Mat3<S>> optical;
  for (const auto& o : al.reference.thigh) optical.push_back(o.cast<S>());
  const Samples3<S> gyro = al.thigh.gyro.values.cast<S>();
  const HeldStates<S> hs = findHeldStates(tg, gyro, to, optical);
  const HeldStates<double> hd = findHeldStates(tg, al.thigh.gyro.values, to, al.reference.thigh);
  REQUIRE(hs.imu.size() == hd.imu.size());
  // One normalised quaternion product per sample: rounding grows at most by ~2·eps per step (worst case,
  // linear in the number of samples); averaging and projection add a few eps.
  const double bound = 2.0 * static_cast<double>(tg.size()) * std::numeric_limits<S>::epsilon() + 1e-12;
  for (std::size_t k = 0; k < hs.imu.size(); ++k) {
    CHECK(distanceDeg(Mat3<double>(hs.imu[k].template cast<double>()), hd.imu[k]) * kRadPerDeg <= bound);
    CHECK(distanceDeg(Mat3<double>(hs.optical[k].template cast<double>()), hd.optical[k]) * kRadPerDeg <= bound);
  }
  // And the misalignment from them, in S.
  const MisalignmentResult<S> r = MisalignmentSearch<S>().closedForm(hs.imu, hs.optical);
  CHECK(distanceDeg(Mat3<double>(r.rotation.template cast<double>()), s.truth.thigh.misalignment) <= 0.01);
}

TEST_CASE("findHeldStates with stillWindows: the gyro inside a hold's window does not move its state; the optical spread is the frames' noise") {
  sim::SessionParams p = shortSession();
  const sim::Session s = sim::simulate(p, 4);
  const sim::Recording& al = s.alignment;
  const std::vector<double> tg = imuSeconds(al.thigh.gyro, al.startEpochMs);
  const std::vector<double> to = opticalSeconds(al.reference, p.optical.alignmentDelaySeconds);
  HeldStateParams still;
  still.stillWindows = true;
  const HeldStates<double> base = findHeldStates(tg, al.thigh.gyro.values, to, al.reference.thigh, still);
  // Replace the gyro inside every averaging window by other noise of the same size around the same mean:
  // the windows and the holds' offsets stay, the held states must not move at all. (A sample is the mean
  // rate over the interval ending at it, so the window's first sample, whose interval starts before the
  // window, is kept.)
  Samples3<double> other = al.thigh.gyro.values;
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0.0, p.thigh.gyro.noise * kRadPerDeg);
  for (std::size_t h = 0; h < base.holds.first.size(); ++h) {
    std::size_t count = 0;
    const Eigen::Vector3d mean = detail::holdGyroMean(tg, al.thigh.gyro.values, base.holds, h, count);
    std::vector<Eigen::Index> rows;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t k = 1; k < tg.size(); ++k)
      if (tg[k - 1] >= base.holds.start[h] && tg[k] <= base.holds.end[h]) {
        const auto r = static_cast<Eigen::Index>(k);
        other.row(r) << noise(rng), noise(rng), noise(rng);
        sum += other.row(r).transpose();
        rows.push_back(r);
      }
    // keep the window's mean (the hold's offset): the kept first sample and the new ones sum to count·mean
    const Eigen::Vector3d kept = mean * double(count) - sum;
    Eigen::Vector3d first = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < tg.size(); ++k)
      if (tg[k] >= base.holds.start[h] && tg[k] <= base.holds.end[h]) {
        first = al.thigh.gyro.values.row(static_cast<Eigen::Index>(k)).transpose();
        break;
      }
    REQUIRE(rows.size() + 1 == count);
    const Eigen::Vector3d shift = (kept - first) / double(rows.size());
    for (const Eigen::Index r : rows) other.row(r) += shift.transpose();
    CHECK(rows.size() > 300);
  }
  const HeldStates<double> moved = findHeldStates(tg, other, to, al.reference.thigh, still);
  REQUIRE(moved.imu.size() == base.imu.size());
  for (std::size_t k = 0; k < base.imu.size(); ++k) CHECK(distanceDeg(moved.imu[k], base.imu[k]) <= 1e-9);
  // Integrating through the windows (stillWindows = false, the default) does see the new noise.
  const HeldStateParams integrate;
  const HeldStates<double> a = findHeldStates(tg, al.thigh.gyro.values, to, al.reference.thigh, integrate);
  const HeldStates<double> b = findHeldStates(tg, other, to, al.reference.thigh, integrate);
  double largest = 0.0;
  for (std::size_t k = 0; k < a.imu.size(); ++k) largest = std::max(largest, distanceDeg(a.imu[k], b.imu[k]));
  CHECK(largest > 1e-4);
  // The optical spread: the simulator's per-axis frame noise (0.1° SD), estimated from ~400 frames per hold.
  REQUIRE(base.opticalSpread.size() == base.holds.first.size());
  for (std::size_t h = 0; h < base.opticalSpread.size(); ++h) {
    CAPTURE(h);
    CHECK(base.opticalSpread[h] * kDegPerRad == doctest::Approx(p.optical.orientationNoiseDeg).epsilon(0.15));
  }
}

TEST_CASE("findHeldStates: a hold by hand that sways; the optical frames' motion is taken out of its offset") {
  // The simulated alignment recording (still holds), with a sway added to the whole recording: the IMU turns by
  // θ(t) = A·sin(2π f t) about a body axis a (A = 0.3°, f = 0.3 Hz; the hand-held sway is up to 0.5°), so each gyro sample gains the mean rate
  // a·(θ(t_k) − θ(t_k−1))/Δt and each optical frame R_rb·exp(θ·M^T a) (R_rb = R_imu·M). Over a hold's 2-5 s
  // window the sway's mean rate reaches 2A/T, which the gyro's mean reads as offset and the turn to the next
  // hold integrates; the optical frames see the same sway. With the motion taken out, what is left is the
  // optical slope's own noise: σ_o·sqrt(12 / (N·T²)) per hold (σ_o the frames' spread, N frames over T s),
  // integrated over the time between windows; the bound is the still recording's own error plus 3 of those.
  sim::SessionParams p = shortSession();
  const sim::Session s = sim::simulate(p, 6);
  const sim::Recording& al = s.alignment;
  const std::vector<double> tg = imuSeconds(al.thigh.gyro, al.startEpochMs);
  const std::vector<double> to = opticalSeconds(al.reference, p.optical.alignmentDelaySeconds);
  const Eigen::Matrix3d m = s.truth.thigh.misalignment;
  const Eigen::Vector3d a = Eigen::Vector3d(0.6, 0.8, 0.0);
  const double amplitude = 0.3 * kRadPerDeg, f = 0.3;
  auto sway = [&](double t) { return amplitude * std::sin(2.0 * kPi * f * t); };
  Samples3<double> gyro = al.thigh.gyro.values;
  for (std::size_t k = 1; k < tg.size(); ++k)
    gyro.row(static_cast<Eigen::Index>(k)) += (a * (sway(tg[k]) - sway(tg[k - 1])) / (tg[k] - tg[k - 1])).transpose();
  std::vector<Eigen::Matrix3d> optical = al.reference.thigh;
  for (std::size_t k = 0; k < optical.size(); ++k)
    if (optical[k].allFinite()) optical[k] = optical[k] * Eigen::AngleAxisd(sway(to[k]), m.transpose() * a).toRotationMatrix();
  const MisalignmentSearchd ms;
  auto error = [&](const Samples3<double>& w, const std::vector<Eigen::Matrix3d>& o, bool opticalMotion, HeldStates<double>* out) {
    HeldStateParams hp;
    hp.opticalMotion = opticalMotion;
    const HeldStates<double> hs = findHeldStates(tg, w, to, o, hp);
    if (out) *out = hs;
    return distanceDeg(Eigen::Matrix3d(ms.closedForm(hs.imu, hs.optical).rotation), m);
  };
  HeldStates<double> still;
  const double errStill = error(al.thigh.gyro.values, al.reference.thigh, true, &still);
  const double errStillMean = error(al.thigh.gyro.values, al.reference.thigh, false, nullptr);
  const double errSway = error(gyro, optical, true, nullptr), errSwayMean = error(gyro, optical, false, nullptr);
  // the optical slope's noise per hold, times the longest time between two holds' windows
  double slopeNoise = 0.0, gap = 0.0;
  for (std::size_t h = 0; h < still.holds.start.size(); ++h) {
    const double span = still.holds.end[h] - still.holds.start[h];
    slopeNoise = std::max(slopeNoise, double(still.opticalSpread[h]) * std::sqrt(12.0 / (double(still.opticalFrames[h]) * span * span)));
    if (h > 0) gap = std::max(gap, 0.5 * (still.holds.start[h] + still.holds.end[h]) - 0.5 * (still.holds.start[h - 1] + still.holds.end[h - 1]));
  }
  const double bound = errStill + 3.0 * slopeNoise * gap * kDegPerRad;
  MESSAGE("misalignment error: still ", errStill, " deg (", errStillMean, " with the mean), swaying ", errSway,
          " deg with the motion taken out, ", errSwayMean, " deg with the mean; bound ", bound, " deg");
  CHECK(errStill == doctest::Approx(errStillMean).epsilon(1e-9));  // still holds: nothing is taken out
  CHECK(errSway <= bound);
  CHECK(errSwayMean > bound);  // the gyro's mean reads the sway as offset
}

TEST_CASE("closedForm on the steps from hold to hold finds the same M as on the states from state 0, noise-free") {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d m = randomRotation<double>(rng, 0.5, 5.0);
    std::vector<Mat3<double>> a, b;
    makeStates<double>(m, randomStates(rng, 3), a, b);
    const MisalignmentSearchd ms;
    const Eigen::Matrix3d fromFirst = ms.closedForm(a, b).rotation;
    const Eigen::Matrix3d steps = ms.closedForm(detail::consecutiveSteps(a), detail::consecutiveSteps(b)).rotation;
    CHECK(distanceDeg(fromFirst, m) <= 1e-9);
    CHECK(distanceDeg(steps, m) <= 1e-9);
  }
}
