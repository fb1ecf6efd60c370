#pragma once
/// \file
/// The ground truth of a simulated session, computed once: knee-angle extremes,
/// cycle boundaries and cadence, the truth series on the thigh gyro's samples,
/// and TruthModel, the same truth at any instant.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "imujoint/core/angles.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/sim/crank_motion.hpp"
#include "imujoint/sim/leg_kinematics.hpp"
#include "imujoint/sim/random.hpp"
#include "imujoint/sim/session.hpp"

namespace imujoint::sim {
namespace detail {

/// 180° − the angle between the two IMU frames (segment · mounting): what a
/// perfect IMU method measures. The one place this is computed, for the truth
/// series and for TruthModel.
inline double imuKneeDeg(const LegPose& p, const Mat3<double>& thighMount, const Mat3<double>& shankMount) {
  return 180.0 - rotationAngle((p.thigh * thighMount).transpose() * (p.shank * shankMount)) * kDegPerRad;
}

/// Knee-angle extremes, the crank angle of the knee-angle peak, the cycle
/// boundaries and the mean cadence. The model is periodic in ψ, so a dense scan
/// plus golden-section refinement finds the extremes once for all cycles.
inline void cycleTruth(const LegModel& leg, const CrankMotion& crank, const SessionParams& params,
                       SessionTruth& truth) {
  const double duration = params.duration();
  auto knee = [&leg](double psi) { return LegModel::kneeAngle(leg.pose(psi)); };
  const int n = 3600;
  int iMax = 0, iMin = 0;
  std::vector<double> values(n);
  for (int k = 0; k < n; ++k) {
    values[static_cast<std::size_t>(k)] = knee(2.0 * kPi * k / n);
    if (values[static_cast<std::size_t>(k)] > values[static_cast<std::size_t>(iMax)]) iMax = k;
    if (values[static_cast<std::size_t>(k)] < values[static_cast<std::size_t>(iMin)]) iMin = k;
  }
  auto refine = [&](int k, double sign) {
    double lo = 2.0 * kPi * (k - 1) / n, hi = 2.0 * kPi * (k + 1) / n;
    const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
    for (int it = 0; it < 60; ++it) {
      const double a = hi - gr * (hi - lo), b = lo + gr * (hi - lo);
      if (sign * knee(a) > sign * knee(b)) hi = b; else lo = a;
    }
    return 0.5 * (lo + hi);
  };
  const double psiMax = refine(iMax, 1.0), psiMin = refine(iMin, -1.0);
  truth.kneeMaxDeg = knee(psiMax) * kDegPerRad;
  truth.kneeMinDeg = knee(psiMin) * kDegPerRad;
  truth.peakCrankDeg = wrap360(psiMax * kDegPerRad);
  // Cycle boundaries: every time ψ passes the peak angle after pedalling starts.
  const double psi0 = params.cadence.startCrankDeg * kRadPerDeg;
  double target = psiMax + 2.0 * kPi * std::ceil((psi0 - psiMax) / (2.0 * kPi));
  if (target <= psi0) target += 2.0 * kPi;
  for (;; target += 2.0 * kPi) {
    const double t = crank.timeOfAngle(target);
    if (!(t <= duration)) break;
    truth.cycleStarts.push_back(t);
  }
  double sum = 0.0;
  int count = 0;
  for (std::size_t k = 0; k + 1 < truth.cycleStarts.size(); ++k) {
    if (truth.cycleStarts[k] < truth.rampEnd) continue;
    sum += 60.0 / (truth.cycleStarts[k + 1] - truth.cycleStarts[k]);
    ++count;
  }
  truth.cadenceMeanRpm = count > 0 ? sum / count : 0.0;
}

/// The truth at one instant of the trial.
struct TruthSample {
  double kneeDeg, kneeImuDeg, crankDeg, cadenceRpm;
  Quat<double> thigh, shank;  ///< segment orientations, body → lab
};

inline TruthSample truthAt(const LegModel& leg, const CrankMotion& crank, double t, const Mat3<double>& thighMount,
                           const Mat3<double>& shankMount) {
  const CrankMotion::State st = crank.at(t);
  const LegPose p = leg.pose(st.angle);
  return {LegModel::kneeAngle(p) * kDegPerRad, imuKneeDeg(p, thighMount, shankMount), wrap360(st.angle * kDegPerRad),
          st.rate * 60.0 / (2.0 * kPi), Quat<double>(p.thigh), Quat<double>(p.shank)};
}

/// The cycle index at increasing times: −1 before the first knee-angle peak, k from peak k on.
class CycleCounter {
public:
  explicit CycleCounter(const std::vector<double>& cycleStarts) : starts_(cycleStarts) {}
  int at(double t) {
    while (next_ < starts_.size() && starts_[next_] <= t) ++next_;
    return static_cast<int>(next_) - 1;
  }

private:
  const std::vector<double>& starts_;
  std::size_t next_ = 0;
};

/// The truth on one stream's sample times (the thigh gyro's): knee angles,
/// crank angle, cadence, cycle index and segment orientations.
inline TruthSeries truthSeries(const LegModel& leg, const CrankMotion& crank, const ImuStream& g,
                               const Mat3<double>& thighMount, const Mat3<double>& shankMount,
                               const std::vector<double>& cycleStarts) {
  TruthSeries s;
  const std::size_t n = g.time.size();
  s.epochMs = g.epochMs;
  s.time = g.time;
  s.kneeDeg.resize(n);
  s.kneeImuDeg.resize(n);
  s.crankDeg.resize(n);
  s.cadenceRpm.resize(n);
  s.cycle.resize(n);
  s.thigh.resize(n);
  s.shank.resize(n);
  CycleCounter cycles(cycleStarts);
  for (std::size_t k = 0; k < n; ++k) {
    const TruthSample t = truthAt(leg, crank, g.time[k], thighMount, shankMount);
    s.kneeDeg[k] = t.kneeDeg;
    s.kneeImuDeg[k] = t.kneeImuDeg;
    s.crankDeg[k] = t.crankDeg;
    s.cadenceRpm[k] = t.cadenceRpm;
    s.cycle[k] = cycles.at(g.time[k]);
    s.thigh[k] = t.thigh;
    s.shank[k] = t.shank;
  }
  return s;
}

}  // namespace detail

/// The trial's truth as functions of time, rebuilt from a Session's parameters and seed
/// (the same crank motion and leg that simulate() used), so it can be evaluated at any
/// instant — e.g. on a pipeline's resampled grid. t is true time in seconds since the
/// trial start; an IMU epoch e (ms) is at t = (e − trial.startEpochMs) / 1000.
class TruthModel {
public:
  explicit TruthModel(const Session& s)
      : leg_(s.params.leg),
        crank_(makeCrank(s.params, s.seed)),
        thighMount_(s.truth.thigh.mounting),
        shankMount_(s.truth.shank.mounting),
        startEpochMs_(s.trial.startEpochMs) {}

