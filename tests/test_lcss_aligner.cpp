// LcssAligner against a plain full-table LCSS (brute force over the definition),
// on many random small inputs, and the windowed mode against its rule.
#include <imujoint/alignment/lcss_aligner.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "imujoint/core/types.hpp"
#include "support.hpp"

using namespace imujoint;

namespace {

// Full (nx+1)×(ny+1) LCSS length with strict |x_i − y_j| < eps and |i − j| < delta.
template <class S>
Eigen::Index fullTableLcss(const Series<S>& x, const Series<S>& y, S eps, Eigen::Index delta) {
  const Eigen::Index nx = x.size(), ny = y.size();
  std::vector<std::vector<Eigen::Index>> t(static_cast<std::size_t>(nx + 1),
                                           std::vector<Eigen::Index>(static_cast<std::size_t>(ny + 1), 0));
  for (Eigen::Index i = 1; i <= nx; ++i)
    for (Eigen::Index j = 1; j <= ny; ++j) {
      auto& cell = t[std::size_t(i)][std::size_t(j)];
      if (std::abs(x(i - 1) - y(j - 1)) < eps && std::abs(i - j) < delta)
        cell = t[std::size_t(i - 1)][std::size_t(j - 1)] + 1;
      else
        cell = std::max(t[std::size_t(i - 1)][std::size_t(j)], t[std::size_t(i)][std::size_t(j - 1)]);
    }
  return t[std::size_t(nx)][std::size_t(ny)];
}

// Every pair matches (within its window, indices relative to the window start) and
// the pairs strictly increase in both indices.
template <class S>
void checkPairs(const LcssMatch& m, const Series<S>& x, const Series<S>& y, S eps, Eigen::Index delta) {
  std::size_t p = 0;
  for (const LcssWindow& w : m.windows)
    for (Eigen::Index q = 0; q < w.pairs; ++q, ++p) {
      REQUIRE(p < m.pairs.size());
      const auto [i, j] = m.pairs[p];
      REQUIRE(i >= w.xStart);
      REQUIRE(i < w.xStart + w.xLength);
      REQUIRE(j >= w.yStart);
      REQUIRE(j < w.yStart + w.yLength);
      REQUIRE(std::abs(x(i) - y(j)) < eps);
      REQUIRE(std::abs((i - w.xStart) - (j - w.yStart)) < delta);
      if (p > 0) {
        REQUIRE(i > m.pairs[p - 1].first);
        REQUIRE(j > m.pairs[p - 1].second);
      }
    }
  REQUIRE(p == m.pairs.size());
}

template <class S>
Series<S> randomSeries(std::mt19937& rng, Eigen::Index n, int levels) {
  std::uniform_int_distribution<int> d(0, levels);
  Series<S> v(n);
  for (Eigen::Index i = 0; i < n; ++i) v(i) = S(d(rng)) + S(0.25);
  return v;
}

}  // namespace

TEST_CASE_TEMPLATE("whole-signal LCSS equals the full-table LCSS on random inputs", S, float, double) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> len(0, 45), deltaDist(1, 20), levelDist(1, 12);  // δ > 8: two words per row
  std::uniform_real_distribution<double> epsDist(0.3, 3.0);
  for (int trial = 0; trial < 3000; ++trial) {
    const Series<S> x = randomSeries<S>(rng, len(rng), levelDist(rng));
    const Series<S> y = randomSeries<S>(rng, len(rng), levelDist(rng));
    typename LcssAligner<S>::Params p;
    // Half-integer ε never ties the integer differences of the samples (strictness matters elsewhere).
    p.epsilon = S(trial % 2 == 0 ? std::round(epsDist(rng)) + 0.5 : epsDist(rng));
    p.delta = deltaDist(rng);
    p.window = 0;
    LcssAligner<S> lcss(p);
    const LcssMatch m = lcss.match(x, y);
    REQUIRE(Eigen::Index(m.pairs.size()) == fullTableLcss(x, y, p.epsilon, p.delta));
    REQUIRE(m.windows.size() == (x.size() > 0 && y.size() > 0 ? 1u : 0u));
    checkPairs(m, x, y, p.epsilon, p.delta);
  }
}

