#pragma once
/// \file
/// Crank motion of a simulated session: still, a smooth spin-up, then a cadence
/// that varies slowly; the angle at any instant and the time of any angle.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "imujoint/core/types.hpp"
#include "imujoint/sim/random.hpp"
#include "imujoint/sim/session_params.hpp"
#include "imujoint/sim/smooth_step.hpp"

namespace imujoint::sim {
namespace detail {

/// Crank angle ψ(t) (rad), its rate and acceleration. Still until `start`, then a
/// quintic spin-up over `ramp` seconds to a cadence that varies slowly (a sum of four
/// sinusoids). ψ is tabulated every 10 ms by 4-point Gauss–Legendre integration of the
/// analytic rate and interpolated by cubic Hermite (error < 1e-8 rad).
class CrankMotion {
public:
  struct State {
    double angle, rate, accel;
  };

  CrankMotion(const CadenceParams& p, double start, double end, Random& rng)
      : start_(start), ramp_(p.rampSeconds), angle0_(p.startCrankDeg * kRadPerDeg) {
    const double k = 2.0 * kPi / 60.0;
    mean_ = p.targetRpm * k;
    const double amp = p.variationRpm * std::sqrt(2.0 / 4.0) * k;
    for (int j = 0; j < 4; ++j) {
      const double period = rng.uniform(p.variationMinPeriod, p.variationMaxPeriod);
      w_[j] = 2.0 * kPi / period;
      phase_[j] = rng.uniform(0.0, 2.0 * kPi);
      a_[j] = amp;
    }
    const int n = static_cast<int>(std::ceil((end - start) / kStep)) + 2;
    nodes_.resize(static_cast<std::size_t>(std::max(n, 2)));
    rates_.resize(nodes_.size());
    for (std::size_t i = 0; i < rates_.size(); ++i) rates_[i] = rateAt(start_ + kStep * static_cast<double>(i));
    nodes_[0] = angle0_;
    // Gauss–Legendre 4-point abscissae and weights on [-1, 1].
    const double x1 = 0.3399810435848563, x2 = 0.8611363115940526;
    const double w1 = 0.6521451548625461, w2 = 0.3478548451374538;
    for (std::size_t i = 1; i < nodes_.size(); ++i) {
      const double a = start_ + kStep * static_cast<double>(i - 1), h = 0.5 * kStep, c = a + h;
      const double integral = h * (w1 * (rateAt(c - h * x1) + rateAt(c + h * x1)) +
                                   w2 * (rateAt(c - h * x2) + rateAt(c + h * x2)));
      nodes_[i] = nodes_[i - 1] + integral;
    }
  }

  /// Analytic crank rate (rad/s).
  double rateAt(double t) const {
    if (t <= start_) return 0.0;
    return quinticStep((t - start_) / ramp_) * cadence(t);
  }

  State at(double t) const {
    if (t <= start_) return {angle0_, 0.0, 0.0};
    const double tau = (t - start_) / ramp_;
    const double s = quinticStep(tau), ds = quinticStepSlope(tau) / ramp_;
    double c = mean_, dc = 0.0;
    for (int j = 0; j < 4; ++j) {
      const double arg = w_[j] * (t - start_) + phase_[j];
      c += a_[j] * std::sin(arg);
      dc += a_[j] * w_[j] * std::cos(arg);
    }
    return {angle(t), s * c, ds * c + s * dc};
  }

  /// The first time ψ reaches `target` (rad), by bisection on the tabulated angle;
  /// +inf if it is never reached.
  double timeOfAngle(double target) const {
    if (target <= nodes_.front()) return start_;
    auto it = std::lower_bound(nodes_.begin(), nodes_.end(), target);
    if (it == nodes_.end()) return std::numeric_limits<double>::infinity();
    const auto i = static_cast<std::size_t>(it - nodes_.begin());  // nodes_[i-1] < target <= nodes_[i]
    double lo = start_ + kStep * static_cast<double>(i - 1), hi = lo + kStep;
    for (int k = 0; k < 60; ++k) {
      const double mid = 0.5 * (lo + hi);
      (angle(mid) < target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }

  double start() const { return start_; }
  double rampEnd() const { return start_ + ramp_; }

private:
  static constexpr double kStep = 0.01;
  double cadence(double t) const {
    double v = mean_;
    for (int j = 0; j < 4; ++j) v += a_[j] * std::sin(w_[j] * (t - start_) + phase_[j]);
    return v;
  }
  double angle(double t) const {
    const double u = (t - start_) / kStep;
    auto i = static_cast<std::size_t>(std::max(0.0, std::floor(u)));
    if (i + 1 >= nodes_.size()) i = nodes_.size() - 2;
    const double t0 = start_ + kStep * static_cast<double>(i);
    const double s = (t - t0) / kStep;
    const double p0 = nodes_[i], p1 = nodes_[i + 1];
    const double m0 = rates_[i] * kStep, m1 = rates_[i + 1] * kStep;
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1;
  }

  double start_, ramp_, angle0_, mean_ = 0.0;
  std::array<double, 4> w_{}, phase_{}, a_{};
  std::vector<double> nodes_;  // ψ at start + 10 ms · i
  std::vector<double> rates_;  // ψ̇ there
};

}  // namespace detail
}  // namespace imujoint::sim
