#pragma once
/// \file
/// RobustEskf<S>: our own robust 6D orientation filter (gyroscope +
/// accelerometer), the default mode of ErrorStateKalman. Same interface and
/// frames as ImufilterEskf: inputs in the body frame (gyro rad/s, accelerometer
/// m/s² with the physical sign); orientation() body -> global with z up, heading
/// arbitrary (body x to "north" at the first sample); up() the global z axis in
/// the body frame. Unusable samples (non-finite or beyond the physical limits of
/// orientation_batch.hpp) and a zero first accelerometer sample are skipped,
/// leave the state exactly as it was, and are counted.
///
/// Design (docs/robust-eskf.md has the equations and the evidence):
///  1. Strapdown: the gyro, less its offset, is integrated into q_I: body -> a
///     quasi-inertial frame I that drifts only by the gyro errors (with the
///     two-sample coning correction).
///  2. Gravity reference: every accelerometer sample is rotated into I and
///     low-passed there (three equal first-order stages). Linear acceleration is
///     the derivative of a bounded velocity, so its mean over seconds in an
///     inertial frame vanishes while gravity's does not: the low-passed vector is
///     gravity. Its gain comes from a scalar Kalman filter: the reference
///     direction random-walks by the gyro error (offset uncertainty at rest, plus
///     an uncertainty that grows with the angle turned through, for scale and
///     misalignment errors), against a fixed linear-acceleration noise, and a
///     smaller one at rest. So the time constant shortens when the sensor turns
///     fast (the gyro is then the weak part) and is long otherwise.
///  3. Tilt: q_E (I -> global, rotations about horizontal axes only) is turned
///     each sample so that the reference points up; output q = q_E * q_I.
///  4. Gyro offset: at rest (gyro and accelerometer within thresholds of their
///     low-pass for a while) the low-passed gyro is the offset. In motion the
///     tilt corrections are integrated into a motion drift rate (the integral
///     part of a PI loop), released again at rest. A body-frame offset reaches
///     the reference through the same three-stage low-pass, so the corrections
///     are mapped to the body frame with the low-passed body -> I rotation (the
///     true regressor), not the current one: components that turn with the body
///     faster than the reference can follow are then (correctly) seen as
///     unobservable instead of feeding back with the wrong phase, which made a
///     steady 60 °/s turn diverge. Only the horizontal part is used. The
///     integral time grows with the time in motion (a running mean of the
///     corrections) from tauAcc up to tauDrift.
#include <algorithm>
#include <cmath>

#include <cstdint>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/orientation/orientation_batch.hpp"

namespace imujoint {
namespace detail {

/// The smallest rotation taking the unit vector u to +z. Its axis u x z is
/// horizontal, so it adds no heading: [sqrt((1+u_z)/2), (u_y, -u_x, 0)/(2w)];
/// a half turn about x when u points straight down.
template <class Scalar>
inline Quat<Scalar> tiltToUp(const Vec3<Scalar>& u) {
  const Scalar c = (Scalar(1) + u.z()) / Scalar(2);
  if (!(c > Scalar(1e-6))) return Quat<Scalar>(Scalar(0), Scalar(1), Scalar(0), Scalar(0));
  const Scalar w = std::sqrt(c);
  const Scalar h = Scalar(0.5) / w;
  return Quat<Scalar>(w, u.y() * h, -u.x() * h, Scalar(0));
}

/// Brings a quaternion that is unit up to rounding back to unit length without a square root
/// (one Newton step for 1/|q|: exact to O((|q|²-1)²)).
template <class Scalar>
inline void renormalise(Quat<Scalar>& q) {
  q.coeffs() *= (Scalar(3) - q.squaredNorm()) / Scalar(2);
}

}  // namespace detail

/// Parameters of RobustEskf; every time constant in seconds, so the same values
/// hold at any sample rate.
template <class Scalar>
struct RobustEskfParams {
  /// [s] time constant of the gravity reference in motion while not turning: the sum of its three
  /// stages. Longer rejects more linear acceleration, shorter follows gyro errors faster. Default 6.
  Scalar tauAcc = Scalar(6);
  /// [s] time constant of the gravity reference at rest (the accelerometer then measures gravity
  /// only, up to its noise). Default 1.
  Scalar tauAccRest = Scalar(1);
  /// [rad/s] turn rate at which the uncertainty the gyro's scale/misalignment errors add to the
  /// quasi-inertial frame equals the offset's: the process noise is q0·(1 + |w|/rateRef), i.e. it
  /// grows with the angle turned through. Default 5 rad/s (≈ 290 °/s).
  Scalar rateRef = Scalar(5);
  /// [s] longest integral time of the motion drift rate (the gyro offset seen in motion, from the tilt
  /// corrections): after rest it grows with the time in motion, from tauAcc up to this; 0 turns the
  /// drift estimate off. Default 10.
  Scalar tauDrift = Scalar(10);
  /// [rad/s] rest: largest deviation of a gyro sample from the low-passed gyro, and largest low-passed
  /// gyro (so an offset above it is not learnt at rest). Default 2 °/s.
  Scalar restGyroThreshold = Scalar(2 * kRadPerDeg);
  /// [m/s²] rest: largest deviation of an accelerometer sample from the low-passed one. Default 0.5.
  Scalar restAccThreshold = Scalar(0.5);
  /// [s] time both deviations must stay below threshold before rest is declared. Default 1.5.
  Scalar restMinTime = Scalar(1.5);
  /// [s] time constant of the gyro/accelerometer low-pass used for rest detection. Default 0.5.
  Scalar tauRest = Scalar(0.5);
  /// [s] time constant with which the offset follows the low-passed gyro at rest (and the motion
  /// drift rate is released). Default 3.
  Scalar tauBiasRest = Scalar(3);

