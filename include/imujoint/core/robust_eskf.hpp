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
/// PLACEHOLDER IMPLEMENTATION: gyro integration plus a fixed-gain tilt
/// correction, to be replaced by the real robust design.
#include <cmath>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint::detail {

template <class Scalar>
struct RobustEskfParams {
  Scalar tiltGain = Scalar(0.01);  ///< [1/s] placeholder correction rate. Default 0.01.

  void validate() const {
    IMUJOINT_CHECK(std::isfinite(tiltGain) && tiltGain >= Scalar(0), "RobustEskfParams.tiltGain = ", tiltGain,
                   ", expected finite and >= 0");
  }
};

template <class Scalar>
class RobustEskf {
public:
  using Params = RobustEskfParams<Scalar>;
  struct State {
    Quat<Scalar> orientation = Quat<Scalar>::Identity();  ///< body -> global
    Vec3<Scalar> gyroBias = Vec3<Scalar>::Zero();         ///< rad/s
    bool initialised = false;
  };

  RobustEskf(const Params& params, Scalar ts) : params_(params), ts_(ts) {
    params_.validate();
    checkSampleTime(ts, "RobustEskf: sample time");
  }

  void reset() { state_ = State{}; }

  void update(const Vec3<Scalar>& gyro, const Vec3<Scalar>& acc) {
    if (!state_.initialised) {
      state_.orientation = Quat<Scalar>::FromTwoVectors(acc, Vec3<Scalar>::UnitZ());
      state_.initialised = true;
      return;
    }
    state_.orientation = (state_.orientation * expQuaternion<Scalar>((gyro - state_.gyroBias) * ts_)).normalized();
    const Vec3<Scalar> accGlobal = state_.orientation * acc;
    const Vec3<Scalar> correction = accGlobal.normalized().cross(Vec3<Scalar>::UnitZ()) * (params_.tiltGain * ts_);
    state_.orientation = (expQuaternion<Scalar>(correction) * state_.orientation).normalized();
  }

  Quat<Scalar> orientation() const { return state_.orientation; }
  Vec3<Scalar> up() const { return state_.orientation.conjugate() * Vec3<Scalar>::UnitZ(); }
  Vec3<Scalar> gyroBias() const { return state_.gyroBias; }
  bool initialised() const { return state_.initialised; }
  const State& state() const { return state_; }
  void setState(const State& s) { state_ = s; }
  const Params& params() const { return params_; }

private:
  Params params_;
  Scalar ts_;
  State state_;
};

}  // namespace imujoint::detail
