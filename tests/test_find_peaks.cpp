// findPeaks / findValleys against scipy.signal.find_peaks (a committed fixture,
// tests/data/find_peaks_scipy.txt), against a brute-force scan of the definition
// on random signals with plateaus and NaN borders, and on analytic signals.
#include <imujoint/cycles/find_peaks.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "imujoint/core/types.hpp"
#include "support.hpp"

using namespace imujoint;

namespace {

// The definition, scanned outwards from every sample: O(N²).
template <class S>
std::vector<Peak<S>> bruteForcePeaks(const Series<S>& x, S threshold) {
  std::vector<Peak<S>> out;
  const Eigen::Index n = x.size();
  for (Eigen::Index i = 1; i + 1 < n; ++i) {
    if (std::isnan(x(i)) || std::isnan(x(i - 1)) || !(x(i) > x(i - 1))) continue;
    Eigen::Index k = i + 1;
    while (k < n && x(k) == x(i)) ++k;
    if (k >= n || std::isnan(x(k)) || !(x(k) < x(i))) continue;
    S leftMin = x(i), rightMin = x(i);
    for (Eigen::Index j = i; j >= 0 && !std::isnan(x(j)) && x(j) <= x(i); --j) leftMin = std::min(leftMin, x(j));
    for (Eigen::Index j = i; j < n && !std::isnan(x(j)) && x(j) <= x(i); ++j) rightMin = std::min(rightMin, x(j));
    const S prominence = x(i) - std::max(leftMin, rightMin);
    if (prominence >= threshold) out.push_back(Peak<S>{i, x(i), prominence});
  }
  return out;
}

template <class S>
void requireSame(const std::vector<Peak<S>>& got, const std::vector<Peak<S>>& expect) {
  REQUIRE(got.size() == expect.size());
  for (std::size_t p = 0; p < got.size(); ++p) {
    REQUIRE(got[p].index == expect[p].index);
    REQUIRE(got[p].value == expect[p].value);
    REQUIRE(got[p].prominence == expect[p].prominence);  // the same two samples subtracted
  }
}

struct ScipyRecord {
  double threshold = 0.0;
  Eigen::VectorXd x;
  std::vector<Eigen::Index> peaks;
  std::vector<double> prominences;
};

std::vector<ScipyRecord> readScipyFixture() {
  std::ifstream in(std::string(IMUJOINT_TEST_DATA_DIR) + "/find_peaks_scipy.txt");
  REQUIRE(in.good());
  std::vector<ScipyRecord> records;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    int id = 0;
    std::size_t count = 0;
    s >> tag >> id;
    if (tag == "signal") {
      records.emplace_back();
      s >> records.back().threshold >> count;
      records.back().x.resize(Eigen::Index(count));
      for (std::size_t i = 0; i < count; ++i) s >> records.back().x(Eigen::Index(i));
    } else if (tag == "peaks") {
      s >> count;
      records.back().peaks.resize(count);
      for (auto& v : records.back().peaks) s >> v;
    } else if (tag == "prominences") {
      s >> count;
      records.back().prominences.resize(count);
      for (auto& v : records.back().prominences) s >> v;
    }
    REQUIRE(!s.fail());
  }
  return records;
}

}  // namespace

TEST_CASE("findPeaks equals scipy.signal.find_peaks(x, prominence=p) on signals without plateaus") {
  const std::vector<ScipyRecord> records = readScipyFixture();
  REQUIRE(records.size() == 48);
  std::size_t total = 0;
  for (const ScipyRecord& r : records) {
    const auto peaks = findPeaks(r.x, r.threshold);
    REQUIRE(peaks.size() == r.peaks.size());
    for (std::size_t p = 0; p < peaks.size(); ++p) {
      CHECK(peaks[p].index == r.peaks[p]);
      CHECK(peaks[p].prominence == r.prominences[p]);  // x[peak] − max(bases), the same doubles
      CHECK(peaks[p].value == r.x(peaks[p].index));
    }
    total += peaks.size();
  }
  CHECK(total > 1000);
}

TEST_CASE_TEMPLATE("findPeaks / findValleys equal the brute-force definition with plateaus and NaN borders", S, float,
                   double) {
  std::mt19937 rng(8);
  std::uniform_int_distribution<int> len(0, 80), level(0, 6), nanChance(0, 14);
  const S nan = std::numeric_limits<S>::quiet_NaN();
  for (int trial = 0; trial < 4000; ++trial) {
    Series<S> x(len(rng));
    for (Eigen::Index i = 0; i < x.size(); ++i) x(i) = nanChance(rng) == 0 ? nan : S(level(rng)) * S(0.5);
    const S threshold = S(trial % 4) * S(0.5);
    requireSame(findPeaks(x, threshold), bruteForcePeaks<S>(x, threshold));
    // Valleys: the peaks of −x, with x's own values.
    std::vector<Peak<S>> expect = bruteForcePeaks<S>(Series<S>(-x), threshold);
    for (auto& p : expect) p.value = -p.value;
    requireSame(findValleys(x, threshold), expect);
  }
}