TEST_CASE_TEMPLATE("both conditions are strict: |x − y| = ε and |i − j| = δ do not match", S, float, double) {
  typename LcssAligner<S>::Params p;
  p.epsilon = S(1);
  p.delta = 2;
  p.window = 0;
  LcssAligner<S> lcss(p);
  Series<S> x(3), y(3);
  x << S(0), S(0), S(0);
  y << S(1), S(-1), S(1);  // |x − y| = ε everywhere
  CHECK(lcss.match(x, y).pairs.empty());
  // x[0] equals y[2] only: |i − j| = 2 = δ, no match; δ = 3 allows it.
  x << S(5), S(0), S(0);
  y << S(9), S(9), S(5);
  CHECK(lcss.match(x, y).pairs.empty());
  p.delta = 3;
  const LcssMatch m = LcssAligner<S>(p).match(x, y);
  REQUIRE(m.pairs.size() == 1);
  CHECK(m.pairs[0] == std::pair<Eigen::Index, Eigen::Index>(0, 2));
}

TEST_CASE_TEMPLATE("windowed LCSS follows its rule: each window restarts after the last matched pair", S, float,
                   double) {
  std::mt19937 rng(29);
  std::uniform_int_distribution<int> len(1, 160), deltaDist(1, 7), windowDist(1, 60), levelDist(2, 10);
  for (int trial = 0; trial < 600; ++trial) {
    const Series<S> x = randomSeries<S>(rng, len(rng), levelDist(rng));
    const Series<S> y = randomSeries<S>(rng, len(rng), levelDist(rng));
    typename LcssAligner<S>::Params p;
    p.epsilon = S(1.5);
    p.delta = deltaDist(rng);
    p.window = windowDist(rng);
    LcssAligner<S> lcss(p);
    const LcssMatch m = lcss.match(x, y);
    checkPairs(m, x, y, p.epsilon, p.delta);
    REQUIRE(!m.windows.empty());
    Eigen::Index a = 0, b = 0;
    std::size_t pairIndex = 0;
    for (const LcssWindow& w : m.windows) {
      REQUIRE(w.xStart == a);
      REQUIRE(w.yStart == b);
      REQUIRE(w.xLength == std::min(p.window, x.size() - a));
      REQUIRE(w.yLength == std::min(p.window, y.size() - b));
      // Each window's count is the full-table LCSS of its two slices.
      const Series<S> xw = x.segment(a, w.xLength), yw = y.segment(b, w.yLength);
      REQUIRE(w.pairs == fullTableLcss(xw, yw, p.epsilon, p.delta));
      pairIndex += std::size_t(w.pairs);
      if (w.pairs == 0) {
        a += w.xLength;
        b += w.yLength;
      } else {
        a = m.pairs[pairIndex - 1].first + 1;
        b = m.pairs[pairIndex - 1].second + 1;
      }
    }
    CHECK((a >= x.size() || b >= y.size()));  // it stops only at an end
  }
}

// y drops one sample of x in every 1001 (a clock ~1000 ppm slower): y[j] = x[i(j)],
// i(j) = j + floor(j / 1000). x has distinct values within any 1009 samples and
// ε = 0.5, so the only possible matches inside a band narrower than 1009 are these
// true correspondences, offset i − j = floor(j / 1000). Whole signal, the band
// |i − j| < 6 holds exactly those with j < 6000. Windows of 3000 re-centre on the
// last match, after which the offset grows by at most 3 < δ: every y is matched.
TEST_CASE("windows follow a clock drift that the whole-signal band cannot") {
  const Eigen::Index nx = 20020, ny = 20000;
  Eigen::VectorXd x(nx), y(ny);
  for (Eigen::Index i = 0; i < nx; ++i) x(i) = double((i * 37) % 1009);
  for (Eigen::Index j = 0; j < ny; ++j) y(j) = x(j + j / 1000);
  LcssAlignerd::Params p;
  p.epsilon = 0.5;
  p.delta = 6;
  p.window = 3000;
  const LcssMatch windowed = LcssAlignerd(p).match(x, y);
  CHECK(windowed.pairs.size() == std::size_t(ny));
  for (const auto& [i, j] : windowed.pairs) REQUIRE(i == j + j / 1000);
  p.window = 0;
  const LcssMatch whole = LcssAlignerd(p).match(x, y);
  CHECK(whole.pairs.size() == 6000u);
}

