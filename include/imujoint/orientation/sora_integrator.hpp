#pragma once
/// \file
/// SoraIntegrator<S>: gyro-only orientation by SORA integration (paper eqs. 5-7),
/// the baseline the filters are compared against (`imujoint orient --method
/// sora`, examples/evaluate_broad). Same interface and frames as the filters of
/// orientation/: it starts at the first usable sample with a non-zero
/// accelerometer reading (tilt from it, heading arbitrary), then turns by each
/// gyro sample, q ← q ⊗ exp(ω·Ts), with no correction at all, so its error grows
/// with the gyro offset and noise. After the start only the gyro matters: a
/// sample whose gyro is unusable (non-finite or beyond the physical limits of
/// orientation_batch.hpp) is skipped, counted, and holds the orientation.
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/orientation/orientation_batch.hpp"

namespace imujoint {

template <class Scalar>
class SoraIntegrator {
public:
  using ScalarType = Scalar;
  using Batch = OrientationBatch<Scalar>;
  /// The whole state, plain data.
  struct State {
    Quat<Scalar> orientation = Quat<Scalar>::Identity();  ///< body -> global, z up
    std::uint64_t skippedSamples = 0;                     ///< samples not used since construction / reset
    bool initialised = false;
  };

  /// sampleTime: seconds between samples (finite, > 0).
  explicit SoraIntegrator(Scalar sampleTime) : ts_(sampleTime) {
    detail::checkSampleTime(sampleTime, "SoraIntegrator: sample time");
  }

  void reset() { state_ = State{}; }

  /// One sample: gyro (rad/s) and accelerometer (m/s², physical sign), body frame.
  /// Returns false (and counts it) when the sample was not used.
  template <class DG, class DA>
  bool update(const Eigen::MatrixBase<DG>& gyro, const Eigen::MatrixBase<DA>& acc) {
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DG, 3)
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DA, 3)
    const Vec3<Scalar> g = gyro.template cast<Scalar>();
    const Vec3<Scalar> a = acc.template cast<Scalar>();
    if (!state_.initialised) {
      if (!detail::usableAcc(a) || !(a.squaredNorm() > Scalar(0))) {
        ++state_.skippedSamples;
        return false;
      }
      state_.orientation = Quat<Scalar>::FromTwoVectors(a, Vec3<Scalar>::UnitZ());
      state_.initialised = true;
      return true;
    }
    if (!detail::usableGyro(g)) {
      ++state_.skippedSamples;
      return false;
    }
    state_.orientation = (state_.orientation * expQuaternion(g * ts_)).normalized();  // eqs. 5-7
    return true;
  }

  /// Runs update() on every row of N×3 gyro and acc (same N) from the current state.
  template <class DG, class DA>
  Batch batch(const Eigen::MatrixBase<DG>& gyro, const Eigen::MatrixBase<DA>& acc) {
    return detail::runBatch(*this, gyro, acc, "SoraIntegrator::batch");
  }

  /// Orientation body -> global (z up); identity before the start.
  Quat<Scalar> orientation() const { return state_.orientation; }
  Mat3<Scalar> matrix() const { return orientation().toRotationMatrix(); }
  /// Unit "up" axis (global z) in the body frame.
  Vec3<Scalar> up() const { return state_.orientation.conjugate() * Vec3<Scalar>::UnitZ(); }
  bool initialised() const { return state_.initialised; }
  std::uint64_t skippedSamples() const { return state_.skippedSamples; }
  const State& state() const { return state_; }
  void setState(const State& s) { state_ = s; }
  Scalar sampleTime() const { return ts_; }

private:
  Scalar ts_;
  State state_;
};

using SoraIntegratorf = SoraIntegrator<float>;
using SoraIntegratord = SoraIntegrator<double>;

}  // namespace imujoint