TEST_CASE_TEMPLATE("plateaus report their first sample; endpoints and NaN neighbours are never peaks", S, float,
                   double) {
  const S nan = std::numeric_limits<S>::quiet_NaN();
  Series<S> x(12);
  x << S(5), S(1), S(3), S(3), S(3), S(0), S(2), nan, S(4), S(1), S(2), S(9);
  const auto peaks = findPeaks(x, S(0));
  // 5 at 0: endpoint. Plateau 3,3,3 at 2..4: first sample 2, bases 1 (left) and 0
  // (right, up to the run end at the NaN): prominence 3 − 1 = 2. 2 at 6 precedes the
  // NaN: an endpoint of its run. 4 at 8 follows the NaN: an endpoint. 9: endpoint.
  REQUIRE(peaks.size() == 1);
  CHECK(peaks[0].index == 2);
  CHECK(peaks[0].value == S(3));
  CHECK(peaks[0].prominence == S(2));
  // A plateau that runs into the end is no peak; one that falls again is.
  Series<S> y(5);
  y << S(0), S(2), S(2), S(2), S(2);
  CHECK(findPeaks(y, S(0)).empty());
  const auto valleys = findValleys(x, S(0));
  // Minima: 1 at 1 (bases: 5 left, 3 right → depth 3 − 1 = 2), 0 at 5 (3 left, 2
  // right → 2), 1 at 9 (4 left up to the NaN, 9 right at the end → 4 − 1 = 3).
  REQUIRE(valleys.size() == 3);
  CHECK(valleys[0].index == 1);
  CHECK(valleys[0].prominence == S(2));
  CHECK(valleys[1].index == 5);
  CHECK(valleys[1].prominence == S(2));
  CHECK(valleys[2].index == 9);
  CHECK(valleys[2].prominence == S(3));
}

TEST_CASE_TEMPLATE("a sampled sinusoid: one peak per period, prominence = the peak-to-peak swing", S, float, double) {
  // 40·sin(2π n/64 + 0.3) + 100: 20 periods; every peak sits at the sample nearest
  // the crest. Its prominence is the crest minus the higher neighbouring trough,
  // except the first: the signal rises from its start (x[0] = 100 + 40·sin 0.3,
  // above the trough), so its left stretch ends at sample 0 with that minimum.
  const Eigen::Index n = 64 * 20;
  Series<S> x(n);
  for (Eigen::Index i = 0; i < n; ++i) x(i) = S(100.0 + 40.0 * std::sin(2.0 * kPi * double(i) / 64.0 + 0.3));
  const auto peaks = findPeaks(x, S(8));
  REQUIRE(peaks.size() == 20);
  CHECK(peaks[0].prominence == peaks[0].value - x(0));
  for (const auto& p : peaks) {
    const double phase = 2.0 * kPi * double(p.index) / 64.0 + 0.3;
    CHECK(std::abs(std::remainder(phase - kPi / 2.0, 2.0 * kPi)) <= kPi / 64.0 + 1e-9);
    if (p.index == peaks[0].index) continue;
    CHECK(double(p.prominence) <= 80.0 + 1e-4);
    CHECK(double(p.prominence) >= 80.0 * std::cos(kPi / 64.0) - 1e-4);  // crest and trough each within half a sample
  }
  CHECK(findPeaks(x, S(81)).empty());
}

TEST_CASE("findPeaks rejects bad input with a named message and NaN-only input has no peaks") {
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(20, 0.0, 1.0);
  CHECK_THROWS_WITH_AS(findPeaks(x, -1.0), doctest::Contains("minProminence = -1"), Error);
  CHECK_THROWS_WITH_AS(findValleys(x, std::nan("")), doctest::Contains("findValleys: minProminence = nan"), Error);
  x(4) = -std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(findPeaks(x, 1.0), doctest::Contains("infinite value -inf at sample 4"), Error);
  CHECK_THROWS_WITH_AS(findPeaks(Eigen::MatrixXd::Zero(3, 3), 1.0), doctest::Contains("expected a vector"), Error);
  CHECK(findPeaks(Eigen::VectorXd::Constant(10, std::nan("")), 0.0).empty());
  CHECK(findPeaks(Eigen::VectorXd(), 0.0).empty());
}
