// findPeaks / findValleys (paper-pipeline.md §7) on a 20-minute knee angle:
// 124,000 samples at 100 Hz, ~1,860 cycles, 0.5° noise. Target: findPeaks with
// prominence 8° in <= 1 ms (scipy.signal.find_peaks needs 4.3 ms here).
//
//   cmake --build build --target bench_find_peaks
//   build/benchmarks/bench_find_peaks --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <cmath>
#include <random>

#include <benchmark/benchmark.h>

#include <imujoint/core/types.hpp>
#include <imujoint/cycles/find_peaks.hpp>

using namespace imujoint;

namespace {

constexpr Eigen::Index kSamples = 124000;

template <class S>
const Series<S>& kneeAngle() {
  static const Series<S> x = [] {
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.5);
    const double w = 2.0 * 3.14159265358979323846 * 1.5 / 100.0;
    Series<S> v(kSamples);
    for (Eigen::Index n = 0; n < kSamples; ++n) {
      const double t = double(n);
      v(n) = S(105.0 + 35.0 * std::sin(w * t) + 4.0 * std::sin(2.0 * w * t + 0.4) + noise(rng));
    }
    return v;
  }();
  return x;
}

template <class S>
class KneeFixture : public benchmark::Fixture {
public:
  void SetUp(const benchmark::State&) override { x = &kneeAngle<S>(); }
  const Series<S>* x = nullptr;
};

template <class S, bool valleys>
void run(benchmark::State& state, const Series<S>& x) {
  std::size_t found = 0;
  for (auto _ : state) {
    auto peaks = valleys ? findValleys(x, S(9)) : findPeaks(x, S(8));
    found = peaks.size();
    benchmark::DoNotOptimize(peaks.data());
  }
  state.SetItemsProcessed(state.iterations() * kSamples);
  state.counters["ns_per_sample"] =
      benchmark::Counter(double(kSamples), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["peaks"] = double(found);
}

}  // namespace

BENCHMARK_TEMPLATE_DEFINE_F(KneeFixture, FindPeaks124k_double, double)(benchmark::State& state) {
  run<double, false>(state, *this->x);
}
BENCHMARK_TEMPLATE_DEFINE_F(KneeFixture, FindPeaks124k_float, float)(benchmark::State& state) {
  run<float, false>(state, *this->x);
}
BENCHMARK_TEMPLATE_DEFINE_F(KneeFixture, FindValleys124k_double, double)(benchmark::State& state) {
  run<double, true>(state, *this->x);
}

BENCHMARK_REGISTER_F(KneeFixture, FindPeaks124k_double)->Unit(benchmark::kMicrosecond);
BENCHMARK_REGISTER_F(KneeFixture, FindPeaks124k_float)->Unit(benchmark::kMicrosecond);
BENCHMARK_REGISTER_F(KneeFixture, FindValleys124k_double)->Unit(benchmark::kMicrosecond);
