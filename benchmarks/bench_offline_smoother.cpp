// Per-sample cost of OfflineSmoother::smooth() (forward and backward RobustEskf passes, fusion,
// strapdown, zero-phase reference), float and double. Fixture: 60 s of synthetic motion at
// 285.7 Hz (BROAD's rate), rotation about a wandering axis with linear acceleration, with a
// rest of 5 s at each end. One iteration = one whole recording; items = samples, so the
// reported items_per_second gives ns/sample = 1e9 / items_per_second.
#include <benchmark/benchmark.h>

#include <cmath>

#include <imujoint/orientation/offline_smoother.hpp>

namespace {

using namespace imujoint;

template <class S>
struct Recording {
  Samples3<S> gyro, acc;
  Recording() {
    const int n = 60 * 285;
    gyro.resize(n, 3);
    acc.resize(n, 3);
    for (int i = 0; i < n; ++i) {
      const double t = i / 285.714;
      const double m = (t > 5 && t < 55) ? 1.0 : 0.0;  // rest at both ends
      gyro.row(i) << S(m * 1.5 * std::sin(1.3 * t) + 0.01), S(m * 0.8 * std::cos(0.7 * t) - 0.01),
          S(m * 2.0 * std::sin(0.4 * t + 1) + 0.005);
      const Eigen::Vector3d up = Eigen::Vector3d(0.3 * std::sin(0.5 * t), 0.2 * std::cos(0.9 * t), 1.0).normalized();
      const Eigen::Vector3d lin(1.5 * std::sin(6 * t), 0.8 * std::cos(5 * t), 0.5 * std::sin(7 * t));
      acc.row(i) = (9.81 * up + m * lin).cast<S>().transpose();
    }
  }
};

template <class S>
void smoothRecording(benchmark::State& state) {
  static const Recording<S> rec;
  const OfflineSmoother<S> smoother(OfflineSmootherParams<S>{}, S(1.0 / 285.714));
  for (auto _ : state) {
    auto out = smoother.smooth(rec.gyro, rec.acc);
    benchmark::DoNotOptimize(out.up.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * rec.gyro.rows());
  // seconds per sample (kIsRate | kInvert), printed with SI prefix: "n" = ns per sample
  state.counters["per_sample"] = benchmark::Counter(double(state.iterations() * rec.gyro.rows()),
                                                    benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void offlineDouble(benchmark::State& s) { smoothRecording<double>(s); }
void offlineFloat(benchmark::State& s) { smoothRecording<float>(s); }

}  // namespace

BENCHMARK(offlineDouble)->Unit(benchmark::kMillisecond);
BENCHMARK(offlineFloat)->Unit(benchmark::kMillisecond);
