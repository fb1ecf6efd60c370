#pragma once
/// \file
/// Pedalling session simulator with ground truth (docs/simulator.md).
///
/// `simulate(params, seed)` returns a Session: the four IMU streams (thigh/shank ×
/// accelerometer/gyroscope, each on its own jittered sample times and start epoch),
/// the optical reference (rigid-body rotations and pedal marker on the optical clock,
/// with drift, start offset, misalignment, noise and occlusion gaps), a separate
/// alignment recording, and the truth (knee angle, crank angle, cycles, segment
/// orientations, every error drawn). Deterministic for a seed on every platform
/// (sim/random.hpp). Units inside: s, m, rad, rad/s, m/s²; MetaBase units (g, deg/s)
/// only appear in the error-model parameters, which are given in the sensor's own units.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "imujoint/core/error.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/sim/leg_kinematics.hpp"
#include "imujoint/sim/random.hpp"

namespace imujoint::sim {

// ---------------------------------------------------------------- parameters

/// Crank motion.
struct CadenceParams {
  double targetRpm = 90.0;          ///< [rpm] mean cadence. Default 90 (the paper's metronome goal).
  double variationRpm = 2.0;        ///< [rpm] SD of the slow random variation (sum of 4 sinusoids). Default 2.
  double variationMinPeriod = 40.0;   ///< [s] shortest period of the variation. Default 40.
  double variationMaxPeriod = 240.0;  ///< [s] longest period of the variation. Default 240.
  double rampSeconds = 2.0;         ///< [s] spin-up from rest to cadence (quintic, smooth acceleration). Default 2.
  double startCrankDeg = 90.0;      ///< [deg] crank angle while sitting still (pedal-marker convention). Default 90.
};

/// Session protocol (trial and alignment recording).
struct ProtocolParams {
  double stationarySeconds = 60.0;  ///< [s] sitting still before pedalling (the stationary minute). Default 60.
  double pedallingMinutes = 5.0;    ///< [min] M, pedalling after the stationary part. Default 5.
  bool alignment = true;            ///< simulate the alignment recording. Default true.
  double alignmentStationarySeconds = 10.0;  ///< [s] still at the start of the alignment recording (s = 0). Default 10.
  double alignmentMoveSeconds = 2.0;  ///< [s] each smooth turn between held orientations. Default 2.
  double alignmentHoldSeconds = 5.0;  ///< [s] each of the three holds (s = 1, 2, 3). Default 5.
  double alignmentTurnMinDeg = 40.0;  ///< [deg] smallest angle of a held orientation from the start. Default 40.
  double alignmentTurnMaxDeg = 90.0;  ///< [deg] largest angle of a held orientation from the start. Default 90.
};

/// Gyroscope error model, in the sensor's units (deg/s). Zero disables a term.
struct GyroErrorModel {
  double offsetMax = 1.5;        ///< [deg/s] constant offset per axis, uniform in ±offsetMax. Default 1.5.
  double biasRandomWalk = 0.001;  ///< [deg/s/√s] random walk of the bias. Default 0.001.
  double noise = 0.07;           ///< [deg/s] white noise SD per sample (BMI160-like). Default 0.07.
  double scaleErrorMax = 0.005;  ///< [1] scale error per axis, uniform in ±max. Default 0.005.
  double lsb = 0.061;            ///< [deg/s] quantisation step (MetaMotionR ±2000 deg/s); 0 = none. Default 0.061.
  double range = 2000.0;         ///< [deg/s] saturation. Default 2000.
  /// No errors at all (no quantisation either): the true body angular velocity.
  static GyroErrorModel none() { return {0.0, 0.0, 0.0, 0.0, 0.0, 2000.0}; }
};

/// Accelerometer error model, in the sensor's units (g). Zero disables a term.
struct AccErrorModel {
  double offsetMax = 0.02;       ///< [g] constant offset per axis, uniform in ±offsetMax. Default 0.02.
  double noise = 0.002;          ///< [g] white noise SD per sample. Default 0.002.
  double scaleErrorMax = 0.005;  ///< [1] scale error per axis, uniform in ±max. Default 0.005.
  double lsb = 0.001;            ///< [g] quantisation step (MetaBase resolution); 0 = none. Default 0.001.
  double range = 16.0;           ///< [g] saturation. Default 16.
  static AccErrorModel none() { return {0.0, 0.0, 0.0, 0.0, 16.0}; }
};

/// One IMU (MetaMotionR-like) on one segment.
struct ImuParams {
  AccErrorModel acc;
  GyroErrorModel gyro;
  double mountingErrorMaxDeg = 2.0;  ///< [deg] x axis off the segment axis: random axis, angle in [0, max]. Default 2.
  double positionFraction = 0.5;     ///< [1] position along the segment from its distal joint (knee/ankle). Default 0.5.
  double lateralOffset = 0.06;       ///< [m] from the segment axis along its lateral z axis (skin). Default 0.06.
  /// Ideal sensor: no errors, no quantisation, no mounting error.
  static ImuParams ideal() {
    ImuParams p;
    p.acc = AccErrorModel::none();
    p.gyro = GyroErrorModel::none();
    p.mountingErrorMaxDeg = 0.0;
    return p;
  }
};

/// IMU clocks and files.
struct ClockParams {
  std::int64_t startEpochMs = 1673511300000;      ///< [ms UTC] session start (2023-01-12T08:15:00Z). Default as given.
  std::int64_t alignmentEpochMs = 1673510400000;  ///< [ms UTC] alignment recording start (15 min earlier). Default as given.
  int utcOffsetMinutes = 120;  ///< [min] local-time offset written in the timestamp column (+0200). Default 120.
  int intervalMinMs = 8;       ///< [ms] shortest sample interval (uniform integer ms). Default 8.
  int intervalMaxMs = 12;      ///< [ms] longest sample interval. Default 12 (mean 10 ms = 100 Hz).
  int startDelayMaxMs = 200;   ///< [ms] each stream starts after a random delay in [0, max]. Default 200.
};

/// Optical motion capture (reference).
struct OpticalParams {
  bool enabled = true;             ///< simulate the reference. Default true.
  double rateHz = 100.0;           ///< [Hz] frame rate on the optical clock. Default 100.
  double clockDriftPpm = 56.0;     ///< [ppm] optical clock fast by this vs the IMU clock (paper: 7 in 124,000). Default 56.
  double leadSeconds = 5.0;        ///< [s] the trial reference starts this long before pedalling. Default 5.
  double alignmentDelaySeconds = 0.5;  ///< [s] alignment reference starts this long after the IMUs. Default 0.5.
  double misalignmentMinDeg = 1.0;  ///< [deg] rigid body vs IMU: random axis, angle uniform in [min, max]. Default 1.
  double misalignmentMaxDeg = 4.0;  ///< [deg] Default 4.
  double orientationNoiseDeg = 0.1;  ///< [deg] SD per axis of a random rotation on every frame. Default 0.1.
  double pedalNoise = 0.0005;        ///< [m] SD per axis of the pedal marker. Default 0.0005.
  double occlusionsPerMinute = 1.0;  ///< [1/min] gaps per rigid body and for the pedal marker. Default 1.
  int occlusionMinFrames = 2;        ///< [frames] shortest gap. Default 2.
  int occlusionMaxFrames = 15;       ///< [frames] longest gap. Default 15.
};

/// Everything the simulator needs. validate() throws imujoint::Error with a message
/// naming the field, its value and what was expected.
struct SessionParams {
  LegGeometry leg;
  CadenceParams cadence;
  ProtocolParams protocol;
  ImuParams thigh;
  ImuParams shank;
  ClockParams clock;
  OpticalParams optical;

