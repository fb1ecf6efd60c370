// Import: the four MetaBase streams of a 20-minute session synchronised onto the
// 100 Hz grid (in memory), and read from a session directory and synchronised.
#include <filesystem>

#include <benchmark/benchmark.h>

#include <imujoint/io/resample.hpp>
#include <imujoint/sim.hpp>

namespace {

struct ImportFixture : benchmark::Fixture {
  imujoint::io::MetabaseStream streams[4];
  std::filesystem::path dir = std::filesystem::temp_directory_path() / "imujoint_bench_import";

  void SetUp(const benchmark::State&) override {
    if (!streams[0].epochMs.empty()) return;
    imujoint::sim::SessionParams p;
    p.protocol.pedallingMinutes = 20.0;
    p.protocol.alignment = false;
    p.optical.enabled = false;
    const imujoint::sim::Session s = imujoint::sim::simulate(p, 1);
    std::filesystem::remove_all(dir);
    imujoint::sim::writeSession(s, dir);
    const char* files[4] = {"thigh_acc.csv", "thigh_gyro.csv", "shank_acc.csv", "shank_gyro.csv"};
    for (int i = 0; i < 4; ++i) streams[i] = imujoint::io::readMetabaseCsv(dir / files[i]);
  }
};

// Resampling and synchronisation only; items = grid samples (each with four 3-axis rows).
BENCHMARK_DEFINE_F(ImportFixture, Synchronise20Minutes)(benchmark::State& state) {
  std::size_t n = 0;
  for (auto _ : state) {
    const auto r = imujoint::io::synchroniseDevices(streams[0], streams[1], streams[2], streams[3]);
    n = r.size();
    benchmark::DoNotOptimize(r.thighAcc.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
}
BENCHMARK_REGISTER_F(ImportFixture, Synchronise20Minutes)->Unit(benchmark::kMillisecond);

// Reading the four files (≈ 490,000 lines) and synchronising.
BENCHMARK_DEFINE_F(ImportFixture, ReadAndSynchronise20Minutes)(benchmark::State& state) {
  std::size_t n = 0;
  for (auto _ : state) {
    const auto r = imujoint::io::readSynchronisedSession(dir);
    n = r.size();
    benchmark::DoNotOptimize(r.thighAcc.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
}
BENCHMARK_REGISTER_F(ImportFixture, ReadAndSynchronise20Minutes)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
