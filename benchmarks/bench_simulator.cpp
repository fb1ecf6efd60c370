// Session simulator: a 20-minute session with reference (the issue's ≤ 2 s target),
// generated in memory, and written to disk as a session directory.
#include <filesystem>

#include <benchmark/benchmark.h>

#include <imujoint/sim.hpp>

namespace {

imujoint::sim::SessionParams twentyMinutes() {
  imujoint::sim::SessionParams p;
  p.protocol.pedallingMinutes = 20.0;  // plus the stationary minute and the alignment recording
  return p;
}

std::size_t imuSamples(const imujoint::sim::Session& s) {
  return s.trial.thigh.acc.time.size() + s.trial.thigh.gyro.time.size() + s.trial.shank.acc.time.size() +
         s.trial.shank.gyro.time.size();
}

// In memory: all four IMU streams, the optical reference, the alignment recording, truth.
void BM_Simulate20MinuteSession(benchmark::State& state) {
  const auto params = twentyMinutes();
  std::size_t samples = 0;
  for (auto _ : state) {
    const imujoint::sim::Session s = imujoint::sim::simulate(params, 1);
    samples = imuSamples(s);
    benchmark::DoNotOptimize(s.truth.cadenceMeanRpm);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * samples));  // IMU samples per second
}
BENCHMARK(BM_Simulate20MinuteSession)->Unit(benchmark::kMillisecond)->Iterations(3);

// Writing the session directory (12 files, 84 MB) to the temp dir.
void BM_Write20MinuteSession(benchmark::State& state) {
  const imujoint::sim::Session s = imujoint::sim::simulate(twentyMinutes(), 1);
  const auto dir = std::filesystem::temp_directory_path() / "imujoint_bench_simulator";
  for (auto _ : state) {
    imujoint::sim::writeSession(s, dir);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * imuSamples(s)));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Write20MinuteSession)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