  /// [s] trial duration: stationary part plus pedalling.
  double duration() const { return protocol.stationarySeconds + 60.0 * protocol.pedallingMinutes; }
  void validate() const;
};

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

Session simulate(const SessionParams& params, std::uint64_t seed);

// ---------------------------------------------------------------- implementation

namespace detail {

/// Random stream tags (one engine each).
enum Stream : std::uint64_t {
  kCadence = 1, kThighConst, kShankConst, kOpticalConst, kAlignConst,
  kTrialBase = 100, kAlignBase = 200  // + 10·imu + 0 acc times, 1 acc noise, 2 gyro times, 3 gyro noise; + 50 optical
};

/// Crank angle ψ(t) (rad), its rate and acceleration. Still until `start`, then a
/// quintic spin-up over `ramp` seconds to a cadence that varies slowly (a sum of four
/// sinusoids). ψ is tabulated every 10 ms by 4-point Gauss–Legendre integration of the
/// analytic rate and interpolated by cubic Hermite (error < 1e-8 rad).
class CrankMotion {
public:
  struct State {
    double angle, rate, accel;
  };

  CrankMotion(const CadenceParams& p, double start, double end, Random& rng)
      : start_(start), ramp_(p.rampSeconds), angle0_(p.startCrankDeg * kRadPerDeg) {
    const double k = 2.0 * kPi / 60.0;
    mean_ = p.targetRpm * k;
    const double amp = p.variationRpm * std::sqrt(2.0 / 4.0) * k;
    for (int j = 0; j < 4; ++j) {
      const double period = rng.uniform(p.variationMinPeriod, p.variationMaxPeriod);
      w_[j] = 2.0 * kPi / period;
      phase_[j] = rng.uniform(0.0, 2.0 * kPi);
      a_[j] = amp;
    }
    const int n = static_cast<int>(std::ceil((end - start) / kStep)) + 2;
    nodes_.resize(static_cast<std::size_t>(std::max(n, 2)));
    rates_.resize(nodes_.size());
    for (std::size_t i = 0; i < rates_.size(); ++i) rates_[i] = rateAt(start_ + kStep * static_cast<double>(i));
    nodes_[0] = angle0_;
    // Gauss–Legendre 4-point abscissae and weights on [-1, 1].
    const double x1 = 0.3399810435848563, x2 = 0.8611363115940526;
    const double w1 = 0.6521451548625461, w2 = 0.3478548451374538;
    for (std::size_t i = 1; i < nodes_.size(); ++i) {
      const double a = start_ + kStep * static_cast<double>(i - 1), h = 0.5 * kStep, c = a + h;
      const double integral = h * (w1 * (rateAt(c - h * x1) + rateAt(c + h * x1)) +
                                   w2 * (rateAt(c - h * x2) + rateAt(c + h * x2)));
      nodes_[i] = nodes_[i - 1] + integral;
    }
  }

  /// Analytic crank rate (rad/s).
  double rateAt(double t) const {
    if (t <= start_) return 0.0;
    return smooth((t - start_) / ramp_) * cadence(t);
  }

  State at(double t) const {
    if (t <= start_) return {angle0_, 0.0, 0.0};
    const double tau = (t - start_) / ramp_;
    const double s = smooth(tau), ds = tau < 1.0 ? 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / ramp_ : 0.0;
    double c = mean_, dc = 0.0;
    for (int j = 0; j < 4; ++j) {
      const double arg = w_[j] * (t - start_) + phase_[j];
      c += a_[j] * std::sin(arg);
      dc += a_[j] * w_[j] * std::cos(arg);
    }
    return {angle(t), s * c, ds * c + s * dc};
  }

