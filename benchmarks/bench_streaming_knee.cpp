// Per-pair cost of StreamingKneeAngle::update() (issue 10 target: <= 1 us per
// sample pair), float and double. Fixture: 60 s of a simulated 100 Hz pedalling
// session (both IMUs, every sensor error of the simulator's default model), fed
// in a loop. Reported per sample pair (items = pairs).
#include <benchmark/benchmark.h>

#include <imujoint/pipeline/streaming_knee_angle.hpp>
#include <imujoint/sim.hpp>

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

BENCHMARK(streamingDouble);
BENCHMARK(streamingFloat);
