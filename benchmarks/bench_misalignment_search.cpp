// MisalignmentSearch: the paper's full brute-force grid (target <= 0.1 s on 2 cores) and the closed form
// (target <= 5 µs per solve), on three noisy held states like an alignment recording's.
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
