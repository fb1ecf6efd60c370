// FFT cross-correlation lag (paper-pipeline.md §6, coarse alignment): the paper's
// first 10,000 samples with every lag, and a whole 20-minute trial (124,000
// samples) with |L| <= 1000, each with a fresh FFT plan per call (the free
// function) and with a reused CrossCorrelator. O(N log N).
//
//   cmake --build build --target bench_cross_correlation
//   build/benchmarks/bench_cross_correlation --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <cmath>
#include <random>

#include <benchmark/benchmark.h>

#include <imujoint/alignment/cross_correlation.hpp>

using namespace imujoint;

namespace {

Eigen::VectorXd kneeLike(Eigen::Index n, Eigen::Index shift, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double w = 2.0 * 3.14159265358979323846 * 1.5 / 100.0;
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = double(i - shift);
    v(i) = 105.0 + 35.0 * std::sin(w * t) + 4.0 * std::sin(0.013 * t) + noise(rng);
  }
  return v;
}

class CrossCorrelationFixture : public benchmark::Fixture {};

// reuse = false: the free function (a fresh FFT plan per call); true: one CrossCorrelator.
void run(benchmark::State& state, Eigen::Index n, Eigen::Index maxLag, bool reuse) {
  const Eigen::VectorXd x = kneeLike(n, 0, 1), y = kneeLike(n, 37, 2);
  Eigen::Index lag = 0;
  CrossCorrelator correlator;
  for (auto _ : state) {
    lag = reuse ? correlator.lag(x, y, maxLag) : crossCorrelationLag(x, y, maxLag);
    benchmark::DoNotOptimize(lag);
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["ns_per_sample"] =
      benchmark::Counter(double(n), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["lag"] = double(lag);
}

}  // namespace

BENCHMARK_DEFINE_F(CrossCorrelationFixture, First10000AllLags)(benchmark::State& state) {
  run(state, 10000, 9999, false);
}
BENCHMARK_DEFINE_F(CrossCorrelationFixture, First10000AllLagsReused)(benchmark::State& state) {
  run(state, 10000, 9999, true);
}
BENCHMARK_DEFINE_F(CrossCorrelationFixture, Trial124kLag1000)(benchmark::State& state) {
  run(state, 124000, 1000, false);
}
BENCHMARK_DEFINE_F(CrossCorrelationFixture, Trial124kLag1000Reused)(benchmark::State& state) {
  run(state, 124000, 1000, true);
}

BENCHMARK_REGISTER_F(CrossCorrelationFixture, First10000AllLags)->Unit(benchmark::kMicrosecond);
BENCHMARK_REGISTER_F(CrossCorrelationFixture, First10000AllLagsReused)->Unit(benchmark::kMicrosecond);
BENCHMARK_REGISTER_F(CrossCorrelationFixture, Trial124kLag1000)->Unit(benchmark::kMicrosecond);
BENCHMARK_REGISTER_F(CrossCorrelationFixture, Trial124kLag1000Reused)->Unit(benchmark::kMicrosecond);
