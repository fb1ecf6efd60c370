// RESEARCH harness (phase 1, issue 11): runs draft filter variants over every BROAD trial
// of DIR (loaded once) and prints one row per variant: per-trial RMSE, mean, and the trials
// worse than VQF's figure + 0.02. Usage: research_orient DIR "k=v,k=v" ["k=v" ...]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>
#include <algorithm>

#include <imujoint/io/orient_csv.hpp>
#include <imujoint/orientation/robust_online_draft.hpp>
#include <imujoint/orientation/offline_smoother_draft.hpp>
#include <imujoint/metrics/inclination.hpp>

using namespace imujoint;
using P = detail::OnlineDraftParams<double>;
using OP = detail::OfflineDraftParams<double>;

static const std::map<std::string, std::pair<double, double>> kVqf = {
    {"01", {0.599, 0.371}}, {"02", {0.429, 0.312}}, {"04", {0.787, 0.408}}, {"06", {0.804, 0.752}},
    {"07", {1.023, 0.959}}, {"09", {0.874, 0.840}}, {"11", {0.420, 0.261}}, {"12", {0.254, 0.193}},
    {"15", {0.470, 0.561}}, {"16", {0.539, 0.427}}, {"21", {1.716, 0.952}}, {"25", {0.382, 0.266}},
    {"26", {0.561, 0.515}}, {"28", {1.206, 0.805}}, {"33", {0.599, 0.392}}};

struct Trial {
  std::string id;
  io::OrientInput in;
  Eigen::MatrixXd truth;
  double ts;
};

static bool set(P& p, OP& o, bool& offline, const std::string& k, double v) {
  std::map<std::string, double*> d = {{"tauAcc", &p.tauAcc}, {"tauAccRest", &p.tauAccRest}, {"rateRef", &p.rateRef},
      {"tauDrift", &p.tauDrift}, {"restGyroThreshold", &p.restGyroThreshold}, {"restAccThreshold", &p.restAccThreshold},
      {"restMinTime", &p.restMinTime}, {"tauRest", &p.tauRest}, {"tauTremor", &p.tauTremor},
      {"offsetSigma", &p.offsetSigma}, {"offsetWanderTime", &p.offsetWanderTime}, {"restNoiseFloor", &p.restNoiseFloor},
      {"tauBiasRest", &p.tauBiasRest}, {"levelBeta", &p.levelBeta}, {"corrTime", &p.corrTime}, {"zeta", &p.zeta}, {"kMax", &p.kMax}, {"scaleMinTime", &p.scaleMinTime}, {"scaleLeak", &p.scaleLeak}, {"scaleRate", &p.scaleRate}, {"tauScale", &p.tauScale}, {"scaleClip", &p.scaleClip}, {"levelMax", &p.levelMax}, {"tauYVar", &p.tauYVar}, {"tauLevel", &p.tauLevel}, {"levelRef", &p.levelRef}, {"levelClip", &p.levelClip}, {"oTau", &o.tauSmooth}, {"oTauRest", &o.tauSmoothRest}, {"oRateRef", &o.rateRef},
      {"oIter", &o.iterations}, {"oZeta", &o.zeta2}, {"oTau2", &o.tau2}, {"oDriftTau", &o.tauDriftSmooth}};
  std::map<std::string, int*> di = {{"biasMode", &p.biasMode}, {"keepDrift", &p.keepDrift}, {"refType", &p.refType}, {"startRest", &p.startRest},
      {"relAbs", &p.relAbs}, {"scaleNorm", &p.scaleNorm}, {"scaleSym", &p.scaleSym}, {"oMode", &o.mode}, {"oScale", &o.fitScale}, {"oUseScale", &o.useScale}};
  if (k == "offline") { offline = v != 0; return true; }
  if (d.count(k)) { *d[k] = v; return true; }
  if (di.count(k)) { *di[k] = int(v); return true; }
  return false;
}

