#pragma once
/// \file
/// StreamingKneeAngle: the knee angle one sample pair at a time, with no
/// look-ahead, for a display on the handlebar. Two RobustEskf filters (thigh,
/// shank) on the raw gyro, their up axes in eqs. 1–3. It is the online robust method
/// of pipeline/knee_methods.hpp (robustOffline = false) sample by sample: fed the
/// same samples from the start of the recording, with the same accelerometer
/// calibrations (none by default), it returns the same angles, to the bit. Per call: two
/// filter steps and two atans; no allocation, no exceptions.
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "imujoint/calibration/accelerometer_calibration.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/joint/segment_angles.hpp"
#include "imujoint/orientation/robust_eskf.hpp"

namespace imujoint {

template <class Scalar>
class StreamingKneeAngle {
public:
  using Params = RobustEskfParams<Scalar>;

  /// sampleTime: seconds between sample pairs (finite, > 0); params of both filters.
  explicit StreamingKneeAngle(Scalar sampleTime, const Params& params = Params{})
      : thigh_(params, sampleTime), shank_(params, sampleTime) {}
  /// The same with each accelerometer's calibration (from the alignment recording: estimateMisalignment;
  /// `.cast<float>()` for the float variant), applied to every sample as KneeMethodsParams' calibrations are
  /// in the batch robust method. Throws imujoint::Error for a calibration that is not finite or sane.
  StreamingKneeAngle(Scalar sampleTime, const Params& params, const AccelerometerCalibration<Scalar>& thighAccelerometer,
                     const AccelerometerCalibration<Scalar>& shankAccelerometer)
      : thigh_(params, sampleTime), shank_(params, sampleTime), thighCal_(thighAccelerometer),
        shankCal_(shankAccelerometer), calibrated_(!thighAccelerometer.isIdentity() || !shankAccelerometer.isIdentity()) {
    thighCal_.validate("StreamingKneeAngle: thigh accelerometer calibration");
    shankCal_.validate("StreamingKneeAngle: shank accelerometer calibration");
  }

  /// One sample pair (gyro rad/s, accelerometer m/s², physical sign, body frames).
  /// Returns the knee angle α = π − β − γ in rad (eqs. 1–3), NaN until both filters started.
  template <class D1, class D2, class D3, class D4>
  Scalar update(const Eigen::MatrixBase<D1>& thighGyro, const Eigen::MatrixBase<D2>& thighAcc,
                const Eigen::MatrixBase<D3>& shankGyro, const Eigen::MatrixBase<D4>& shankAcc) {
    if (calibrated_) {
      thigh_.update(thighGyro, thighCal_.apply(thighAcc));
      shank_.update(shankGyro, shankCal_.apply(shankAcc));
    } else {
      thigh_.update(thighGyro, thighAcc);
      shank_.update(shankGyro, shankAcc);
    }
    return angle();
  }

  /// The knee angle after the last update (rad), NaN until both filters started.
  Scalar angle() const {
    if (!(thigh_.initialised() && shank_.initialised())) return std::numeric_limits<Scalar>::quiet_NaN();
    return jointAngle<Scalar>(thigh_.up(), shank_.up());
  }
  void reset() {
    thigh_.reset();
    shank_.reset();
  }
  const RobustEskf<Scalar>& thigh() const { return thigh_; }
  const RobustEskf<Scalar>& shank() const { return shank_; }

private:
  RobustEskf<Scalar> thigh_, shank_;
  AccelerometerCalibration<Scalar> thighCal_{}, shankCal_{};
  bool calibrated_ = false;  ///< either calibration is not the identity (the identity costs nothing)
};

using StreamingKneeAnglef = StreamingKneeAngle<float>;
using StreamingKneeAngled = StreamingKneeAngle<double>;

}  // namespace imujoint
