#pragma once
/// \file
/// A hand-held IMU recording with ground truth, like the MetaMotionR recordings of the paper
/// (sensors held by hand through quasi-static holds): the sensor starts at rest in the hand
/// (tremor and a slow sway, never truly still), the gyro has an uncompensated offset, and
/// movements alternate with holds. The orientation filters' scenario tests and the example
/// examples/handheld_scenario.cpp run on it (docs/robust-eskf.md, "Hand-held scenario").
///
/// Truth: an angular velocity in the body frame (movements + sway + tremor) integrated exactly
/// (sub-stepped) into the orientation body -> global (z up), a position (minimum-jerk
/// displacements in the movements + tremor). The gyro sample k is the mean rate over
/// (t_k-1, t_k] (the rotation vector of the true increment / Ts) plus offset and white noise;
/// the accelerometer sample is the mean of the specific force R^T (a + g e_z) over the same
/// interval (trapezoid over the sub-steps; the first sample instantaneous) plus white noise.
#include <cmath>
#include <cstdint>
#include <vector>

#include "imujoint/core/angles.hpp"
#include "imujoint/core/error.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/sim/random.hpp"

namespace imujoint::sim {

struct HandheldParams {
  double sampleRate = 100;          ///< [Hz] output rate (MetaMotionR recordings: 100 Hz). Default 100.
  double initialRest = 10;          ///< [s] rest in the hand before the first movement. Default 10.
  int holds = 3;                    ///< number of holds after the first movement. Default 3.
  double holdMin = 2, holdMax = 10;  ///< [s] hold durations, uniform in [holdMin, holdMax]. Default 2, 10.
  double moveMin = 2, moveMax = 4;  ///< [s] movement durations, uniform. Default 2, 4.
  double moveAngleMin = 30 * kRadPerDeg, moveAngleMax = 90 * kRadPerDeg;  ///< [rad] rotation per movement. Default 30-90°.
  double moveDisplacement = 0.3;    ///< [m] largest displacement per movement (uniform per axis in ±this). Default 0.3.
  double tremorGyroMin = 1 * kRadPerDeg, tremorGyroMax = 5 * kRadPerDeg;  ///< [rad/s] tremor std per axis, uniform. Default 1-5 °/s.
  double tremorFreqMin = 6, tremorFreqMax = 11;  ///< [Hz] tremor frequencies (physiological tremor). Default 6-11.
  double tremorAcc = 0.2;           ///< [m/s²] tremor acceleration amplitude per axis. Default 0.2.
  double swayAngle = 0.5 * kRadPerDeg;  ///< [rad] sway amplitude per axis (0.1-0.5 Hz). Default 0.5°.
  double offsetMin = 0.5 * kRadPerDeg, offsetMax = 1.0 * kRadPerDeg;  ///< [rad/s] |gyro offset| per axis, random sign. Default 0.5-1 °/s.
  double gyroNoise = 0.1 * kRadPerDeg;  ///< [rad/s] white gyro noise per sample and axis. Default 0.1 °/s.
  double accNoise = 0.03;           ///< [m/s²] white accelerometer noise per sample and axis. Default 0.03.
  double gravity = kGravity;        ///< [m/s²] Default kGravity.
  int substeps = 8;                 ///< truth integration sub-steps per sample. Default 8.
};

struct HandheldRecording {
  double sampleTime = 0;              ///< [s]
  Series<double> time;                ///< [s] N
  Samples3<double> gyro, acc;         ///< N×3 rad/s, m/s²
  std::vector<Quat<double>> truth;    ///< body -> global at each sample
  std::vector<int> hold;              ///< -1 moving; 0 initial rest; 1..holds the holds
  Vec3<double> gyroOffset = Vec3<double>::Zero();  ///< [rad/s] the true offset
  /// Up axis (global z) in the body frame at sample i.
  Vec3<double> up(Eigen::Index i) const { return truth[std::size_t(i)].conjugate() * Vec3<double>::UnitZ(); }
};

/// One hand-held recording; the same seed gives the same recording on every platform.
inline HandheldRecording simulateHandheld(const HandheldParams& p, std::uint64_t seed) {
  IMUJOINT_CHECK(p.sampleRate > 0 && p.initialRest >= 0 && p.holds >= 0 && p.holdMin > 0 && p.holdMax >= p.holdMin &&
                     p.moveMin > 0 && p.moveMax >= p.moveMin && p.substeps >= 1,
                 "simulateHandheld: HandheldParams out of range; expected rate > 0, durations > 0 and max >= min");
  Random rnd(seed, 0x4A4E44u);
  const double ts = 1.0 / p.sampleRate;
  // segments: rest, then (move, hold) x holds, then a last move and a short rest
  struct Segment {
    double start, end;
    int hold;  // -1 move
    Vec3<double> axis;
    double angle;
    Vec3<double> disp;
  };
  std::vector<Segment> seg;
  double t = 0;
  seg.push_back({t, t + p.initialRest, 0, Vec3<double>::UnitZ(), 0, Vec3<double>::Zero()});
  t += p.initialRest;
  for (int h = 1; h <= p.holds; ++h) {
    // every draw in its own statement: the order of function arguments and operands is unspecified, and
    // the same seed must give the same scenario with every compiler
    const double dm = rnd.uniform(p.moveMin, p.moveMax);
    const double dx = rnd.uniform(-1, 1), dy = rnd.uniform(-1, 1), dz = rnd.uniform(-1, 1);
    const Vec3<double> d(dx, dy, dz);
    const Vec3<double> axis = rnd.unitVector();
    const double angle = rnd.uniform(p.moveAngleMin, p.moveAngleMax);
    const double sign = rnd.uniform() < 0.5 ? -1 : 1;
    seg.push_back({t, t + dm, -1, axis, angle * sign, d * p.moveDisplacement});
    t += dm;
    const double dh = rnd.uniform(p.holdMin, p.holdMax);
    seg.push_back({t, t + dh, h, Vec3<double>::UnitZ(), 0, Vec3<double>::Zero()});
    t += dh;
  }
  const double total = t;
  // tremor and sway: per axis one tremor sinusoid (rate) and two sway sinusoids (angle)
  Vec3<double> trAmp, trFreq, trPhase, trAccFreq, trAccPhase;
  double swF[3][2], swP[3][2];
  Vec3<double> offset;
  for (int a = 0; a < 3; ++a) {
    trAmp(a) = rnd.uniform(p.tremorGyroMin, p.tremorGyroMax) * std::sqrt(2.0);  // std -> amplitude
    trFreq(a) = rnd.uniform(p.tremorFreqMin, p.tremorFreqMax);
    trPhase(a) = rnd.uniform(0, 2 * kPi);
    trAccFreq(a) = rnd.uniform(p.tremorFreqMin, p.tremorFreqMax);
    trAccPhase(a) = rnd.uniform(0, 2 * kPi);
    for (int j = 0; j < 2; ++j) {
      swF[a][j] = rnd.uniform(0.1, 0.5);
      swP[a][j] = rnd.uniform(0, 2 * kPi);
    }
    offset(a) = rnd.uniform(p.offsetMin, p.offsetMax) * (rnd.uniform() < 0.5 ? -1 : 1);
  }
  // minimum-jerk profile s(u), u in [0,1]: 10u³ - 15u⁴ + 6u⁵ ; s' and s''
  auto sd = [](double u) { return 30 * u * u - 60 * u * u * u + 30 * u * u * u * u; };
  auto sdd = [](double u) { return 60 * u - 180 * u * u + 120 * u * u * u; };
  auto bodyRate = [&](double tt) {
    Vec3<double> w = Vec3<double>::Zero();
    for (int a = 0; a < 3; ++a) {
      w(a) += trAmp(a) * std::sin(2 * kPi * trFreq(a) * tt + trPhase(a));
      for (int j = 0; j < 2; ++j)
        w(a) += p.swayAngle / 2 * 2 * kPi * swF[a][j] * std::cos(2 * kPi * swF[a][j] * tt + swP[a][j]);
    }
    for (const Segment& s : seg)
      if (s.hold < 0 && tt >= s.start && tt < s.end) {
        const double d = s.end - s.start;
        w += s.axis * (s.angle * sd((tt - s.start) / d) / d);
      }
    return w;
  };
  auto linAcc = [&](double tt) {
    Vec3<double> a = Vec3<double>::Zero();
    for (int k = 0; k < 3; ++k)
      a(k) = p.tremorAcc * std::sin(2 * kPi * trAccFreq(k) * tt + trAccPhase(k));
    for (const Segment& s : seg)
      if (s.hold < 0 && tt >= s.start && tt < s.end) {
        const double d = s.end - s.start;
        a += s.disp * (sdd((tt - s.start) / d) / (d * d));
      }
    return a;
  };

  const Eigen::Index n = static_cast<Eigen::Index>(std::floor(total / ts)) + 1;
  HandheldRecording r;
  r.sampleTime = ts;
  r.gyroOffset = offset;
  r.time.resize(n);
  r.gyro.resize(n, 3);
  r.acc.resize(n, 3);
  r.truth.resize(std::size_t(n));
  r.hold.resize(std::size_t(n));
  Random noise(seed, 0x4E4F4953u);
  // initial orientation: a random tilt up to 30° and a random heading
  const double heading = rnd.uniform(-kPi, kPi);
  const double tx = rnd.uniform(-1, 1), ty = rnd.uniform(-1, 1);
  const double tilt = rnd.uniform(0, 30 * kRadPerDeg);
  Quat<double> q = expQuaternion(Vec3<double>(0, 0, heading)) *
                   expQuaternion(Vec3<double>(Vec3<double>(tx, ty, 0).normalized() * tilt));
  const double h = ts / p.substeps;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double ti = double(i) * ts;
    auto specificForce = [&](const Quat<double>& qt, double tt) {
      return Vec3<double>(qt.conjugate() * (linAcc(tt) + Vec3<double>(0, 0, p.gravity)));
    };
    Vec3<double> f;
    if (i > 0) {
      const Quat<double> q0 = q;
      const double t0 = ti - ts;
      // the accelerometer sample is the mean specific force over the interval, like the gyro's mean rate
      // (the sample convention of docs/simulator.md): trapezoid rule over the sub-step boundaries
      f = specificForce(q, t0) / 2;
      for (int s = 0; s < p.substeps; ++s) {
        // midpoint rule per sub-step
        q = q * expQuaternion(bodyRate(t0 + (s + 0.5) * h) * h);
        q.normalize();
        f += specificForce(q, t0 + (s + 1) * h) * (s + 1 < p.substeps ? 1.0 : 0.5);
      }
      f /= p.substeps;
      const Vec3<double> inc = logQuaternion(Quat<double>(q0.conjugate() * q));
      r.gyro.row(i) = (inc / ts + offset + p.gyroNoise * noise.normal3()).transpose();
    } else {
      // the first sample has no interval before it: instantaneous, as in the session simulator
      r.gyro.row(i) = (bodyRate(0) + offset + p.gyroNoise * noise.normal3()).transpose();
      f = specificForce(q, ti);
    }
    r.acc.row(i) = (f + p.accNoise * noise.normal3()).transpose();
    r.time(i) = ti;
    r.truth[std::size_t(i)] = q;
    int hold = -1;
    for (const Segment& s : seg)
      if (ti >= s.start && ti < s.end) hold = s.hold;
    if (ti >= total) hold = seg.back().hold;
    r.hold[std::size_t(i)] = hold;
  }
  return r;
}

}  // namespace imujoint::sim