double runOnline(const Trial& t, const P& p) {
  detail::OnlineDraft<double> f(p, t.ts);
  const Eigen::Index n = t.in.gyro.rows();
  Samples3<double> up(n, 3);
  const char* diag = std::getenv("DIAG");
  const bool dg = diag && t.id == diag;
  bool prevRest = false;
  for (Eigen::Index i = 0; i < n; ++i) {
    f.update(t.in.gyro.row(i).transpose(), t.in.acc.row(i).transpose());
    up.row(i) = f.up().transpose();
    if (dg && (f.rest() != prevRest || i % 2000 == 0)) {
      const Eigen::Vector3d b = f.gyroBias() * kDegPerRad;
      std::fprintf(stderr, "t=%8.2f rest=%d mov=%g E=%.4f bias=(%.3f %.3f %.3f) var=%.2e gvar=%.2e\n", t.in.time(i), f.rest(), f.state().E.norm(),
                   t.truth(i, 4), b.x(), b.y(), b.z(), std::sqrt(f.state().biasVariance) * kDegPerRad,
                   std::sqrt(f.state().gyroVar) * kDegPerRad);
    }
    prevRest = f.rest();
  }
  const char* ed = std::getenv("ERRDUMP");
  if (ed && t.id == ed) {
    const Eigen::Index bin = Eigen::Index(2.0 / t.ts);
    for (Eigen::Index b0 = 0; b0 + bin <= n; b0 += bin) {
      Samples3<double> u = up.middleRows(b0, bin);
      Eigen::MatrixXd tr = t.truth.middleRows(b0, bin);
      double w = 0, la = 0;
      for (Eigen::Index i = b0; i < b0 + bin; ++i) {
        w += t.in.gyro.row(i).norm();
        la += std::pow(t.in.acc.row(i).norm() - 9.81, 2);
      }
      std::fprintf(stderr, "t=%6.1f err=%.3f |w|=%6.1f deg/s lin=%.2f mov=%g\n", t.in.time(b0), inclinationRmseDeg(u, tr),
                   w / bin * kDegPerRad, std::sqrt(la / bin), t.truth(b0, 4));
    }
  }
  return inclinationRmseDeg(up, t.truth);
}

double runOffline(const Trial& t, const P& p, const OP& o) {
  Samples3<double> up = detail::offlineDraftUp<double>(t.in.gyro, t.in.acc, t.ts, p, o);
  return inclinationRmseDeg(up, t.truth);
}

int main(int argc, char** argv) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(argv[1]))
    if (e.path().extension() == ".csv") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<Trial> trials;
  for (const auto& f : files) {
    Trial t;
    t.id = f.stem().string().substr(0, 2);
    t.in = io::readOrientCsv(f.string());
    t.truth = io::readCsvColumns(f.string(), {"opt_qw", "opt_qx", "opt_qy", "opt_qz", "movement"});
    const Eigen::Index n = t.in.time.size();
    t.ts = (t.in.time(n - 1) - t.in.time(0)) / double(n - 1);
    trials.push_back(std::move(t));
  }
  std::printf("%-40s", "variant");
  for (auto& t : trials) std::printf(" %6s", t.id.c_str());
  std::printf("   mean  nworse maxexcess\n");
  const bool loco = std::getenv("LOCO") != nullptr;
  std::vector<std::vector<double>> res;
  for (int a = 2; a < argc; ++a) {
    res.emplace_back();
    P p;
    OP o;
    bool offline = false;
    std::stringstream ss(argv[a]);
    std::string kv;
    while (std::getline(ss, kv, ',')) {
      if (kv.empty()) continue;
      const auto eq = kv.find('=');
      if (!set(p, o, offline, kv.substr(0, eq), std::atof(kv.substr(eq + 1).c_str()))) {
        std::fprintf(stderr, "unknown %s\n", kv.c_str());
        return 2;
      }
    }
    double sum = 0, maxEx = -1e9;
    int worse = 0;
    std::printf("%-40s", argv[a]);
    for (auto& t : trials) {
      const double r = offline ? runOffline(t, p, o) : runOnline(t, p);
      const double v = offline ? kVqf.at(t.id).second : kVqf.at(t.id).first;
      res.back().push_back(r);
      sum += r;
      maxEx = std::max(maxEx, r - v);
      if (r > v + 0.02) ++worse;
      std::printf(" %6.3f", r);
    }
    std::printf(" %6.4f %4d %8.3f\n", sum / trials.size(), worse, maxEx);
    std::fflush(stdout);
  }
  if (loco) {
    auto cat = [](const std::string& id) {
      static const std::map<std::string, int> c = {{"01", 0}, {"02", 0}, {"04", 0}, {"06", 1}, {"07", 1}, {"09", 1},
                                                    {"11", 2}, {"12", 2}, {"15", 3}, {"16", 3}, {"21", 4},
                                                    {"25", 5}, {"26", 5}, {"28", 5}, {"33", 5}};
      return c.at(id);
    };
    const char* names[] = {"slow rotation", "fast rotation", "slow translation", "fast translation", "combined", "disturbed"};
    std::vector<double> held(trials.size());
    for (int c = 0; c < 6; ++c) {
      std::size_t best = 0;
      double bestMean = 1e9;
      for (std::size_t v = 0; v < res.size(); ++v) {
        double s2 = 0;
        int m = 0;
        for (std::size_t t = 0; t < trials.size(); ++t)
          if (cat(trials[t].id) != c) { s2 += res[v][t]; ++m; }
        if (s2 / m < bestMean) { bestMean = s2 / m; best = v; }
      }
      std::printf("held out %-17s -> chosen %s:", names[c], argv[2 + best]);
      for (std::size_t t = 0; t < trials.size(); ++t)
        if (cat(trials[t].id) == c) { held[t] = res[best][t]; std::printf(" %s=%.3f", trials[t].id.c_str(), held[t]); }
      std::printf("\n");
    }
    double hs = 0;
    for (double h : held) hs += h;
    std::printf("held-out mean %.4f\n", hs / held.size());
  }
}
