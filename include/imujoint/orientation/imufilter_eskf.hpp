#pragma once
/// \file
/// ImufilterEskf<S>: an independent implementation of the error-state Kalman
/// filter the paper used (MATLAB imufilter, paper §2.2 and §3.4; the equations
/// in our words are in docs/eskf.md). 9-value error state: orientation error
/// (rad), gyroscope-offset error (rad/s), linear-acceleration error (m/s²).
///
/// Frames of every public output (as for every filter in orientation/):
///  - inputs in the sensor (body) frame: gyro rad/s, accelerometer m/s² with the
///    PHYSICAL sign (+9.81 on the axis that points up at rest);
///  - orientation(): body -> global, global z UP (ENU-like). The heading is not
///    observable without a magnetometer: at the first sample "north" is the
///    horizontal projection of the body x axis (MATLAB's choice), so only the
///    tilt is comparable between two filters;
///  - up(): the unit global z axis expressed in the body frame (q⁻¹·e_z).
///
/// Internally the filter runs MATLAB's equations in MATLAB's frames: navigation
/// frame NED, accelerometer with MATLAB's sign (at rest it reads +9.81 along
/// "down", i.e. the negated physical reading), and a quaternion that, read as a
/// Hamilton point rotation, maps body -> NED (MATLAB's "frame" rotation NED ->
/// body is the same four numbers). The outputs are converted once:
/// q_ENU = q_(NED->ENU) ⊗ q_NED, up = -down.
///
/// Unusable samples (non-finite or beyond the physical limits of
/// orientation_batch.hpp) are skipped: the state is left exactly as it was and
/// skippedSamples() counts them. A first accelerometer sample of zero length
/// cannot start the filter and is skipped (and counted) the same way.
#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/error.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/core/window_statistics.hpp"
#include "imujoint/orientation/orientation_batch.hpp"

namespace imujoint {

/// Parameters of ImufilterEskf. Variances are per axis (the filter uses
/// scalar·I₃). Defaults are MATLAB's defaults.
template <class Scalar>
struct ImufilterEskfParams {
  // MATLAB property names in brackets.
  /// [AccelerometerNoise] (m/s²)². Default 1.924722e-4.
  Scalar accelerometerNoise = Scalar(1.924722e-4);
  /// [GyroscopeNoise] (rad/s)². Default 9.1385e-5.
  Scalar gyroscopeNoise = Scalar(9.1385e-5);
  /// [GyroscopeDriftNoise] (rad/s)². Default 3.0462e-13 (the paper: 2e-9).
  Scalar gyroscopeDriftNoise = Scalar(3.0462e-13);
  /// [LinearAccelerationNoise] (m/s²)². Default 9.62361e-3.
  Scalar linearAccelerationNoise = Scalar(9.62361e-3);
  /// [LinearAccelerationDecayFactor] ν, unitless, in [0, 1). Default 0.5 (the paper: 0.25).
  Scalar linearAccelerationDecay = Scalar(0.5);
  /// Initial error covariance, orientation part, rad². Default 6.0923e-6 (MATLAB's).
  Scalar initialOrientationVariance = Scalar(6.0923e-6);
  /// Initial error covariance, gyro-offset part, (rad/s)². Default 7.6154e-5 (MATLAB's).
  Scalar initialGyroOffsetVariance = Scalar(7.6154e-5);
  /// Initial error covariance, linear-acceleration part, (m/s²)². Default 9.6236e-3 (MATLAB's).
  Scalar initialLinearAccelerationVariance = Scalar(9.6236e-3);
  /// Length of the predicted gravity vector, m/s². Default 9.81: recent MATLAB
  /// releases scale the predicted "down" axis by 9.81 so that it is compared
  /// with the accelerometer in m/s², consistent with the noise variances in
  /// (m/s²)²; an older release compared it against a unit vector (set 1 to
  /// reproduce that: the 8.81 m/s² radial mismatch then ends up in the
  /// linear-acceleration state). See docs/eskf.md.
  Scalar gravityScaling = Scalar(9.81);

