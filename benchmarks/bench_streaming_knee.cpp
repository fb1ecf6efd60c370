// Per-pair cost of StreamingKneeAngle::update() (issue 10 target: <= 1 us per
// sample pair), float and double. Fixture: 60 s of a simulated 100 Hz pedalling
// session (both IMUs, every sensor error of the simulator's default model), fed
// in a loop. Reported per sample pair (items = pairs).
// streamingTwoHoursMemory: 2 hours of pairs (720,000) through one StreamingKneeAngle,
// with the heap in use (glibc mallinfo2) and the resident set before and after:
// the streaming memory must stay constant.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <malloc.h>

#include <imujoint/pipeline/streaming_knee_angle.hpp>
#include <imujoint/sim.hpp>

#include "process_memory.hpp"

namespace {

using namespace imujoint;

template <class S>
struct Pairs {
  Samples3<S> thighGyro, thighAcc, shankGyro, shankAcc;
  Pairs() {
    sim::SessionParams p;
    p.protocol.pedallingMinutes = 1.0;
    p.protocol.alignment = false;
    p.optical.enabled = false;
    p.clock = sim::ClockParams::fixedGrid(10);
    const sim::Session s = sim::simulate(p, 11);
    thighGyro = s.trial.thigh.gyro.values.cast<S>();
    thighAcc = s.trial.thigh.acc.values.cast<S>();
    shankGyro = s.trial.shank.gyro.values.cast<S>();
    shankAcc = s.trial.shank.acc.values.cast<S>();
  }
};

template <class S>
void perPair(benchmark::State& state) {
  static const Pairs<S> data;
  StreamingKneeAngle<S> knee(S(0.01));
  const Eigen::Index n = data.thighGyro.rows();
  Eigen::Index i = 0;
  for (auto _ : state) {
    const Vec3<S> g1 = data.thighGyro.row(i).transpose(), a1 = data.thighAcc.row(i).transpose();
    const Vec3<S> g2 = data.shankGyro.row(i).transpose(), a2 = data.shankAcc.row(i).transpose();
    benchmark::DoNotOptimize(knee.update(g1, a1, g2, a2));
    if (++i == n) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

void streamingDouble(benchmark::State& s) { perPair<double>(s); }
void streamingFloat(benchmark::State& s) { perPair<float>(s); }

}  // namespace

void streamingTwoHoursMemory(benchmark::State& state) {
  static const Pairs<double> data;
  const Eigen::Index n = data.thighGyro.rows();
  constexpr long kPairs = 2L * 3600L * 100L;  // two hours at 100 Hz
  for (auto _ : state) {
    StreamingKneeAngle<double> knee(0.01);
    const double rssBefore = bench::residentKiB();
    const double heapBefore = double(mallinfo2().uordblks);
    double last = 0;
    for (long k = 0; k < kPairs; ++k) {
      const Eigen::Index i = static_cast<Eigen::Index>(k % n);
      last = knee.update(data.thighGyro.row(i).transpose(), data.thighAcc.row(i).transpose(),
                         data.shankGyro.row(i).transpose(), data.shankAcc.row(i).transpose());
    }
    benchmark::DoNotOptimize(last);
    state.counters["heap_growth_bytes"] = double(mallinfo2().uordblks) - heapBefore;
    state.counters["rss_growth_kB"] = bench::residentKiB() - rssBefore;
    state.counters["finite_at_end"] = std::isfinite(last) ? 1.0 : 0.0;
    state.counters["object_bytes"] = double(sizeof(knee));
  }
  state.SetItemsProcessed(state.iterations() * kPairs);
}

BENCHMARK(streamingDouble);
BENCHMARK(streamingFloat);
BENCHMARK(streamingTwoHoursMemory)->Iterations(1)->Unit(benchmark::kMillisecond);
