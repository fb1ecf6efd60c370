#pragma once
/// \file
/// The IMU model of the simulator: where a sensor sits on its segment, its
/// kinematics during the trial (ω, specific force), its jittered sample clock,
/// and the error model (scale, offset, bias walk, noise, quantisation, range).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "imujoint/core/error.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/sim/crank_motion.hpp"
#include "imujoint/sim/leg_kinematics.hpp"
#include "imujoint/sim/random.hpp"
#include "imujoint/sim/session.hpp"

namespace imujoint::sim {
namespace detail {

struct SensorState {
  Mat3<double> orientation;    ///< IMU → lab
  Vec3<double> omega;          ///< [rad/s] body frame
  Vec3<double> specificForce;  ///< [m/s²] body frame, physical sign (+g up at rest)
};

/// Where an IMU sits on its segment.
struct Mount {
  bool thigh = true;
  Mat3<double> rotation = Mat3<double>::Identity();
  double fraction = 0.5, lateral = 0.06;
};

inline void sensorFrame(const LegModel& leg, const LegPose& p, const Mount& m, Mat3<double>& r, Vec3<double>& pos) {
  const Mat3<double>& seg = m.thigh ? p.thigh : p.shank;
  const Vec3<double>& distal = m.thigh ? p.knee : p.ankle;
  const double length = m.thigh ? leg.geometry().thighLength : leg.geometry().shankLength;
  r = seg * m.rotation;
  pos = distal + (m.fraction * length) * seg.col(0) + m.lateral * seg.col(2);
}

/// The sensor during the trial. Everything is a function of ψ; time enters through
/// ψ̇ and ψ̈: ω = ψ̇·Ω(ψ) with Ω = log(R(ψ−h)ᵀR(ψ+h))/(2h) (second order, body frame),
/// a = p''(ψ)·ψ̇² + p'(ψ)·ψ̈ by central differences, f = Rᵀ(a + g·e_z).
inline SensorState trialSensor(const LegModel& leg, const CrankMotion& crank, const Mount& m, double t) {
  const CrankMotion::State st = crank.at(t);
  SensorState out;
  Vec3<double> p0;
  sensorFrame(leg, leg.pose(st.angle), m, out.orientation, p0);
  Vec3<double> a = Vec3<double>::Zero();
  out.omega.setZero();
  if (st.rate != 0.0 || st.accel != 0.0) {
    constexpr double h = 1e-3;  // rad of crank angle
    Mat3<double> rm, rp;
    Vec3<double> pm, pp;
    sensorFrame(leg, leg.pose(st.angle - h), m, rm, pm);
    sensorFrame(leg, leg.pose(st.angle + h), m, rp, pp);
    out.omega = logMatrix(rm.transpose() * rp) * (st.rate / (2.0 * h));
    const Vec3<double> d1 = (pp - pm) / (2.0 * h);
    const Vec3<double> d2 = (pp - 2.0 * p0 + pm) / (h * h);
    a = d2 * (st.rate * st.rate) + d1 * st.accel;
  }
  out.specificForce = out.orientation.transpose() * (a + Vec3<double>(0.0, 0.0, kGravity));
  return out;
}

/// Alignment recording: held orientations joined by minimum-jerk turns about a fixed
/// body axis, R(t) = R_a·exp(s(t)·v) with v = log(R_aᵀR_b), so ω_body = ṡ·v exactly.

/// Sample epochs of one stream: a random start delay, then jittered integer intervals.
inline void sampleTimes(const ClockParams& c, std::int64_t epoch0, double duration, Random& rng, ImuStream& s) {
  std::int64_t offset = rng.uniformInt(0, c.startDelayMaxMs);
  const auto endMs = static_cast<std::int64_t>(std::floor(duration * 1000.0));
  const auto expected = static_cast<std::size_t>(duration * 1000.0 / (0.5 * (c.intervalMinMs + c.intervalMaxMs))) + 16;
  s.epochMs.reserve(expected);
  s.time.reserve(expected);
  while (offset <= endMs) {
    s.epochMs.push_back(epoch0 + offset);
    s.time.push_back(static_cast<double>(offset) / 1000.0);
    offset += rng.uniformInt(c.intervalMinMs, c.intervalMaxMs);
  }
}

/// Constant errors of one IMU (same device in the trial and the alignment recording).
struct ImuConstants {
  Vec3<double> gyroOffset, gyroScale, accOffset, accScale;  // SI offsets
};

inline ImuConstants drawConstants(const ImuParams& p, Random& rng) {
  ImuConstants c;
  for (int i = 0; i < 3; ++i) c.gyroOffset[i] = rng.uniform(-p.gyro.offsetMax, p.gyro.offsetMax) * kRadPerDeg;
  for (int i = 0; i < 3; ++i) c.gyroScale[i] = 1.0 + rng.uniform(-p.gyro.scaleErrorMax, p.gyro.scaleErrorMax);
  for (int i = 0; i < 3; ++i) c.accOffset[i] = rng.uniform(-p.acc.offsetMax, p.acc.offsetMax) * kGravity;
  for (int i = 0; i < 3; ++i) c.accScale[i] = 1.0 + rng.uniform(-p.acc.scaleErrorMax, p.acc.scaleErrorMax);
  return c;
}

/// Round to the quantisation step and saturate, in the sensor's units.
inline double quantise(double v, double lsb, double range) {
  if (lsb > 0.0) v = std::round(v / lsb) * lsb;
  return std::clamp(v, -range, range);
}

/// Fill one stream's values (and true orientations) from a motion source.
/// A sample is the mean of the sensed quantity over the interval that ends at its
/// time stamp, as a MEMS sensor's decimation filter delivers it (Simpson's rule over
/// the interval, in the body frame; the first sample is the value at its instant).
/// The true orientation is the one at the time stamp.
/// gyro: (1+s)∘ω̄ + bias(t) + noise, the bias starting at the offset and walking;
/// acc: (1+s)∘f̄ + offset + noise; both quantised in the sensor's units.
template <class Motion>
void fillStream(const Motion& motion, bool gyro, const ImuParams& p, const ImuConstants& c, Random& noise,
                ImuStream& s, Vec3<double>* biasEnd) {
  const std::size_t n = s.time.size();
  s.values.resize(static_cast<Eigen::Index>(n), 3);
  s.orientation.resize(n);
  Vec3<double> bias = c.gyroOffset;
  const double rw = p.gyro.biasRandomWalk * kRadPerDeg, gn = p.gyro.noise * kRadPerDeg, an = p.acc.noise * kGravity;
  auto sensed = [gyro](const SensorState& st) { return gyro ? st.omega : st.specificForce; };
  Vec3<double> previous = Vec3<double>::Zero();  // the sensed quantity at the previous time stamp
  for (std::size_t k = 0; k < n; ++k) {
    const SensorState st = motion(s.time[k]);
    s.orientation[k] = Quat<double>(st.orientation);
    const Vec3<double> now = sensed(st);
    const Vec3<double> mean =
        k == 0 ? now : Vec3<double>((previous + 4.0 * sensed(motion(0.5 * (s.time[k - 1] + s.time[k]))) + now) / 6.0);
    previous = now;
    const auto row = static_cast<Eigen::Index>(k);
    if (gyro) {
      if (k > 0 && rw > 0.0) bias += noise.normal3() * (rw * std::sqrt(s.time[k] - s.time[k - 1]));
      Vec3<double> m = c.gyroScale.cwiseProduct(mean) + bias;
      if (gn > 0.0) m += noise.normal3() * gn;
      for (int i = 0; i < 3; ++i)
        s.values(row, i) = quantise(m[i] * kDegPerRad, p.gyro.lsb, p.gyro.range) * kRadPerDeg;
    } else {
      Vec3<double> m = c.accScale.cwiseProduct(mean) + c.accOffset;
      if (an > 0.0) m += noise.normal3() * an;
      for (int i = 0; i < 3; ++i) s.values(row, i) = quantise(m[i] / kGravity, p.acc.lsb, p.acc.range) * kGravity;
    }
  }
  if (biasEnd != nullptr) *biasEnd = bias;
}

}  // namespace detail
}  // namespace imujoint::sim
