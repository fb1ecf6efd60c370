#pragma once
/// \file
/// GravityTracker: the gravity reaction vector in the body frame, started from
/// a stationary window and turned by each gyroscope sample's SORA rotation
/// (paper §2.1, eq. 4, with the rotation of eqs. 5-7).
///
/// Row vectors vs column vectors. The paper writes g as a 1×3 row vector and
/// post-multiplies, g[n+1] = g[n]·R[n] (eq. 4), where R[n] is the SORA matrix of
/// ω[n]·Ts (eq. 7). R[n] maps coordinates in the body frame at n+1 to the body
/// frame at n (the sensor turns by R[n] in its own, rotating, frame). Gravity is
/// fixed in the world, so its body coordinates change by the inverse rotation:
/// as column vectors g_col[n+1] = R[n]ᵀ·g_col[n], which is the transpose of eq. 4.
/// This class stores g as a column vector (Vec3) and applies exactly that.
///
/// Constant rate: with ω constant (axis u, rate |ω|), every R[n] is the same
/// rotation by |ω|·Ts about u, so after n samples g_col[n] = Rot(u, -|ω|·n·Ts)·g_col[0].
#include <cmath>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint {

/// How the SORA rotation of one sample is applied to g.
enum class RotationForm {
  Matrix,     ///< the paper's choice: the rotation matrix of eq. 7, g_row·R (eq. 4)
  Quaternion  ///< the same rotation as the unit quaternion q = [cos(φ/2), sin(φ/2)·u]: g ← q*·g·q
};

template <class Scalar>
struct GravityTrackerParams {
  /// Matrix (eq. 7, the paper) or Quaternion; same rotation, different rounding
  /// and cost (see docs/benchmarks.md). Default Matrix.
  RotationForm form = RotationForm::Matrix;
  /// [rad/s] gyroscope offset subtracted from every sample before the rotation
  /// (the mean over the Nc window, paper §2.2). Default zero (no compensation).
  Vec3<Scalar> gyroOffset = Vec3<Scalar>::Zero();

  void validate() const {
    IMUJOINT_CHECK(form == RotationForm::Matrix || form == RotationForm::Quaternion,
                   "GravityTrackerParams.form = ", static_cast<int>(form), ", expected Matrix or Quaternion");
    IMUJOINT_CHECK(gyroOffset.allFinite(), "GravityTrackerParams.gyroOffset = (", gyroOffset.x(), ", ",
                   gyroOffset.y(), ", ", gyroOffset.z(), ") rad/s, expected finite numbers");
  }
};

namespace detail {

/// One eq. 4 step with the matrix of eq. 7 (detail::expMatrix): the row
/// vector times the matrix, g_row·R, which as a column vector is Rᵀ·g.
template <class Scalar>
inline Vec3<Scalar> gravityStepMatrix(const Vec3<Scalar>& g, const Vec3<Scalar>& rv) {
  return expMatrix(rv).transpose() * g;
}

/// The same step with the unit quaternion q = (w, v) = (cos(φ/2), ½·sinc(φ/2)·rv):
/// g' = q*·g·q, i.e. g rotated by q's conjugate (the inverse rotation, as Rᵀ above),
/// evaluated as t = 2·(g × v), g' = g + w·t - v × t.
template <class Scalar>
inline Vec3<Scalar> gravityStepQuaternion(const Vec3<Scalar>& g, const Vec3<Scalar>& rv) {
  const SoraHalfAngle<Scalar> h(rv);
  const Scalar w = h.cosHalf;
  const Vec3<Scalar> v = (Scalar(0.5) * h.sincHalf) * rv;
  const Vec3<Scalar> t = Scalar(2) * g.cross(v);
  return g + w * t - v.cross(t);
}

}  // namespace detail

template <class Scalar>
class GravityTracker {
public:
  using Params = GravityTrackerParams<Scalar>;
  struct State {
    Vec3<Scalar> gravity = Vec3<Scalar>::Zero();  ///< g[n] in the body frame (units of the start vector, e.g. m/s²)
    bool initialised = false;                     ///< false until reset(g0) / initialiseFromWindow()
  };

