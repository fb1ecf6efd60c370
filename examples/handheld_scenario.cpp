// handheld_scenario [SEEDS]: the online filter (RobustEskf) and the offline smoother on
// simulated hand-held recordings like the paper's MetaMotionR files
// (sim/handheld_scenario.hpp: rest in the hand with tremor 1-5 °/s and sway, gyro offset
// 0.5-1 °/s per axis, three holds of 2-10 s between movements, 100 Hz). Prints per seed the
// largest up-axis error (deg) against the truth in each phase, and the bounds.
// Environment overrides for the ablations in docs/robust-eskf.md: SCALE_TIME, TAU_DRIFT, REST_MIN, TAU_ACC (s),
// REST_RESTART (0 or 1).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <imujoint/metrics/inclination.hpp>
#include <imujoint/orientation/offline_smoother.hpp>
#include <imujoint/orientation/robust_eskf.hpp>
#include <imujoint/sim/handheld_scenario.hpp>

using namespace imujoint;

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 10;
  RobustEskfd::Params params;
  if (const char* v = std::getenv("SCALE_TIME")) params.scaleTime = std::atof(v);
  if (const char* v = std::getenv("TAU_DRIFT")) params.tauDrift = std::atof(v);
  if (const char* v = std::getenv("REST_MIN")) params.restMinTime = std::atof(v);
  if (const char* v = std::getenv("TAU_ACC")) params.tauAcc = std::atof(v);
  if (const char* v = std::getenv("REST_RESTART")) params.restRestart = std::atoi(v) != 0;
  OfflineSmootherd::Params offParams;
  offParams.online = params;
  std::printf("| seed | online, first 0.25 s | online, 0.25 s on | online, rest after 5 s | online, holds | "
              "online, holds after 2 s | offline, holds |\n|---|---:|---:|---:|---:|---:|---:|\n");
  double worst[6] = {0, 0, 0, 0, 0, 0};
  // issue 11's bounds per column (0: none): online <= 1° from 0.25 s on, <= 0.3° at rest from 5 s on,
  // offline <= 0.2° at every hold
  const double bound[6] = {0, 1, 0.3, 0, 0, 0.2};
  int within[6] = {0, 0, 0, 0, 0, 0};
  for (int seed = 1; seed <= seeds; ++seed) {
    const sim::HandheldRecording r = sim::simulateHandheld(sim::HandheldParams{}, std::uint64_t(seed));
    const auto on = RobustEskfd(params, r.sampleTime).batch(r.gyro, r.acc);
    const auto off = OfflineSmootherd(offParams, r.sampleTime).smooth(r.gyro, r.acc);
    double m[6] = {0, 0, 0, 0, 0, 0};
    for (Eigen::Index i = 0; i < r.time.size(); ++i) {
      const Vec3<double> truth = r.up(i);
      const double e = inclinationError<double>(on.up.row(i).transpose(), truth) * kDegPerRad;
      const double eo = inclinationError<double>(off.up.row(i).transpose(), truth) * kDegPerRad;
      const int hold = r.hold[std::size_t(i)];
      const double t = r.time(i);
      m[t < 0.25 ? 0 : 1] = std::max(m[t < 0.25 ? 0 : 1], e);
      if (hold == 0 && t >= 5) m[2] = std::max(m[2], e);
      if (hold > 0) {
        m[3] = std::max(m[3], e);
        m[5] = std::max(m[5], eo);
        const Eigen::Index back = static_cast<Eigen::Index>(2.0 / r.sampleTime);
        if (i >= back && r.hold[std::size_t(i - back)] == hold) m[4] = std::max(m[4], e);
      }
    }
    std::printf("| %d | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |\n", seed, m[0], m[1], m[2], m[3], m[4], m[5]);
    for (int k = 0; k < 6; ++k) {
      worst[k] = std::max(worst[k], m[k]);
      if (m[k] <= bound[k]) ++within[k];
    }
  }
  std::printf("| **worst** | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |\n", worst[0], worst[1], worst[2], worst[3],
              worst[4], worst[5]);
  std::printf("| issue 11 bound | – | 1 | 0.3 | – | – | 0.2 |\n");
  std::printf("| seeds within it | – | %d of %d | %d of %d | – | – | %d of %d |\n", within[1], seeds, within[2], seeds,
              within[5], seeds);
  return 0;
}
