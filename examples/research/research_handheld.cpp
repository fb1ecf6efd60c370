// RESEARCH: draft online/offline filters on the hand-held scenario (sim/handheld_scenario.hpp).
// Usage: research_handheld NSEEDS "k=v,..."   (same keys as research_orient for the online params)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <map>
#include <algorithm>
#include <imujoint/orientation/offline_smoother_draft.hpp>
#include <imujoint/sim/handheld_scenario.hpp>
using namespace imujoint;
using P = detail::OnlineDraftParams<double>;
int main(int argc, char** argv) {
  const int seeds = std::atoi(argv[1]);
  for (int a = 2; a < argc; ++a) {
    P p;
    detail::OfflineDraftParams<double> o;
    std::stringstream ss(argv[a]);
    std::string kv;
    std::map<std::string, double*> d = {{"tauAcc", &p.tauAcc}, {"tauAccRest", &p.tauAccRest}, {"tauDrift", &p.tauDrift},
      {"restGyroThreshold", &p.restGyroThreshold}, {"restAccThreshold", &p.restAccThreshold}, {"restMinTime", &p.restMinTime},
      {"tauRest", &p.tauRest}, {"tauTremor", &p.tauTremor}, {"offsetSigma", &p.offsetSigma}, {"offsetWanderTime", &p.offsetWanderTime},
      {"rateRef", &p.rateRef}, {"zeta", &p.zeta}, {"kMax", &p.kMax}, {"tauScale", &p.tauScale}, {"scaleRate", &p.scaleRate}, {"oRateRef", &o.rateRef},
      {"oTau", &o.tauSmooth}};
    std::map<std::string, int*> di = {{"refType", &p.refType}, {"startRest", &p.startRest}, {"biasMode", &p.biasMode}, {"relAbs", &p.relAbs}, {"scaleNorm", &p.scaleNorm}, {"oMode", &o.mode}};
    while (std::getline(ss, kv, ',')) {
      const auto eq = kv.find('=');
      const std::string k = kv.substr(0, eq);
      const double v = std::atof(kv.substr(eq + 1).c_str());
      if (d.count(k)) *d[k] = v; else if (di.count(k)) *di[k] = int(v); else { std::fprintf(stderr, "unknown %s\n", k.c_str()); return 2; }
    }
    std::printf("%s\n", argv[a]);
    for (int s = 1; s <= seeds; ++s) {
      const sim::HandheldRecording r = sim::simulateHandheld(sim::HandheldParams{}, std::uint64_t(s));
      detail::OnlineDraft<double> f(p, r.sampleTime);
      const Eigen::Index n = r.time.size();
      double maxAll = 0, maxAfter5 = 0, maxHoldOn = 0, at10 = 0, maxMove = 0;
      double restFrac = 0; int restCnt = 0;
      double win[6] = {0, 0, 0, 0, 0, 0};  // [0,.25) [.25,1) [1,2) [2,5) [5,10) hold-first-2s
      for (Eigen::Index i = 0; i < n; ++i) {
        f.update(r.gyro.row(i).transpose(), r.acc.row(i).transpose());
        const Vec3<double> u = f.up(), ut = r.up(i);
        const double e = std::atan2(u.cross(ut).norm(), u.dot(ut)) * kDegPerRad;
        maxAll = std::max(maxAll, e);
        const int h = r.hold[std::size_t(i)];
        if (r.time(i) >= 5 && h >= 0) maxAfter5 = std::max(maxAfter5, e);
        if (h < 0) maxMove = std::max(maxMove, e);
        if (h > 0) maxHoldOn = std::max(maxHoldOn, e);
        if (std::abs(r.time(i) - 10) < r.sampleTime / 2) at10 = e;
        if (h >= 0) { restFrac += f.rest(); ++restCnt; }
        const double ti = r.time(i);
        const int wi = ti < 0.25 ? 0 : ti < 1 ? 1 : ti < 2 ? 2 : ti < 5 ? 3 : ti < 10 ? 4 : -1;
        if (wi >= 0) win[wi] = std::max(win[wi], e);
        if (h > 0 && i >= 200 && r.hold[std::size_t(i - 200)] != h) win[5] = std::max(win[5], e);
      }
      Samples3<double> up = detail::offlineDraftUp<double>(r.gyro, r.acc, r.sampleTime, p, o);
      double maxHoldOff = 0, maxOffAll = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        const Vec3<double> u = up.row(i).transpose(), ut = r.up(i);
        const double e = std::atan2(u.cross(ut).norm(), u.dot(ut)) * kDegPerRad;
        maxOffAll = std::max(maxOffAll, e);
        if (r.hold[std::size_t(i)] > 0) maxHoldOff = std::max(maxHoldOff, e);
      }
      const Vec3<double> b = f.gyroBias() * kDegPerRad, bt = r.gyroOffset * kDegPerRad;
      std::printf("  seed %d: online max %.3f, moving max %.3f, rest/holds after 5 s max %.3f, holds max %.3f, at 10 s %.3f | "
                  "offline holds max %.3f all %.3f | rest detected %.0f%% of still | offset err (%.3f %.3f %.3f) deg/s\n",
                  s, maxAll, maxMove, maxAfter5, maxHoldOn, at10, maxHoldOff, maxOffAll, 100.0 * restFrac / restCnt,
                  b.x() - bt.x(), b.y() - bt.y(), b.z() - bt.z());
      std::printf("     windows: [0,.25) %.3f [.25,1) %.3f [1,2) %.3f [2,5) %.3f [5,10) %.3f, hold after its first 2 s %.3f\n", win[0], win[1], win[2], win[3], win[4], win[5]);
    }
  }
}