  /// ts: sample time Ts in s (finite, > 0), fixed for the tracker's lifetime.
  GravityTracker(const Params& params, Scalar ts) : params_(params), ts_(ts) {
    params_.validate();
    detail::checkSampleTime(ts, "GravityTracker: Ts");
  }
  explicit GravityTracker(Scalar ts) : GravityTracker(Params{}, ts) {}

  /// Back to "not initialised" (gravity zero).
  void reset() { state_ = State{}; }

  /// Start from g[0] (finite, non-zero), e.g. the mean accelerometer over Ns.
  template <class Derived>
  void reset(const Eigen::MatrixBase<Derived>& g0) {
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 3)
    const Vec3<Scalar> g = g0.template cast<Scalar>();
    IMUJOINT_CHECK(g.allFinite() && g.squaredNorm() > Scalar(0), "GravityTracker: start vector g0 = (", g.x(),
                   ", ", g.y(), ", ", g.z(), "), expected finite and non-zero");
    state_.gravity = g;
    state_.initialised = true;
  }

  /// Start from the mean of the accelerometer rows [start, start+length) of an
  /// N×3 series: g[0] of the paper's Ns window (§2.1).
  template <class Derived>
  void initialiseFromWindow(const Eigen::MatrixBase<Derived>& acc, Eigen::Index start, Eigen::Index length) {
    detail::checkCols(acc, 3, "GravityTracker: accelerometer samples");
    detail::checkWindow(acc, start, length, "GravityTracker: start");
    detail::checkFiniteRows(acc, start, start + length, "GravityTracker: accelerometer samples");
    reset(Vec3<Scalar>(acc.middleRows(start, length).template cast<Scalar>().colwise().mean().transpose()));
  }

  /// One gyroscope sample ω[n] (rad/s, body frame): g ← g[n+1] (eq. 4).
  /// Hot path: no checks; ω must be finite and the tracker initialised.
  void update(const Vec3<Scalar>& gyro) {
    IMUJOINT_ASSERT(state_.initialised);
    const Vec3<Scalar> rv = (gyro - params_.gyroOffset) * ts_;
    state_.gravity = params_.form == RotationForm::Matrix ? detail::gravityStepMatrix(state_.gravity, rv)
                                                          : detail::gravityStepQuaternion(state_.gravity, rv);
  }

  /// A whole N×3 gyro series. Row n of the result is g[n], the gravity at
  /// sample n BEFORE ω[n] is applied: row 0 is the current gravity (g[0] after
  /// a reset), row n = g[n-1]·R[n-1]. Afterwards the state is g[N] (all N
  /// samples applied), so batches can be chained. Checks everything first:
  /// on bad input it throws and the state is unchanged.
  template <class Derived>
  Samples3<Scalar> track(const Eigen::MatrixBase<Derived>& gyro) {
    IMUJOINT_CHECK(state_.initialised, "GravityTracker::track: not initialised; call reset(g0) or initialiseFromWindow first");
    detail::checkCols(gyro, 3, "GravityTracker::track: gyro samples");
    detail::checkRows(gyro, 1, "GravityTracker::track: gyro samples");
    detail::checkFinite(gyro, "GravityTracker::track: gyro samples");
    Samples3<Scalar> out(gyro.rows(), 3);
    for (Eigen::Index n = 0; n < gyro.rows(); ++n) {
      out.row(n) = state_.gravity.transpose();
      update(gyro.row(n).transpose().template cast<Scalar>());
    }
    return out;
  }

  /// g[n] in the body frame.
  const Vec3<Scalar>& gravity() const { return state_.gravity; }
  bool initialised() const { return state_.initialised; }
  const State& state() const { return state_; }
  void setState(const State& s) { state_ = s; }
  const Params& params() const { return params_; }
  Scalar sampleTime() const { return ts_; }

private:
  Params params_;
  Scalar ts_;
  State state_;
};

using GravityTrackerf = GravityTracker<float>;
using GravityTrackerd = GravityTracker<double>;

}  // namespace imujoint
