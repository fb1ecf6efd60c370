#pragma once
/// \file
/// The alignment recording of the simulator (paper §2.3, eqs. 11-14): each
/// sensor held still, then turned into three held orientations by minimum-jerk
/// turns about a fixed body axis.
#include <array>
#include <cstdint>

#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/sim/leg_kinematics.hpp"
#include "imujoint/sim/random.hpp"
#include "imujoint/sim/sensor_model.hpp"
#include "imujoint/sim/session_params.hpp"
#include "imujoint/sim/smooth_step.hpp"

namespace imujoint::sim::detail {

struct AlignmentMotion {
  std::array<Quat<double>, 4> held;
  std::array<double, 4> holdStart{}, holdEnd{};  // holdEnd[s] = start of the turn to s+1

  SensorState at(double t) const {
    SensorState out;
    out.omega.setZero();
    int s = 0;
    while (s < 3 && t >= holdStart[s + 1]) ++s;
    Quat<double> q = held[s];
    if (s < 3 && t > holdEnd[s]) {
      const double dur = holdStart[s + 1] - holdEnd[s];
      const double tau = (t - holdEnd[s]) / dur;
      const double sm = quinticStep(tau);
      const double ds = quinticStepSlope(tau) / dur;
      const Vec3<double> v = logQuaternion(Quat<double>(held[s].conjugate() * held[s + 1]));
      q = held[s] * expQuaternion(v * sm);
      out.omega = v * ds;
    }
    out.orientation = q.normalized().toRotationMatrix();
    out.specificForce = out.orientation.transpose() * Vec3<double>(0.0, 0.0, kGravity);
    return out;
  }
};

/// The two sensors' alignment motions: both start as on the bike at rest (the
/// leg at the start crank angle, IMU frames = segment · mounting), stay still
/// for alignmentStationarySeconds, then turn into three held orientations, each
/// a random rotation of alignmentTurnMinDeg..MaxDeg from the start and at least
/// 20° from the others (so that the misalignment is determined, eqs. 11-14).
inline std::array<AlignmentMotion, 2> makeAlignmentMotions(const SessionParams& params, const LegModel& leg,
                                                         const std::array<Mat3<double>, 2>& mountings,
                                                         std::uint64_t seed) {
  const ProtocolParams& pr = params.protocol;
  Random rng(seed, kAlignConst);
  const LegPose rest = leg.pose(params.cadence.startCrankDeg * kRadPerDeg);
  std::array<AlignmentMotion, 2> motions;
  for (int i = 0; i < 2; ++i) {
    AlignmentMotion& m = motions[static_cast<std::size_t>(i)];
    const Mat3<double> r0 = (i == 0 ? rest.thigh : rest.shank) * mountings[static_cast<std::size_t>(i)];
    m.held[0] = Quat<double>(r0);
    for (int s = 1; s < 4; ++s) {
      // Distinct: each held orientation at least 20° from every other one.
      for (int attempt = 0;; ++attempt) {
        const Mat3<double> turn = rng.rotation(pr.alignmentTurnMinDeg * kRadPerDeg, pr.alignmentTurnMaxDeg * kRadPerDeg);
        const Quat<double> q(Mat3<double>(r0 * turn));
        bool distinct = true;
        for (int o = 1; o < s; ++o) distinct = distinct && q.angularDistance(m.held[o]) > 20.0 * kRadPerDeg;
        if (distinct || attempt > 100) {
          m.held[s] = q;
          break;
        }
      }
    }
    m.holdStart[0] = 0.0;
    m.holdEnd[0] = pr.alignmentStationarySeconds;
    for (int s = 1; s < 4; ++s) {
      m.holdStart[s] = m.holdEnd[s - 1] + pr.alignmentMoveSeconds;
      m.holdEnd[s] = m.holdStart[s] + pr.alignmentHoldSeconds;
    }
  }
  return motions;
}

}  // namespace imujoint::sim::detail
