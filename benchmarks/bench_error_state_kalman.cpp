// Per-sample cost of ErrorStateKalman::update(), both modes, float and double.
// Fixture: 10 s of synthetic motion at 285.7 Hz (BROAD's rate): rotation about
// a wandering axis with linear acceleration, so every branch of the filters
// runs as on real data. Reported per sample (items = samples).
#include <benchmark/benchmark.h>

#include <cmath>

#include <imujoint/orientation/error_state_kalman.hpp>

namespace {

using namespace imujoint;

template <class S>
struct Motion {
  Samples3<S> gyro, acc;
  Motion() {
    const int n = 2857;
    gyro.resize(n, 3);
    acc.resize(n, 3);
    for (int i = 0; i < n; ++i) {
      const double t = i / 285.714;
      gyro.row(i) << S(1.5 * std::sin(1.3 * t)), S(0.8 * std::cos(0.7 * t)), S(2.0 * std::sin(0.4 * t + 1));
      const Eigen::Vector3d up = Eigen::Vector3d(0.3 * std::sin(0.5 * t), 0.2 * std::cos(0.9 * t), 1.0).normalized();
      const Eigen::Vector3d lin(1.5 * std::sin(6 * t), 0.8 * std::cos(5 * t), 0.5 * std::sin(7 * t));
      acc.row(i) = (9.81 * up + lin).cast<S>().transpose();
    }
  }
};

template <class S>
void perSample(benchmark::State& state, EskfMode mode) {
  static const Motion<S> motion;
  ErrorStateKalmanParams<S> p;
  p.mode = mode;
  ErrorStateKalman<S> f(p, S(1.0 / 285.714));
  const Eigen::Index n = motion.gyro.rows();
  Eigen::Index i = 0;
  for (auto _ : state) {
    const Vec3<S> g = motion.gyro.row(i).transpose(), a = motion.acc.row(i).transpose();
    f.update(g, a);
    benchmark::DoNotOptimize(f);
    benchmark::ClobberMemory();
    if (++i == n) i = 0;
  }
  benchmark::DoNotOptimize(f.orientation());
  state.SetItemsProcessed(state.iterations());
}

void imufilterDouble(benchmark::State& s) { perSample<double>(s, EskfMode::Imufilter); }
void imufilterFloat(benchmark::State& s) { perSample<float>(s, EskfMode::Imufilter); }
void robustDouble(benchmark::State& s) { perSample<double>(s, EskfMode::Robust); }
void robustFloat(benchmark::State& s) { perSample<float>(s, EskfMode::Robust); }

}  // namespace

// One iteration = one sample: the reported time is ns per sample.
BENCHMARK(imufilterDouble);
BENCHMARK(imufilterFloat);
BENCHMARK(robustDouble);
BENCHMARK(robustFloat);