  /// Throws imujoint::Error naming the first bad field.
  void validate() const {
    checkVariance(accelerometerNoise, "accelerometerNoise");
    checkVariance(gyroscopeNoise, "gyroscopeNoise");
    checkVariance(gyroscopeDriftNoise, "gyroscopeDriftNoise");
    checkVariance(linearAccelerationNoise, "linearAccelerationNoise");
    checkVariance(initialOrientationVariance, "initialOrientationVariance");
    checkVariance(initialGyroOffsetVariance, "initialGyroOffsetVariance");
    checkVariance(initialLinearAccelerationVariance, "initialLinearAccelerationVariance");
    // Qv = (accelerometerNoise + linearAccelerationNoise + ...)·I must be invertible.
    IMUJOINT_CHECK(accelerometerNoise + linearAccelerationNoise > Scalar(0),
                   "ImufilterEskf params: accelerometerNoise + linearAccelerationNoise = 0; expected > 0 "
                   "(the measurement covariance must be invertible)");
    IMUJOINT_CHECK(std::isfinite(linearAccelerationDecay) && linearAccelerationDecay >= Scalar(0) &&
                       linearAccelerationDecay < Scalar(1),
                   "ImufilterEskf params: linearAccelerationDecay = ", linearAccelerationDecay,
                   ", expected a finite value in [0, 1)");
    IMUJOINT_CHECK(std::isfinite(gravityScaling) && gravityScaling > Scalar(0),
                   "ImufilterEskf params: gravityScaling = ", gravityScaling,
                   " m/s^2, expected finite and > 0 (9.81, or 1 for the older unit-vector variant)");
  }

private:
  static void checkVariance(Scalar v, const char* name) {
    IMUJOINT_CHECK(std::isfinite(v), "ImufilterEskf params: ", name, " = ", v,
                   " is not finite; expected a finite variance >= 0");
    IMUJOINT_CHECK(v >= Scalar(0), "ImufilterEskf params: ", name, " = ", v,
                   " is a negative variance; expected >= 0");
  }
};

template <class Scalar>
class ImufilterEskf {
public:
  using ScalarType = Scalar;
  using Params = ImufilterEskfParams<Scalar>;
  using Batch = OrientationBatch<Scalar>;

  /// The whole state, plain data. The error covariance is
  /// kept in the form step 11 of docs/eskf.md rebuilds it in: per axis i the
  /// diagonal entries (i,i), (i+3,i+3), (i+6,i+6) and the cross term (i,i+3);
  /// every other entry of the 9×9 matrix is zero, exactly.
  struct State {
    Quat<Scalar> orientationNed = Quat<Scalar>::Identity();  ///< body -> NED (MATLAB's frame quaternion)
    Vec3<Scalar> gyroOffset = Vec3<Scalar>::Zero();          ///< rad/s, body frame
    Vec3<Scalar> linearAcceleration = Vec3<Scalar>::Zero();  ///< m/s², body frame, MATLAB's sign
    Vec3<Scalar> qwOrientation = Vec3<Scalar>::Zero();       ///< Qw(i,i), rad²
    Vec3<Scalar> qwGyroOffset = Vec3<Scalar>::Zero();        ///< Qw(i+3,i+3), (rad/s)²
    Vec3<Scalar> qwCross = Vec3<Scalar>::Zero();             ///< Qw(i,i+3) = Qw(i+3,i), rad²/s
    Vec3<Scalar> qwLinearAcceleration = Vec3<Scalar>::Zero();  ///< Qw(i+6,i+6), (m/s²)²
    Vec3<Scalar> angularVelocity = Vec3<Scalar>::Zero();  ///< rad/s, gyro minus the offset used in the last step
    std::uint64_t skippedSamples = 0;  ///< unusable samples since construction / reset
    bool initialised = false;
  };

  /// sampleTime: seconds between samples (finite, > 0). Checks params once and
  /// derives the constant parts of the covariances (docs/eskf.md steps 11-12).
  ImufilterEskf(const Params& params, Scalar sampleTime) : params_(checked(params, sampleTime)), ts_(sampleTime) {
    const Scalar ts2 = ts_ * ts_;
    qv_ = params_.accelerometerNoise + params_.linearAccelerationNoise +
          ts2 * (params_.gyroscopeDriftNoise + params_.gyroscopeNoise);
    attitudeGrowth_ = ts2 * (params_.gyroscopeDriftNoise + params_.gyroscopeNoise);
    decay2_ = params_.linearAccelerationDecay * params_.linearAccelerationDecay;
    reset();
  }

  /// Construct from a sample rate in Hz (finite, > 0).
  static ImufilterEskf withRate(const Params& params, Scalar rateHz) {
    detail::checkSampleRate(rateHz, "ImufilterEskf");
    return ImufilterEskf(params, Scalar(1) / rateHz);
  }