  /// The first time ψ reaches `target` (rad), by bisection on the tabulated angle;
  /// +inf if it is never reached.
  double timeOfAngle(double target) const {
    if (target <= nodes_.front()) return start_;
    auto it = std::lower_bound(nodes_.begin(), nodes_.end(), target);
    if (it == nodes_.end()) return std::numeric_limits<double>::infinity();
    const auto i = static_cast<std::size_t>(it - nodes_.begin());  // nodes_[i-1] < target <= nodes_[i]
    double lo = start_ + kStep * static_cast<double>(i - 1), hi = lo + kStep;
    for (int k = 0; k < 60; ++k) {
      const double mid = 0.5 * (lo + hi);
      (angle(mid) < target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }

  double start() const { return start_; }
  double rampEnd() const { return start_ + ramp_; }

private:
  static constexpr double kStep = 0.01;
  static double smooth(double tau) {
    if (tau >= 1.0) return 1.0;
    return tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
  }
  double cadence(double t) const {
    double v = mean_;
    for (int j = 0; j < 4; ++j) v += a_[j] * std::sin(w_[j] * (t - start_) + phase_[j]);
    return v;
  }
  double angle(double t) const {
    const double u = (t - start_) / kStep;
    auto i = static_cast<std::size_t>(std::max(0.0, std::floor(u)));
    if (i + 1 >= nodes_.size()) i = nodes_.size() - 2;
    const double t0 = start_ + kStep * static_cast<double>(i);
    const double s = (t - t0) / kStep;
    const double p0 = nodes_[i], p1 = nodes_[i + 1];
    const double m0 = rates_[i] * kStep, m1 = rates_[i + 1] * kStep;
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1;
  }

  double start_, ramp_, angle0_, mean_ = 0.0;
  std::array<double, 4> w_{}, phase_{}, a_{};
  std::vector<double> nodes_;  // ψ at start + 10 ms · i
  std::vector<double> rates_;  // ψ̇ there
};

/// Kinematics of one sensor at one instant.
struct SensorState {
  Mat3<double> orientation;    ///< IMU → lab
  Vec3<double> omega;          ///< [rad/s] body frame
  Vec3<double> specificForce;  ///< [m/s²] body frame, physical sign (+g up at rest)
};

/// Where an IMU sits on its segment.
struct Mount {
  bool thigh = true;
  Mat3<double> rotation = Mat3<double>::Identity();
  double fraction = 0.5, lateral = 0.06;
};

inline void sensorFrame(const LegModel& leg, const LegPose& p, const Mount& m, Mat3<double>& r, Vec3<double>& pos) {
  const Mat3<double>& seg = m.thigh ? p.thigh : p.shank;
  const Vec3<double>& distal = m.thigh ? p.knee : p.ankle;
  const double length = m.thigh ? leg.geometry().thighLength : leg.geometry().shankLength;
  r = seg * m.rotation;
  pos = distal + (m.fraction * length) * seg.col(0) + m.lateral * seg.col(2);
}

/// The sensor during the trial. Everything is a function of ψ; time enters through
/// ψ̇ and ψ̈: ω = ψ̇·Ω(ψ) with Ω = log(R(ψ−h)ᵀR(ψ+h))/(2h) (second order, body frame),
/// a = p''(ψ)·ψ̇² + p'(ψ)·ψ̈ by central differences, f = Rᵀ(a + g·e_z).
inline SensorState trialSensor(const LegModel& leg, const CrankMotion& crank, const Mount& m, double t) {
  const CrankMotion::State st = crank.at(t);
  SensorState out;
  Vec3<double> p0;
  sensorFrame(leg, leg.pose(st.angle), m, out.orientation, p0);
  Vec3<double> a = Vec3<double>::Zero();
  out.omega.setZero();
  if (st.rate != 0.0 || st.accel != 0.0) {
    constexpr double h = 1e-3;  // rad of crank angle
    Mat3<double> rm, rp;
    Vec3<double> pm, pp;
    sensorFrame(leg, leg.pose(st.angle - h), m, rm, pm);
    sensorFrame(leg, leg.pose(st.angle + h), m, rp, pp);
    out.omega = logMatrix(rm.transpose() * rp) * (st.rate / (2.0 * h));
    const Vec3<double> d1 = (pp - pm) / (2.0 * h);
    const Vec3<double> d2 = (pp - 2.0 * p0 + pm) / (h * h);
    a = d2 * (st.rate * st.rate) + d1 * st.accel;
  }
  out.specificForce = out.orientation.transpose() * (a + Vec3<double>(0.0, 0.0, kGravity));
  return out;
}

/// Alignment recording: held orientations joined by minimum-jerk turns about a fixed
/// body axis, R(t) = R_a·exp(s(t)·v) with v = log(R_aᵀR_b), so ω_body = ṡ·v exactly.
/// The sensor turns about itself (no linear acceleration).
struct AlignmentMotion {
  std::array<Quat<double>, 4> held;
  std::array<double, 4> holdStart{}, holdEnd{};  // holdEnd[s] = start of the turn to s+1

  SensorState at(double t) const {
    SensorState out;
    out.omega.setZero();
    int s = 0;
    while (s < 3 && t >= holdStart[s + 1]) ++s;
    Quat<double> q = held[s];
    if (s < 3 && t > holdEnd[s]) {
      const double dur = holdStart[s + 1] - holdEnd[s];
      const double tau = (t - holdEnd[s]) / dur;
      const double sm = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
      const double ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / dur;
      const Vec3<double> v = logQuaternion(Quat<double>(held[s].conjugate() * held[s + 1]));
      q = held[s] * expQuaternion(v * sm);
      out.omega = v * ds;
    }
    out.orientation = q.normalized().toRotationMatrix();
    out.specificForce = out.orientation.transpose() * Vec3<double>(0.0, 0.0, kGravity);
    return out;
  }
};

/// Sample epochs of one stream: a random start delay, then jittered integer intervals.
inline void sampleTimes(const ClockParams& c, std::int64_t epoch0, double duration, Random& rng, ImuStream& s) {
  std::int64_t offset = rng.uniformInt(0, c.startDelayMaxMs);
  const auto endMs = static_cast<std::int64_t>(std::floor(duration * 1000.0));
  const auto expected = static_cast<std::size_t>(duration * 1000.0 / (0.5 * (c.intervalMinMs + c.intervalMaxMs))) + 16;
  s.epochMs.reserve(expected);
  s.time.reserve(expected);
  while (offset <= endMs) {
    s.epochMs.push_back(epoch0 + offset);
    s.time.push_back(static_cast<double>(offset) / 1000.0);
    offset += rng.uniformInt(c.intervalMinMs, c.intervalMaxMs);
  }
}

/// Constant errors of one IMU (same device in the trial and the alignment recording).
struct ImuConstants {
  Vec3<double> gyroOffset, gyroScale, accOffset, accScale;  // SI offsets
};

inline ImuConstants drawConstants(const ImuParams& p, Random& rng) {
  ImuConstants c;
  for (int i = 0; i < 3; ++i) c.gyroOffset[i] = rng.uniform(-p.gyro.offsetMax, p.gyro.offsetMax) * kRadPerDeg;
  for (int i = 0; i < 3; ++i) c.gyroScale[i] = 1.0 + rng.uniform(-p.gyro.scaleErrorMax, p.gyro.scaleErrorMax);
  for (int i = 0; i < 3; ++i) c.accOffset[i] = rng.uniform(-p.acc.offsetMax, p.acc.offsetMax) * kGravity;
  for (int i = 0; i < 3; ++i) c.accScale[i] = 1.0 + rng.uniform(-p.acc.scaleErrorMax, p.acc.scaleErrorMax);
  return c;
}

/// Round to the quantisation step and saturate, in the sensor's units.
inline double quantise(double v, double lsb, double range) {
  if (lsb > 0.0) v = std::round(v / lsb) * lsb;
  return std::clamp(v, -range, range);
}

/// Fill one stream's values (and true orientations) from a motion source.
/// gyro: (1+s)∘ω + bias(t) + noise, the bias starting at the offset and walking;
/// acc: (1+s)∘f + offset + noise; both quantised in the sensor's units.
template <class Motion>
void fillStream(const Motion& motion, bool gyro, const ImuParams& p, const ImuConstants& c, Random& noise,
                ImuStream& s, Vec3<double>* biasEnd) {
  const std::size_t n = s.time.size();
  s.values.resize(static_cast<Eigen::Index>(n), 3);
  s.orientation.resize(n);
  Vec3<double> bias = c.gyroOffset;
  const double rw = p.gyro.biasRandomWalk * kRadPerDeg, gn = p.gyro.noise * kRadPerDeg, an = p.acc.noise * kGravity;
  for (std::size_t k = 0; k < n; ++k) {
    const SensorState st = motion(s.time[k]);
    s.orientation[k] = Quat<double>(st.orientation);
    const auto row = static_cast<Eigen::Index>(k);
    if (gyro) {
      if (k > 0 && rw > 0.0) bias += noise.normal3() * (rw * std::sqrt(s.time[k] - s.time[k - 1]));
      Vec3<double> m = c.gyroScale.cwiseProduct(st.omega) + bias;
      if (gn > 0.0) m += noise.normal3() * gn;
      for (int i = 0; i < 3; ++i)
        s.values(row, i) = quantise(m[i] * kDegPerRad, p.gyro.lsb, p.gyro.range) * kRadPerDeg;
    } else {
      Vec3<double> m = c.accScale.cwiseProduct(st.specificForce) + c.accOffset;
      if (an > 0.0) m += noise.normal3() * an;
      for (int i = 0; i < 3; ++i) s.values(row, i) = quantise(m[i] / kGravity, p.acc.lsb, p.acc.range) * kGravity;
    }
  }
  if (biasEnd != nullptr) *biasEnd = bias;
}

/// Optical frames on the drifting clock, t_k = start + (k / rate) / (1 + drift·1e-6).
template <class Frame>
void fillOptical(const OpticalParams& o, double start, double duration, Random& rng, const Frame& frame,
                 OpticalStream& out) {
  const double rate = 1.0 + o.clockDriftPpm * 1e-6;
  const auto n = static_cast<std::size_t>(std::max(0.0, std::floor((duration - start) * rate * o.rateHz)) + 1);
  out.clockTime.resize(n);
  out.time.resize(n);
  out.thigh.resize(n);
  out.shank.resize(n);
  out.pedal.resize(static_cast<Eigen::Index>(n), 3);
  const double noise = o.orientationNoiseDeg * kRadPerDeg;
  for (std::size_t k = 0; k < n; ++k) {
    out.clockTime[k] = static_cast<double>(k) / o.rateHz;
    out.time[k] = start + out.clockTime[k] / rate;
    Mat3<double> thigh, shank;
    Vec3<double> pedal;
    frame(out.time[k], thigh, shank, pedal);
    if (noise > 0.0) {
      thigh = thigh * expMatrix(rng.normal3() * noise);
      shank = shank * expMatrix(rng.normal3() * noise);
    }
    if (o.pedalNoise > 0.0) pedal += rng.normal3() * o.pedalNoise;
    out.thigh[k] = thigh;
    out.shank[k] = shank;
    out.pedal.row(static_cast<Eigen::Index>(k)) = pedal.transpose();
  }
  // Occlusion gaps: for each of thigh, shank, pedal, about rate·minutes gaps at random frames.
  const double expected = o.occlusionsPerMinute * static_cast<double>(n) / (o.rateHz * 60.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int channel = 0; channel < 3 && n > 0; ++channel) {
    const auto gaps = static_cast<int>(std::floor(expected + rng.uniform()));
    for (int g = 0; g < gaps; ++g) {
      const auto first = static_cast<std::size_t>(rng.uniformInt(0, static_cast<std::int64_t>(n) - 1));
      const auto len = static_cast<std::size_t>(rng.uniformInt(o.occlusionMinFrames, o.occlusionMaxFrames));
      for (std::size_t k = first; k < std::min(n, first + len); ++k) {
        if (channel == 0) out.thigh[k].setConstant(nan);
        if (channel == 1) out.shank[k].setConstant(nan);
        if (channel == 2) out.pedal.row(static_cast<Eigen::Index>(k)).setConstant(nan);
      }
    }
  }
}

inline double wrap360(double deg) {
  double w = std::fmod(deg, 360.0);
  if (w < 0.0) w += 360.0;
  return w;
}

}  // namespace detail

/// The trial's truth as functions of time, rebuilt from a Session's parameters and seed
/// (the same crank motion and leg that simulate() used), so it can be evaluated at any
/// instant — e.g. on a pipeline's resampled grid. t is true time in seconds since the
/// trial start; an IMU epoch e (ms) is at t = (e − trial.startEpochMs) / 1000.
class TruthModel {
public:
  explicit TruthModel(const Session& s)
      : leg_(s.params.leg),
        crank_(makeCrank(s.params, s.seed)),
        thighMount_(s.truth.thigh.mounting),
        shankMount_(s.truth.shank.mounting),
        startEpochMs_(s.trial.startEpochMs) {}

