#pragma once
/// \file
/// The optical reference of the simulator: frames on a drifting clock, rotation
/// noise, pedal-marker noise and occlusion gaps.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "imujoint/core/error.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/sim/random.hpp"
#include "imujoint/sim/session.hpp"

namespace imujoint::sim {
namespace detail {

template <class Frame>
void fillOptical(const OpticalParams& o, double start, double duration, Random& rng, const Frame& frame,
                 OpticalStream& out) {
  const double rate = 1.0 + o.clockDriftPpm * 1e-6;
  const auto n = static_cast<std::size_t>(std::max(0.0, std::floor((duration - start) * rate * o.rateHz)) + 1);
  out.clockTime.resize(n);
  out.time.resize(n);
  out.thigh.resize(n);
  out.shank.resize(n);
  out.pedal.resize(static_cast<Eigen::Index>(n), 3);
  const double noise = o.orientationNoiseDeg * kRadPerDeg;
  for (std::size_t k = 0; k < n; ++k) {
    out.clockTime[k] = static_cast<double>(k) / o.rateHz;
    out.time[k] = start + out.clockTime[k] / rate;
    Mat3<double> thigh, shank;
    Vec3<double> pedal;
    frame(out.time[k], thigh, shank, pedal);
    if (noise > 0.0) {
      thigh = thigh * expMatrix(rng.normal3() * noise);
      shank = shank * expMatrix(rng.normal3() * noise);
    }
    if (o.pedalNoise > 0.0) pedal += rng.normal3() * o.pedalNoise;
    out.thigh[k] = thigh;
    out.shank[k] = shank;
    out.pedal.row(static_cast<Eigen::Index>(k)) = pedal.transpose();
  }
  // Occlusion gaps: for each of thigh, shank, pedal, about rate·minutes gaps at random frames.
  const double expected = o.occlusionsPerMinute * static_cast<double>(n) / (o.rateHz * 60.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int channel = 0; channel < 3 && n > 0; ++channel) {
    const auto gaps = static_cast<int>(std::floor(expected + rng.uniform()));
    for (int g = 0; g < gaps; ++g) {
      const auto first = static_cast<std::size_t>(rng.uniformInt(0, static_cast<std::int64_t>(n) - 1));
      const auto len = static_cast<std::size_t>(rng.uniformInt(o.occlusionMinFrames, o.occlusionMaxFrames));
      for (std::size_t k = first; k < std::min(n, first + len); ++k) {
        if (channel == 0) out.thigh[k].setConstant(nan);
        if (channel == 1) out.shank[k].setConstant(nan);
        if (channel == 2) out.pedal.row(static_cast<Eigen::Index>(k)).setConstant(nan);
      }
    }
  }
}

}  // namespace detail
}  // namespace imujoint::sim
