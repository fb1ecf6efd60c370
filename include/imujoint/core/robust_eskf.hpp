#pragma once
/// \file
/// The algorithm behind ErrorStateKalman's `robust` mode (namespace detail:
/// users reach it through ErrorStateKalman<S> with Mode::Robust).
///
/// INTERFACE CONTRACT (ErrorStateKalman depends on exactly this; keep it):
///   RobustEskfParams<S>            every field documented with unit and default; validate() throws imujoint::Error
///   RobustEskf<S>(params, ts)      checks params and ts once; derives coefficients from ts
///   reset()                        back to "not initialised"; next update() initialises from its accelerometer sample
///   update(gyro rad/s, acc m/s²)   hot path, no allocation/exceptions; inputs are finite (the caller skips non-finite)
///   orientation()                  body -> global quaternion, global z up; heading arbitrary (body x to "north" at start)
///   up()                           unit "up" axis in the body frame
///   gyroBias()                     rad/s, the current gyro offset estimate
///   initialised()
///   state() / setState(State)      the whole state, plain data
///
/// Design (docs/robust-eskf.md):
///  1. strapdown: the gyro (offset removed) is integrated into q_I, body -> a
///     quasi-inertial frame I that drifts only slowly (by the offset error);
///  2. gravity reference: each accelerometer sample is rotated into I and
///     low-passed there; linear acceleration is the derivative of a bounded
///     velocity, so its mean in an inertial frame vanishes while gravity's does
///     not. Samples whose magnitude or innovation is implausible get less weight;
///  3. tilt: q_E (I -> global, about horizontal axes only) is corrected so the
///     low-passed gravity points up; output q = q_E * q_I;
///  4. gyro offset: a Kalman filter over the offset, fed at rest by the gyro
///     itself (rest = low gyro and accelerometer deviation for a while).
#include <cmath>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint::detail {

/// The smallest rotation taking the unit vector u to +z (its axis u x z is horizontal, so it adds no
/// heading): [sqrt((1+u_z)/2), (u_y, -u_x, 0)/(2w)]; a half turn about x when u points straight down.
template <class Scalar>
inline Quat<Scalar> tiltToUp(const Vec3<Scalar>& u) {
  const Scalar c = (Scalar(1) + u.z()) / Scalar(2);
  if (!(c > Scalar(1e-6))) return Quat<Scalar>(Scalar(0), Scalar(1), Scalar(0), Scalar(0));
  const Scalar w = std::sqrt(c);
  const Scalar h = Scalar(0.5) / w;
  return Quat<Scalar>(w, u.y() * h, -u.x() * h, Scalar(0));
}

template <class Scalar>
struct RobustEskfParams {
  /// [s] time constant of the gravity reference (the accelerometer low-passed in the quasi-inertial frame)
  /// while not rotating. Longer rejects more linear acceleration, shorter follows gyro drift faster. Default 6.
  Scalar tauAcc = Scalar(6);
  /// [rad/s] angular rate at which gyro scale/misalignment errors drift the quasi-inertial frame as fast as the
  /// offset uncertainty does at rest: the reference time constant shrinks by sqrt(1 + |w|²/rateRef²).
  /// Default 5 rad/s (≈ 290 °/s, i.e. ~0.1–0.5 % scale error of a MEMS gyro against ~0.01 °/s offset drift).
  Scalar rateRef = Scalar(5);
  /// [s] integral time of the drift-rate estimate of the quasi-inertial frame (0: off). Default 10.
  Scalar tauDrift = Scalar(10);
  /// [rad/s] rest: largest deviation of the gyro from its low-passed value. Default 2 °/s.
  Scalar restGyroThreshold = Scalar(2 * kRadPerDeg);
  /// [m/s²] rest: largest deviation of the accelerometer from its low-passed value. Default 0.5.
  Scalar restAccThreshold = Scalar(0.5);
  /// [s] time both deviations must stay below threshold before rest is declared. Default 1.5.
  Scalar restMinTime = Scalar(1.5);
  /// [s] time constant of the low-pass of gyro and accelerometer used by rest detection. Default 0.5.
  Scalar tauRest = Scalar(0.5);
  /// [s] time constant with which the offset follows the low-passed gyro at rest. Default 3.
  Scalar tauBiasRest = Scalar(3);

  void validate() const {
    checkPositive(tauAcc, "tauAcc", " s");
    checkPositive(rateRef, "rateRef", " rad/s");
    IMUJOINT_CHECK(std::isfinite(tauDrift) && tauDrift >= Scalar(0), "RobustEskfParams.tauDrift = ", tauDrift,
                   " s, expected finite and >= 0 (0 turns drift estimation off)");
    checkPositive(restGyroThreshold, "restGyroThreshold", " rad/s");
    checkPositive(restAccThreshold, "restAccThreshold", " m/s^2");
    IMUJOINT_CHECK(std::isfinite(restMinTime) && restMinTime >= Scalar(0), "RobustEskfParams.restMinTime = ",
                   restMinTime, " s, expected finite and >= 0");
    checkPositive(tauRest, "tauRest", " s");
    checkPositive(tauBiasRest, "tauBiasRest", " s");
  }

private:
  static void checkPositive(Scalar v, const char* name, const char* unit) {
    IMUJOINT_CHECK(std::isfinite(v) && v > Scalar(0), "RobustEskfParams.", name, " = ", v, unit,
                   ", expected finite and > 0");
  }
};