  /// Back to "not started": the next usable sample initialises the tilt.
  /// The skip counter is cleared too.
  void reset() {
    imu_ = State{};
    imu_.qwOrientation.setConstant(params_.initialOrientationVariance);
    imu_.qwGyroOffset.setConstant(params_.initialGyroOffsetVariance);
    imu_.qwLinearAcceleration.setConstant(params_.initialLinearAccelerationVariance);
  }

  /// One sample: gyro (rad/s) and accelerometer (m/s², physical sign), body frame.
  /// Returns false (and counts it) when the sample was skipped.
  template <class DG, class DA>
  bool update(const Eigen::MatrixBase<DG>& gyro, const Eigen::MatrixBase<DA>& acc) {
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DG, 3)
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DA, 3)
    const Vec3<Scalar> g = gyro.template cast<Scalar>();
    const Vec3<Scalar> a = acc.template cast<Scalar>();
    if (IMUJOINT_UNLIKELY(!detail::usableImuSample(g, a) || (!imu_.initialised && !(a.squaredNorm() > Scalar(0))))) {
      ++imu_.skippedSamples;
      return false;
    }
    imu_.angularVelocity = g - imu_.gyroOffset;
    step(g, a);
    return true;
  }

  /// Runs update() on every row of N×3 gyro and acc (same N) from the current
  /// state, and returns every sample's orientation and up axis.
  template <class DG, class DA>
  Batch batch(const Eigen::MatrixBase<DG>& gyro, const Eigen::MatrixBase<DA>& acc) {
    return detail::runBatch(*this, gyro, acc, "ImufilterEskf::batch");
  }

  /// Orientation body -> global (z up); identity before the first sample.
  Quat<Scalar> orientation() const {
    // NED -> ENU: (x, y, z) -> (y, x, -z), the half turn about (1, 1, 0)/√2.
    const Scalar h = Scalar(0.70710678118654752440);
    const Quat<Scalar> nedToEnu(Scalar(0), h, h, Scalar(0));
    return imu_.initialised ? Quat<Scalar>(nedToEnu * imu_.orientationNed) : Quat<Scalar>::Identity();
  }
  /// The same rotation as a matrix (body -> global).
  Mat3<Scalar> matrix() const { return orientation().toRotationMatrix(); }
  /// Unit "up" axis (global z) in the body frame; +z before the first sample.
  Vec3<Scalar> up() const {
    return imu_.initialised ? Vec3<Scalar>(-downBody(imu_.orientationNed)) : Vec3<Scalar>::UnitZ();
  }
  /// Gyroscope-offset estimate, rad/s, body frame (subtracted from the gyro).
  Vec3<Scalar> gyroOffset() const { return imu_.gyroOffset; }
  /// Angular velocity of the last used sample, rad/s, body frame: the gyro minus
  /// the offset estimate that sample was integrated with (eskf.md step 13).
  Vec3<Scalar> angularVelocity() const { return imu_.angularVelocity; }
  /// True once a usable sample has started the filter.
  bool initialised() const { return imu_.initialised; }
  /// Samples skipped since construction / reset (unusable, or zero first accelerometer).
  std::uint64_t skippedSamples() const { return imu_.skippedSamples; }

  const State& state() const { return imu_; }
  void setState(const State& s) { imu_ = s; }
  const Params& params() const { return params_; }
  Scalar sampleTime() const { return ts_; }

