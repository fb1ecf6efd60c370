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
  HeldStateParams holds{};        ///< hold detection (thresholds in rad/s and s)
  MisalignmentSearchParams search{};  ///< grid, refinement, progress callback
};

/// Both bodies' misalignment R_miss (R_rb = R_imu·R_miss) and how it was found.
struct AlignmentEstimate {
  MisalignmentResult<double> thigh, shank;
  double opticalOffsetSeconds = 0.0;  ///< IMU-grid time of optical time t is t − opticalOffsetSeconds
  HeldStates<double> thighStates, shankStates;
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
  const MisalignmentSearch<double> search(p.search);
  out.thigh = p.bruteForce ? search.bruteForce(out.thighStates.imu, out.thighStates.optical)
                           : search.closedForm(out.thighStates.imu, out.thighStates.optical);
  out.shank = p.bruteForce ? search.bruteForce(out.shankStates.imu, out.shankStates.optical)
                           : search.closedForm(out.shankStates.imu, out.shankStates.optical);
  return out;
}

}  // namespace imujoint
