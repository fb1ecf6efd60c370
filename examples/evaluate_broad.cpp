// evaluate_broad DIR: runs every orientation method of imujoint on every BROAD
// trial CSV in DIR (columns t_s, gyr_*, acc_*, opt_q*, movement; see
// shared/data/broad/README.md and docs/eskf-evaluation.md) and prints a
// markdown table of the inclination RMSE (deg) per trial and method, with
// VQF's published-here figure beside ours.
//
// Metric (BROAD, imujoint/metrics/inclination.hpp): inclination error = angle between
// the estimated and the optical "up" axis in the body frame; RMSE over samples
// with movement == 1 and a finite optical quaternion.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <imujoint/imujoint.hpp>
#include <imujoint/io/orient_csv.hpp>

namespace {

using namespace imujoint;

double inclinationRmse(const Samples3<double>& up, const Eigen::MatrixXd& truth) { return inclinationRmseDeg(up, truth); }

// VQF (6D, default parameters) on the five shared trials, measured on this
// machine (shared/data/broad/README.md), keyed by the trial number.
const std::map<std::string, double> kVqf = {{"02", 0.43}, {"07", 1.02}, {"11", 0.42}, {"16", 0.54}, {"25", 0.38}};
constexpr double kVqfMean = 0.56;

// Up axis in the body frame for each sample, per method.
Samples3<double> runEskf(EskfMode mode, const io::OrientInput& in, double ts) {
  ErrorStateKalmand::Params p;
  p.mode = mode;
  ErrorStateKalmand f(p, ts);
  return f.batch(in.gyro, in.acc).up;
}

// The paper's use of imufilter (§2.2, §3.4): gyro offset = mean of the
// stationary window, subtracted; noise parameters by the recipe from the
// stationary window and from the motion part ("cycling"). BROAD trials start at
// rest: the stationary window is [0, first movement sample - 1 s), the motion
// part the rows from the first to the last movement sample.
Samples3<double> runImufilterPaper(const io::OrientInput& in, const Eigen::MatrixXd& truth, double ts) {
  Eigen::Index first = 0, last = truth.rows() - 1;
  while (first < truth.rows() && truth(first, 4) != 1.0) ++first;
  while (last > first && truth(last, 4) != 1.0) --last;
  const Eigen::Index still = first - static_cast<Eigen::Index>(1.0 / ts);
  IMUJOINT_CHECK(still >= 2 && last > first + 2, "evaluate_broad: trial without a rest phase before its motion; "
                 "expected BROAD's protocol (rest, then movement == 1)");
  Samples3<double> gyro = in.gyro;
  gyro.rowwise() -= windowMean(gyro, 0, still).transpose();
  const ErrorStateKalmand::Params p = imufilterParamsFromWindows(
      gyro.topRows(still), in.acc.topRows(still), in.acc.middleRows(first, last - first + 1));
  ErrorStateKalmand f(p, ts);
  return f.batch(gyro, in.acc).up;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: evaluate_broad DIR   (DIR holds BROAD trial CSVs)\n");
    return 2;
  }
  try {
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(argv[1]))
      if (e.path().extension() == ".csv") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    IMUJOINT_CHECK(!files.empty(), argv[1], ": no *.csv files; expected BROAD trial CSVs");
    std::printf("| trial | imufilter (MATLAB defaults) | imufilter (paper recipe) | robust | sora (gyro only) "
                "| VQF |\n");
    std::printf("|---|---:|---:|---:|---:|---:|\n");
    double sums[4] = {0, 0, 0, 0};
    double vqfSum = 0;
    int vqfCount = 0;
    for (const auto& file : files) {
      const io::OrientInput in = io::readOrientCsv(file.string());
      const Eigen::MatrixXd truth =
          io::readCsvColumns(file.string(), {"opt_qw", "opt_qx", "opt_qy", "opt_qz", "movement"});
      const double ts = 1.0 / medianSampleRate(in.time, file.string());
      const double r[4] = {inclinationRmse(runEskf(EskfMode::Imufilter, in, ts), truth),
                           inclinationRmse(runImufilterPaper(in, truth, ts), truth),
                           inclinationRmse(runEskf(EskfMode::Robust, in, ts), truth),
                           inclinationRmse(SoraIntegratord(ts).batch(in.gyro, in.acc).up, truth)};
      const std::string stem = file.stem().string();
      const auto v = kVqf.find(stem.substr(0, 2));
      char vqf[32] = "–";
      if (v != kVqf.end()) {
        std::snprintf(vqf, sizeof vqf, "%.2f", v->second);
        vqfSum += v->second;
        ++vqfCount;
      }
      std::printf("| %s | %.2f | %.2f | %.2f | %.2f | %s |\n", stem.c_str(), r[0], r[1], r[2], r[3], vqf);
      for (int k = 0; k < 4; ++k) sums[k] += r[k];
    }
    const double n = double(files.size());
    std::printf("| **mean** | **%.3f** | **%.3f** | **%.3f** | **%.3f** | **%.2f** |\n", sums[0] / n, sums[1] / n,
                sums[2] / n, sums[3] / n,
                vqfCount == 5 && files.size() == 5 ? kVqfMean : (vqfCount ? vqfSum / vqfCount : std::nan("")));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
