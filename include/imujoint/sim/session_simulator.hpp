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
#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>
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
namespace detail {

/// Everything a session is made of that is drawn once, before any sample: the leg,
/// the crank motion, both IMUs' constant errors and mountings, the misalignments, the
/// alignment motions, and the truth that follows from them (SessionTruth without the
/// series and the gyro bias at the end, which come with the samples). simulate() fills
/// the recordings from it in memory; writeSimulatedSession() streams them to files.
/// Each stream draws from its own random source (session_params.hpp), so a stream is
/// the same whether it is made alone or beside the others.
struct SessionPlan {
  SessionParams params;
  std::uint64_t seed;
  LegModel leg;
  CrankMotion crank;
  std::array<ImuConstants, 2> constants;
  std::array<Mount, 2> mounts;
  std::array<AlignmentMotion, 2> motions;  ///< default (unused) without an alignment recording
  SessionTruth truth;
  double trialDuration, alignmentDuration;

  SessionPlan(const SessionParams& p, std::uint64_t s)
      : params((p.validate(), p)), seed(s), leg(p.leg), crank(makeCrank(p, s)), trialDuration(p.duration()),
        alignmentDuration(0.0) {
    truth.thighHeld.fill(Quat<double>::Identity());  // stays so when there is no alignment recording
    truth.shankHeld.fill(Quat<double>::Identity());
    truth.pedallingStart = params.protocol.stationarySeconds;
    truth.rampEnd = crank.rampEnd();
    Random opticalConst(seed, kOpticalConst);
    for (int i = 0; i < 2; ++i) {
      const auto u = static_cast<std::size_t>(i);
      Random rng(seed, i == 0 ? kThighConst : kShankConst);
      constants[u] = drawConstants(imu(i), rng);
      mounts[u].thigh = i == 0;
      mounts[u].rotation = rng.rotation(0.0, imu(i).mountingErrorMaxDeg * kRadPerDeg);
      mounts[u].fraction = imu(i).positionFraction;
      mounts[u].lateral = imu(i).lateralOffset;
      ImuTruth& t = imuTruth(i);
      t.mounting = mounts[u].rotation;
      t.misalignment = opticalConst.rotation(params.optical.misalignmentMinDeg * kRadPerDeg,
                                             params.optical.misalignmentMaxDeg * kRadPerDeg);
      t.misalignmentDeg = rotationAngle(t.misalignment) * kDegPerRad;
      t.gyroOffset = constants[u].gyroOffset;
      t.gyroScale = constants[u].gyroScale;
      t.accOffset = constants[u].accOffset;
      t.accScale = constants[u].accScale;
    }
    cycleTruth(leg, crank, params, truth);
    truth.opticalDriftPpm = params.optical.clockDriftPpm;
    if (params.optical.enabled) truth.opticalStart = truth.pedallingStart - params.optical.leadSeconds;
    if (params.protocol.alignment) {
      // Both bodies start as on the bike at rest, then turn into three distinct held orientations.
      const ProtocolParams& pr = params.protocol;
      alignmentDuration = pr.alignmentStationarySeconds + 3.0 * (pr.alignmentMoveSeconds + pr.alignmentHoldSeconds);
      motions = makeAlignmentMotions(params, leg, {mounts[0].rotation, mounts[1].rotation}, seed);
      truth.holdStart = motions[0].holdStart;
      truth.holdEnd = motions[0].holdEnd;
      truth.thighHeld = motions[0].held;
      truth.shankHeld = motions[1].held;
      if (params.optical.enabled) truth.alignmentOpticalStart = params.optical.alignmentDelaySeconds;
    }
  }

  const ImuParams& imu(int i) const { return i == 0 ? params.thigh : params.shank; }
  ImuTruth& imuTruth(int i) { return i == 0 ? truth.thigh : truth.shank; }
  std::int64_t startEpochMs(bool alignment) const {
    return alignment ? params.clock.alignmentEpochMs : params.clock.startEpochMs;
  }
  double duration(bool alignment) const { return alignment ? alignmentDuration : trialDuration; }

  /// One IMU stream of the trial or the alignment recording, sample by sample:
  /// sink(epochMs, time, value, orientation) with value in m/s² or rad/s.
  /// Returns the gyro bias after the last sample.
  template <class Sink>
  Vec3<double> generateImu(bool alignment, int i, bool gyro, Sink&& sink) const {
    const auto base = static_cast<std::uint64_t>((alignment ? kAlignBase : kTrialBase) + 10 * i);
    Random times(seed, base + (gyro ? 2 : 0)), noise(seed, base + (gyro ? 3 : 1));
    SampleClock clock(params.clock, startEpochMs(alignment), duration(alignment), times);
    const auto run = [&](const auto& motion) {
      StreamSynthesizer<std::decay_t<decltype(motion)>> synth(motion, gyro, imu(i), constants[static_cast<std::size_t>(i)],
                                                             noise);
      std::int64_t epoch = 0;
      double time = 0.0;
      Vec3<double> value;
      Quat<double> orientation;
      const std::int64_t first = startEpochMs(alignment);
      const double stretch = i == 1 ? params.clock.shankClockPpm * 1e-6 : 0.0;  // the shank device's clock
      while (clock.next(epoch, time)) {
        synth.next(time, value, orientation);
        if (stretch != 0.0) epoch += static_cast<std::int64_t>(std::llround(double(epoch - first) * stretch));
        sink(epoch, time, value, orientation);
      }
      return synth.bias();
    };
    if (alignment) {
      const AlignmentMotion& m = motions[static_cast<std::size_t>(i)];
      return run([&m](double t) { return m.at(t); });
    }
    const Mount mount = mounts[static_cast<std::size_t>(i)];
    return run([this, mount](double t) { return trialSensor(leg, crank, mount, t); });
  }

