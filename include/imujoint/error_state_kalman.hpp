#pragma once
/// \file
/// ErrorStateKalman<S>: 6D orientation / gravity filter (gyroscope + accelerometer).
///
/// Two modes share one API:
///  - Mode::Imufilter: an independent implementation of the error-state Kalman
///    filter the paper used (MATLAB imufilter, paper §2.2 and §3.4; the
///    equations are described in docs/eskf.md). 9-value error state:
///    orientation error (rad), gyroscope-offset error (rad/s),
///    linear-acceleration error (m/s²).
///  - Mode::Robust: our own design (detail::RobustEskf, core/robust_eskf.hpp).
///
/// Frames (both modes, every public output):
///  - inputs in the sensor (body) frame: gyro rad/s, accelerometer m/s² with the
///    PHYSICAL sign (+9.81 on the axis that points up at rest);
///  - orientation(): body -> global, global z UP (ENU-like: x "east", y "north").
///    The heading is not observable without a magnetometer: at the first sample
///    "north" is the horizontal projection of the body x axis (MATLAB's choice),
///    so only the tilt is comparable between two filters;
///  - up(): the unit global z axis expressed in the body frame (q⁻¹·e_z).
///
/// Internally the imufilter mode runs MATLAB's equations in MATLAB's frames:
/// navigation frame NED, accelerometer with MATLAB's sign (at rest it reads
/// +9.81 along "down", i.e. the negated physical reading), and a quaternion
/// that, read as a Hamilton point rotation, maps body -> NED (MATLAB's "frame"
/// rotation NED -> body is the same four numbers). The outputs are converted
/// once: q_ENU = q_(NED->ENU) ⊗ q_NED, up = -down.
///
/// Non-finite samples (any of the six values NaN or ±inf) are skipped: the
/// state is left exactly as it was and skippedSamples() counts them. A first
/// accelerometer sample of zero length cannot start the filter and is skipped
/// (and counted) the same way.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "imujoint/core/window_statistics.hpp"
#include "imujoint/core/checks.hpp"
#include "imujoint/core/error.hpp"
#include "imujoint/core/robust_eskf.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint {

/// Which algorithm ErrorStateKalman runs.
enum class EskfMode {
  Imufilter,  ///< MATLAB imufilter's error-state Kalman filter (the paper's; docs/eskf.md)
  Robust,     ///< our own robust design (core/robust_eskf.hpp)
};

/// Parameters of ErrorStateKalman. Variances are per axis (the filter uses
/// scalar·I₃). Defaults of the imufilter fields are MATLAB's defaults.
template <class Scalar>
struct ErrorStateKalmanParams {
  using Mode = EskfMode;

  /// Algorithm. Default Robust (the better one; Imufilter reproduces the paper).
  Mode mode = Mode::Robust;

  // ---- imufilter mode (MATLAB property names in brackets) -------------------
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

  // ---- robust mode ------------------------------------------------------------
  /// Parameters of the robust mode (documented in core/robust_eskf.hpp).
  detail::RobustEskfParams<Scalar> robust{};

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
                   "ErrorStateKalman params: accelerometerNoise + linearAccelerationNoise = 0; expected > 0 "
                   "(the measurement covariance must be invertible)");
    IMUJOINT_CHECK(std::isfinite(linearAccelerationDecay) && linearAccelerationDecay >= Scalar(0) &&
                       linearAccelerationDecay < Scalar(1),
                   "ErrorStateKalman params: linearAccelerationDecay = ", linearAccelerationDecay,
                   ", expected a finite value in [0, 1)");
    IMUJOINT_CHECK(std::isfinite(gravityScaling) && gravityScaling > Scalar(0),
                   "ErrorStateKalman params: gravityScaling = ", gravityScaling,
                   " m/s^2, expected finite and > 0 (9.81, or 1 for the older unit-vector variant)");
    IMUJOINT_CHECK(mode == Mode::Imufilter || mode == Mode::Robust, "ErrorStateKalman params: mode = ",
                   static_cast<int>(mode), ", expected Imufilter or Robust");
    robust.validate();
  }

private:
  static void checkVariance(Scalar v, const char* name) {
    IMUJOINT_CHECK(std::isfinite(v), "ErrorStateKalman params: ", name, " = ", v,
                   " is not finite; expected a finite variance >= 0");
    IMUJOINT_CHECK(v >= Scalar(0), "ErrorStateKalman params: ", name, " = ", v,
                   " is a negative variance; expected >= 0");
  }
};

