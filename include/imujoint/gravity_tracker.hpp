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
#include <cstddef>
#include <limits>
#include <type_traits>

#include "imujoint/core/checks.hpp"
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

/// Horner evaluation of c[0] + c[1]·x + ... + c[N-1]·x^(N-1).
template <class Scalar, std::size_t N>
inline Scalar horner(const double (&c)[N], Scalar x) {
  Scalar r = Scalar(c[N - 1]);
  for (std::size_t k = N - 1; k-- > 0;) r = r * x + Scalar(c[k]);
  return r;
}

/// The half-angle cosine of the rotation vector rv and the factor
/// sinc(φ/2) = sin(φ/2)/(φ/2), shared by both forms (and by eq. 7 through
/// sin φ = 2·sin(φ/2)·cos(φ/2), 1 - cos φ = 2·sin²(φ/2)).
///
/// Why a polynomial: per gyro sample φ/2 = |ω|·Ts/2 is small (0.1 rad at
/// 20 rad/s and 100 Hz), and for |φ/2| <= 0.25 the Taylor series of sinc and
/// cos in h² = (φ/2)², cut where the first dropped term is below half an ulp
/// (double: h¹⁰ for sinc, h¹² for cos; float: h⁶ and h⁸), give the same values as
/// std::sin/std::cos to rounding at a fraction of the cost of a sincos call, exactly
/// 1 at ω = 0 and with no 0/0. Larger angles use std::sin/std::cos.
template <class Scalar>
struct SoraHalfAngle {
  Scalar halfSquared;  ///< (φ/2)²
  Scalar cosHalf;      ///< cos(φ/2)
  Scalar sincHalf;     ///< sin(φ/2)/(φ/2); sin²(φ/2) = halfSquared·sincHalf²

  explicit SoraHalfAngle(const Vec3<Scalar>& rv) {
    // 1/(2k+1)! and 1/(2k)! with alternating signs.
    static constexpr double kSincD[] = {1.0, -1.0 / 6, 1.0 / 120, -1.0 / 5040, 1.0 / 362880, -1.0 / 39916800};
    static constexpr double kCosD[] = {1.0,          -1.0 / 2,       1.0 / 24,         -1.0 / 720,
                                       1.0 / 40320, -1.0 / 3628800, 1.0 / 479001600};
    static constexpr double kSincF[] = {1.0, -1.0 / 6, 1.0 / 120, -1.0 / 5040};
    static constexpr double kCosF[] = {1.0, -1.0 / 2, 1.0 / 24, -1.0 / 720, 1.0 / 40320};
    // The polynomial needs only (φ/2)² = |rv|²/4: no square root on the common path.
    halfSquared = Scalar(0.25) * rv.squaredNorm();
    if (halfSquared <= Scalar(0.0625)) {  // φ/2 <= 0.25
      if constexpr (std::is_same_v<Scalar, float>) {
        sincHalf = horner(kSincF, halfSquared);
        cosHalf = horner(kCosF, halfSquared);
      } else {
        sincHalf = horner(kSincD, halfSquared);
        cosHalf = horner(kCosD, halfSquared);
      }
    } else {
      const Scalar half = Scalar(0.5) * rv.norm();
      cosHalf = std::cos(half);
      sincHalf = std::sin(half) / half;
    }
  }
};

/// One eq. 4 step with the matrix of eq. 7: returns (g_rowᵀ·R)ᵀ = Rᵀ·g.
/// R = c·I + a·[rv]x + b·rv·rvᵀ with c = cos φ, a = sin φ/φ, b = (1 - cos φ)/φ²,
/// which is eq. 7 with u = rv/φ (c·I + (1-c)·u·uᵀ gives the diagonal u_x² + c·(u_y² + u_z²)).
/// The nine entries are formed as in eq. 7, then multiplied by the row vector.
template <class Scalar>
inline Vec3<Scalar> gravityStepMatrix(const Vec3<Scalar>& g, const Vec3<Scalar>& rv) {
  const SoraHalfAngle<Scalar> h(rv);
  const Scalar a = h.sincHalf * h.cosHalf;                      // sin φ/φ = 2 sin(φ/2) cos(φ/2)/φ
  const Scalar b = Scalar(0.5) * h.sincHalf * h.sincHalf;       // (1 - cos φ)/φ² = 2 sin²(φ/2)/φ²
  const Scalar c = Scalar(1) - Scalar(4) * h.halfSquared * b;  // cos φ = 1 - 2 sin²(φ/2), accurate for small φ
  const Scalar x = rv.x(), y = rv.y(), z = rv.z();
  const Scalar r11 = c + b * x * x, r12 = b * x * y - a * z, r13 = b * x * z + a * y;
  const Scalar r21 = b * x * y + a * z, r22 = c + b * y * y, r23 = b * y * z - a * x;
  const Scalar r31 = b * x * z - a * y, r32 = b * y * z + a * x, r33 = c + b * z * z;
  // Row vector times matrix: g'_j = Σ_i g_i·R_ij.
  return Vec3<Scalar>(g.x() * r11 + g.y() * r21 + g.z() * r31,  //
                      g.x() * r12 + g.y() * r22 + g.z() * r32,  //
                      g.x() * r13 + g.y() * r23 + g.z() * r33);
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
    IMUJOINT_CHECK(length >= 1 && start >= 0 && start + length <= acc.rows(), "GravityTracker: window [", start,
                   ", ", start + length, ") does not fit in ", acc.rows(),
                   " accelerometer samples; expected 0 <= start, length >= 1, start + length <= samples");
    for (Eigen::Index r = start; r < start + length; ++r)
      for (Eigen::Index c = 0; c < 3; ++c)
        IMUJOINT_CHECK(std::isfinite(acc(r, c)), "GravityTracker: accelerometer samples: non-finite value ", acc(r, c),
                       " at sample ", r, ", column ", c, "; expected finite numbers in the start window");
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
