#pragma once
/// \file
/// What simulate() returns: the recordings as the devices log them (four IMU
/// streams, the optical reference) and the ground truth of the session.
#include <array>
#include <cstdint>
#include <vector>

#include "imujoint/core/types.hpp"
#include "imujoint/sim/session_params.hpp"

namespace imujoint::sim {

// ---------------------------------------------------------------- results

/// One sensor stream as the device logs it.
struct ImuStream {
  std::vector<std::int64_t> epochMs;   ///< [ms] the device clock (the CSV's `epoc (ms)` column)
  std::vector<double> time;            ///< [s] true time of each sample since the recording start
  Samples3<double> values;             ///< m/s² (accelerometer, physical sign) or rad/s (gyroscope), every error applied
  std::vector<Quat<double>> orientation;  ///< true IMU orientation (IMU → lab) at each sample
};

/// One IMU: accelerometer and gyroscope streams.
struct ImuRecording {
  ImuStream acc;
  ImuStream gyro;
};

/// The optical reference on its own clock. Occluded frames hold NaN.
struct OpticalStream {
  std::vector<double> clockTime;         ///< [s] optical clock, k / rateHz (reference.csv's time_s)
  std::vector<double> time;              ///< [s] true time of each frame since the recording start
  std::vector<Mat3<double>> thigh;       ///< rigid-body rotation, body → lab (R_rb = R_imu·M)
  std::vector<Mat3<double>> shank;
  Samples3<double> pedal;                ///< [m] pedal marker, lab
};

/// A recording: two IMUs and (optionally) the reference.
struct Recording {
  std::int64_t startEpochMs = 0;  ///< [ms] epoch of true time 0
  double duration = 0.0;          ///< [s]
  ImuRecording thigh;
  ImuRecording shank;
  OpticalStream reference;        ///< empty when the optical system is disabled
};

/// What was drawn for one IMU.
struct ImuTruth {
  Mat3<double> mounting = Mat3<double>::Identity();      ///< R_imu = R_segment·mounting
  Mat3<double> misalignment = Mat3<double>::Identity();  ///< M: R_rb = R_imu·M (R_miss of paper-pipeline.md §5)
  double misalignmentDeg = 0.0;                          ///< rotation angle of M
  Vec3<double> gyroOffset = Vec3<double>::Zero();        ///< [rad/s] constant offset (the bias walk starts here)
  Vec3<double> gyroScale = Vec3<double>::Ones();         ///< [1] per-axis gain
  Vec3<double> gyroBiasEnd = Vec3<double>::Zero();       ///< [rad/s] bias at the end of the trial (after the walk)
  Vec3<double> accOffset = Vec3<double>::Zero();         ///< [m/s²]
  Vec3<double> accScale = Vec3<double>::Ones();          ///< [1]
};

/// Truth on the thigh gyroscope's sample times of the trial.
struct TruthSeries {
  std::vector<std::int64_t> epochMs;  ///< [ms] thigh gyro epoch
  std::vector<double> time;           ///< [s] true time
  std::vector<double> kneeDeg;        ///< 180° − angle between the segment frames
  std::vector<double> kneeImuDeg;     ///< 180° − angle between the IMU frames (what a perfect IMU method sees)
  std::vector<double> crankDeg;       ///< crank angle wrapped to [0, 360)
  std::vector<double> cadenceRpm;     ///< instantaneous crank rate
  std::vector<int> cycle;             ///< cycle index (−1 before the first knee-angle peak)
  std::vector<Quat<double>> thigh;    ///< segment orientation, body → lab
  std::vector<Quat<double>> shank;
};

/// Ground truth of a session.
struct SessionTruth {
  ImuTruth thigh, shank;
  double pedallingStart = 0.0;       ///< [s] true time the crank starts to turn (end of the stationary part)
  double rampEnd = 0.0;              ///< [s] cadence reached
  double opticalStart = 0.0;         ///< [s] true time of reference frame 0 (trial)
  double opticalDriftPpm = 0.0;      ///< [ppm]
  double alignmentOpticalStart = 0.0;  ///< [s] true time of alignment reference frame 0
  double peakCrankDeg = 0.0;         ///< crank angle of the knee-angle peak (every cycle starts there)
  double kneeMinDeg = 0.0;           ///< extremes of the knee angle over one revolution (the model)
  double kneeMaxDeg = 0.0;
  std::vector<double> cycleStarts;   ///< [s] knee-angle peaks after pedalling starts (cycle k: [k], [k+1])
  double cadenceMeanRpm = 0.0;       ///< mean of 60/period over complete cycles after the ramp
  TruthSeries series;
  /// Alignment recording: [start, end] true time of s = 0 (stationary) and the three holds.
  std::array<double, 4> holdStart{}, holdEnd{};
  std::array<Quat<double>, 4> thighHeld, shankHeld;  ///< IMU orientations held (IMU → lab)
};

struct Session {
  SessionParams params;
  std::uint64_t seed = 0;
  Recording trial;
  Recording alignment;  ///< empty when protocol.alignment is false
  SessionTruth truth;
};

}  // namespace imujoint::sim
