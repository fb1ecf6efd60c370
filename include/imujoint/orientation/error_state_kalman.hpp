#pragma once
/// \file
/// ErrorStateKalman<S>: one name for the orientation filters, switched by
/// EskfMode at run time (the CLI and the pipeline choose the method from user
/// input). A thin façade over a std::variant of the two filters, which are
/// public classes of their own:
///  - EskfMode::Imufilter: ImufilterEskf<S>, the paper's MATLAB imufilter (§2.2);
///  - EskfMode::Robust (default): RobustEskf<S>, our own design.
/// Every call forwards to the active filter; frames, skipping of unusable
/// samples and outputs are those of the filters (orientation/imufilter_eskf.hpp).
/// The per-sample cost of the dispatch is one branch on the variant's index.
#include <cstdint>
#include <variant>

#include <Eigen/Core>

#include "imujoint/core/checks.hpp"
#include "imujoint/core/error.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/orientation/imufilter_eskf.hpp"
#include "imujoint/orientation/orientation_batch.hpp"
#include "imujoint/orientation/robust_eskf.hpp"

namespace imujoint {

/// Which filter ErrorStateKalman runs.
enum class EskfMode {
  Imufilter,  ///< ImufilterEskf: MATLAB imufilter's error-state Kalman filter (the paper's; docs/eskf.md)
  Robust,     ///< RobustEskf: our own robust design (docs/robust-eskf.md)
};

/// Parameters of ErrorStateKalman: the imufilter fields (inherited, so they
/// read as before: p.accelerometerNoise, ...), the robust filter's, and the mode.
template <class Scalar>
struct ErrorStateKalmanParams : ImufilterEskfParams<Scalar> {
  using Mode = EskfMode;

  /// Algorithm. Default Robust (the better one; Imufilter reproduces the paper).
  Mode mode = Mode::Robust;
  /// Parameters of the robust mode (orientation/robust_eskf.hpp).
  RobustEskfParams<Scalar> robust{};

  ErrorStateKalmanParams() = default;
  /// Imufilter parameters (e.g. from imufilterParamsFromWindows) select the imufilter mode.
  ErrorStateKalmanParams(const ImufilterEskfParams<Scalar>& imufilter)  // NOLINT: implicit on purpose
      : ImufilterEskfParams<Scalar>(imufilter), mode(Mode::Imufilter) {}

  /// The imufilter part alone.
  const ImufilterEskfParams<Scalar>& imufilter() const { return *this; }

  /// Throws imujoint::Error naming the first bad field.
  void validate() const {
    IMUJOINT_CHECK(mode == Mode::Imufilter || mode == Mode::Robust, "ErrorStateKalman params: mode = ",
                   static_cast<int>(mode), ", expected Imufilter or Robust");
    ImufilterEskfParams<Scalar>::validate();
    robust.validate();
  }
};

template <class Scalar>
class ErrorStateKalman {
public:
  using ScalarType = Scalar;
  using Params = ErrorStateKalmanParams<Scalar>;
  using Mode = EskfMode;
  using Imufilter = ImufilterEskf<Scalar>;
  using Robust = RobustEskf<Scalar>;
  using Batch = OrientationBatch<Scalar>;
  using Quaternions = typename Batch::Quaternions;
  /// The active filter's whole state.
  using State = std::variant<typename Imufilter::State, typename Robust::State>;

  /// sampleTime: seconds between samples (finite, > 0). Checks params once.
  ErrorStateKalman(const Params& params, Scalar sampleTime) : params_(checked(params, sampleTime)),
        filter_(makeFilter(params_, sampleTime)) {}

  /// Construct from a sample rate in Hz (finite, > 0).
  static ErrorStateKalman withRate(const Params& params, Scalar rateHz) {
    detail::checkSampleRate(rateHz, "ErrorStateKalman");
    return ErrorStateKalman(params, Scalar(1) / rateHz);
  }

  /// Back to "not started"; the skip counter is cleared too.
  void reset() { visit([](auto& f) { f.reset(); }); }

