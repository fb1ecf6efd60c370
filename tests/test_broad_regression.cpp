// Regression on real data: a 70 s slice of BROAD trial 16 (undisturbed fast
// translation; Laidig et al., Data 2021, 6(7):72, CC BY 4.0; tests/data/README.md).
// Both modes of ErrorStateKalman run on it; the inclination RMSE (BROAD metric:
// angle between estimated and optical up axis in the body frame, over
// movement == 1 samples with a finite optical quaternion) must stay below a
// bound derived from the measured figure and its run-to-run spread.
//
// Derivation of the bounds (numbers measured when the bound was set; see
// docs/eskf-evaluation.md). "Runs" = the 10 variants below: float and double,
// times the slice started at 0, 2, 4, 6 and 8 s (all inside the initial rest
// phase, which lasts 10.3 s of the slice, so every run starts at rest as a
// user's recording would). For each mode:
//   bound = worst run + (worst run - best run),
// i.e. one more full spread of margin above the worst run seen: a change that
// moves the figure by less than the variation that choices which do not matter
// (precision, start sample) already cause is not a regression; more is.
// Measured (deg):                      best    worst   -> bound
//   imufilter (MATLAB defaults)        18.57   18.72   -> 18.72 + 0.15 = 18.87
//     (float and double agree to 2e-4 deg; the spread is the start offset)
//   robust                             0.496   0.650   -> 0.650 + 0.154 = 0.804
//     (robust_eskf.hpp as of commit 6c45c3b)
#include <imujoint/orientation/error_state_kalman.hpp>
#include <imujoint/io/orient_csv.hpp>

#include <algorithm>
#include <string>

#include "support.hpp"

using namespace imujoint;

namespace {

const std::string kSlice = std::string(IMUJOINT_TEST_DATA_DIR) + "/broad_16_fast_translation_slice.csv";
constexpr double kImufilterBound = 18.87;
constexpr double kRobustBound = 0.804;

struct Trial {
  io::OrientInput in;
  Eigen::MatrixXd truth;  // opt_qw, opt_qx, opt_qy, opt_qz, movement
};

const Trial& trial() {
  static const Trial t{io::readOrientCsv(kSlice),
                       io::readCsvColumns(kSlice, {"opt_qw", "opt_qx", "opt_qy", "opt_qz", "movement"})};
  return t;
}

template <class S>
double inclinationRmse(EskfMode mode, Eigen::Index start) {
  const Trial& t = trial();
  const Eigen::Index n = t.in.gyro.rows() - start;
  ErrorStateKalmanParams<S> p;
  p.mode = mode;
  ErrorStateKalman<S> f(p, S(1.0 / 285.714286));
  const auto out = f.batch(t.in.gyro.bottomRows(n).template cast<S>(), t.in.acc.bottomRows(n).template cast<S>());
  double sum = 0;
  long count = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto row = t.truth.row(start + i);
    if (row(4) != 1.0 || !row.head<4>().allFinite()) continue;
    const Eigen::Vector3d upOpt =
        Eigen::Quaterniond(row(0), row(1), row(2), row(3)).normalized().conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d e = out.up.row(i).transpose().template cast<double>();
    const double a = std::atan2(e.cross(upOpt).norm(), e.dot(upOpt));
    sum += a * a;
    ++count;
  }
  REQUIRE(count > 10000);  // the metric covers most of the slice
  return std::sqrt(sum / double(count)) * kDegPerRad;
}

void checkMode(EskfMode mode, double bound) {
  const double rate = 285.714286;
  double best = 1e9, worst = 0;
  for (int offsetSeconds : {0, 2, 4, 6, 8}) {
    const auto start = static_cast<Eigen::Index>(offsetSeconds * rate);
    for (double r : {inclinationRmse<double>(mode, start), inclinationRmse<float>(mode, start)}) {
      CAPTURE(offsetSeconds);
      CHECK(std::isfinite(r));
      CHECK(r <= bound);
      best = std::min(best, r);
      worst = std::max(worst, r);
    }
  }
  MESSAGE("inclination RMSE over 10 runs: best ", best, " deg, worst ", worst, " deg, bound ", bound);
}

}  // namespace

TEST_CASE("BROAD slice: the data is what the test expects") {
  const Trial& t = trial();
  CHECK(t.in.gyro.rows() == 20000);
  CHECK(t.in.time(0) == doctest::Approx(25.0005));
  CHECK(t.truth(0, 4) == 0.0);  // starts at rest
}

TEST_CASE("BROAD slice: imufilter mode inclination RMSE within its derived bound") {
  checkMode(EskfMode::Imufilter, kImufilterBound);
}

TEST_CASE("BROAD slice: robust mode inclination RMSE within its derived bound") {
  checkMode(EskfMode::Robust, kRobustBound);
}
