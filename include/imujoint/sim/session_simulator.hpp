#pragma once
/// \file
/// Pedalling session simulator with ground truth (docs/simulator.md).
///
/// `simulate(params, seed)` returns a Session: the four IMU streams (thigh/shank ×
/// accelerometer/gyroscope, each on its own jittered sample times and start epoch),
/// the optical reference (rigid-body rotations and pedal marker on the optical clock,
/// with drift, start offset, misalignment, noise and occlusion gaps), a separate
/// alignment recording, and the truth (knee angle, crank angle, cycles, segment
/// orientations, every error drawn). Deterministic for a seed on every platform
/// (sim/random.hpp). Units inside: s, m, rad, rad/s, m/s²; MetaBase units (g, deg/s)
/// only appear in the error-model parameters, which are given in the sensor's own units.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "imujoint/core/error.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/sim/alignment_motion.hpp"
#include "imujoint/sim/crank_motion.hpp"
#include "imujoint/sim/leg_kinematics.hpp"
#include "imujoint/sim/optical_model.hpp"
#include "imujoint/sim/random.hpp"
#include "imujoint/sim/sensor_model.hpp"
#include "imujoint/sim/session.hpp"
#include "imujoint/sim/session_params.hpp"
#include "imujoint/sim/truth.hpp"

