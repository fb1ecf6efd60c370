// ErrorStateKalman on a simulated pedalling session (sim/session_simulator.hpp):
// the up axis of each mode against the simulator's true IMU orientation.
#include <imujoint/calibration.hpp>
#include <imujoint/orientation/error_state_kalman.hpp>
#include <imujoint/sim/session_simulator.hpp>

#include <string>

#include "support.hpp"

using namespace imujoint;

namespace {

struct UpErrors {
  double filter = 0;       ///< RMSE (deg) of the filter's up axis over the pedalling part
  double accOnly = 0;      ///< RMSE (deg) of acc/|acc| taken as "up" (no gyro at all)
  double accOffsetTilt = 0;  ///< tilt (deg) the drawn accelerometer offset alone causes at rest
};

sim::SessionParams sessionParams(bool ideal) {
  sim::SessionParams p;
  p.protocol.stationarySeconds = 20;
  p.protocol.pedallingMinutes = 1.5;
  p.protocol.alignment = false;
  p.optical.enabled = false;
  // Regular 100 Hz, accelerometer and gyroscope on the same instants: the
  // filter takes simultaneous pairs (a real recording is resampled first).
  p.clock.intervalMinMs = p.clock.intervalMaxMs = 10;
  p.clock.startDelayMaxMs = 0;
  if (ideal) p.thigh = p.shank = sim::ImuParams::ideal();
  return p;
}

UpErrors run(const sim::Session& s, bool shank, EskfMode mode) {
  const sim::ImuRecording& imu = shank ? s.trial.shank : s.trial.thigh;
  const sim::ImuTruth& truth = shank ? s.truth.shank : s.truth.thigh;
  const Eigen::Index n = std::min(imu.acc.values.rows(), imu.gyro.values.rows());
  REQUIRE(n > 1000);
  for (Eigen::Index i = 0; i < n; i += 997) REQUIRE(imu.acc.time[std::size_t(i)] == imu.gyro.time[std::size_t(i)]);
  const double ts = 0.01;
  const auto still = static_cast<Eigen::Index>(0.9 * s.truth.pedallingStart / ts);  // inside the stationary part
  Samples3<double> gyro = imu.gyro.values.topRows(n);
  const Samples3<double> acc = imu.acc.values.topRows(n);
  ErrorStateKalmand::Params p;
  if (mode == EskfMode::Imufilter) {
    // The paper: offset-compensated gyro, noise parameters from the windows (§2.2, §3.4).
    const Eigen::RowVector3d offset = windowMean(gyro, 0, still).transpose();
    gyro.rowwise() -= offset;
    const auto cyclingStart = static_cast<Eigen::Index>(s.truth.rampEnd / ts);
    p = imufilterParamsFromWindows(gyro.topRows(still), acc.topRows(still),
                                   acc.middleRows(cyclingStart, n - cyclingStart));
  } else {
    p.mode = EskfMode::Robust;  // raw gyro: the robust mode estimates the offset itself
  }
  ErrorStateKalmand f(p, ts);
  const auto out = f.batch(gyro, acc);
  UpErrors e;
  long count = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (imu.acc.time[std::size_t(i)] < s.truth.pedallingStart) continue;
    const Eigen::Vector3d upTrue = imu.acc.orientation[std::size_t(i)].conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d upEst = out.up.row(i).transpose();
    const Eigen::Vector3d upAcc = acc.row(i).transpose().normalized();
    const auto angle = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return std::atan2(a.cross(b).norm(), a.dot(b));
    };
    e.filter += std::pow(angle(upEst, upTrue), 2);
    e.accOnly += std::pow(angle(upAcc, upTrue), 2);
    ++count;
  }
  e.filter = std::sqrt(e.filter / count) * kDegPerRad;
  e.accOnly = std::sqrt(e.accOnly / count) * kDegPerRad;
  // A constant accelerometer offset b tilts the measured gravity by up to
  // atan(|b_perp| / 9.81) whatever the filter does: the unavoidable part.
  e.accOffsetTilt = std::atan(truth.accOffset.norm() / 9.81) * kDegPerRad;
  return e;
}

}  // namespace

// The bound: the paper (abstract, §5) reaches a knee-angle RMSE per cycle below
// 3.2 deg with this filter; the knee angle is pi - beta - gamma (eqs. 1-3) of the
// two segments' inclinations, so its error is at most the sum of the two
// segments' errors, leaving 3.2 / 2 = 1.6 deg for each segment's up axis. With
// sensor errors the accelerometer offset drawn by the simulator adds a tilt no
// filter can remove (atan(|b| / g), computed from the truth), so the bound
// becomes 1.6 deg + that tilt. Both are limits from the physics and the paper,
// not from what the code prints. The accelerometer alone ("up" = acc/|acc|) is
// 30-70 deg off during pedalling (linear acceleration of ~9 m/s² at 90 rpm):
// the check that it is large shows the test exercises the fusion, not a still sensor.
TEST_CASE("simulated pedalling: up axis of both modes against the truth") {
  constexpr double kSegmentBudgetDeg = 3.2 / 2;
  for (bool ideal : {true, false}) {
    const sim::Session s = sim::simulate(sessionParams(ideal), 5);
    for (bool shank : {false, true}) {
      for (EskfMode mode : {EskfMode::Imufilter, EskfMode::Robust}) {
        const UpErrors e = run(s, shank, mode);
        const std::string what = std::string(ideal ? "ideal sensors, " : "sensor errors, ") +
                                 (shank ? "shank, " : "thigh, ") + (mode == EskfMode::Robust ? "robust" : "imufilter");
        CAPTURE(what);
        MESSAGE(what, ": up RMSE ", e.filter, " deg (accelerometer alone ", e.accOnly, ", offset tilt ",
                e.accOffsetTilt, ")");
        CHECK(e.accOnly >= 10.0);
        CHECK(e.filter <= kSegmentBudgetDeg + e.accOffsetTilt);
      }
    }
  }
}