  /// Leg pose (segment frames body → lab, joint and pedal positions) at time t.
  LegPose pose(double t) const { return leg_.pose(crank_.at(t).angle); }
  /// True knee angle (deg): 180° − angle between the segment frames.
  double kneeDeg(double t) const { return LegModel::kneeAngle(pose(t)) * kDegPerRad; }
  /// 180° − angle between the two IMU frames (segment · mounting).
  double kneeImuDeg(double t) const {
    const LegPose p = pose(t);
    return 180.0 - rotationAngle((p.thigh * thighMount_).transpose() * (p.shank * shankMount_)) * kDegPerRad;
  }
  /// Crank angle (deg, [0, 360), pedal-marker convention) and unwrapped (rad).
  double crankDeg(double t) const { return detail::wrap360(crank_.at(t).angle * kDegPerRad); }
  double crankAngleUnwrapped(double t) const { return crank_.at(t).angle; }
  /// Instantaneous cadence (rpm).
  double cadenceRpm(double t) const { return crank_.at(t).rate * 60.0 / (2.0 * kPi); }
  /// True time of an IMU epoch (ms) of the trial.
  double timeOfEpoch(std::int64_t epochMs) const { return static_cast<double>(epochMs - startEpochMs_) / 1000.0; }

private:
  static detail::CrankMotion makeCrank(const SessionParams& p, std::uint64_t seed) {
    Random rng(seed, detail::kCadence);
    return detail::CrankMotion(p.cadence, p.protocol.stationarySeconds, p.duration(), rng);
  }
  LegModel leg_;
  detail::CrankMotion crank_;
  Mat3<double> thighMount_, shankMount_;
  std::int64_t startEpochMs_;
};

inline void SessionParams::validate() const {
  leg.validate();
  auto finite = [](double v) { return std::isfinite(v); };
  IMUJOINT_CHECK(finite(cadence.targetRpm) && cadence.targetRpm > 0.0, "SessionParams.cadence.targetRpm = ",
                 cadence.targetRpm, ": expected a finite cadence > 0 rpm");
  IMUJOINT_CHECK(finite(cadence.variationRpm) && cadence.variationRpm >= 0.0 &&
                     cadence.variationRpm * std::sqrt(8.0) < cadence.targetRpm,
                 "SessionParams.cadence.variationRpm = ", cadence.variationRpm,
                 ": expected >= 0 and below targetRpm / 2.83 (the crank must never stop or turn back)");
  IMUJOINT_CHECK(finite(cadence.variationMinPeriod) && cadence.variationMinPeriod > 0.0 &&
                     finite(cadence.variationMaxPeriod) && cadence.variationMaxPeriod >= cadence.variationMinPeriod,
                 "SessionParams.cadence.variationMinPeriod/MaxPeriod = ", cadence.variationMinPeriod, "/",
                 cadence.variationMaxPeriod, " s: expected 0 < min <= max");
  IMUJOINT_CHECK(finite(cadence.rampSeconds) && cadence.rampSeconds > 0.0, "SessionParams.cadence.rampSeconds = ",
                 cadence.rampSeconds, ": expected > 0 s");
  IMUJOINT_CHECK(finite(cadence.startCrankDeg), "SessionParams.cadence.startCrankDeg must be finite");
  IMUJOINT_CHECK(finite(protocol.stationarySeconds) && protocol.stationarySeconds >= 0.0 &&
                     protocol.stationarySeconds <= 3600.0,
                 "SessionParams.protocol.stationarySeconds = ", protocol.stationarySeconds, ": expected 0..3600 s");
  IMUJOINT_CHECK(finite(protocol.pedallingMinutes) && protocol.pedallingMinutes > 0.0 &&
                     protocol.pedallingMinutes <= 600.0,
                 "SessionParams.protocol.pedallingMinutes = ", protocol.pedallingMinutes,
                 ": expected 0 < minutes <= 600");
  IMUJOINT_CHECK(finite(protocol.alignmentStationarySeconds) && protocol.alignmentStationarySeconds > 0.0 &&
                     finite(protocol.alignmentMoveSeconds) && protocol.alignmentMoveSeconds > 0.0 &&
                     finite(protocol.alignmentHoldSeconds) && protocol.alignmentHoldSeconds > 0.0,
                 "SessionParams.protocol: alignment stationary/move/hold seconds (", protocol.alignmentStationarySeconds,
                 ", ", protocol.alignmentMoveSeconds, ", ", protocol.alignmentHoldSeconds, "): expected each > 0");
  IMUJOINT_CHECK(protocol.alignmentTurnMinDeg >= 10.0 && protocol.alignmentTurnMaxDeg >= protocol.alignmentTurnMinDeg &&
                     protocol.alignmentTurnMaxDeg <= 170.0,
                 "SessionParams.protocol.alignmentTurnMinDeg/MaxDeg = ", protocol.alignmentTurnMinDeg, "/",
                 protocol.alignmentTurnMaxDeg, ": expected 10 <= min <= max <= 170 deg");
  for (const ImuParams* imu : {&thigh, &shank}) {
    const char* name = imu == &thigh ? "SessionParams.thigh" : "SessionParams.shank";
    const GyroErrorModel& g = imu->gyro;
    const AccErrorModel& a = imu->acc;
    IMUJOINT_CHECK(g.offsetMax >= 0.0 && g.biasRandomWalk >= 0.0 && g.noise >= 0.0 && g.scaleErrorMax >= 0.0 &&
                       g.scaleErrorMax < 0.5 && g.lsb >= 0.0 && g.range > 0.0 && finite(g.offsetMax + g.biasRandomWalk +
                                                                                         g.noise + g.lsb + g.range),
                   name, ".gyro: offsetMax ", g.offsetMax, ", biasRandomWalk ", g.biasRandomWalk, ", noise ", g.noise,
                   ", scaleErrorMax ", g.scaleErrorMax, ", lsb ", g.lsb, ", range ", g.range,
                   ": expected finite, >= 0, scale < 0.5 and range > 0");
    IMUJOINT_CHECK(a.offsetMax >= 0.0 && a.noise >= 0.0 && a.scaleErrorMax >= 0.0 && a.scaleErrorMax < 0.5 &&
                       a.lsb >= 0.0 && a.range > 0.0 && finite(a.offsetMax + a.noise + a.lsb + a.range),
                   name, ".acc: offsetMax ", a.offsetMax, ", noise ", a.noise, ", scaleErrorMax ", a.scaleErrorMax,
                   ", lsb ", a.lsb, ", range ", a.range, ": expected finite, >= 0, scale < 0.5 and range > 0");
    IMUJOINT_CHECK(imu->mountingErrorMaxDeg >= 0.0 && imu->mountingErrorMaxDeg <= 45.0, name,
                   ".mountingErrorMaxDeg = ", imu->mountingErrorMaxDeg, ": expected 0..45 deg");
    IMUJOINT_CHECK(imu->positionFraction >= 0.0 && imu->positionFraction <= 1.0, name, ".positionFraction = ",
                   imu->positionFraction, ": expected 0..1 (along the segment)");
    IMUJOINT_CHECK(finite(imu->lateralOffset) && std::abs(imu->lateralOffset) < 0.3, name, ".lateralOffset = ",
                   imu->lateralOffset, " m: expected |offset| < 0.3 m");
  }
  IMUJOINT_CHECK(clock.intervalMinMs > 0 && clock.intervalMaxMs >= clock.intervalMinMs && clock.intervalMaxMs <= 10000,
                 "SessionParams.clock.intervalMinMs/MaxMs = ", clock.intervalMinMs, "/", clock.intervalMaxMs,
                 ": expected 0 < min <= max ms (a zero interval is a zero sample rate)");
  IMUJOINT_CHECK(clock.startDelayMaxMs >= 0, "SessionParams.clock.startDelayMaxMs = ", clock.startDelayMaxMs,
                 ": expected >= 0");
  IMUJOINT_CHECK(clock.utcOffsetMinutes > -24 * 60 && clock.utcOffsetMinutes < 24 * 60,
                 "SessionParams.clock.utcOffsetMinutes = ", clock.utcOffsetMinutes, ": expected within ±24 h");
  if (optical.enabled) {
    IMUJOINT_CHECK(finite(optical.rateHz) && optical.rateHz > 0.0 && optical.rateHz <= 10000.0,
                   "SessionParams.optical.rateHz = ", optical.rateHz, ": expected a frame rate > 0 Hz");
    IMUJOINT_CHECK(finite(optical.clockDriftPpm) && std::abs(optical.clockDriftPpm) < 1e5,
                   "SessionParams.optical.clockDriftPpm = ", optical.clockDriftPpm, ": expected |drift| < 1e5 ppm");
    IMUJOINT_CHECK(finite(optical.leadSeconds) && optical.leadSeconds >= 0.0 &&
                       optical.leadSeconds <= protocol.stationarySeconds,
                   "SessionParams.optical.leadSeconds = ", optical.leadSeconds,
                   ": expected 0 <= lead <= protocol.stationarySeconds (", protocol.stationarySeconds, ")");
    IMUJOINT_CHECK(finite(optical.alignmentDelaySeconds) && optical.alignmentDelaySeconds >= 0.0 &&
                       optical.alignmentDelaySeconds < protocol.alignmentStationarySeconds,
                   "SessionParams.optical.alignmentDelaySeconds = ", optical.alignmentDelaySeconds,
                   ": expected 0 <= delay < protocol.alignmentStationarySeconds");
    IMUJOINT_CHECK(optical.misalignmentMinDeg >= 0.0 && optical.misalignmentMaxDeg >= optical.misalignmentMinDeg &&
                       optical.misalignmentMaxDeg <= 45.0,
                   "SessionParams.optical.misalignmentMinDeg/MaxDeg = ", optical.misalignmentMinDeg, "/",
                   optical.misalignmentMaxDeg, ": expected 0 <= min <= max <= 45 deg");
    IMUJOINT_CHECK(optical.orientationNoiseDeg >= 0.0 && optical.orientationNoiseDeg < 10.0 &&
                       optical.pedalNoise >= 0.0 && optical.pedalNoise < 0.1,
                   "SessionParams.optical: orientationNoiseDeg ", optical.orientationNoiseDeg, ", pedalNoise ",
                   optical.pedalNoise, ": expected >= 0 and small (< 10 deg, < 0.1 m)");
    IMUJOINT_CHECK(optical.occlusionsPerMinute >= 0.0 && finite(optical.occlusionsPerMinute) &&
                       optical.occlusionMinFrames >= 1 && optical.occlusionMaxFrames >= optical.occlusionMinFrames,
                   "SessionParams.optical: occlusionsPerMinute ", optical.occlusionsPerMinute, ", frames ",
                   optical.occlusionMinFrames, "..", optical.occlusionMaxFrames, ": expected rate >= 0, 1 <= min <= max");
  }
}

inline Session simulate(const SessionParams& params, std::uint64_t seed) {
  using namespace detail;
  params.validate();
  Session session;
  session.params = params;
  session.seed = seed;
  SessionTruth& truth = session.truth;
  truth.thighHeld.fill(Quat<double>::Identity());  // stays so when there is no alignment recording
  truth.shankHeld.fill(Quat<double>::Identity());
  const LegModel leg(params.leg);
  const double duration = params.duration();
  const double start = params.protocol.stationarySeconds;

  Random cadenceRng(seed, kCadence);
  const CrankMotion crank(params.cadence, start, duration, cadenceRng);
  truth.pedallingStart = start;
  truth.rampEnd = crank.rampEnd();

  // Constant errors and mountings of both IMUs, misalignments of both rigid bodies.
  const ImuParams* imuParams[2] = {&params.thigh, &params.shank};
  ImuTruth* imuTruth[2] = {&truth.thigh, &truth.shank};
  ImuConstants constants[2];
  Mount mounts[2];
  Random opticalConst(seed, kOpticalConst);
  for (int i = 0; i < 2; ++i) {
    Random rng(seed, i == 0 ? kThighConst : kShankConst);
    constants[i] = drawConstants(*imuParams[i], rng);
    mounts[i].thigh = i == 0;
    mounts[i].rotation = rng.rotation(0.0, imuParams[i]->mountingErrorMaxDeg * kRadPerDeg);
    mounts[i].fraction = imuParams[i]->positionFraction;
    mounts[i].lateral = imuParams[i]->lateralOffset;
    ImuTruth& t = *imuTruth[i];
    t.mounting = mounts[i].rotation;
    t.misalignment = opticalConst.rotation(params.optical.misalignmentMinDeg * kRadPerDeg,
                                           params.optical.misalignmentMaxDeg * kRadPerDeg);
    t.misalignmentDeg = rotationAngle(t.misalignment) * kDegPerRad;
    t.gyroOffset = constants[i].gyroOffset;
    t.gyroScale = constants[i].gyroScale;
    t.accOffset = constants[i].accOffset;
    t.accScale = constants[i].accScale;
  }

  // ---- the trial
  Recording& trial = session.trial;
  trial.startEpochMs = params.clock.startEpochMs;
  trial.duration = duration;
  ImuRecording* recs[2] = {&trial.thigh, &trial.shank};
  for (int i = 0; i < 2; ++i) {
    const auto base = static_cast<std::uint64_t>(kTrialBase + 10 * i);
    Random accTimes(seed, base + 0), accNoise(seed, base + 1), gyroTimes(seed, base + 2), gyroNoise(seed, base + 3);
    sampleTimes(params.clock, trial.startEpochMs, duration, accTimes, recs[i]->acc);
    sampleTimes(params.clock, trial.startEpochMs, duration, gyroTimes, recs[i]->gyro);
    const Mount mount = mounts[i];
    auto motion = [&leg, &crank, mount](double t) { return trialSensor(leg, crank, mount, t); };
    fillStream(motion, false, *imuParams[i], constants[i], accNoise, recs[i]->acc, nullptr);
    fillStream(motion, true, *imuParams[i], constants[i], gyroNoise, recs[i]->gyro, &imuTruth[i]->gyroBiasEnd);
  }

  // Knee-angle extremes and the crank angle of the peak: the model is periodic in ψ,
  // so a dense scan plus golden-section refinement finds them once for all cycles.
  {
    auto knee = [&leg](double psi) { return LegModel::kneeAngle(leg.pose(psi)); };
    const int n = 3600;
    int iMax = 0, iMin = 0;
    std::vector<double> values(n);
    for (int k = 0; k < n; ++k) {
      values[static_cast<std::size_t>(k)] = knee(2.0 * kPi * k / n);
      if (values[static_cast<std::size_t>(k)] > values[static_cast<std::size_t>(iMax)]) iMax = k;
      if (values[static_cast<std::size_t>(k)] < values[static_cast<std::size_t>(iMin)]) iMin = k;
    }
    auto refine = [&](int k, double sign) {
      double lo = 2.0 * kPi * (k - 1) / n, hi = 2.0 * kPi * (k + 1) / n;
      const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
      for (int it = 0; it < 60; ++it) {
        const double a = hi - gr * (hi - lo), b = lo + gr * (hi - lo);
        if (sign * knee(a) > sign * knee(b)) hi = b; else lo = a;
      }
      return 0.5 * (lo + hi);
    };
    const double psiMax = refine(iMax, 1.0), psiMin = refine(iMin, -1.0);
    truth.kneeMaxDeg = knee(psiMax) * kDegPerRad;
    truth.kneeMinDeg = knee(psiMin) * kDegPerRad;
    truth.peakCrankDeg = wrap360(psiMax * kDegPerRad);
    // Cycle boundaries: every time ψ passes the peak angle after pedalling starts.
    const double psi0 = params.cadence.startCrankDeg * kRadPerDeg;
    double target = psiMax + 2.0 * kPi * std::ceil((psi0 - psiMax) / (2.0 * kPi));
    if (target <= psi0) target += 2.0 * kPi;
    for (;; target += 2.0 * kPi) {
      const double t = crank.timeOfAngle(target);
      if (!(t <= duration)) break;
      truth.cycleStarts.push_back(t);
    }
    double sum = 0.0;
    int count = 0;
    for (std::size_t k = 0; k + 1 < truth.cycleStarts.size(); ++k) {
      if (truth.cycleStarts[k] < truth.rampEnd) continue;
      sum += 60.0 / (truth.cycleStarts[k + 1] - truth.cycleStarts[k]);
      ++count;
    }
    truth.cadenceMeanRpm = count > 0 ? sum / count : 0.0;
  }

  // Truth on the thigh gyro's samples.
  {
    TruthSeries& s = truth.series;
    const ImuStream& g = trial.thigh.gyro;
    const std::size_t n = g.time.size();
    s.epochMs = g.epochMs;
    s.time = g.time;
    s.kneeDeg.resize(n);
    s.kneeImuDeg.resize(n);
    s.crankDeg.resize(n);
    s.cadenceRpm.resize(n);
    s.cycle.resize(n);
    s.thigh.resize(n);
    s.shank.resize(n);
    std::size_t next = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const CrankMotion::State st = crank.at(g.time[k]);
      const LegPose p = leg.pose(st.angle);
      s.kneeDeg[k] = LegModel::kneeAngle(p) * kDegPerRad;
      const Mat3<double> ti = p.thigh * mounts[0].rotation, si = p.shank * mounts[1].rotation;
      s.kneeImuDeg[k] = 180.0 - rotationAngle(ti.transpose() * si) * kDegPerRad;
      s.crankDeg[k] = wrap360(st.angle * kDegPerRad);
      s.cadenceRpm[k] = st.rate * 60.0 / (2.0 * kPi);
      while (next < truth.cycleStarts.size() && truth.cycleStarts[next] <= g.time[k]) ++next;
      s.cycle[k] = static_cast<int>(next) - 1;
      s.thigh[k] = Quat<double>(p.thigh);
      s.shank[k] = Quat<double>(p.shank);
    }
  }