  /// One sample: gyro (rad/s) and accelerometer (m/s², physical sign), body frame.
  /// Returns false (and counts it) when the sample was skipped.
  template <class DG, class DA>
  bool update(const Eigen::MatrixBase<DG>& gyro, const Eigen::MatrixBase<DA>& acc) {
    if (auto* r = std::get_if<Robust>(&filter_)) return r->update(gyro, acc);
    return std::get<Imufilter>(filter_).update(gyro, acc);
  }

  /// Runs update() on every row of N×3 gyro and acc (same N) from the current
  /// state, and returns every sample's orientation and up axis.
  template <class DG, class DA>
  Batch batch(const Eigen::MatrixBase<DG>& gyro, const Eigen::MatrixBase<DA>& acc) {
    return visit([&](auto& f) { return detail::runBatch(f, gyro, acc, "ErrorStateKalman::batch"); });
  }

  /// Orientation body -> global (z up); identity before the first sample.
  Quat<Scalar> orientation() const { return visit([](const auto& f) { return f.orientation(); }); }
  /// The same rotation as a matrix (body -> global).
  Mat3<Scalar> matrix() const { return orientation().toRotationMatrix(); }
  /// Unit "up" axis (global z) in the body frame; +z before the first sample.
  Vec3<Scalar> up() const { return visit([](const auto& f) { return f.up(); }); }
  /// Gyroscope-offset estimate, rad/s, body frame (subtracted from the gyro).
  Vec3<Scalar> gyroOffset() const { return visit([](const auto& f) { return f.gyroOffset(); }); }
  /// Angular velocity of the last used sample, rad/s, body frame.
  Vec3<Scalar> angularVelocity() const { return visit([](const auto& f) { return f.angularVelocity(); }); }
  /// True once a usable sample has started the filter.
  bool initialised() const { return visit([](const auto& f) { return f.initialised(); }); }
  /// Samples skipped since construction / reset.
  std::uint64_t skippedSamples() const { return visit([](const auto& f) { return f.skippedSamples(); }); }

  State state() const { return visit([](const auto& f) { return State(f.state()); }); }
  /// Restores a state of the same mode; throws imujoint::Error for the other mode's.
  void setState(const State& s) {
    IMUJOINT_CHECK(s.index() == filter_.index(), "ErrorStateKalman::setState: a state of the ",
                   s.index() == 0 ? "imufilter" : "robust", " mode, but this filter runs the ",
                   filter_.index() == 0 ? "imufilter" : "robust", " mode; expected a state of the same mode");
    if (auto* r = std::get_if<Robust>(&filter_)) r->setState(std::get<typename Robust::State>(s));
    else std::get<Imufilter>(filter_).setState(std::get<typename Imufilter::State>(s));
  }
  const Params& params() const { return params_; }
  Scalar sampleTime() const { return visit([](const auto& f) { return f.sampleTime(); }); }
  Mode mode() const { return params_.mode; }

  /// The active filter, for mode-specific reads (nullptr for the other mode).
  const Imufilter* imufilter() const { return std::get_if<Imufilter>(&filter_); }
  const Robust* robust() const { return std::get_if<Robust>(&filter_); }

private:
  using Filter = std::variant<Imufilter, Robust>;

  static const Params& checked(const Params& p, Scalar ts) {
    detail::checkSampleTime(ts, "ErrorStateKalman: sample time");
    p.validate();
    return p;
  }
  static Filter makeFilter(const Params& p, Scalar ts) {
    if (p.mode == Mode::Imufilter) return Filter(std::in_place_type<Imufilter>, p.imufilter(), ts);
    return Filter(std::in_place_type<Robust>, p.robust, ts);
  }
  template <class F>
  decltype(auto) visit(F&& f) {
    return std::visit(std::forward<F>(f), filter_);
  }
  template <class F>
  decltype(auto) visit(F&& f) const {
    return std::visit(std::forward<F>(f), filter_);
  }

  Params params_;
  Filter filter_;
};

using ErrorStateKalmanf = ErrorStateKalman<float>;
using ErrorStateKalmand = ErrorStateKalman<double>;

}  // namespace imujoint