  /// Leg pose (segment frames body → lab, joint and pedal positions) at time t.
  LegPose pose(double t) const { return leg_.pose(crank_.at(t).angle); }
  /// True knee angle (deg): 180° − angle between the segment frames.
  double kneeDeg(double t) const { return LegModel::kneeAngle(pose(t)) * kDegPerRad; }
  /// 180° − angle between the two IMU frames (segment · mounting).
  double kneeImuDeg(double t) const {
    return detail::imuKneeDeg(pose(t), thighMount_, shankMount_);
  }
  /// Crank angle (deg, [0, 360), pedal-marker convention) and unwrapped (rad).
  double crankDeg(double t) const { return wrap360(crank_.at(t).angle * kDegPerRad); }
  double crankAngleUnwrapped(double t) const { return crank_.at(t).angle; }
  /// Instantaneous cadence (rpm).
  double cadenceRpm(double t) const { return crank_.at(t).rate * 60.0 / (2.0 * kPi); }
  /// True time of an IMU epoch (ms) of the trial.
  double timeOfEpoch(std::int64_t epochMs) const { return static_cast<double>(epochMs - startEpochMs_) / 1000.0; }

private:
  static detail::CrankMotion makeCrank(const SessionParams& p, std::uint64_t seed) {
    Random rng(seed, detail::kCadence);
    return detail::CrankMotion(p.cadence, p.protocol.stationarySeconds, p.duration(), rng);
  }
  LegModel leg_;
  detail::CrankMotion crank_;
  Mat3<double> thighMount_, shankMount_;
  std::int64_t startEpochMs_;
};

}  // namespace imujoint::sim
