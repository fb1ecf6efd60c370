// Crank angle (eq. 16) and the crank-circle fit: exact on analytic circles,
// within derived noise bounds on noisy ones, and on the simulated pedal marker
// against the simulator's true crank angle.
#include <imujoint/joint/crank_angle.hpp>

#include <cmath>
#include <limits>
#include <random>

#include <imujoint/sim.hpp>

#include "support.hpp"

using namespace imujoint;
using test::tol;

namespace {

// Pedal path x = x0 + r·sin ψ, z = z0 + r·cos ψ (y arbitrary), plus noise per axis.
template <class S>
Samples3<S> circlePath(const Eigen::VectorXd& psi, double x0, double z0, double r, double sigma, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  Samples3<S> p(psi.size(), 3);
  for (Eigen::Index i = 0; i < psi.size(); ++i) {
    p(i, 0) = S(x0 + r * std::sin(psi(i)) + sigma * noise(rng));
    p(i, 1) = S(-0.15 + sigma * noise(rng));
    p(i, 2) = S(z0 + r * std::cos(psi(i)) + sigma * noise(rng));
  }
  return p;
}

double wrapPi(double a) { return std::remainder(a, 2.0 * kPi); }

}  // namespace

TEST_CASE_TEMPLATE("exact circle: the fit returns its centre and radius, ψ its angle", S, float, double) {
  std::mt19937 rng(1);
  for (double arcDeg : {360.0, 120.0, 45.0}) {
    const Eigen::VectorXd psi = Eigen::VectorXd::LinSpaced(400, -0.3, -0.3 + arcDeg * kRadPerDeg);
    const Samples3<S> p = circlePath<S>(psi, 0.35, 0.30, 0.1725, 0.0, rng);
    const CrankCircle<S> c = fitCrankCircle(p);
    // float: coordinates carry a rounding of ~3e-8 m; a 45° arc amplifies it in the centre.
    const double t = tol<S>(1e-10, arcDeg < 100 ? 2e-5 : 2e-6);
    CHECK(std::abs(double(c.centre(0)) - 0.35) <= t);
    CHECK(std::abs(double(c.centre(1)) - 0.30) <= t);
    CHECK(std::abs(double(c.radius) - 0.1725) <= t);
    CHECK(c.frames == 400);
    const Series<S> angle = crankAngle(p);
    for (Eigen::Index i = 0; i < psi.size(); ++i)
      REQUIRE(std::abs(wrapPi(double(angle(i)) - psi(i))) <= t / 0.1725 + tol<S>(1e-14, 2e-6));
  }
}

// Isotropic noise σ per axis, N frames spread over the whole circle: the
// geometric fit's centre has an SD of σ·sqrt(2/N) per coordinate (Σ n nᵀ = N/2·I
// for unit radial n) and the radius σ/√N; the angle error per frame is the
// tangential noise over r, SD σ/r, so its RMS over N frames is σ/r within a few
// times 1/sqrt(2N).
TEST_CASE("noisy circle: centre, radius and angle errors match the noise") {
  std::mt19937 rng(2);
  const Eigen::Index n = 3000;
  const double sigma = 0.0005, r = 0.1725;
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  Eigen::VectorXd psi(n);
  for (Eigen::Index i = 0; i < n; ++i) psi(i) = angle(rng);
  const Samples3<double> p = circlePath<double>(psi, 0.35, 0.30, r, sigma, rng);
  const CrankCircle<double> c = fitCrankCircle(p);
  const double centreSd = sigma * std::sqrt(2.0 / double(n));
  CHECK(std::abs(c.centre(0) - 0.35) <= 5.0 * centreSd);
  CHECK(std::abs(c.centre(1) - 0.30) <= 5.0 * centreSd);
  CHECK(std::abs(c.radius - r) <= 5.0 * sigma / std::sqrt(double(n)));
  CHECK(c.rmsResidual == doctest::Approx(sigma).epsilon(5.0 / std::sqrt(2.0 * double(n))));
  const Eigen::VectorXd got = crankAngle(p);
  double ss = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) ss += std::pow(wrapPi(got(i) - psi(i)), 2);
  const double rms = std::sqrt(ss / double(n));
  CHECK(rms == doctest::Approx(sigma / r).epsilon(5.0 / std::sqrt(2.0 * double(n))));
}

TEST_CASE("occluded (NaN) frames are skipped by the fit and give NaN angles") {
  std::mt19937 rng(3);
  const Eigen::VectorXd psi = Eigen::VectorXd::LinSpaced(500, 0.0, 6.0);
  Samples3<double> p = circlePath<double>(psi, 0.1, -0.2, 0.17, 0.001, rng);
  Samples3<double> gaps = p;
  Samples3<double> kept(0, 3);
  std::vector<Eigen::Index> keptRows;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    if (i % 7 == 3) gaps.row(i).setConstant(std::nan(""));
    else if (i % 11 == 5) gaps(i, 2) = std::nan("");
    else keptRows.push_back(i);
  }
  kept.resize(Eigen::Index(keptRows.size()), 3);
  for (std::size_t k = 0; k < keptRows.size(); ++k) kept.row(Eigen::Index(k)) = p.row(keptRows[k]);
  const CrankCircle<double> a = fitCrankCircle(gaps), b = fitCrankCircle(kept);
  CHECK(a.frames == b.frames);
  CHECK((a.centre - b.centre).norm() <= 1e-12);
  CHECK(std::abs(a.radius - b.radius) <= 1e-12);
  const Eigen::VectorXd angle = crankAngle(gaps, a.centre);
  for (Eigen::Index i = 0; i < p.rows(); ++i)
    CHECK(std::isnan(angle(i)) == (i % 7 == 3 || i % 11 == 5));
}