namespace imujoint::sim {

inline Session simulate(const SessionParams& params, std::uint64_t seed) {
  using namespace detail;
  params.validate();
  Session session;
  session.params = params;
  session.seed = seed;
  SessionTruth& truth = session.truth;
  truth.thighHeld.fill(Quat<double>::Identity());  // stays so when there is no alignment recording
  truth.shankHeld.fill(Quat<double>::Identity());
  const LegModel leg(params.leg);
  const double duration = params.duration();
  const double start = params.protocol.stationarySeconds;

  Random cadenceRng(seed, kCadence);
  const CrankMotion crank(params.cadence, start, duration, cadenceRng);
  truth.pedallingStart = start;
  truth.rampEnd = crank.rampEnd();

  // Constant errors and mountings of both IMUs, misalignments of both rigid bodies.
  const ImuParams* imuParams[2] = {&params.thigh, &params.shank};
  ImuTruth* imuTruth[2] = {&truth.thigh, &truth.shank};
  ImuConstants constants[2];
  Mount mounts[2];
  Random opticalConst(seed, kOpticalConst);
  for (int i = 0; i < 2; ++i) {
    Random rng(seed, i == 0 ? kThighConst : kShankConst);
    constants[i] = drawConstants(*imuParams[i], rng);
    mounts[i].thigh = i == 0;
    mounts[i].rotation = rng.rotation(0.0, imuParams[i]->mountingErrorMaxDeg * kRadPerDeg);
    mounts[i].fraction = imuParams[i]->positionFraction;
    mounts[i].lateral = imuParams[i]->lateralOffset;
    ImuTruth& t = *imuTruth[i];
    t.mounting = mounts[i].rotation;
    t.misalignment = opticalConst.rotation(params.optical.misalignmentMinDeg * kRadPerDeg,
                                           params.optical.misalignmentMaxDeg * kRadPerDeg);
    t.misalignmentDeg = rotationAngle(t.misalignment) * kDegPerRad;
    t.gyroOffset = constants[i].gyroOffset;
    t.gyroScale = constants[i].gyroScale;
    t.accOffset = constants[i].accOffset;
    t.accScale = constants[i].accScale;
  }

  // ---- the trial
  Recording& trial = session.trial;
  trial.startEpochMs = params.clock.startEpochMs;
  trial.duration = duration;
  ImuRecording* recs[2] = {&trial.thigh, &trial.shank};
  for (int i = 0; i < 2; ++i) {
    const auto base = static_cast<std::uint64_t>(kTrialBase + 10 * i);
    Random accTimes(seed, base + 0), accNoise(seed, base + 1), gyroTimes(seed, base + 2), gyroNoise(seed, base + 3);
    sampleTimes(params.clock, trial.startEpochMs, duration, accTimes, recs[i]->acc);
    sampleTimes(params.clock, trial.startEpochMs, duration, gyroTimes, recs[i]->gyro);
    const Mount mount = mounts[i];
    auto motion = [&leg, &crank, mount](double t) { return trialSensor(leg, crank, mount, t); };
    fillStream(motion, false, *imuParams[i], constants[i], accNoise, recs[i]->acc, nullptr);
    fillStream(motion, true, *imuParams[i], constants[i], gyroNoise, recs[i]->gyro, &imuTruth[i]->gyroBiasEnd);
  }

  cycleTruth(leg, crank, params, truth);
  truth.series = truthSeries(leg, crank, trial.thigh.gyro, mounts[0].rotation, mounts[1].rotation, truth.cycleStarts);

  // Optical reference of the trial: R_rb = R_segment·mounting·M, noise, gaps; pedal marker.
  const Mat3<double> rbThigh = mounts[0].rotation * truth.thigh.misalignment;
  const Mat3<double> rbShank = mounts[1].rotation * truth.shank.misalignment;
  truth.opticalDriftPpm = params.optical.clockDriftPpm;
  if (params.optical.enabled) {
    truth.opticalStart = start - params.optical.leadSeconds;
    Random rng(seed, kTrialBase + 50);
    auto frame = [&](double t, Mat3<double>& th, Mat3<double>& sh, Vec3<double>& pedal) {
      const LegPose p = leg.pose(crank.at(t).angle);
      th = p.thigh * rbThigh;
      sh = p.shank * rbShank;
      pedal = p.pedal;
    };
    fillOptical(params.optical, truth.opticalStart, duration, rng, frame, trial.reference);
  }

  // ---- the alignment recording: both bodies start as on the bike at rest, then turn
  // into three distinct held orientations.
  if (params.protocol.alignment) {
    const ProtocolParams& pr = params.protocol;
    Recording& al = session.alignment;
    al.startEpochMs = params.clock.alignmentEpochMs;
    al.duration = pr.alignmentStationarySeconds + 3.0 * (pr.alignmentMoveSeconds + pr.alignmentHoldSeconds);
    const LegPose rest = leg.pose(params.cadence.startCrankDeg * kRadPerDeg);
    const std::array<AlignmentMotion, 2> motions = makeAlignmentMotions(params, leg, {mounts[0].rotation, mounts[1].rotation}, seed);
    truth.holdStart = motions[0].holdStart;
    truth.holdEnd = motions[0].holdEnd;
    truth.thighHeld = motions[0].held;
    truth.shankHeld = motions[1].held;
    ImuRecording* arecs[2] = {&al.thigh, &al.shank};
    for (int i = 0; i < 2; ++i) {
      const auto base = static_cast<std::uint64_t>(kAlignBase + 10 * i);
      Random accTimes(seed, base + 0), accNoise(seed, base + 1), gyroTimes(seed, base + 2), gyroNoise(seed, base + 3);
      sampleTimes(params.clock, al.startEpochMs, al.duration, accTimes, arecs[i]->acc);
      sampleTimes(params.clock, al.startEpochMs, al.duration, gyroTimes, arecs[i]->gyro);
      const AlignmentMotion& m = motions[i];
      auto motion = [&m](double t) { return m.at(t); };
      fillStream(motion, false, *imuParams[i], constants[i], accNoise, arecs[i]->acc, nullptr);
      fillStream(motion, true, *imuParams[i], constants[i], gyroNoise, arecs[i]->gyro, nullptr);
    }
    if (params.optical.enabled) {
      truth.alignmentOpticalStart = params.optical.alignmentDelaySeconds;
      Random orng(seed, kAlignBase + 50);
      const Mat3<double> mThigh = truth.thigh.misalignment, mShank = truth.shank.misalignment;
      auto frame = [&](double t, Mat3<double>& th, Mat3<double>& sh, Vec3<double>& pedal) {
        th = motions[0].at(t).orientation * mThigh;
        sh = motions[1].at(t).orientation * mShank;
        pedal = rest.pedal;
      };
      fillOptical(params.optical, truth.alignmentOpticalStart, al.duration, orng, frame, al.reference);
    }
  }
  return session;
}

}  // namespace imujoint::sim