  void validate() const {
    checkPositive(tauAcc, "tauAcc", " s");
    checkPositive(tauAccRest, "tauAccRest", " s");
    checkPositive(rateRef, "rateRef", " rad/s");
    IMUJOINT_CHECK(std::isfinite(tauDrift) && tauDrift >= Scalar(0), "RobustEskfParams.tauDrift = ", tauDrift,
                   " s, expected finite and >= 0 (0 turns the motion drift estimate off)");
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
  using ScalarType = Scalar;
  using Params = RobustEskfParams<Scalar>;
  using Batch = OrientationBatch<Scalar>;
  /// The whole state, plain data.
  struct State {
    Quat<Scalar> qI = Quat<Scalar>::Identity();     ///< body -> quasi-inertial frame I
    Quat<Scalar> qE = Quat<Scalar>::Identity();     ///< I -> global: the tilt correction
    Vec3<Scalar> stage1 = Vec3<Scalar>::Zero();     ///< gravity reference, first low-pass stage (in I), m/s²
    Vec3<Scalar> stage2 = Vec3<Scalar>::Zero();     ///< second stage, m/s²
    Vec3<Scalar> gravityI = Vec3<Scalar>::Zero();   ///< third stage: the gravity reference in I, m/s²
    Scalar refVariance = Scalar(0);                 ///< Kalman variance of the reference (units of q0·s)
    Mat3<Scalar> rot1 = Mat3<Scalar>::Identity();   ///< body -> I rotation matrix, first low-pass stage
    Mat3<Scalar> rot2 = Mat3<Scalar>::Identity();   ///< second stage
    Mat3<Scalar> rot3 = Mat3<Scalar>::Identity();   ///< third stage: the drift estimate's regressor
    Vec3<Scalar> gyroBias = Vec3<Scalar>::Zero();   ///< rad/s, offset measured at rest
    Vec3<Scalar> motionDrift = Vec3<Scalar>::Zero();  ///< rad/s, extra offset seen in motion
    Vec3<Scalar> prevInc = Vec3<Scalar>::Zero();    ///< previous strapdown increment, rad
    Vec3<Scalar> restGyro = Vec3<Scalar>::Zero();   ///< low-passed gyro, rad/s
    Vec3<Scalar> restAcc = Vec3<Scalar>::Zero();    ///< low-passed accelerometer, m/s²
    Scalar restTime = Scalar(0);                    ///< [s] time both deviations stayed below threshold
    Scalar motionTime = Scalar(0);                  ///< [s] time in motion (with a reference) since the last rest
    Vec3<Scalar> angularVelocity = Vec3<Scalar>::Zero();  ///< rad/s, gyro minus the offset used in the last step
    std::uint64_t skippedSamples = 0;               ///< unusable samples since construction / reset
    bool rest = false;
    bool initialised = false;
  };

  /// ts: seconds between samples (finite, > 0). Checks params once and derives
  /// every coefficient from ts.
  RobustEskf(const Params& params, Scalar ts) : params_(params), ts_(ts) {
    params_.validate();
    detail::checkSampleTime(ts, "RobustEskf: sample time");
    // Scalar Kalman filter of the reference: variance += q0·ts·(1 + |w|/rateRef) per sample, gain
    // k = P/(P + r). Only the ratio r/q0 matters (q0 = 1): with a constant q the steady gain is
    // k ≈ ts·sqrt(q0/(r·ts)), so r = tauStage²/ts makes each stage a first-order low-pass of time
    // constant tauStage = tau/3 (the same in seconds at any sample rate).
    const Scalar stageMotion = params_.tauAcc / Scalar(3);
    const Scalar stageRest = params_.tauAccRest / Scalar(3);
    rMotion_ = stageMotion * stageMotion / ts;
    rRest_ = stageRest * stageRest / ts;
    invRateRef_ = Scalar(1) / params_.rateRef;
    kRest_ = Scalar(1) - std::exp(-ts / params_.tauRest);
    kBiasRest_ = Scalar(1) - std::exp(-ts / params_.tauBiasRest);
  }

  /// Construct from a sample rate in Hz (finite, > 0).
  static RobustEskf withRate(const Params& params, Scalar rateHz) {
    detail::checkSampleRate(rateHz, "RobustEskf");
    return RobustEskf(params, Scalar(1) / rateHz);
  }

  /// Back to "not started" (the skip counter is cleared too); the next usable
  /// sample initialises the tilt from its accelerometer reading.
  void reset() { state_ = State{}; }

  /// One sample: gyro (rad/s) and accelerometer (m/s², physical sign), body frame.
  /// Returns false (and counts it) when the sample was skipped.
  template <class DG, class DA>
  bool update(const Eigen::MatrixBase<DG>& gyroIn, const Eigen::MatrixBase<DA>& accIn) {
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DG, 3)
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DA, 3)
    const Vec3<Scalar> gyro = gyroIn.template cast<Scalar>();
    const Vec3<Scalar> acc = accIn.template cast<Scalar>();
    State& s = state_;
    if (IMUJOINT_UNLIKELY(!detail::usableImuSample(gyro, acc) || (!s.initialised && !(acc.squaredNorm() > Scalar(0))))) {
      ++s.skippedSamples;
      return false;
    }
    s.angularVelocity = gyro - gyroOffset();
    if (IMUJOINT_UNLIKELY(!s.initialised)) {
      initialise(gyro, acc);
      return true;
    }
    step(gyro, acc);
    return true;
  }

