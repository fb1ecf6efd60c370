#pragma once
/// \file
/// Platform-independent random numbers for the simulator.
///
/// The standard distributions (std::normal_distribution, std::uniform_real_distribution)
/// are implementation-defined, so the same seed would give different sessions with
/// different standard libraries. Only the engine (std::mt19937_64, fully specified by
/// the standard) is used here; every distribution is written out from its raw 64-bit
/// output, so a seed gives the same numbers everywhere.
#include <cmath>
#include <cstdint>
#include <random>

#include "imujoint/core/angles.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint::sim {

/// splitmix64 finaliser: turns (seed, stream tag) into well-mixed, unrelated engine seeds,
/// so each part of the simulation draws from its own engine and changing one part's
/// parameters does not reshuffle the others.
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// A seeded random source with explicitly implemented distributions.
class Random {
public:
  /// seed: the user's seed; stream: a tag naming the part of the simulation that draws.
  Random(std::uint64_t seed, std::uint64_t stream) : engine_(splitmix64(seed ^ splitmix64(stream + 1))) {}

  /// Uniform in [0, 1): the top 53 bits of one engine output.
  double uniform() { return static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0); }
  /// Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  /// Uniform integer in [lo, hi] (both included; hi >= lo).
  std::int64_t uniformInt(std::int64_t lo, std::int64_t hi) {
    const double span = static_cast<double>(hi - lo + 1);
    auto k = static_cast<std::int64_t>(uniform() * span);
    if (k > hi - lo) k = hi - lo;  // guards the rounding of uniform() * span to span
    return lo + k;
  }
  /// Standard normal, Box–Muller (the second value of each pair is kept for the next call).
  double normal() {
    if (hasSpare_) {
      hasSpare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double phi = 2.0 * kPi * u2;
    spare_ = r * std::sin(phi);
    hasSpare_ = true;
    return r * std::cos(phi);
  }
  /// Advances the source exactly as `count` calls of normal() would, without computing
  /// them (a pair costs two engine outputs): so a later part of a stream can be drawn
  /// before an earlier one, as the optical gaps are (sim/optical_model.hpp).
  void skipNormals(std::uint64_t count) {
    if (count > 0 && hasSpare_) {
      hasSpare_ = false;
      --count;
    }
    engine_.discard(2 * (count / 2));
    if (count % 2 == 1) normal();  // draws the last pair and keeps its spare, as normal() would
  }
  /// Three independent standard normals.
  Vec3<double> normal3() {
    const double a = normal();
    const double b = normal();
    const double c = normal();
    return {a, b, c};
  }
  /// A unit vector uniform on the sphere (normalised Gaussian vector).
  Vec3<double> unitVector() {
    for (;;) {
      const Vec3<double> v = normal3();
      const double n = v.norm();
      if (n > 1e-6) return v / n;
    }
  }
  /// A rotation about a uniformly random axis by an angle uniform in [minAngle, maxAngle] (rad).
  Mat3<double> rotation(double minAngle, double maxAngle) {
    const Vec3<double> axis = unitVector();
    const double angle = uniform(minAngle, maxAngle);
    return expMatrix(axis * angle);
  }

private:
  std::mt19937_64 engine_;
  bool hasSpare_ = false;
  double spare_ = 0.0;
};

}  // namespace imujoint::sim
