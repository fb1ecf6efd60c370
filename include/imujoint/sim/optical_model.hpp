#pragma once
/// \file
/// The optical reference of the simulator: frames on a drifting clock, rotation
/// noise, pedal-marker noise and occlusion gaps.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "imujoint/core/error.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/sim/random.hpp"
#include "imujoint/sim/session.hpp"

namespace imujoint::sim {
namespace detail {

/// Frames of an optical recording that starts at true time `start` and runs to `duration`.
inline std::size_t opticalFrameCount(const OpticalParams& o, double start, double duration) {
  const double rate = 1.0 + o.clockDriftPpm * 1e-6;
  return static_cast<std::size_t>(std::max(0.0, std::floor((duration - start) * rate * o.rateHz)) + 1);
}

/// Occlusion gaps, a bit per frame (1 thigh, 2 shank, 4 pedal): for each channel about
/// occlusionsPerMinute gaps per minute at random frames. `rng` is the optical source
/// after the frames' noise (the gaps are drawn after it).
inline std::vector<std::uint8_t> occlusionMask(const OpticalParams& o, std::size_t n, Random& rng) {
  std::vector<std::uint8_t> mask(n, 0);
  const double expected = o.occlusionsPerMinute * static_cast<double>(n) / (o.rateHz * 60.0);
  for (int channel = 0; channel < 3 && n > 0; ++channel) {
    const auto gaps = static_cast<int>(std::floor(expected + rng.uniform()));
    for (int g = 0; g < gaps; ++g) {
      const auto first = static_cast<std::size_t>(rng.uniformInt(0, static_cast<std::int64_t>(n) - 1));
      const auto len = static_cast<std::size_t>(rng.uniformInt(o.occlusionMinFrames, o.occlusionMaxFrames));
      for (std::size_t k = first; k < std::min(n, first + len); ++k) mask[k] |= static_cast<std::uint8_t>(1 << channel);
    }
  }
  return mask;
}

/// The optical frames one at a time, gaps included: sink(clockTime, time, thigh, shank,
/// pedal) per frame, occluded entries NaN. frame(t, thigh, shank, pedal) gives the true
/// rigid-body rotations and pedal position at true time t. The gaps are drawn first
/// from a copy of `rng` advanced past the frames' noise, so the frames can go out as
/// they are made (constant memory but the one-byte mask per frame).
template <class Frame, class Sink>
void generateOptical(const OpticalParams& o, double start, double duration, Random& rng, const Frame& frame,
                     Sink&& sink) {
  const double rate = 1.0 + o.clockDriftPpm * 1e-6;
  const std::size_t n = opticalFrameCount(o, start, duration);
  const double noise = o.orientationNoiseDeg * kRadPerDeg;
  Random gapRng = rng;
  gapRng.skipNormals(static_cast<std::uint64_t>(n) * ((noise > 0.0 ? 6u : 0u) + (o.pedalNoise > 0.0 ? 3u : 0u)));
  const std::vector<std::uint8_t> mask = occlusionMask(o, n, gapRng);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < n; ++k) {
    const double clockTime = static_cast<double>(k) / o.rateHz;
    const double time = start + clockTime / rate;
    Mat3<double> thigh, shank;
    Vec3<double> pedal;
    frame(time, thigh, shank, pedal);
    if (noise > 0.0) {
      thigh = thigh * expMatrix(rng.normal3() * noise);
      shank = shank * expMatrix(rng.normal3() * noise);
    }
    if (o.pedalNoise > 0.0) pedal += rng.normal3() * o.pedalNoise;
    if (mask[k] & 1) thigh.setConstant(nan);
    if (mask[k] & 2) shank.setConstant(nan);
    if (mask[k] & 4) pedal.setConstant(nan);
    sink(clockTime, time, thigh, shank, pedal);
  }
  rng = gapRng;  // where drawing the gaps after the frames leaves it
}

}  // namespace detail
}  // namespace imujoint::sim
