#pragma once
/// \file
/// The quintic smoothstep s(τ) = τ³(10 − 15τ + 6τ²) on [0, 1] and its slope
/// 30τ²(1 − τ)²: zero velocity and acceleration at both ends, so the crank's
/// spin-up and the turns of the alignment recording start and stop without a
/// jolt that the simulated accelerometer would show as a spike.
namespace imujoint::sim::detail {

/// s(τ), 0 below 0, 1 above 1.
inline double quinticStep(double tau) {
  if (tau <= 0.0) return 0.0;
  if (tau >= 1.0) return 1.0;
  return tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
}

/// ds/dτ, 0 outside (0, 1).
inline double quinticStepSlope(double tau) {
  if (tau <= 0.0 || tau >= 1.0) return 0.0;
  return 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau);
}

}  // namespace imujoint::sim::detail
