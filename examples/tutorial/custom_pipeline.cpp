// Tutorial (docs/tutorial.md): a knee-angle pipeline of your own, built from
// imujoint's parts. It simulates a short session on a fixed 100 Hz clock (so no
// resampling is needed), finds the calibration windows, then compares two
// variants of the paper's method 1 — gravity carried by SORA matrices (eq. 7)
// or quaternions — and the robust filter, against the simulator's truth.
//
//   build/examples/tutorial_custom_pipeline [minutes] [seed]
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <imujoint/imujoint.hpp>
#include <imujoint/sim.hpp>

int main(int argc, char** argv) {
  using namespace imujoint;
  const double minutes = argc > 1 ? std::atof(argv[1]) : 2.0;
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  try {
    // 1. Data: two IMUs, every sensor error of the default model, one 10 ms clock.
    sim::SessionParams sp;
    sp.protocol.pedallingMinutes = minutes;
    sp.protocol.alignment = false;
    sp.optical.enabled = false;
    sp.clock = sim::ClockParams::fixedGrid(10);
    const sim::Session s = sim::simulate(sp, seed);
    const Samples3<double>& thighGyro = s.trial.thigh.gyro.values;
    const Samples3<double>& thighAcc = s.trial.thigh.acc.values;
    const Samples3<double>& shankGyro = s.trial.shank.gyro.values;
    const Samples3<double>& shankAcc = s.trial.shank.acc.values;
    const double ts = 0.01;

    // 2. Calibration windows (paper §3.4): motion start, Ns before it, Nc per IMU in the still part.
    const Eigen::Index start = detectMotionStart(thighGyro, shankGyro, StableWindowParams<double>{});
    const Window ns = lastStableWindow(thighGyro, thighAcc, shankGyro, shankAcc, start, StableWindowParams<double>{});
    const Window ncThigh = leastVarianceWindow(thighGyro, std::min<Eigen::Index>(650, ns.end()), 0, ns.end());
    const Window ncShank = leastVarianceWindow(shankGyro, std::min<Eigen::Index>(650, ns.end()), 0, ns.end());
    std::printf("motion starts at sample %ld; Ns = [%ld, %ld); Nc thigh = [%ld, %ld)\n", long(start), long(ns.start),
                long(ns.end()), long(ncThigh.start), long(ncThigh.end()));

    // 3. Method 1 with either rotation form: offset from Nc, g[0] from Ns, eq. 4, detrend, eqs. 1-3.
    const Eigen::Index first = ns.end(), m = thighGyro.rows() - first;
    auto method1 = [&](RotationForm form) {
      GravityTrackerParams<double> tp;
      tp.form = form;
      tp.gyroOffset = windowMean(thighGyro, ncThigh);
      GravityTracker<double> thigh(tp, ts);
      tp.gyroOffset = windowMean(shankGyro, ncShank);
      GravityTracker<double> shank(tp, ts);
      thigh.initialiseFromWindow(thighAcc, ns.start, ns.length);
      shank.initialiseFromWindow(shankAcc, ns.start, ns.length);
      const Samples3<double> g1 = detrend(thigh.track(thighGyro.bottomRows(m)));
      const Samples3<double> g2 = detrend(shank.track(shankGyro.bottomRows(m)));
      return Series<double>(jointAngles(g1, g2) * kDegPerRad);
    };
    const Series<double> matrixForm = method1(RotationForm::Matrix);
    const Series<double> quaternionForm = method1(RotationForm::Quaternion);

    // 4. The robust filter per segment; its up axis goes straight into eqs. 2-3.
    RobustEskfd thighFilter({}, ts), shankFilter({}, ts);
    const Samples3<double> up1 = thighFilter.batch(thighGyro, thighAcc).up.bottomRows(m);
    const Samples3<double> up2 = shankFilter.batch(shankGyro, shankAcc).up.bottomRows(m);
    const Series<double> robust = jointAngles(up1, up2) * kDegPerRad;

    // 5. Against the truth (the knee angle between the IMU frames, on the same samples).
    auto rms = [&](const Series<double>& deg) {
      double sum = 0;
      for (Eigen::Index i = 0; i < m; ++i) {
        const double e = deg(i) - s.truth.series.kneeImuDeg[static_cast<std::size_t>(first + i)];
        sum += e * e;
      }
      return std::sqrt(sum / double(m));
    };
    std::printf("RMS error against the truth over %.1f min: detrend (matrix) %.2f deg, detrend (quaternion) "
                "%.2f deg, robust %.2f deg\n", double(m) * ts / 60.0, rms(matrixForm), rms(quaternionForm),
                rms(robust));
    std::printf("largest difference between the two rotation forms: %.2e deg\n",
                (matrixForm - quaternionForm).cwiseAbs().maxCoeff());
  } catch (const Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
