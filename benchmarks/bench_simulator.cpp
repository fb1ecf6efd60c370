// Session simulator: a 20-minute session with reference (the issue's ≤ 2 s target),
// generated in memory, and written to disk as a session directory; and the session
// streamed to disk (writeSimulatedSession, what `imujoint simulate` runs) for 20 and
// 120 minutes, with the resident peak of that run alone (VmHWM reset before it):
// constant memory means the peak does not grow with the minutes.
//
//   build/benchmarks/bench_simulator
//   build/benchmarks/bench_simulator --benchmark_filter=Stream   (the streamed runs alone: peak_rss_MB is theirs)
#include <filesystem>

#include <benchmark/benchmark.h>

#include <imujoint/sim.hpp>

#include "process_memory.hpp"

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
  std::filesystem::remove_all(dir);
  for (auto _ : state) {
    imujoint::sim::writeSession(s, dir, imujoint::sim::OnExisting::Replace);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * imuSamples(s)));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Write20MinuteSession)->Unit(benchmark::kMillisecond)->Iterations(3);

// Simulate and write sample by sample, as `imujoint simulate --minutes M` does (M = the argument).
void BM_StreamSessionToDisk(benchmark::State& state) {
  imujoint::sim::SessionParams params;
  params.protocol.pedallingMinutes = static_cast<double>(state.range(0));
  const auto dir = std::filesystem::temp_directory_path() / "imujoint_bench_simulator_stream";
  std::filesystem::remove_all(dir);
  std::size_t samples = 0;
  const double residentBefore = imujoint::bench::residentKiB() / 1024.0;
  const bool reset = imujoint::bench::resetPeakResident();
  for (auto _ : state) {
    const imujoint::sim::SessionSummary s =
        imujoint::sim::writeSimulatedSession(params, 1, dir, imujoint::sim::OnExisting::Replace);
    samples = s.trial.thighAcc.samples + s.trial.thighGyro.samples + s.trial.shankAcc.samples + s.trial.shankGyro.samples;
    benchmark::DoNotOptimize(s.truth.cadenceMeanRpm);
  }
  // The peak of this run above what the process held before it (0 if the kernel cannot reset VmHWM),
  // and the process's peak over the run (run alone, --benchmark_filter=Stream, it is the whole need).
  state.counters["peak_rss_growth_MB"] = reset ? imujoint::bench::peakResidentMB() - residentBefore : 0.0;
  state.counters["peak_rss_MB"] = imujoint::bench::peakResidentMB();
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * samples));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_StreamSessionToDisk)->Arg(20)->Arg(120)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