template <class Scalar>
class ErrorStateKalman {
public:
  using Params = ErrorStateKalmanParams<Scalar>;
  using Mode = EskfMode;
  using Robust = detail::RobustEskf<Scalar>;
  /// N×4 quaternions (w, x, y, z), one row per sample.
  using Quaternions = Eigen::Matrix<Scalar, Eigen::Dynamic, 4, Eigen::RowMajor>;

  /// The imufilter mode's whole state, plain data. The error covariance is
  /// kept in the form step 11 of docs/eskf.md rebuilds it in: per axis i the
  /// diagonal entries (i,i), (i+3,i+3), (i+6,i+6) and the cross term (i,i+3);
  /// every other entry of the 9×9 matrix is zero, exactly.
  struct ImufilterState {
    Quat<Scalar> orientationNed = Quat<Scalar>::Identity();  ///< body -> NED (MATLAB's frame quaternion)
    Vec3<Scalar> gyroOffset = Vec3<Scalar>::Zero();          ///< rad/s, body frame
    Vec3<Scalar> linearAcceleration = Vec3<Scalar>::Zero();  ///< m/s², body frame, MATLAB's sign
    Vec3<Scalar> qwOrientation = Vec3<Scalar>::Zero();       ///< Qw(i,i), rad²
    Vec3<Scalar> qwGyroOffset = Vec3<Scalar>::Zero();        ///< Qw(i+3,i+3), (rad/s)²
    Vec3<Scalar> qwCross = Vec3<Scalar>::Zero();             ///< Qw(i,i+3) = Qw(i+3,i), rad²/s
    Vec3<Scalar> qwLinearAcceleration = Vec3<Scalar>::Zero();  ///< Qw(i+6,i+6), (m/s²)²
    bool initialised = false;
  };

  /// Everything needed to continue a run: both modes' states and the skip counter.
  struct State {
    ImufilterState imufilter;
    typename Robust::State robust;
    Vec3<Scalar> angularVelocity = Vec3<Scalar>::Zero();  ///< rad/s, gyro minus the offset used in the last step
    std::uint64_t skippedSamples = 0;
  };

  /// Orientation (body -> global, z up) and up axis (body frame) of a batch.
  struct Batch {
    Quaternions quaternions;  ///< N×4, (w, x, y, z); NaN rows before the filter could start
    Samples3<Scalar> up;      ///< N×3 unit up axis in the body frame; NaN rows likewise
  };

  /// sampleTime: seconds between samples (finite, > 0). Checks params once.
  ErrorStateKalman(const Params& params, Scalar sampleTime)
      : params_(checked(params, sampleTime)), ts_(sampleTime), robust_(params.robust, sampleTime) {
    const Scalar ts2 = ts_ * ts_;
    qv_ = params_.accelerometerNoise + params_.linearAccelerationNoise +
          ts2 * (params_.gyroscopeDriftNoise + params_.gyroscopeNoise);
    attitudeGrowth_ = ts2 * (params_.gyroscopeDriftNoise + params_.gyroscopeNoise);
    decay2_ = params_.linearAccelerationDecay * params_.linearAccelerationDecay;
    reset();
  }

  /// Construct from a sample rate in Hz (finite, > 0).
  static ErrorStateKalman withRate(const Params& params, Scalar rateHz) {
    IMUJOINT_CHECK(std::isfinite(rateHz) && rateHz > Scalar(0), "ErrorStateKalman: sample rate = ", rateHz,
                   " Hz, expected a finite rate > 0");
    return ErrorStateKalman(params, Scalar(1) / rateHz);
  }

  /// Back to "not started": the next finite sample initialises the tilt.
  /// The skip counter is cleared too.
  void reset() {
    imu_ = ImufilterState{};
    imu_.qwOrientation.setConstant(params_.initialOrientationVariance);
    imu_.qwGyroOffset.setConstant(params_.initialGyroOffsetVariance);
    imu_.qwLinearAcceleration.setConstant(params_.initialLinearAccelerationVariance);
    robust_.reset();
    rate_.setZero();
    skipped_ = 0;
  }

