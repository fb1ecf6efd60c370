// MisalignmentSearch: the paper's full brute-force grid (target <= 0.1 s on 2 cores) and the closed form
// (target <= 5 µs per solve), on three noisy held states like an alignment recording's.
#include <limits>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "imujoint/alignment/misalignment_search.hpp"

namespace {

using namespace imujoint;

template <class S>
struct States {
  std::vector<Mat3<S>> a, b;
  States() {
    std::mt19937 rng(42);
    std::normal_distribution<double> n(0.0, 1.0);
    auto rotation = [&](double angleDeg) {
      const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
      return Eigen::Matrix3d(expMatrix(Eigen::Vector3d(angleDeg * kRadPerDeg * axis)));
    };
    const Eigen::Matrix3d m = rotation(3.0);
    for (double angle : {50.0, 70.0, 90.0}) {
      const Eigen::Matrix3d bs = rotation(angle);
      a.push_back(Eigen::Matrix3d(m * bs * m.transpose() * rotation(0.3)).template cast<S>());
      b.push_back(bs.template cast<S>());
    }
  }
};

template <class S>
void BM_BruteForceFullGrid(benchmark::State& state) {
  const States<S> st;
  MisalignmentSearchParams p;
  p.threads = static_cast<unsigned>(state.range(0));  // 0 = all cores
  const MisalignmentSearch<S> ms(p);
  for (auto _ : state) {
    MisalignmentResult<S> r = ms.bruteForce(st.a, st.b);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(ms.gridSize()));
  state.counters["candidates"] = static_cast<double>(ms.gridSize());
}
BENCHMARK_TEMPLATE(BM_BruteForceFullGrid, double)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_BruteForceFullGrid, float)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

template <class S>
void BM_ClosedForm(benchmark::State& state) {
  const States<S> st;
  const MisalignmentSearch<S> ms;
  for (auto _ : state) {
    MisalignmentResult<S> r = ms.closedForm(st.a, st.b);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations());  // solves
}
BENCHMARK_TEMPLATE(BM_ClosedForm, double)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_ClosedForm, float)->Unit(benchmark::kMicrosecond);

}  // namespace

namespace {

// Baseline for comparison: the plain candidate loop (rebuild R by Rodrigues, eq. 14 written out) on one
// thread, over the x = 0 slice of the grid (1/41 of it); per-candidate time in items_per_second.
void BM_PlainLoopBaseline(benchmark::State& state) {
  const States<double> st;
  double best = 0.0;
  std::int64_t count = 0;
  for (auto _ : state) {
    best = std::numeric_limits<double>::infinity();
    count = 0;
    for (int k = 0; k <= 100; ++k)
      for (int j = 0; j <= 40; ++j)
        for (int l = 0; l <= 40; ++l) {
          if (j == 20 && l == 20) continue;
          const Eigen::Vector3d u = Eigen::Vector3d(0.0, (j - 20) / 20.0, (l - 20) / 20.0).normalized();
          const Eigen::Matrix3d r = expMatrix(Eigen::Vector3d(k * 0.05 * kRadPerDeg * u));
          double crit = 0.0;
          for (std::size_t s = 0; s < st.a.size(); ++s) crit += (st.a[s] - r * st.b[s] * r.transpose()).squaredNorm();
          best = crit < best ? crit : best;
          ++count;
        }
    benchmark::DoNotOptimize(best);
  }
  state.SetItemsProcessed(state.iterations() * count);
}
BENCHMARK(BM_PlainLoopBaseline)->Unit(benchmark::kMillisecond);

}  // namespace

#include <imujoint/sim.hpp>

#include "imujoint/alignment/held_states.hpp"

namespace {

// findHeldStates on a simulated alignment recording (31 s, ~3,100 gyro samples, ~3,050 optical frames);
// per gyro sample in items_per_second.
void BM_FindHeldStates(benchmark::State& state) {
  imujoint::sim::SessionParams p;
  p.protocol.pedallingMinutes = 0.05;
  const imujoint::sim::Session s = imujoint::sim::simulate(p, 1);
  const imujoint::sim::Recording& al = s.alignment;
  std::vector<double> tg, to;
  for (std::int64_t e : al.thigh.gyro.epochMs) tg.push_back(static_cast<double>(e - al.startEpochMs) / 1000.0);
  for (double c : al.reference.clockTime) to.push_back(c + p.optical.alignmentDelaySeconds);
  for (auto _ : state) {
    HeldStates<double> hs = findHeldStates(tg, al.thigh.gyro.values, to, al.reference.thigh);
    benchmark::DoNotOptimize(hs);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(tg.size()));
}
BENCHMARK(BM_FindHeldStates)->Unit(benchmark::kMicrosecond);

}  // namespace
