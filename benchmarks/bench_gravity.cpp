// Per-sample cost of the gravity step (eq. 4): the SORA matrix form (eq. 7)
// against the SORA quaternion form, float and double, over a pre-generated
// random gyro series. For reference, the same step composed by hand from the
// public SoraRotation (which checks ω and Ts on every call) shows what the
// tracker's check-once design saves.
//
//   cmake --build build --target bench_gravity
//   build/benchmarks/bench_gravity --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// items_per_second = samples per second; ns_per_sample = the per-sample time.
#include <random>

#include <benchmark/benchmark.h>

#include <imujoint/core/rotation.hpp>
#include <imujoint/orientation/gravity_tracker.hpp>
#include <imujoint/orientation/sora_rotation.hpp>

using namespace imujoint;

namespace {

constexpr Eigen::Index kSamples = 100000;

// Random pedalling-like rates (σ = 3 rad/s per axis), 100 Hz.
template <class S>
const Samples3<S>& gyroSeries() {
  static const Samples3<S> series = [] {
    std::mt19937 rng(2023);
    std::normal_distribution<double> d(0.0, 3.0);
    Samples3<S> w(kSamples, 3);
    for (Eigen::Index i = 0; i < kSamples; ++i)
      for (int a = 0; a < 3; ++a) w(i, a) = S(d(rng));
    return w;
  }();
  return series;
}

template <class S>
class GyroSeries : public benchmark::Fixture {
public:
  void SetUp(const benchmark::State&) override { gyro = &gyroSeries<S>(); }
  const Samples3<S>* gyro = nullptr;
};

template <class S>
void finish(benchmark::State& state) {
  state.SetItemsProcessed(state.iterations() * kSamples);
  state.counters["ns_per_sample"] =
      benchmark::Counter(double(kSamples), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

template <class S>
void runTracker(benchmark::State& state, const Samples3<S>& gyro, RotationForm form) {
  GravityTrackerParams<S> params;
  params.form = form;
  params.gyroOffset = Vec3<S>(S(0.01), S(-0.02), S(0.005));
  GravityTracker<S> tracker(params, S(0.01));
  for (auto _ : state) {
    tracker.reset(Vec3<S>(S(0.3), S(-9.7), S(1.2)));
    for (Eigen::Index i = 0; i < kSamples; ++i) tracker.update(gyro.row(i).transpose());
    benchmark::DoNotOptimize(tracker.gravity());
    benchmark::ClobberMemory();
  }
  finish<S>(state);
}

// The same step composed by hand from the public SoraRotation (which checks its
// input on every call), as a user building their own loop would.
template <class S>
void runPublicSoraMatrix(benchmark::State& state, const Samples3<S>& gyro) {
  const Vec3<S> offset(S(0.01), S(-0.02), S(0.005));
  for (auto _ : state) {
    Vec3<S> g(S(0.3), S(-9.7), S(1.2));
    for (Eigen::Index i = 0; i < kSamples; ++i) {
      const Mat3<S> r = SoraRotation<S>(gyro.row(i).transpose() - offset, S(0.01)).matrix();
      g = r.transpose() * g;  // (g_row·R)ᵀ
    }
    benchmark::DoNotOptimize(g);
    benchmark::ClobberMemory();
  }
  finish<S>(state);
}

template <class S>
void runPublicSoraQuaternion(benchmark::State& state, const Samples3<S>& gyro) {
  const Vec3<S> offset(S(0.01), S(-0.02), S(0.005));
  for (auto _ : state) {
    Vec3<S> g(S(0.3), S(-9.7), S(1.2));
    for (Eigen::Index i = 0; i < kSamples; ++i)
      g = SoraRotation<S>(gyro.row(i).transpose() - offset, S(0.01)).quaternion().conjugate() * g;
    benchmark::DoNotOptimize(g);
    benchmark::ClobberMemory();
  }
  finish<S>(state);
}

}  // namespace

BENCHMARK_TEMPLATE_DEFINE_F(GyroSeries, SoraMatrix_double, double)(benchmark::State& st) {
  runTracker<double>(st, *gyro, RotationForm::Matrix);
}
BENCHMARK_TEMPLATE_DEFINE_F(GyroSeries, SoraQuaternion_double, double)(benchmark::State& st) {
  runTracker<double>(st, *gyro, RotationForm::Quaternion);
}
BENCHMARK_TEMPLATE_DEFINE_F(GyroSeries, SoraMatrix_float, float)(benchmark::State& st) {
  runTracker<float>(st, *gyro, RotationForm::Matrix);
}
BENCHMARK_TEMPLATE_DEFINE_F(GyroSeries, SoraQuaternion_float, float)(benchmark::State& st) {
  runTracker<float>(st, *gyro, RotationForm::Quaternion);
}
BENCHMARK_TEMPLATE_DEFINE_F(GyroSeries, PublicSoraMatrix_double, double)(benchmark::State& st) {
  runPublicSoraMatrix<double>(st, *gyro);
}
BENCHMARK_TEMPLATE_DEFINE_F(GyroSeries, PublicSoraQuaternion_double, double)(benchmark::State& st) {
  runPublicSoraQuaternion<double>(st, *gyro);
}
BENCHMARK_TEMPLATE_DEFINE_F(GyroSeries, PublicSoraMatrix_float, float)(benchmark::State& st) {
  runPublicSoraMatrix<float>(st, *gyro);
}
BENCHMARK_TEMPLATE_DEFINE_F(GyroSeries, PublicSoraQuaternion_float, float)(benchmark::State& st) {
  runPublicSoraQuaternion<float>(st, *gyro);
}

BENCHMARK_REGISTER_F(GyroSeries, SoraMatrix_double)->Unit(benchmark::kMillisecond);
BENCHMARK_REGISTER_F(GyroSeries, SoraQuaternion_double)->Unit(benchmark::kMillisecond);
BENCHMARK_REGISTER_F(GyroSeries, SoraMatrix_float)->Unit(benchmark::kMillisecond);
BENCHMARK_REGISTER_F(GyroSeries, SoraQuaternion_float)->Unit(benchmark::kMillisecond);
BENCHMARK_REGISTER_F(GyroSeries, PublicSoraMatrix_double)->Unit(benchmark::kMillisecond);
BENCHMARK_REGISTER_F(GyroSeries, PublicSoraQuaternion_double)->Unit(benchmark::kMillisecond);
BENCHMARK_REGISTER_F(GyroSeries, PublicSoraMatrix_float)->Unit(benchmark::kMillisecond);
BENCHMARK_REGISTER_F(GyroSeries, PublicSoraQuaternion_float)->Unit(benchmark::kMillisecond);