  /// One sample: gyro (rad/s) and accelerometer (m/s², physical sign), body frame.
  /// Returns false (and counts it) when the sample was skipped.
  template <class DG, class DA>
  bool update(const Eigen::MatrixBase<DG>& gyro, const Eigen::MatrixBase<DA>& acc) {
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DG, 3)
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DA, 3)
    const Vec3<Scalar> g = gyro.template cast<Scalar>();
    const Vec3<Scalar> a = acc.template cast<Scalar>();
    if (IMUJOINT_UNLIKELY(!(g.allFinite() && a.allFinite()))) {
      ++skipped_;
      return false;
    }
    if (params_.mode == Mode::Imufilter) {
      if (IMUJOINT_UNLIKELY(!imu_.initialised) && !(a.squaredNorm() > Scalar(0))) {
        ++skipped_;
        return false;
      }
      rate_ = g - imu_.gyroOffset;
      imufilterStep(g, a);
    } else {
      if (IMUJOINT_UNLIKELY(!robust_.initialised()) && !(a.squaredNorm() > Scalar(0))) {
        ++skipped_;
        return false;
      }
      rate_ = g - robust_.gyroBias();
      robust_.update(g, a);
    }
    return true;
  }

  /// Runs update() on every row of N×3 gyro and acc (same N) from the current
  /// state, and returns every sample's orientation and up axis.
  template <class DG, class DA>
  Batch batch(const Eigen::MatrixBase<DG>& gyro, const Eigen::MatrixBase<DA>& acc) {
    detail::checkCols(gyro, 3, "ErrorStateKalman::batch: gyro");
    detail::checkCols(acc, 3, "ErrorStateKalman::batch: acc");
    IMUJOINT_CHECK(gyro.rows() == acc.rows(), "ErrorStateKalman::batch: gyro has ", gyro.rows(),
                   " samples but acc has ", acc.rows(), "; expected the same number");
    const Eigen::Index n = gyro.rows();
    Batch out;
    out.quaternions.resize(n, 4);
    out.up.resize(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Vec3<Scalar> g = gyro.row(i).transpose().template cast<Scalar>();
      const Vec3<Scalar> a = acc.row(i).transpose().template cast<Scalar>();
      update(g, a);
      if (initialised()) {
        const Quat<Scalar> q = orientation();
        out.quaternions.row(i) << q.w(), q.x(), q.y(), q.z();
        out.up.row(i) = up().transpose();
      } else {
        out.quaternions.row(i).setConstant(std::numeric_limits<Scalar>::quiet_NaN());
        out.up.row(i).setConstant(std::numeric_limits<Scalar>::quiet_NaN());
      }
    }
    return out;
  }

  /// Orientation body -> global (z up); identity before the first sample.
  Quat<Scalar> orientation() const {
    if (params_.mode == Mode::Robust) return robust_.orientation();
    // NED -> ENU: (x, y, z) -> (y, x, -z), the half turn about (1, 1, 0)/√2.
    const Scalar h = Scalar(0.70710678118654752440);
    const Quat<Scalar>& q = imu_.orientationNed;
    const Quat<Scalar> nedToEnu(Scalar(0), h, h, Scalar(0));
    return imu_.initialised ? Quat<Scalar>(nedToEnu * q) : Quat<Scalar>::Identity();
  }
  /// The same rotation as a matrix (body -> global).
  Mat3<Scalar> matrix() const { return orientation().toRotationMatrix(); }
  /// Unit "up" axis (global z) in the body frame.
  Vec3<Scalar> up() const {
    if (params_.mode == Mode::Robust) return robust_.up();
    // Before the first sample the orientation is the identity, whose up is +z.
    return imu_.initialised ? Vec3<Scalar>(-downBody(imu_.orientationNed)) : Vec3<Scalar>::UnitZ();
  }
  /// Gyroscope-offset estimate, rad/s, body frame (subtracted from the gyro).
  Vec3<Scalar> gyroOffset() const {
    return params_.mode == Mode::Robust ? robust_.gyroBias() : imu_.gyroOffset;
  }
  /// Angular velocity of the last used sample, rad/s, body frame: the gyro minus
  /// the offset estimate that sample was integrated with (eskf.md step 13).
  Vec3<Scalar> angularVelocity() const { return rate_; }
  /// True once a usable sample has started the filter.
  bool initialised() const { return params_.mode == Mode::Robust ? robust_.initialised() : imu_.initialised; }
  /// Samples skipped since construction / reset (non-finite, or zero first accelerometer).
  std::uint64_t skippedSamples() const { return skipped_; }

  State state() const { return State{imu_, robust_.state(), rate_, skipped_}; }
  void setState(const State& s) {
    imu_ = s.imufilter;
    robust_.setState(s.robust);
    rate_ = s.angularVelocity;
    skipped_ = s.skippedSamples;
  }
  const Params& params() const { return params_; }
  Scalar sampleTime() const { return ts_; }

