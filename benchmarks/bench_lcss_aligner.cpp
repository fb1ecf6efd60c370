// LCSS fine alignment (paper-pipeline.md §6) on a 20-minute trial: 124,000
// samples at 100 Hz, ε = 6°, δ = 6. Target: whole signal in <= 10 ms and <= 8 MB.
// Memory is reported as counters: workspace_MB = the banded DP storage the aligner
// holds (two direction bits per band cell + two int32 rows), pairs_MB = the
// returned pairs, peak_rss_MB = the process high-water mark (VmHWM, whole program).
//
//   cmake --build build --target bench_lcss_aligner
//   build/benchmarks/bench_lcss_aligner --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <cmath>
#include <random>
#include <string>

#include <benchmark/benchmark.h>

#include <imujoint/alignment/lcss_aligner.hpp>

#include "process_memory.hpp"

using namespace imujoint;

namespace {

constexpr Eigen::Index kSamples = 124000;

// Knee-angle-like signals (deg): 90 rpm cycles between ~70° and ~140° with 1° noise;
// the reference runs 56 ppm fast (7 samples over the trial) as in the paper.
struct Trial {
  Eigen::VectorXd imu, reference;
  Trial() : imu(kSamples), reference(kSamples) {
    std::mt19937 rng(2023);
    std::normal_distribution<double> noise(0.0, 1.0);
    const double w = 2.0 * 3.14159265358979323846 * 1.5 / 100.0;
    for (Eigen::Index n = 0; n < kSamples; ++n) {
      const double t = double(n), tr = double(n) * (1.0 + 56e-6);
      imu(n) = 105.0 + 35.0 * std::sin(w * t) + 4.0 * std::sin(2.0 * w * t + 0.4) + noise(rng);
      reference(n) = 105.0 + 35.0 * std::sin(w * tr) + 4.0 * std::sin(2.0 * w * tr + 0.4) + noise(rng);
    }
  }
};

class LcssFixture : public benchmark::Fixture {
public:
  void SetUp(const benchmark::State&) override {
    static const Trial t;
    trial = &t;
  }
  const Trial* trial = nullptr;
};

// fresh = true: a new aligner per call (the workspace is allocated and first touched
// every time, as in a one-shot pipeline run); false: one aligner reused.
void run(benchmark::State& state, const Trial& trial, Eigen::Index window, bool fresh = false) {
  LcssAlignerd::Params p;
  p.epsilon = 6.0;
  p.delta = 6;
  p.window = window;
  LcssAlignerd lcss(p);
  std::size_t pairs = 0;
  for (auto _ : state) {
    LcssMatch m = fresh ? LcssAlignerd(p).match(trial.imu, trial.reference) : lcss.match(trial.imu, trial.reference);
    pairs = m.pairs.size();
    benchmark::DoNotOptimize(m.pairs.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kSamples);
  state.counters["ns_per_sample"] =
      benchmark::Counter(double(kSamples), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["pairs"] = double(pairs);
  if (fresh) lcss.match(trial.imu, trial.reference);  // the same workspace, for the counter
  state.counters["workspace_MB"] = double(lcss.workspaceBytes()) / (1024.0 * 1024.0);
  state.counters["pairs_MB"] = double(pairs * 2 * sizeof(Eigen::Index)) / (1024.0 * 1024.0);
  state.counters["peak_rss_MB"] = bench::peakResidentMB();
}

}  // namespace

BENCHMARK_DEFINE_F(LcssFixture, WholeSignal124k)(benchmark::State& state) { run(state, *trial, 0); }
BENCHMARK_DEFINE_F(LcssFixture, WholeSignal124kFresh)(benchmark::State& state) { run(state, *trial, 0, true); }
BENCHMARK_DEFINE_F(LcssFixture, Windows5000_124k)(benchmark::State& state) { run(state, *trial, 5000); }

BENCHMARK_REGISTER_F(LcssFixture, WholeSignal124k)->Unit(benchmark::kMillisecond);
BENCHMARK_REGISTER_F(LcssFixture, WholeSignal124kFresh)->Unit(benchmark::kMillisecond);
BENCHMARK_REGISTER_F(LcssFixture, Windows5000_124k)->Unit(benchmark::kMillisecond);