TEST_CASE("LcssAligner: identical long signals match every sample; workspace is the band") {
  const Eigen::Index n = 124000;
  Eigen::VectorXd x(n);
  for (Eigen::Index i = 0; i < n; ++i) x(i) = 100.0 * std::sin(0.094 * double(i));
  LcssAlignerd::Params p;
  p.window = 0;
  LcssAlignerd lcss(p);
  const LcssMatch m = lcss.match(x, x);
  CHECK(m.pairs.size() == std::size_t(n));
  // Two direction bits for each of the 2δ − 1 = 11 band cells: one 32-bit word per row,
  // plus two int32 rows of lengths.
  CHECK(lcss.workspaceBytes() == std::size_t(n * 4 + 2 * 11 * 4));
  lcss.reset();
  CHECK(lcss.workspaceBytes() == 0);
}

TEST_CASE("keepMatchedX / keepMatchedY select the matched rows of any series") {
  Eigen::VectorXd x(6), y(5);
  x << 0, 10, 20, 30, 40, 50;
  y << 10, 20, 99, 40, 50;
  LcssAlignerd::Params p;
  p.epsilon = 0.5;
  p.delta = 3;
  p.window = 0;
  const LcssMatch m = LcssAlignerd(p).match(x, y);
  // Matches: x[1..2] = y[0..1], x[4..5] = y[3..4] (offset 1 < δ).
  REQUIRE(m.pairs.size() == 4u);
  const Eigen::VectorXd kx = keepMatchedX(x, m), ky = keepMatchedY(y, m);
  CHECK(kx == ky);
  Samples3<double> pedal(5, 3);
  for (Eigen::Index r = 0; r < 5; ++r) pedal.row(r) << double(r), 2.0 * r, 3.0 * r;
  const Samples3<double> kp = keepMatchedY(pedal, m);
  REQUIRE(kp.rows() == 4);
  for (std::size_t k = 0; k < 4; ++k) CHECK(kp(Eigen::Index(k), 2) == 3.0 * double(m.pairs[k].second));
  CHECK_THROWS_WITH_AS(keepMatchedX(x.head(5), m),
                       doctest::Contains("keepMatchedX: series has 5 rows, the match uses row 5"), Error);
}

TEST_CASE("LcssAligner rejects bad parameters and input, naming them") {
  LcssAlignerd::Params p;
  p.epsilon = 0.0;
  CHECK_THROWS_WITH_AS(LcssAlignerd{p}, doctest::Contains("epsilon = 0"), Error);
  p.epsilon = -1.0;
  CHECK_THROWS_WITH_AS(LcssAlignerd{p}, doctest::Contains("epsilon = -1"), Error);
  p.epsilon = std::nan("");
  CHECK_THROWS_WITH_AS(LcssAlignerd{p}, doctest::Contains("expected a finite tolerance > 0"), Error);
  p = LcssAlignerd::Params{};
  p.delta = 0;
  CHECK_THROWS_WITH_AS(LcssAlignerd{p}, doctest::Contains("delta = 0"), Error);
  p = LcssAlignerd::Params{};
  p.window = -1;
  CHECK_THROWS_WITH_AS(LcssAlignerd{p}, doctest::Contains("window = -1"), Error);
  LcssAlignerd lcss;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(10), y = Eigen::VectorXd::Zero(12);
  y(7) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(lcss.match(x, y), doctest::Contains("y: non-finite value inf at sample 7"), Error);
  CHECK(lcss.workspaceBytes() == 0);  // nothing ran
  CHECK(lcss.match(Eigen::VectorXd(), y.head(5)).pairs.empty());
}