private:
  static const Params& checked(const Params& p, Scalar ts) {
    detail::checkSampleTime(ts, "ErrorStateKalman: sample time");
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
  void imufilterStep(const Vec3<Scalar>& gyro, const Vec3<Scalar>& accPhysical) {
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
  ImufilterState imu_;
  Robust robust_;
  Vec3<Scalar> rate_ = Vec3<Scalar>::Zero();
  std::uint64_t skipped_ = 0;
};

using ErrorStateKalmanf = ErrorStateKalman<float>;
using ErrorStateKalmand = ErrorStateKalman<double>;

/// Windows for imufilterParamsFromWindows, as row ranges of one recording.
struct ImufilterWindows {
  Eigen::Index stationaryStart = 0;   ///< first row of the stationary calibration window (Nc / Ns)
  Eigen::Index stationaryLength = 0;  ///< its length, >= 2 rows
  Eigen::Index cyclingStart = 0;      ///< first row of the cycling part
  Eigen::Index cyclingLength = 0;     ///< its length, >= 2 rows
};

/// The paper's noise settings for imufilter mode (§2.2, §3.4): every variance
/// is the LARGEST per-axis variance (MATLAB var, N-1) of a window:
/// accelerometerNoise from the stationary accelerometer (m/s²), gyroscopeNoise
/// from the stationary gyroscope (rad/s), linearAccelerationNoise from the
/// accelerometer over the cycling part; gyroscopeDriftNoise = 2e-9,
/// linearAccelerationDecay = 0.25. Other fields are taken from `base`;
/// mode is set to Imufilter.
template <class DG, class DA, class DC>
ErrorStateKalmanParams<typename DG::Scalar> imufilterParamsFromWindows(
    const Eigen::MatrixBase<DG>& gyroStationary, const Eigen::MatrixBase<DA>& accStationary,
    const Eigen::MatrixBase<DC>& accCycling,
    ErrorStateKalmanParams<typename DG::Scalar> base = ErrorStateKalmanParams<typename DG::Scalar>{}) {
  using Scalar = typename DG::Scalar;
  detail::checkRows(gyroStationary, 2, "imufilterParamsFromWindows: stationary gyro window");
  detail::checkRows(accStationary, 2, "imufilterParamsFromWindows: stationary accelerometer window");
  detail::checkRows(accCycling, 2, "imufilterParamsFromWindows: cycling accelerometer window");
  detail::checkFinite(gyroStationary, "imufilterParamsFromWindows: stationary gyro window");
  detail::checkFinite(accStationary, "imufilterParamsFromWindows: stationary accelerometer window");
  detail::checkFinite(accCycling, "imufilterParamsFromWindows: cycling accelerometer window");
  base.mode = EskfMode::Imufilter;
  base.gyroscopeNoise = windowVariance(gyroStationary, 0, gyroStationary.rows()).maxCoeff();
  base.accelerometerNoise =
      static_cast<Scalar>(windowVariance(accStationary, 0, accStationary.rows()).maxCoeff());
  base.linearAccelerationNoise = static_cast<Scalar>(windowVariance(accCycling, 0, accCycling.rows()).maxCoeff());
  base.gyroscopeDriftNoise = Scalar(2e-9);
  base.linearAccelerationDecay = Scalar(0.25);
  base.validate();
  return base;
}

/// The same from one recording (N×3 gyro and acc) and row windows.
template <class DG, class DA>
ErrorStateKalmanParams<typename DG::Scalar> imufilterParamsFromWindows(
    const Eigen::MatrixBase<DG>& gyro, const Eigen::MatrixBase<DA>& acc, const ImufilterWindows& w,
    ErrorStateKalmanParams<typename DG::Scalar> base = ErrorStateKalmanParams<typename DG::Scalar>{}) {
  detail::checkCols(gyro, 3, "imufilterParamsFromWindows: gyro");
  detail::checkCols(acc, 3, "imufilterParamsFromWindows: acc");
  IMUJOINT_CHECK(w.stationaryLength >= 2 && w.cyclingLength >= 2,
                 "imufilterParamsFromWindows: window lengths ", w.stationaryLength, " and ", w.cyclingLength,
                 ", expected >= 2 samples each");
  detail::checkWindow(gyro, w.stationaryStart, w.stationaryLength, "imufilterParamsFromWindows: stationary gyro");
  detail::checkWindow(acc, w.stationaryStart, w.stationaryLength, "imufilterParamsFromWindows: stationary acc");
  detail::checkWindow(acc, w.cyclingStart, w.cyclingLength, "imufilterParamsFromWindows: cycling acc");
  return imufilterParamsFromWindows(gyro.middleRows(w.stationaryStart, w.stationaryLength),
                                    acc.middleRows(w.stationaryStart, w.stationaryLength),
                                    acc.middleRows(w.cyclingStart, w.cyclingLength), base);
}

}  // namespace imujoint
