#include <imujoint/signal/detrend.hpp>

#include <type_traits>

#include "imujoint/core/types.hpp"
#include "support.hpp"

using namespace imujoint;
using test::tol;

namespace {

// Largest |a - b| relative to max(1, |b|) over all entries.
template <class A, class B>
double maxRelativeError(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  const Eigen::MatrixXd ad = a.template cast<double>(), bd = b.template cast<double>();
  return ((ad - bd).array().abs() / bd.array().abs().max(1.0)).maxCoeff();
}

// Least-squares slope over the sample index, two-pass in double.
template <class Derived>
double slope(const Eigen::MatrixBase<Derived>& column) {
  const Eigen::Index n = column.size();
  const double centre = double(n - 1) / 2.0;
  const double mean = column.template cast<double>().mean();
  double sxy = 0.0, sxx = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    sxy += (double(i) - centre) * (double(column(i)) - mean);
    sxx += (double(i) - centre) * (double(i) - centre);
  }
  return sxy / sxx;
}

}  // namespace

// base[n] is even about the centre n̄ = (N-1)/2, so its least-squares slope is
// exactly 0 (Σ(n - n̄)·base[n] pairs n with 2n̄ - n and cancels). The fitted line
// of base + a + b·n is therefore a' + b·n, the detrended signal base + a - a',
// and shifting it to the original first-L mean gives base + a + b·(L-1)/2.
TEST_CASE_TEMPLATE("detrend removes an added line exactly and keeps the start level", S, float, double) {
  const Eigen::Index n = 1000, level = 200;
  const double centre = double(n - 1) / 2.0;
  const double a[3] = {9.5, -3.0, 0.25};
  const double b[3] = {0.004, -0.0123, 1e-5};
  Eigen::MatrixXd base(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double c = double(i) - centre;
    base(i, 0) = std::cos(2.0 * kPi * 3.0 * c / double(n));
    base(i, 1) = 0.5 * c * c / double(n * n) - 0.1;
    base(i, 2) = std::exp(-c * c / 20000.0);
  }
  Samples3<S> signal(n, 3);
  Eigen::MatrixXd expected(n, 3);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      signal(i, k) = S(base(i, k) + a[k] + b[k] * double(i));
      expected(i, k) = base(i, k) + a[k] + b[k] * double(level - 1) / 2.0;
    }
  const Samples3<S> y = detrend(signal);
  static_assert(std::is_same_v<std::decay_t<decltype(y)>, Samples3<S>>);
  CHECK(maxRelativeError(y, expected) <= tol<S>(1e-13, 2e-6));
  // Start level: mean over the first 200 samples unchanged.
  for (int k = 0; k < 3; ++k)
    CHECK(double(y.col(k).head(level).template cast<double>().mean()) ==
          doctest::Approx(double(signal.col(k).head(level).template cast<double>().mean())).epsilon(tol<S>(1e-13, 1e-6)));
}

TEST_CASE_TEMPLATE("detrend of any signal: slope removed, start level kept, linear in the added line", S, float,
                   double) {
  std::mt19937 rng(37);
  std::normal_distribution<double> d(0.0, 1.0);
  const Eigen::Index n = 777;
  Eigen::Matrix<S, Eigen::Dynamic, 2> x(n, 2), line(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    x(i, 0) = S(d(rng) + 0.01 * double(i));
    x(i, 1) = S(std::sin(0.03 * double(i)) + 0.2 * d(rng));
    line(i, 0) = S(2.0 + 0.05 * double(i));
    line(i, 1) = S(-1.0 - 0.002 * double(i));
  }
  for (Eigen::Index level : {Eigen::Index(1), Eigen::Index(50), Eigen::Index(200), n}) {
    CAPTURE(level);
    const auto y = detrend(x, level);
    for (int k = 0; k < 2; ++k) {
      CHECK(std::abs(slope(y.col(k))) <= tol<S>(1e-15, 1e-7));
      CHECK(double(y.col(k).head(level).template cast<double>().mean()) ==
            doctest::Approx(double(x.col(k).head(level).template cast<double>().mean())).epsilon(tol<S>(1e-12, 1e-5)));
    }
    // Adding a + b·n shifts the output by the constant a + b·(L-1)/2.
    const Eigen::Matrix<S, Eigen::Dynamic, 2> withLine = x + line;
    const Eigen::MatrixXd shift = (detrend(withLine, level) - y).template cast<double>();
    const double c0 = 2.0 + 0.05 * double(level - 1) / 2.0, c1 = -1.0 - 0.002 * double(level - 1) / 2.0;
    CHECK((shift.col(0).array() - c0).abs().maxCoeff() <= tol<S>(1e-12, 1e-4));
    CHECK((shift.col(1).array() - c1).abs().maxCoeff() <= tol<S>(1e-12, 1e-4));
  }
}

TEST_CASE_TEMPLATE("detrend: a pure line becomes its start level; two samples work", S, float, double) {
  Series<S> x(5);
  x << 1, 3, 5, 7, 9;  // 1 + 2n
  const Series<S> y = detrend(x, 2);
  // Start level: mean of the first two samples = 2.
  IMUJOINT_CHECK_NEAR(y, Series<S>::Constant(5, S(2)), tol<S>(1e-15, 1e-6));
  Series<S> two(2);
  two << 4, 6;
  IMUJOINT_CHECK_NEAR(detrend(two, 1), Series<S>::Constant(2, S(4)), tol<S>(1e-15, 1e-6));
}

// ---- bad input: one test per case -------------------------------------------

TEST_CASE("detrend rejects fewer than 2 samples") {
  CHECK_THROWS_WITH_AS(detrend(Eigen::VectorXd::Ones(1), 1), doctest::Contains("1 samples, expected at least 2"), Error);
  CHECK_THROWS_WITH_AS(detrend(Samples3<double>(0, 3), 1), doctest::Contains("0 samples, expected at least 2"), Error);
}

TEST_CASE("detrend rejects a level window longer than the data") {
  CHECK_THROWS_WITH_AS(detrend(Eigen::VectorXd::Ones(150)),
                       doctest::Contains("level window of 200 samples does not fit in 150 samples"), Error);
  CHECK_THROWS_WITH_AS(detrend(Eigen::VectorXd::Ones(150), 0), doctest::Contains("level window of 0 samples"), Error);
}

TEST_CASE("detrend rejects an input without columns") {
  CHECK_THROWS_WITH_AS(detrend(Eigen::MatrixXd(10, 0), 5), doctest::Contains("0 columns, expected at least 1"), Error);
}

TEST_CASE("detrend names a non-finite sample") {
  Samples3<double> x = Samples3<double>::Ones(300, 3);
  x(123, 2) = std::nan("");
  CHECK_THROWS_WITH_AS(detrend(x), doctest::Contains("at sample 123, column 2"), Error);
}