  /// The optical reference of the trial or the alignment recording, frame by frame:
  /// sink(clockTime, time, thigh, shank, pedal) (generateOptical()). R_rb = R_imu·M.
  template <class Sink>
  void generateReference(bool alignment, Sink&& sink) const {
    const Mat3<double> mThigh = truth.thigh.misalignment, mShank = truth.shank.misalignment;
    if (alignment) {
      Random rng(seed, kAlignBase + 50);
      const Vec3<double> restPedal = leg.pose(params.cadence.startCrankDeg * kRadPerDeg).pedal;
      const auto frame = [&](double t, Mat3<double>& th, Mat3<double>& sh, Vec3<double>& pedal) {
        th = motions[0].at(t).orientation * mThigh;
        sh = motions[1].at(t).orientation * mShank;
        pedal = restPedal;
      };
      generateOptical(params.optical, truth.alignmentOpticalStart, alignmentDuration, rng, frame, sink);
      return;
    }
    Random rng(seed, kTrialBase + 50);
    const Mat3<double> rbThigh = mounts[0].rotation * mThigh, rbShank = mounts[1].rotation * mShank;
    const auto frame = [&](double t, Mat3<double>& th, Mat3<double>& sh, Vec3<double>& pedal) {
      const LegPose pose = leg.pose(crank.at(t).angle);
      th = pose.thigh * rbThigh;
      sh = pose.shank * rbShank;
      pedal = pose.pedal;
    };
    generateOptical(params.optical, truth.opticalStart, trialDuration, rng, frame, sink);
  }

  /// The truth at the trial's thigh-gyro sample at true time t.
  TruthSample truthAt(double t) const {
    return detail::truthAt(leg, crank, t, mounts[0].rotation, mounts[1].rotation);
  }

private:
  static CrankMotion makeCrank(const SessionParams& p, std::uint64_t seed) {
    Random rng(seed, kCadence);
    return CrankMotion(p.cadence, p.protocol.stationarySeconds, p.duration(), rng);
  }
};

/// One IMU stream of a plan, in memory.
inline ImuStream imuStream(const SessionPlan& plan, bool alignment, int i, bool gyro, Vec3<double>* biasEnd) {
  ImuStream s;
  const std::size_t expected = SampleClock::expectedCount(plan.params.clock, plan.duration(alignment));
  s.epochMs.reserve(expected);
  s.time.reserve(expected);
  s.orientation.reserve(expected);
  std::vector<double> values;
  values.reserve(3 * expected);
  const Vec3<double> bias = plan.generateImu(
      alignment, i, gyro, [&](std::int64_t epoch, double time, const Vec3<double>& v, const Quat<double>& q) {
        s.epochMs.push_back(epoch);
        s.time.push_back(time);
        s.orientation.push_back(q);
        values.insert(values.end(), {v.x(), v.y(), v.z()});
      });
  s.values = Eigen::Map<const Samples3<double>>(values.data(), static_cast<Eigen::Index>(s.time.size()), 3);
  if (biasEnd != nullptr) *biasEnd = bias;
  return s;
}

/// The optical reference of a plan, in memory.
inline OpticalStream opticalStream(const SessionPlan& plan, bool alignment) {
  OpticalStream o;
  std::vector<double> pedal;
  plan.generateReference(alignment, [&](double clockTime, double time, const Mat3<double>& thigh,
                                        const Mat3<double>& shank, const Vec3<double>& p) {
    o.clockTime.push_back(clockTime);
    o.time.push_back(time);
    o.thigh.push_back(thigh);
    o.shank.push_back(shank);
    pedal.insert(pedal.end(), {p.x(), p.y(), p.z()});
  });
  o.pedal = Eigen::Map<const Samples3<double>>(pedal.data(), static_cast<Eigen::Index>(o.time.size()), 3);
  return o;
}

}  // namespace detail

/// A whole session in memory (see the file comment). Memory grows with the length,
/// about 7 MB per minute; writeSimulatedSession() writes the same files in constant memory.
inline Session simulate(const SessionParams& params, std::uint64_t seed) {
  const detail::SessionPlan plan(params, seed);
  Session session;
  session.params = plan.params;
  session.seed = seed;
  session.truth = plan.truth;
  SessionTruth& truth = session.truth;
  const auto fill = [&](Recording& r, bool alignment) {
    r.startEpochMs = plan.startEpochMs(alignment);
    r.duration = plan.duration(alignment);
    for (int i = 0; i < 2; ++i) {
      ImuRecording& rec = i == 0 ? r.thigh : r.shank;
      ImuTruth& t = i == 0 ? truth.thigh : truth.shank;
      rec.acc = detail::imuStream(plan, alignment, i, false, nullptr);
      rec.gyro = detail::imuStream(plan, alignment, i, true, alignment ? nullptr : &t.gyroBiasEnd);
    }
    if (params.optical.enabled) r.reference = detail::opticalStream(plan, alignment);
  };
  fill(session.trial, false);
  truth.series = detail::truthSeries(plan.leg, plan.crank, session.trial.thigh.gyro, plan.mounts[0].rotation,
                                     plan.mounts[1].rotation, truth.cycleStarts);
  if (params.protocol.alignment) fill(session.alignment, true);
  return session;
}

}  // namespace imujoint::sim