template <class Scalar>
class RobustEskf {
public:
  using Params = RobustEskfParams<Scalar>;
  struct State {
    Quat<Scalar> qI = Quat<Scalar>::Identity();  ///< body -> quasi-inertial frame I
    Quat<Scalar> qE = Quat<Scalar>::Identity();  ///< I -> global (tilt correction)
    Vec3<Scalar> acc1 = Vec3<Scalar>::Zero();    ///< first low-pass stage of the accelerometer in I, m/s²
    Vec3<Scalar> acc2 = Vec3<Scalar>::Zero();    ///< second stage: the gravity reference in I, m/s²
    Scalar accVar = Scalar(0);                   ///< [rad²] variance of the gravity reference direction
    Vec3<Scalar> gyroBias = Vec3<Scalar>::Zero();  ///< rad/s
    Vec3<Scalar> drift = Vec3<Scalar>::Zero();     ///< rad/s, drift rate of I seen in motion (in I)
    Vec3<Scalar> restGyro = Vec3<Scalar>::Zero();  ///< low-passed gyro, rad/s
    Vec3<Scalar> restAcc = Vec3<Scalar>::Zero();   ///< low-passed accelerometer, m/s²
    Scalar restTime = Scalar(0);                   ///< [s] time both deviations stayed below threshold
    bool rest = false;
    bool initialised = false;
  };

  RobustEskf(const Params& params, Scalar ts) : params_(params), ts_(ts) {
    params_.validate();
    checkSampleTime(ts, "RobustEskf: sample time");
    // two cascaded first-order stages, each tau/2: critically damped, total time constant tauAcc
    // Kalman form of the low-pass: the reference direction random-walks by the gyro error (rest drift q0 per
    // second, plus (scale·|w|)² when rotating); measurement noise r per sample. At rest the steady gain is
    // ts/(tauAcc/2) per stage, which fixes r/q0 = (tauAcc/2)² / ts² ... choose q0 = 1 rad²/s (only the ratio matters).
    q0_ = ts;
    invRateRef2_ = Scalar(1) / (params_.rateRef * params_.rateRef);
    rAcc_ = (params_.tauAcc / Scalar(2)) * (params_.tauAcc / Scalar(2)) / ts;
    kDrift_ = params_.tauDrift > Scalar(0) ? ts / params_.tauDrift : Scalar(0);
    kRest_ = Scalar(1) - std::exp(-ts / params_.tauRest);
    kBiasRest_ = Scalar(1) - std::exp(-ts / params_.tauBiasRest);
  }

  void reset() { state_ = State{}; }

  void update(const Vec3<Scalar>& gyro, const Vec3<Scalar>& acc) {
    State& s = state_;
    if (!s.initialised) {
      s = State{};
      s.qI = tiltToUp<Scalar>(acc.normalized());
      s.acc1 = s.acc2 = s.qI * acc;
      s.accVar = q0_ * Scalar(1e6);
      s.restGyro = gyro;
      s.restAcc = acc;
      s.initialised = true;
      return;
    }
    // 1. strapdown
    s.qI = s.qI * expQuaternion<Scalar>((gyro - s.gyroBias) * ts_);
    if (kDrift_ > Scalar(0)) {
      const Vec3<Scalar> h = s.drift * (ts_ / Scalar(2));
      s.qI = Quat<Scalar>(Scalar(1), h.x(), h.y(), h.z()) * s.qI;
    }
    s.qI.normalize();
    // 2. gravity reference in I
    const Vec3<Scalar> accI = s.qI * acc;
    const Vec3<Scalar> w = gyro - s.gyroBias;
    s.accVar += q0_ * (Scalar(1) + w.squaredNorm() * invRateRef2_);
    const Scalar k = s.accVar / (s.accVar + rAcc_);
    s.accVar *= Scalar(1) - k;
    s.acc1 += k * (accI - s.acc1);
    s.acc2 += k * (s.acc1 - s.acc2);
    // 3. tilt correction: rotate q_E so that q_E * acc2 points up (rotation about a horizontal axis)
    Vec3<Scalar> u = s.qE * s.acc2;
    u.normalize();
    const Quat<Scalar> corr = tiltToUp<Scalar>(u);
    s.qE = corr * s.qE;
    if (kDrift_ > Scalar(0)) {
      const Vec3<Scalar> rho = s.qE.conjugate() * Vec3<Scalar>(corr.x(), corr.y(), Scalar(0));  // half rotation vector, in I
      s.drift += (Scalar(2) * kDrift_ / ts_) * rho;
    }
    s.qE.normalize();
    // 4. rest detection and offset at rest
    s.restGyro += kRest_ * (gyro - s.restGyro);
    s.restAcc += kRest_ * (acc - s.restAcc);
    const bool still = (gyro - s.restGyro).squaredNorm() < params_.restGyroThreshold * params_.restGyroThreshold &&
                       (acc - s.restAcc).squaredNorm() < params_.restAccThreshold * params_.restAccThreshold;
    s.restTime = still ? s.restTime + ts_ : Scalar(0);
    s.rest = s.restTime >= params_.restMinTime;
    if (s.rest) {
      s.gyroBias += kBiasRest_ * (s.restGyro - s.gyroBias);
      s.drift *= Scalar(1) - kBiasRest_;
    }
  }

  Quat<Scalar> orientation() const { return state_.qE * state_.qI; }
  Vec3<Scalar> up() const { return orientation().conjugate() * Vec3<Scalar>::UnitZ(); }
  Vec3<Scalar> gyroBias() const { return state_.gyroBias; }
  bool initialised() const { return state_.initialised; }
  bool rest() const { return state_.rest; }
  const State& state() const { return state_; }
  void setState(const State& s) { state_ = s; }
  const Params& params() const { return params_; }

private:
  Params params_;
  Scalar ts_;
  Scalar q0_{}, invRateRef2_{}, rAcc_{}, kDrift_{}, kRest_{}, kBiasRest_{};
  State state_;
};

}  // namespace imujoint::detail