private:
  static const Params& checked(const Params& p, Scalar ts) {
    detail::checkSampleTime(ts, "ImufilterEskf: sample time");
    p.validate();
    return p;
  }

  /// NED "down" in the body frame: third row of the body -> NED matrix
  /// (= third column of MATLAB's frame rotation matrix).
  static Vec3<Scalar> downBody(const Quat<Scalar>& q) {
    const Scalar w = q.w(), x = q.x(), y = q.y(), z = q.z();
    return Vec3<Scalar>(Scalar(2) * (x * z - w * y), Scalar(2) * (y * z + w * x),
                        Scalar(1) - Scalar(2) * (x * x + y * y));
  }

  /// Tilt from one accelerometer sample (MATLAB sign, i.e. the "down" direction
  /// in the body frame), heading so that the body x axis points north.
  static Quat<Scalar> tiltQuaternion(const Vec3<Scalar>& accMatlab) {
    const Vec3<Scalar> d = accMatlab.normalized();
    // North = body x projected on the horizontal plane; body y if x is vertical.
    Vec3<Scalar> north = Vec3<Scalar>::UnitX() - d.x() * d;
    if (north.squaredNorm() < Scalar(1e-6)) north = Vec3<Scalar>::UnitY() - d.y() * d;
    north.normalize();
    const Vec3<Scalar> east = d.cross(north);
    // Rows of body -> NED are the NED axes in body coordinates.
    Mat3<Scalar> r;
    r.row(0) = north.transpose();
    r.row(1) = east.transpose();
    r.row(2) = d.transpose();
    Quat<Scalar> q(r);
    q.normalize();
    if (q.w() < Scalar(0)) q.coeffs() = -q.coeffs();
    return q;
  }

  /// One step of docs/eskf.md (steps 1-12), exploiting that Qw couples only
  /// axis i with i+3: Qw·Hᵀ is three 3×3 blocks, diag(α)·Aᵀ, diag(β)·Aᵀ and
  /// diag(Qw_lin), and only diag(P) is needed for the next Qw (step 11).
  void step(const Vec3<Scalar>& gyro, const Vec3<Scalar>& accPhysical) {
    const Vec3<Scalar> accMatlab = -accPhysical;  // MATLAB's sign: +9.81 along "down" at rest
    if (IMUJOINT_UNLIKELY(!imu_.initialised)) {      // step 1
      imu_.orientationNed = tiltQuaternion(accMatlab);
      imu_.initialised = true;
    }
    const Scalar ts = ts_;
    // Step 2: predict with the offset-compensated gyro (body-frame increment).
    const Quat<Scalar> qPrior = imu_.orientationNed * expQuaternion((gyro - imu_.gyroOffset) * ts);
    // Step 3: predicted gravity; step 4: decayed linear-acceleration prior.
    const Vec3<Scalar> gPred = params_.gravityScaling * downBody(qPrior);
    const Vec3<Scalar> linPrior = params_.linearAccelerationDecay * imu_.linearAcceleration;
    // Steps 5-6: innovation.
    const Vec3<Scalar> z = accMatlab + linPrior - gPred;
    // Step 7: A = h(gPred) = -[gPred]x; H = [A, -ts·A, I].
    const Mat3<Scalar> a = -skew(gPred);
    const Vec3<Scalar>& d1 = imu_.qwOrientation;
    const Vec3<Scalar>& d2 = imu_.qwGyroOffset;
    const Vec3<Scalar>& c = imu_.qwCross;
    const Vec3<Scalar>& d3 = imu_.qwLinearAcceleration;
    const Vec3<Scalar> alpha = d1 - ts * c;  // rows 0-2 of Qw·Hᵀ = diag(alpha)·Aᵀ
    const Vec3<Scalar> beta = c - ts * d2;   // rows 3-5 of Qw·Hᵀ = diag(beta)·Aᵀ
    const Mat3<Scalar> at = a.transpose();
    const Mat3<Scalar> u = alpha.asDiagonal() * at;
    const Mat3<Scalar> v = beta.asDiagonal() * at;
    // Step 8: S = H·Qw·Hᵀ + Qv = A·diag(alpha - ts·beta)·Aᵀ + diag(d3) + qv·I.
    Mat3<Scalar> s = a * (alpha - ts * beta).asDiagonal() * at;
    s.diagonal() += d3 + Vec3<Scalar>::Constant(qv_);
    const Mat3<Scalar> sInv = s.inverse();
    const Mat3<Scalar> kOri = u * sInv;
    const Mat3<Scalar> kOff = v * sInv;
    const Mat3<Scalar> kLin = d3.asDiagonal() * sInv;
    const Vec3<Scalar> xOri = kOri * z;
    const Vec3<Scalar> xOff = kOff * z;
    const Vec3<Scalar> xLin = kLin * z;
    // Step 10 (diagonal only): P(j,j) = Qw(j,j) - Σ_k K(j,k)·(Qw·Hᵀ)(j,k).
    const Vec3<Scalar> pOri = d1 - (kOri.cwiseProduct(u)).rowwise().sum();
    const Vec3<Scalar> pOff = d2 - (kOff.cwiseProduct(v)).rowwise().sum();
    const Vec3<Scalar> pLin = d3 - kLin.diagonal().cwiseProduct(d3);
    // Step 9: correct.
    Quat<Scalar> q = qPrior * expQuaternion(xOri).conjugate();
    q.normalize();
    if (q.w() < Scalar(0)) q.coeffs() = -q.coeffs();
    imu_.orientationNed = q;
    imu_.gyroOffset -= xOff;
    imu_.linearAcceleration = linPrior - xLin;
    // Step 11: rebuild Qw from diag(P).
    imu_.qwGyroOffset = pOff.array() + params_.gyroscopeDriftNoise;
    imu_.qwOrientation = pOri + ts * ts * pOff + Vec3<Scalar>::Constant(attitudeGrowth_);
    imu_.qwCross = -ts * imu_.qwGyroOffset;
    imu_.qwLinearAcceleration = decay2_ * pLin.array() + params_.linearAccelerationNoise;
  }

  Params params_;
  Scalar ts_;
  Scalar qv_ = Scalar(0);
  Scalar attitudeGrowth_ = Scalar(0);
  Scalar decay2_ = Scalar(0);
  State imu_;
};

