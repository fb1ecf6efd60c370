#pragma once
/// \file
/// The misalignment of both rigid bodies from an alignment recording (paper
/// §2.4, eqs. 11–14; docs/pipeline.md §5): the IMUs on one grid, the optical
/// reference on its own clock. The two clocks are put together first: the
/// angular speed the gyros measure and the one the optical rotations imply are
/// the same signal, so their cross-correlation gives the optical clock's offset.
/// Then the held states are found in the gyro (alignment/held_states.hpp) and
/// each body's rotation is solved (closed form by default, the paper's grid on
/// request). Composition only.
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "imujoint/alignment/cross_correlation.hpp"
#include "imujoint/alignment/held_states.hpp"
#include "imujoint/alignment/misalignment_search.hpp"
#include "imujoint/core/error.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/io/reference_csv.hpp"
#include "imujoint/io/resample.hpp"

namespace imujoint {

/// How estimateMisalignment works.
struct AlignmentRecordingParams {
  bool bruteForce = false;        ///< the paper's grid (0–5°) instead of the closed form. Default false.
  /// Estimate each gyro's per-axis gains jointly with R_miss from all held states (A[s](g) = R_miss·B[s]·R_missᵀ,
  /// Gauss-Newton with a prior g = 1 ± 1 % per axis), then solve with the corrected A[s]. A MEMS gyro's scale
  /// error (0.5 % here) otherwise turns a 90° hold by 0.45°, ten times the misalignment accuracy wanted.
  /// Not applied (gains 1, a note) when the estimate leaves maxGyroScaleError. Default true.
  bool estimateGyroScale = true;
  /// [1] largest per-axis scale correction accepted (MEMS sensitivity tolerances are about 1-3 %). Default 0.03.
  double maxGyroScaleError = 0.03;
  HeldStateParams holds{};        ///< hold detection (thresholds in rad/s and s)
  MisalignmentSearchParams search{};  ///< grid, refinement, progress callback
};

/// Both bodies' misalignment R_miss (R_rb = R_imu·R_miss) and how it was found.
struct AlignmentEstimate {
  MisalignmentResult<double> thigh, shank;
  double opticalOffsetSeconds = 0.0;  ///< IMU-grid time of optical time t is t − opticalOffsetSeconds
  HeldStates<double> thighStates, shankStates;
  /// [1] per-axis gain applied to each gyro (true rate = gain ∘ (measured − offset)); ones when not estimated.
  Vec3<double> thighGyroGain = Vec3<double>::Ones(), shankGyroGain = Vec3<double>::Ones();
  std::string thighScaleNote, shankScaleNote;  ///< why a gain was not applied (empty when it was)
};

namespace detail {

/// |ω| per optical frame from consecutive rotations (rad/s), 0 where a frame is occluded.
inline Series<double> opticalAngularSpeed(const std::vector<Mat3<double>>& r, const std::vector<double>& time) {
  Series<double> w = Series<double>::Zero(static_cast<Eigen::Index>(r.size()));
  for (std::size_t k = 0; k + 1 < r.size(); ++k)
    if (r[k].allFinite() && r[k + 1].allFinite() && time[k + 1] > time[k])
      w(static_cast<Eigen::Index>(k)) = logMatrix(Mat3<double>(r[k].transpose() * r[k + 1])).norm() / (time[k + 1] - time[k]);
  return w;
}

/// Per-axis gyro gains g from the holds, jointly with the misalignment: A[s](g) = M·B[s]·Mᵀ for s = 1..S−1
/// (nine equations for three held states, six unknowns), solved by Gauss-Newton on M = M0·exp(δ) and g
/// with a prior g = 1 ± priorSigma per axis (a MEMS gyro's sensitivity tolerance), so that an axis the
/// turns barely used keeps its gain of 1 (its scale then hardly matters). The residuals are weighted by
/// measurementSigma (the holds' own noise). The hold windows stay those found on the raw gyro. Replaces
/// states.imu by the corrected A[s] and returns g; ones and a note when it does not settle in range.
template <class Derived>
Vec3<double> applyGyroGain(const std::vector<double>& gyroTime, const Eigen::MatrixBase<Derived>& gyro,
                           HeldStates<double>& states, const HeldStateParams& hp, double maxError, std::string& note) {
  constexpr double priorSigma = 0.01, measurementSigma = 0.01 * kRadPerDeg;
  const std::size_t m = states.optical.size();
  if (m < 2) {
    note = "fewer than 2 held states besides the start: the gyro scale is not observable";
    return Vec3<double>::Ones();
  }
  auto relative = [&](const Vec3<double>& gain) {
    std::vector<std::size_t> count;
    return relativeToFirst(heldImuMeans(gyroTime, gyro, states, hp.trapezoid, gain, count));
  };
  const MisalignmentSearch<double> search;
  const Mat3<double> m0 = search.closedForm(states.imu, states.optical).rotation;
  const auto rows = static_cast<Eigen::Index>(3 * m + 3);
  auto residual = [&](const Eigen::Matrix<double, 6, 1>& x) {
    const Vec3<double> gain = Vec3<double>::Ones() + x.tail<3>();
    const Mat3<double> mm = m0 * expMatrix(Vec3<double>(x.head<3>()));
    const std::vector<Mat3<double>> a = relative(gain);
    Eigen::VectorXd r(rows);
    for (std::size_t s = 0; s < m; ++s)
      r.segment<3>(static_cast<Eigen::Index>(3 * s)) =
          logMatrix(Mat3<double>(a[s].transpose() * mm * states.optical[s] * mm.transpose())) / measurementSigma;
    r.tail<3>() = x.tail<3>() / priorSigma;
    return r;
  };
  Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
  constexpr double h = 1e-6;
  for (int iter = 0; iter < 10; ++iter) {
    const Eigen::VectorXd r = residual(x);
    Eigen::MatrixXd j(rows, 6);
    for (int c = 0; c < 6; ++c) {
      Eigen::Matrix<double, 6, 1> up = x, down = x;
      up(c) += h;
      down(c) -= h;
      j.col(c) = (residual(up) - residual(down)) / (2 * h);
    }
    const Eigen::Matrix<double, 6, 1> step = (j.transpose() * j).ldlt().solve(-j.transpose() * r);
    x += step;
    if (!x.allFinite() || x.tail<3>().cwiseAbs().maxCoeff() > maxError) {
      note = "the gyro scale estimate left the accepted range";
      return Vec3<double>::Ones();
    }
    if (step.cwiseAbs().maxCoeff() < 1e-10) break;
  }
  const Vec3<double> gain = Vec3<double>::Ones() + x.tail<3>();
  states.imu = relative(gain);
  note.clear();
  return gain;
}

}  // namespace detail

/// The misalignment of both bodies from an alignment recording. Throws
/// imujoint::Error when the holds or the clock offset cannot be found.
template <class Recording, class Table>
AlignmentEstimate estimateMisalignment(const Recording& imu, const Table& ref,
                                              const AlignmentRecordingParams& p = {}) {
  IMUJOINT_CHECK(imu.thighGyro.rows() >= 100 && ref.time.size() >= 100, "estimateMisalignment: ",
                 imu.thighGyro.rows(), " IMU samples and ", ref.time.size(),
                 " optical frames; expected at least 100 of each (an alignment recording of a few holds)");
  // Clock offset: both bodies' angular speed, IMU against optical, at the optical frame rate (both ~100 Hz).
  const Eigen::Index n = imu.thighGyro.rows();
  Series<double> wImu(n);
  for (Eigen::Index i = 0; i < n; ++i) wImu(i) = imu.thighGyro.row(i).norm() + imu.shankGyro.row(i).norm();
  const Series<double> wOpt = detail::opticalAngularSpeed(ref.thigh, ref.time) + detail::opticalAngularSpeed(ref.shank, ref.time);
  const double opticalStep = (ref.time.back() - ref.time.front()) / double(ref.time.size() - 1);
  const double imuStep = 1.0 / imu.rateHz;
  IMUJOINT_CHECK(std::abs(opticalStep - imuStep) <= 0.05 * imuStep, "estimateMisalignment: optical frame step ",
                 opticalStep, " s but IMU grid step ", imuStep, " s; expected the same rate (resample the reference)");
  const Eigen::Index lag = crossCorrelationLag(wImu, wOpt, std::min<Eigen::Index>(n, wOpt.size()) - 1);
  AlignmentEstimate out;
  // Frame k + lag pairs with IMU sample k: optical time t_(k+lag) is IMU time t_k.
  out.opticalOffsetSeconds = ref.time.front() + double(lag) * opticalStep - imu.time(0);
  std::vector<double> opticalOnImu(ref.time.size());
  for (std::size_t k = 0; k < ref.time.size(); ++k) opticalOnImu[k] = ref.time[k] - out.opticalOffsetSeconds;
  const std::vector<double> gyroTime(imu.time.data(), imu.time.data() + imu.time.size());
  out.thighStates = findHeldStates(gyroTime, imu.thighGyro, opticalOnImu, ref.thigh, p.holds);
  out.shankStates = findHeldStates(gyroTime, imu.shankGyro, opticalOnImu, ref.shank, p.holds);
  if (p.estimateGyroScale) {
    out.thighGyroGain = detail::applyGyroGain(gyroTime, imu.thighGyro, out.thighStates, p.holds, p.maxGyroScaleError,
                                              out.thighScaleNote);
    out.shankGyroGain = detail::applyGyroGain(gyroTime, imu.shankGyro, out.shankStates, p.holds, p.maxGyroScaleError,
                                              out.shankScaleNote);
  }
  const MisalignmentSearch<double> search(p.search);
  out.thigh = p.bruteForce ? search.bruteForce(out.thighStates.imu, out.thighStates.optical)
                           : search.closedForm(out.thighStates.imu, out.thighStates.optical);
  out.shank = p.bruteForce ? search.bruteForce(out.shankStates.imu, out.shankStates.optical)
                           : search.closedForm(out.shankStates.imu, out.shankStates.optical);
  return out;
}

}  // namespace imujoint