  /// Runs update() on every row of N×3 gyro and acc (same N) from the current
  /// state, and returns every sample's orientation and up axis.
  template <class DG, class DA>
  Batch batch(const Eigen::MatrixBase<DG>& gyro, const Eigen::MatrixBase<DA>& acc) {
    return detail::runBatch(*this, gyro, acc, "RobustEskf::batch");
  }

  /// Orientation body -> global (z up); identity before the first sample.
  Quat<Scalar> orientation() const { return state_.qE * state_.qI; }
  /// The same rotation as a matrix (body -> global).
  Mat3<Scalar> matrix() const { return orientation().toRotationMatrix(); }
  /// Unit "up" axis (global z) in the body frame; +z before the first sample.
  Vec3<Scalar> up() const { return orientation().conjugate() * Vec3<Scalar>::UnitZ(); }
  /// The gyro offset used now, rad/s, body frame: the rest estimate plus the drift seen in motion.
  Vec3<Scalar> gyroOffset() const { return state_.gyroBias + state_.motionDrift; }
  /// Angular velocity of the last used sample, rad/s: the gyro minus the offset it was integrated with.
  Vec3<Scalar> angularVelocity() const { return state_.angularVelocity; }
  /// True once a usable sample has started the filter.
  bool initialised() const { return state_.initialised; }
  /// True while rest is detected (the offset is then being measured).
  bool rest() const { return state_.rest; }
  /// Samples skipped since construction / reset (unusable, or zero first accelerometer).
  std::uint64_t skippedSamples() const { return state_.skippedSamples; }
  const State& state() const { return state_; }
  void setState(const State& s) { state_ = s; }
  const Params& params() const { return params_; }
  Scalar sampleTime() const { return ts_; }

private:
  /// One step of the design above on a usable sample of an initialised filter.
  void step(const Vec3<Scalar>& gyro, const Vec3<Scalar>& acc) {
    State& s = state_;
    // 1. strapdown, body frame increment. The two-sample coning term θ_prev × θ / 12 is the second-order
    // part of the rotation vector when the rate's axis changes within the sample (the Bortz equation with
    // the rate linear between samples; no constant to tune). It matters at low rates and fast turns.
    const Vec3<Scalar> rate = gyro - s.gyroBias - s.motionDrift;
    const Vec3<Scalar> inc = rate * ts_;
    s.qI = s.qI * expQuaternion(inc + s.prevInc.cross(inc) / Scalar(12));
    s.prevInc = inc;
    detail::renormalise(s.qI);

    // 2. gravity reference in I: Kalman gain from the gyro error model, three equal stages
    s.refVariance += ts_ * (Scalar(1) + rate.norm() * invRateRef_);
    const Scalar k = s.refVariance / (s.refVariance + (s.rest ? rRest_ : rMotion_));
    s.refVariance *= Scalar(1) - k;
    const Vec3<Scalar> accI = s.qI * acc;
    s.stage1 += k * (accI - s.stage1);
    s.stage2 += k * (s.stage1 - s.stage2);
    s.gravityI += k * (s.stage2 - s.gravityI);
    // the same three stages applied to the body -> I rotation: the regressor of the drift estimate (4a)
    const Mat3<Scalar> rotI = s.qI.toRotationMatrix();
    s.rot1 += k * (rotI - s.rot1);
    s.rot2 += k * (s.rot1 - s.rot2);
    s.rot3 += k * (s.rot2 - s.rot3);

    // 3. tilt: turn q_E (about a horizontal axis) so that q_E * gravityI points up. (No reference at all,
    // e.g. free fall from the first sample on: gyro only.)
    const Vec3<Scalar> up = s.qE * s.gravityI;
    const Scalar upNorm = up.norm();
    if (upNorm > Scalar(1e-3)) {
      const Quat<Scalar> corr = detail::tiltToUp<Scalar>(up / upNorm);
      s.qE = corr * s.qE;
      detail::renormalise(s.qE);

      // 4a. motion drift: the correction, seen as a missing body-frame rotation, integrated (the PI loop's
      // I part). corr = [w, v], v = half the (global, horizontal) rotation vector; taken into I, then to the
      // body frame with the low-passed rotation rot3: the reference saw the offset through that low-pass.
      if (params_.tauDrift > Scalar(0) && !s.rest) {
        const Vec3<Scalar> missing =
            s.rot3.transpose() * (s.qE.conjugate() * Vec3<Scalar>(Scalar(2) * corr.x(), Scalar(2) * corr.y(), Scalar(0)));
        // Integral time: the drift is released at rest, so at the start of motion it knows nothing and
        // averages the corrections seen so far (1/t, the Kalman gain for a constant without a prior), up to a
        // memory of tauDrift (the offset wanders). Never shorter than the reference's own time constant
        // tauAcc: the loop compares the gyro with that reference, and a faster integral would underdamp it
        // (damping ½·sqrt(T/tauAcc) >= ½).
        if (s.motionTime < params_.tauDrift) s.motionTime += ts_;  // (capped: no float stall in long runs)
        const Scalar integralTime = std::min(params_.tauDrift, std::max(params_.tauAcc, s.motionTime));
        s.motionDrift -= missing / integralTime;
      }
    }

    // 4b. rest detection; at rest the low-passed gyro is the offset
    s.restGyro += kRest_ * (gyro - s.restGyro);
    s.restAcc += kRest_ * (acc - s.restAcc);
    const Scalar gThr = params_.restGyroThreshold, aThr = params_.restAccThreshold;
    // still: every sample close to the low-pass, and the low-passed gyro itself small (a gyro at rest reads
    // only its offset; without this a constant turn would pass for rest and be learnt as offset)
    const bool still = (gyro - s.restGyro).squaredNorm() < gThr * gThr && s.restGyro.squaredNorm() < gThr * gThr &&
                       (acc - s.restAcc).squaredNorm() < aThr * aThr;
    s.restTime = still ? s.restTime + ts_ : Scalar(0);
    s.rest = s.restTime >= params_.restMinTime;
    if (s.rest) {
      s.motionTime = Scalar(0);
      s.gyroBias += kBiasRest_ * (s.restGyro - s.gyroBias);
      s.motionDrift *= Scalar(1) - kBiasRest_;
    }
  }

  void initialise(const Vec3<Scalar>& gyro, const Vec3<Scalar>& acc) {
    State& s = state_;
    const std::uint64_t skipped = s.skippedSamples;
    s = State{};
    s.skippedSamples = skipped;
    const Scalar n = acc.norm();
    s.qI = n > Scalar(0) ? detail::tiltToUp<Scalar>(acc / n) : Quat<Scalar>::Identity();
    s.stage1 = s.stage2 = s.gravityI = s.qI * acc;
    s.rot1 = s.rot2 = s.rot3 = s.qI.toRotationMatrix();
    s.refVariance = Scalar(1e6) * ts_;  // no prior: the first samples set the reference
    s.restGyro = gyro;
    s.restAcc = acc;
    s.initialised = true;
  }

  Params params_;
  Scalar ts_;
  Scalar rMotion_{}, rRest_{}, invRateRef_{}, kRest_{}, kBiasRest_{};
  State state_;
};

using RobustEskff = RobustEskf<float>;
using RobustEskfd = RobustEskf<double>;

}  // namespace imujoint