  // Optical reference of the trial: R_rb = R_segment·mounting·M, noise, gaps; pedal marker.
  const Mat3<double> rbThigh = mounts[0].rotation * truth.thigh.misalignment;
  const Mat3<double> rbShank = mounts[1].rotation * truth.shank.misalignment;
  truth.opticalDriftPpm = params.optical.clockDriftPpm;
  if (params.optical.enabled) {
    truth.opticalStart = start - params.optical.leadSeconds;
    Random rng(seed, kTrialBase + 50);
    auto frame = [&](double t, Mat3<double>& th, Mat3<double>& sh, Vec3<double>& pedal) {
      const LegPose p = leg.pose(crank.at(t).angle);
      th = p.thigh * rbThigh;
      sh = p.shank * rbShank;
      pedal = p.pedal;
    };
    fillOptical(params.optical, truth.opticalStart, duration, rng, frame, trial.reference);
  }

  // ---- the alignment recording: both bodies start as on the bike at rest, then turn
  // into three distinct held orientations.
  if (params.protocol.alignment) {
    const ProtocolParams& pr = params.protocol;
    Recording& al = session.alignment;
    al.startEpochMs = params.clock.alignmentEpochMs;
    al.duration = pr.alignmentStationarySeconds + 3.0 * (pr.alignmentMoveSeconds + pr.alignmentHoldSeconds);
    Random rng(seed, kAlignConst);
    const LegPose rest = leg.pose(params.cadence.startCrankDeg * kRadPerDeg);
    AlignmentMotion motions[2];
    for (int i = 0; i < 2; ++i) {
      AlignmentMotion& m = motions[i];
      const Mat3<double> r0 = (i == 0 ? rest.thigh : rest.shank) * mounts[i].rotation;
      m.held[0] = Quat<double>(r0);
      for (int s = 1; s < 4; ++s) {
        // Distinct: each held orientation at least 20° from every other one.
        for (int attempt = 0;; ++attempt) {
          const Mat3<double> turn = rng.rotation(pr.alignmentTurnMinDeg * kRadPerDeg, pr.alignmentTurnMaxDeg * kRadPerDeg);
          const Quat<double> q(Mat3<double>(r0 * turn));
          bool distinct = true;
          for (int o = 1; o < s; ++o) distinct = distinct && q.angularDistance(m.held[o]) > 20.0 * kRadPerDeg;
          if (distinct || attempt > 100) {
            m.held[s] = q;
            break;
          }
        }
      }
      m.holdStart[0] = 0.0;
      m.holdEnd[0] = pr.alignmentStationarySeconds;
      for (int s = 1; s < 4; ++s) {
        m.holdStart[s] = m.holdEnd[s - 1] + pr.alignmentMoveSeconds;
        m.holdEnd[s] = m.holdStart[s] + pr.alignmentHoldSeconds;
      }
    }
    truth.holdStart = motions[0].holdStart;
    truth.holdEnd = motions[0].holdEnd;
    truth.thighHeld = motions[0].held;
    truth.shankHeld = motions[1].held;
    ImuRecording* arecs[2] = {&al.thigh, &al.shank};
    for (int i = 0; i < 2; ++i) {
      const auto base = static_cast<std::uint64_t>(kAlignBase + 10 * i);
      Random accTimes(seed, base + 0), accNoise(seed, base + 1), gyroTimes(seed, base + 2), gyroNoise(seed, base + 3);
      sampleTimes(params.clock, al.startEpochMs, al.duration, accTimes, arecs[i]->acc);
      sampleTimes(params.clock, al.startEpochMs, al.duration, gyroTimes, arecs[i]->gyro);
      const AlignmentMotion& m = motions[i];
      auto motion = [&m](double t) { return m.at(t); };
      fillStream(motion, false, *imuParams[i], constants[i], accNoise, arecs[i]->acc, nullptr);
      fillStream(motion, true, *imuParams[i], constants[i], gyroNoise, arecs[i]->gyro, nullptr);
    }
    if (params.optical.enabled) {
      truth.alignmentOpticalStart = params.optical.alignmentDelaySeconds;
      Random orng(seed, kAlignBase + 50);
      const Mat3<double> mThigh = truth.thigh.misalignment, mShank = truth.shank.misalignment;
      auto frame = [&](double t, Mat3<double>& th, Mat3<double>& sh, Vec3<double>& pedal) {
        th = motions[0].at(t).orientation * mThigh;
        sh = motions[1].at(t).orientation * mShank;
        pedal = rest.pedal;
      };
      fillOptical(params.optical, truth.alignmentOpticalStart, al.duration, orng, frame, al.reference);
    }
  }
  return session;
}

}  // namespace imujoint::sim