TEST_CASE_TEMPLATE("figure form 360° − wrap360(ψ)", S, float, double) {
  CHECK(figureCrankAngleDeg(S(0)) == S(360));
  CHECK(double(figureCrankAngleDeg(S(kPi / 2))) == doctest::Approx(270.0).epsilon(1e-6));
  CHECK(double(figureCrankAngleDeg(S(-kPi / 2))) == doctest::Approx(90.0).epsilon(1e-6));
  CHECK(double(figureCrankAngleDeg(S(2.5 * kPi))) == doctest::Approx(270.0).epsilon(1e-6));
  CHECK(double(figureCrankAngleDeg(S(kPi))) == doctest::Approx(180.0).epsilon(1e-6));
  CHECK(std::isnan(figureCrankAngleDeg(std::numeric_limits<S>::quiet_NaN())));
  Series<S> psi(3);
  psi << S(0), S(kPi / 2), S(-kPi / 2);
  const Series<S> f = figureCrankAnglesDeg(psi);
  CHECK(f(0) == S(360));
  CHECK(double(f(2)) == doctest::Approx(90.0).epsilon(1e-6));
  // The range is (0°, 360°]: a tiny negative ψ (whose wrap would round to 360°) gives 360°, not 0°.
  CHECK(figureCrankAngleDeg(S(-1e-30)) == S(360));
}

// The simulated pedal marker is centre + r·(sin ψ, ·, cos ψ) plus 0.5 mm noise
// per axis (simulator.md), ψ = the true crank angle at each frame's true time.
// Angle error per frame: SD σ/r = 0.166°; over ~30,000 frames the largest is
// below 6 SD (a two-sided Gaussian tail of 2e-9 per frame). Centre: 5·σ·sqrt(2/N) at most
// (the frames cover the whole circle, apart from the 5 s at rest).
TEST_CASE("simulated pedal marker: the fitted crank angle follows the true crank angle") {
  sim::SessionParams sp;
  sp.protocol.pedallingMinutes = 5.0;
  const sim::Session s = sim::simulate(sp, 12);
  const sim::TruthModel truth(s);
  const Samples3<double>& pedal = s.trial.reference.pedal;
  const CrankCircle<double> c = fitCrankCircle(pedal);
  const double sigma = sp.optical.pedalNoise, r = sp.leg.crankLength;
  const double centreBound = 5.0 * sigma * std::sqrt(2.0 / double(c.frames));
  CHECK(std::abs(c.centre(0) - sp.leg.crankCentre(0)) <= centreBound);
  CHECK(std::abs(c.centre(1) - sp.leg.crankCentre(2)) <= centreBound);
  CHECK(std::abs(c.radius - r) <= 5.0 * sigma / std::sqrt(double(c.frames)));
  const Eigen::VectorXd psi = crankAngle(pedal, c.centre);
  double worst = 0.0, ss = 0.0;
  Eigen::Index used = 0;
  for (Eigen::Index k = 0; k < pedal.rows(); ++k) {
    if (std::isnan(psi(k))) continue;
    const double trueDeg = truth.crankDeg(s.trial.reference.time[std::size_t(k)]);
    const double err = std::remainder(wrap360(psi(k) * kDegPerRad) - trueDeg, 360.0);
    worst = std::max(worst, std::abs(err));
    ss += err * err;
    ++used;
  }
  REQUIRE(used == c.frames);
  const double sdDeg = sigma / r * kDegPerRad;
  CHECK(worst <= 6.0 * sdDeg + centreBound / r * kDegPerRad);
  CHECK(std::sqrt(ss / double(used)) == doctest::Approx(sdDeg).epsilon(0.1));
}

TEST_CASE("crank angle rejects bad input with a named message") {
  CHECK_THROWS_WITH_AS(fitCrankCircle(Eigen::MatrixXd::Zero(5, 2)), doctest::Contains("2 columns; expected 3"), Error);
  Samples3<double> p(4, 3);
  p << 0, 0, 1, 1, 0, 0, std::nan(""), 0, 0, 0, 0, -1;
  CHECK_NOTHROW(fitCrankCircle(p));
  p(1, 0) = std::nan("");
  CHECK_THROWS_WITH_AS(fitCrankCircle(p), doctest::Contains("2 frames with finite x and z; expected at least 3"),
                       Error);
  Samples3<double> line(5, 3);
  for (int i = 0; i < 5; ++i) line.row(i) << 0.1 * i, 0.0, 0.2 * i;
  CHECK_THROWS_WITH_AS(fitCrankCircle(line), doctest::Contains("collinear"), Error);
  line(2, 1) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(crankAngle(line), doctest::Contains("infinite value at frame 2, column 1"), Error);
  CHECK_THROWS_WITH_AS(crankAngle(p, Eigen::Vector2d(std::nan(""), 0.0)), doctest::Contains("crank centre"), Error);
}