using ImufilterEskff = ImufilterEskf<float>;
using ImufilterEskfd = ImufilterEskf<double>;

/// The paper's noise settings for imufilter mode (§2.2, §3.4): every variance
/// is the LARGEST per-axis variance (MATLAB var, N-1) of a window:
/// accelerometerNoise from the stationary accelerometer (m/s²), gyroscopeNoise
/// from the stationary gyroscope (rad/s), linearAccelerationNoise from the
/// accelerometer over the cycling part; gyroscopeDriftNoise = 2e-9,
/// linearAccelerationDecay = 0.25. Other fields are taken from `base`.
template <class DG, class DA, class DC>
ImufilterEskfParams<typename DG::Scalar> imufilterParamsFromWindows(
    const Eigen::MatrixBase<DG>& gyroStationary, const Eigen::MatrixBase<DA>& accStationary,
    const Eigen::MatrixBase<DC>& accCycling,
    ImufilterEskfParams<typename DG::Scalar> base = ImufilterEskfParams<typename DG::Scalar>{}) {
  using Scalar = typename DG::Scalar;
  detail::checkRows(gyroStationary, 2, "imufilterParamsFromWindows: stationary gyro window");
  detail::checkRows(accStationary, 2, "imufilterParamsFromWindows: stationary accelerometer window");
  detail::checkRows(accCycling, 2, "imufilterParamsFromWindows: cycling accelerometer window");
  detail::checkFinite(gyroStationary, "imufilterParamsFromWindows: stationary gyro window");
  detail::checkFinite(accStationary, "imufilterParamsFromWindows: stationary accelerometer window");
  detail::checkFinite(accCycling, "imufilterParamsFromWindows: cycling accelerometer window");
  base.gyroscopeNoise = maxAxisVariance(gyroStationary, 0, gyroStationary.rows());
  base.accelerometerNoise = static_cast<Scalar>(maxAxisVariance(accStationary, 0, accStationary.rows()));
  base.linearAccelerationNoise = static_cast<Scalar>(maxAxisVariance(accCycling, 0, accCycling.rows()));
  base.gyroscopeDriftNoise = Scalar(2e-9);
  base.linearAccelerationDecay = Scalar(0.25);
  base.validate();
  return base;
}

/// The same from one recording (N×3 gyro and acc) and two row windows: the
/// stationary calibration window (Nc / Ns) and the cycling part.
template <class DG, class DA>
ImufilterEskfParams<typename DG::Scalar> imufilterParamsFromWindows(
    const Eigen::MatrixBase<DG>& gyro, const Eigen::MatrixBase<DA>& acc, const Window& stationary,
    const Window& cycling, ImufilterEskfParams<typename DG::Scalar> base = ImufilterEskfParams<typename DG::Scalar>{}) {
  detail::checkCols(gyro, 3, "imufilterParamsFromWindows: gyro");
  detail::checkCols(acc, 3, "imufilterParamsFromWindows: acc");
  IMUJOINT_CHECK(stationary.length >= 2 && cycling.length >= 2, "imufilterParamsFromWindows: window lengths ",
                 stationary.length, " and ", cycling.length, ", expected >= 2 samples each");
  detail::checkWindow(gyro, stationary.start, stationary.length, "imufilterParamsFromWindows: stationary gyro");
  detail::checkWindow(acc, stationary.start, stationary.length, "imufilterParamsFromWindows: stationary acc");
  detail::checkWindow(acc, cycling.start, cycling.length, "imufilterParamsFromWindows: cycling acc");
  return imufilterParamsFromWindows(gyro.middleRows(stationary.start, stationary.length),
                                    acc.middleRows(stationary.start, stationary.length),
                                    acc.middleRows(cycling.start, cycling.length), base);
}

}  // namespace imujoint
