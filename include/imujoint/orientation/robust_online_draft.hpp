#pragma once
/// \file
/// RESEARCH DRAFT (phase 1 of issue 11): the online robust filter with switches for the
/// variants being compared. Becomes RobustEskf<S> in orientation/robust_eskf.hpp.
///
/// Same structure as core/robust_eskf.hpp (strapdown into a quasi-inertial frame I, the
/// accelerometer low-passed in I as the gravity reference, full tilt correction, motion
/// drift from the tilt corrections), with:
///  - rest detection on pre-filtered signals (hand tremor at 4-12 Hz must not break rest),
///  - the offset at rest from a scalar Kalman filter whose measurement noise is the
///    gyro's own variance measured at rest (fast learning at the start, no fixed 3 s),
///  - the offset variance kept across motion (random walk), so the offset learnt at one
///    rest is carried to the next with its uncertainty.
#include <algorithm>
#include <cmath>

#include "imujoint/core/checks.hpp"
#include "imujoint/orientation/robust_eskf.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint::detail {

template <class Scalar>
struct OnlineDraftParams {
  Scalar tauAcc = Scalar(6);       ///< [s] gravity reference in motion (sum of three stages)
  Scalar tauAccRest = Scalar(1);   ///< [s] the same at rest
  Scalar rateRef = Scalar(5);      ///< [rad/s] rate at which scale errors equal the offset's uncertainty
  Scalar tauDrift = Scalar(10);    ///< [s] longest integral time of the motion drift
  Scalar restGyroThreshold = Scalar(2 * kRadPerDeg);  ///< [rad/s]
  Scalar restAccThreshold = Scalar(0.5);              ///< [m/s²]
  Scalar restMinTime = Scalar(1.5);                   ///< [s]
  Scalar tauRest = Scalar(0.5);                       ///< [s] low-pass of the rest detector
  Scalar tauTremor = Scalar(0);                       ///< [s] pre-filter of rest detection (2 stages), 0 = raw
  Scalar offsetSigma = Scalar(1 * kRadPerDeg);        ///< [rad/s] prior std of the offset per axis
  Scalar offsetWanderTime = Scalar(100);              ///< [s] time in which the offset wanders by offsetSigma
  Scalar restNoiseFloor = Scalar(0.05 * kRadPerDeg);  ///< [rad/s] floor of the rest measurement noise
  Scalar tauBiasRest = Scalar(3);                     ///< [s] old mode: fixed offset time constant at rest
  int biasMode = 1;     ///< 0: old fixed time constant, 1: Kalman
  int keepDrift = 0;    ///< 1: the motion drift is not released at rest
  int refType = 0;      ///< 0: three stages with Kalman gain, 1: 2nd-order Butterworth (fixed tauAcc)
  int relAbs = 1;
  Scalar levelBeta = Scalar(0);    ///< exponent of the linear-acceleration level in the reference noise
  Scalar tauLevel = Scalar(10);    ///< [s] low-pass of the linear-acceleration level
  Scalar levelRef = Scalar(1);     ///< [(m/s²)²] level at which the noise is the nominal one
  Scalar levelClip = Scalar(4);
  Scalar levelMax = Scalar(1);     ///< largest noise scaling (1: the level only shortens the reference)
  Scalar zeta = Scalar(0.70710678);  ///< damping of the 2nd-order reference (refType 1); delay = tauAcc
  Scalar tauScale = Scalar(0);   ///< [s] integral time of the scale/misalignment estimate (0 = off)
  int scaleSym = 1;
  int startRest = 0;
  Scalar kMax = Scalar(0.05);
  Scalar scaleMinTime = Scalar(0);  ///< [s] shortest learning time constant (NLMS cap)
  Scalar scaleLeak = Scalar(0);  ///< [s] leak of the scale estimate towards 0 in motion (0 = none)
  int scaleNorm = 0;
  Scalar scaleRate = Scalar(0.1);  ///< [rad/s] regularising rate of the normalised scale update              ///< 1: symmetric part only
  Scalar scaleClip = Scalar(0.02);  ///< largest |E_ij|
  Scalar corrTime = Scalar(3);     ///< [s] correlation time of the correction-rate noise (biasMode 3)
  Scalar tauYVar = Scalar(10);     ///< [s] low-pass of the correction-rate variance    ///< factor range of the noise scaling (1/clip .. clip)       ///< 1: absolute gyro test relative to the offset estimate, widened by its uncertainty
};

template <class Scalar>
class OnlineDraft {
public:
  using Params = OnlineDraftParams<Scalar>;
  struct State {
    Quat<Scalar> qI = Quat<Scalar>::Identity(), qE = Quat<Scalar>::Identity();
    Vec3<Scalar> s1 = Vec3<Scalar>::Zero(), s2 = Vec3<Scalar>::Zero(), gI = Vec3<Scalar>::Zero();
    Vec3<Scalar> bw1 = Vec3<Scalar>::Zero(), bw2 = Vec3<Scalar>::Zero();  // butterworth state
    Mat3<Scalar> r1 = Mat3<Scalar>::Identity(), r2 = Mat3<Scalar>::Identity(), r3 = Mat3<Scalar>::Identity();
    Mat3<Scalar> rw1 = Mat3<Scalar>::Zero(), rw2 = Mat3<Scalar>::Zero();
    Scalar refVariance = 0;
    Vec3<Scalar> bias = Vec3<Scalar>::Zero(), drift = Vec3<Scalar>::Zero(), prevInc = Vec3<Scalar>::Zero();
    Scalar biasVariance = 0;
    Vec3<Scalar> gf1 = Vec3<Scalar>::Zero(), gf2 = Vec3<Scalar>::Zero(), af1 = Vec3<Scalar>::Zero(),
                 af2 = Vec3<Scalar>::Zero();
    Vec3<Scalar> restGyro = Vec3<Scalar>::Zero(), restAcc = Vec3<Scalar>::Zero();
    Scalar gyroVar = 0;
    Vec3<Scalar> stillSum = Vec3<Scalar>::Zero();
    Scalar stillCount = 0;
    Scalar restTime = 0, motionTime = 0;
    bool rest = false, initialised = false;
    Scalar lastK = 0;
    Scalar level = 1;
    Eigen::Matrix<Scalar, 12, 1> z[5];
    Mat3<Scalar> P = Mat3<Scalar>::Zero();  ///< offset covariance (biasMode 3)
    Scalar yVar = 0;
    Mat3<Scalar> E = Mat3<Scalar>::Zero();   ///< gyro scale/misalignment estimate
    Mat3<Scalar> phi[3], phiV[3];             ///< low-passed w_j R_I and their filter velocity
    Scalar w2 = 0;                            ///< low-passed |w|²                        ///< variance of the correction rate in motion, (rad/s)²
    Mat3<Scalar> rv = Mat3<Scalar>::Zero();
  };

  OnlineDraft(const Params& p, Scalar ts) : p_(p), ts_(ts) {
    const Scalar div = p.refType == 2 ? Scalar(1) : Scalar(3);
    const Scalar sm = p.tauAcc / div, sr = p.tauAccRest / div;
    kLevel_ = 1 - std::exp(-ts / p.tauLevel);
    kYVar_ = 1 - std::exp(-ts / p.tauYVar);
    rMotion_ = sm * sm / ts;
    rRest_ = sr * sr / ts;
    invRateRef_ = 1 / p.rateRef;
    kRest_ = 1 - std::exp(-ts / p.tauRest);
    kTremor_ = p.tauTremor > 0 ? 1 - std::exp(-ts / p.tauTremor) : Scalar(1);
    kBiasRest_ = 1 - std::exp(-ts / p.tauBiasRest);
    qBias_ = p.offsetSigma * p.offsetSigma / p.offsetWanderTime * ts;
    if (p.refType >= 3) {
      // Butterworth of order 3 or 4 whose DC group delay is tauAcc: delay = sum over poles of 1/(zeta_i wc) terms;
      // order 3: 2/wc, order 4: 2.6131/wc
      const Scalar wc = (p.refType == 3 ? Scalar(2) : Scalar(2.6131259)) / p.tauAcc;
      const Scalar cc = 1 / std::tan(wc * ts / 2);
      auto biquad = [&](Scalar zeta) {
        const Scalar dd = cc * cc + 2 * zeta * cc + 1;
        return Biquad{1 / dd, 2 / dd, 1 / dd, 2 * (1 - cc * cc) / dd, (cc * cc - 2 * zeta * cc + 1) / dd};
      };
      if (p.refType == 3) {
        f1b_ = 1 / (1 + cc);
        f1a_ = (1 - cc) / (1 + cc);
        bq_[0] = biquad(Scalar(0.5));
        nBiquad_ = 1;
      } else {
        bq_[0] = biquad(Scalar(0.38268343));
        bq_[1] = biquad(Scalar(0.92387953));
        nBiquad_ = 2;
      }
    }
    // 2nd-order Butterworth, cutoff fc = sqrt(2)/(2 pi tauAcc), bilinear transform with prewarping
    const Scalar wc0 = 2 * p.zeta / p.tauAcc;
    const Scalar c = 1 / std::tan(wc0 * ts / 2);
    const Scalar d = c * c + 2 * p.zeta * c + 1;
    b0_ = 1 / d;
    b1_ = 2 / d;
    b2_ = 1 / d;
    a1_ = 2 * (1 - c * c) / d;
    a2_ = (c * c - 2 * p.zeta * c + 1) / d;
  }

  void reset() { s_ = State{}; }

  void update(const Vec3<Scalar>& gyro, const Vec3<Scalar>& acc) {
    State& s = s_;
    if (!s.initialised) {
      init(gyro, acc);
      return;
    }
    const Vec3<Scalar> rawRate = gyro - s.bias - s.drift;
    const Vec3<Scalar> rate = p_.tauScale > 0 ? Vec3<Scalar>(rawRate + s.E * rawRate) : rawRate;
    const Vec3<Scalar> inc = rate * ts_;
    s.qI = s.qI * expQuaternion(inc + s.prevInc.cross(inc) / Scalar(12));
    s.prevInc = inc;
    renormalise(s.qI);

    const Vec3<Scalar> accI = s.qI * acc;
    const Mat3<Scalar> rotI = s.qI.toRotationMatrix();
    Scalar rScale = 1;
    if (p_.levelBeta != 0) {
      s.level += kLevel_ * ((accI - s.gI).squaredNorm() - s.level);
      rScale = std::pow(std::max(s.level, Scalar(1e-9)) / p_.levelRef, p_.levelBeta);
      rScale = std::min(std::max(rScale, 1 / p_.levelClip), p_.levelMax);
    }
    if (p_.refType == 2) {
      s.refVariance += ts_ * (Scalar(1) + rate.norm() * invRateRef_);
      Scalar k = s.refVariance / (s.refVariance + (s.rest ? rRest_ : rMotion_) * rScale);
      s.refVariance *= Scalar(1) - k;
      // the discrete 2nd-order section is well damped only while wc·Ts = 2·zeta·k is small: at the start (k -> 1)
      // it would overshoot, so the time constant is never shorter than 1/(0.25) samples
      s.lastK = k;
      if (k > p_.kMax) {
        // start-up: the reference has no prior yet; a running mean (first order) until the gain is small,
        // where the 2nd-order section is well damped
        s.gI += k * (accI - s.gI);
        s.r3 += k * (rotI - s.r3);
        s.bw1.setZero();
        s.rv.setZero();
        if (p_.tauScale > 0)
          for (int j = 0; j < 3; ++j) {
            s.phi[j] += k * (rawRate(j) * rotI - s.phi[j]);
            s.phiV[j].setZero();
          }
      } else {
      const Scalar c1 = 4 * p_.zeta * p_.zeta * k * k, c2 = 4 * p_.zeta * p_.zeta * k;
      s.bw1 += c1 * (accI - s.gI) - c2 * s.bw1;
      s.gI += s.bw1;
      s.rv += c1 * (rotI - s.r3) - c2 * s.rv;
      s.r3 += s.rv;
      if (p_.tauScale > 0) {
        for (int j = 0; j < 3; ++j) {
          s.phiV[j] += c1 * (rawRate(j) * rotI - s.phi[j]) - c2 * s.phiV[j];
          s.phi[j] += s.phiV[j];
        }
      }
      }
    } else if (p_.refType >= 3) {
      using V12 = Eigen::Matrix<Scalar, 12, 1>;
      V12 x;
      x.template head<3>() = accI;
      x.template tail<9>() = Eigen::Map<const Eigen::Matrix<Scalar, 9, 1>>(rotI.data());
      // first-order section (odd order) then second-order sections
      int sec = 0;
      if (p_.refType == 3) {
        const V12 y = f1b_ * x + s.z[0];
        s.z[0] = f1b_ * x - f1a_ * y;
        x = y;
        sec = 1;
      }
      for (int j = 0; j < nBiquad_; ++j) {
        const Biquad& q = bq_[j];
        const V12 y = q.b0 * x + s.z[sec];
        s.z[sec] = q.b1 * x - q.a1 * y + s.z[sec + 1];
        s.z[sec + 1] = q.b2 * x - q.a2 * y;
        sec += 2;
        x = y;
      }
      s.gI = x.template head<3>();
      s.r3 = Eigen::Map<const Mat3<Scalar>>(x.data() + 3);
    } else if (p_.refType == 0) {
      s.refVariance += ts_ * (Scalar(1) + rate.norm() * invRateRef_);
      const Scalar k = s.refVariance / (s.refVariance + (s.rest ? rRest_ : rMotion_) * rScale);
      s.lastK = k;
      s.refVariance *= Scalar(1) - k;
      s.s1 += k * (accI - s.s1);
      s.s2 += k * (s.s1 - s.s2);
      s.gI += k * (s.s2 - s.gI);
      s.r1 += k * (rotI - s.r1);
      s.r2 += k * (s.r1 - s.r2);
      s.r3 += k * (s.r2 - s.r3);
    } else {
      // direct form II transposed
      const Vec3<Scalar> y = b0_ * accI + s.bw1;
      s.bw1 = b1_ * accI - a1_ * y + s.bw2;
      s.bw2 = b2_ * accI - a2_ * y;
      s.gI = y;
      const Mat3<Scalar> ry = b0_ * rotI + s.rw1;
      s.rw1 = b1_ * rotI - a1_ * ry + s.rw2;
      s.rw2 = b2_ * rotI - a2_ * ry;
      s.r3 = ry;
    }

    const Vec3<Scalar> up = s.qE * s.gI;
    const Scalar upNorm = up.norm();
    if (upNorm > Scalar(1e-3)) {
      const Quat<Scalar> corr = tiltToUp<Scalar>(up / upNorm);
      s.qE = corr * s.qE;
      renormalise(s.qE);
      if (p_.biasMode == 3 && !s.rest) {
        const Eigen::Matrix<Scalar, 2, 1> y(-2 * corr.x() / ts_, -2 * corr.y() / ts_);
        s.yVar += kYVar_ * (y.squaredNorm() / 2 - s.yVar);
        const Mat3<Scalar> RE = s.qE.toRotationMatrix() * s.r3;
        const Eigen::Matrix<Scalar, 2, 3> C = RE.template topRows<2>();
        const Eigen::Matrix<Scalar, 3, 2> PC = s.P * C.transpose();
        Eigen::Matrix<Scalar, 2, 2> S = C * PC;
        const Scalar rm = std::max(s.yVar, Scalar(1e-12)) * p_.corrTime / ts_;
        S(0, 0) += rm;
        S(1, 1) += rm;
        const Eigen::Matrix<Scalar, 3, 2> K = PC * S.inverse();
        s.bias += K * y;
        s.P -= K * PC.transpose();
      } else if (p_.tauDrift > 0 && !s.rest && p_.biasMode != 3 && s.lastK <= p_.kMax) {
        const Vec3<Scalar> missing =
            s.r3.transpose() * (s.qE.conjugate() * Vec3<Scalar>(2 * corr.x(), 2 * corr.y(), Scalar(0)));
        if (s.motionTime < p_.tauDrift) s.motionTime += ts_;
        const Scalar T = std::min(p_.tauDrift, std::max(p_.tauAcc, s.motionTime));
        s.drift -= missing / T;
        if (p_.tauScale > 0) {
          const Vec3<Scalar> cI = s.qE.conjugate() * Vec3<Scalar>(2 * corr.x(), 2 * corr.y(), Scalar(0));
          Mat3<Scalar> dE;
          for (int j = 0; j < 3; ++j) dE.col(j) = s.phi[j].transpose() * cI;
          if (p_.scaleNorm) {
            const Scalar pw = (s.phi[0].squaredNorm() + s.phi[1].squaredNorm() + s.phi[2].squaredNorm()) / 3;
            dE /= p_.tauScale * (pw + p_.scaleRate * p_.scaleRate);
          } else {
            const Scalar pw = (s.phi[0].squaredNorm() + s.phi[1].squaredNorm() + s.phi[2].squaredNorm()) / 3;
            dE /= p_.tauScale * Scalar(0.01) + p_.scaleMinTime * pw;
          }
          if (p_.scaleSym) dE = ((dE + dE.transpose()) / 2).eval();
          s.E += dE;
          if (p_.scaleLeak > 0) s.E *= 1 - ts_ / p_.scaleLeak;
          s.E = s.E.cwiseMax(-p_.scaleClip).cwiseMin(p_.scaleClip);
        }
      }
    }

    // rest detection
    const Vec3<Scalar>* gIn = &gyro;
    const Vec3<Scalar>* aIn = &acc;
    if (p_.tauTremor > 0) {
      s.gf1 += kTremor_ * (gyro - s.gf1);
      s.gf2 += kTremor_ * (s.gf1 - s.gf2);
      s.af1 += kTremor_ * (acc - s.af1);
      s.af2 += kTremor_ * (s.af1 - s.af2);
      gIn = &s.gf2;
      aIn = &s.af2;
    }
    s.restGyro += kRest_ * (*gIn - s.restGyro);
    s.restAcc += kRest_ * (*aIn - s.restAcc);
    s.gyroVar += kRest_ * ((gyro - s.restGyro).squaredNorm() / 3 - s.gyroVar);
    const Scalar gThr = p_.restGyroThreshold, aThr = p_.restAccThreshold;
    Scalar absThr2 = gThr * gThr;
    Vec3<Scalar> absRef = Vec3<Scalar>::Zero();
    if (p_.relAbs) {
      absRef = s.bias + s.drift;
      const Scalar w = gThr + 2 * std::sqrt(3 * s.biasVariance);
      absThr2 = w * w;
    }
    const bool still = (*gIn - s.restGyro).squaredNorm() < gThr * gThr &&
                       (s.restGyro - absRef).squaredNorm() < absThr2 && (*aIn - s.restAcc).squaredNorm() < aThr * aThr;
    s.restTime = still ? s.restTime + ts_ : Scalar(0);
    if (still) {
      s.stillSum += gyro;
      s.stillCount += 1;
    } else {
      s.stillSum.setZero();
      s.stillCount = 0;
    }
    const bool wasRest = s.rest;
    s.rest = s.restTime >= p_.restMinTime;
    s.biasVariance += qBias_;
    if (p_.biasMode == 3) s.P.diagonal().array() += qBias_;
    if (s.rest) {
      if (!p_.keepDrift) s.motionTime = 0;
      if (p_.biasMode == 3) {
        const Scalar r = std::max(s.gyroVar, p_.restNoiseFloor * p_.restNoiseFloor);
        Vec3<Scalar> y;
        Scalar rm;
        if (!wasRest) {
          y = s.stillSum / s.stillCount;
          rm = r / s.stillCount;
        } else {
          y = gyro;
          rm = r;
        }
        Mat3<Scalar> S = s.P;
        S.diagonal().array() += rm;
        const Mat3<Scalar> K = s.P * S.inverse();
        s.bias += K * (y - s.bias);
        s.P -= K * s.P;
        s.P = (s.P + s.P.transpose()).eval() / 2;
        s.biasVariance = s.P.trace() / 3;
      } else if (p_.biasMode == 0) {
        s.bias += kBiasRest_ * (s.restGyro - s.bias);
        s.drift *= Scalar(1) - kBiasRest_;
      } else {
        const Scalar r = std::max(s.gyroVar, p_.restNoiseFloor * p_.restNoiseFloor);
        Vec3<Scalar> y;
        Scalar rm;
        if (!wasRest) {  // first rest sample: the low-pass so far is the measurement (variance r·Ts/(2 tauRest))
          y = s.stillSum / s.stillCount;
          rm = r / s.stillCount;
        } else {
          y = gyro;
          rm = r;
        }
        const Scalar k = s.biasVariance / (s.biasVariance + rm);
        s.biasVariance *= 1 - k;
        if (p_.biasMode == 2) {
          s.bias += k * (y - s.bias);
          s.drift *= Scalar(1) - kBiasRest_;
        } else if (p_.keepDrift) {
          s.bias += k * (y - s.bias - s.drift);
        } else {
          // the drift is folded into the offset (the rest measurement sees both)
          s.bias += s.drift;
          s.drift.setZero();
          s.bias += k * (y - s.bias);
        }
      }
    }
  }

  Quat<Scalar> orientation() const { return s_.qE * s_.qI; }
  Vec3<Scalar> up() const { return orientation().conjugate() * Vec3<Scalar>::UnitZ(); }
  Vec3<Scalar> gyroBias() const { return s_.bias + s_.drift; }
  bool rest() const { return s_.rest; }
  const State& state() const { return s_; }

private:
  void init(const Vec3<Scalar>& gyro, const Vec3<Scalar>& acc) {
    State& s = s_;
    s = State{};
    const Scalar n = acc.norm();
    s.qI = n > 0 ? tiltToUp<Scalar>(acc / n) : Quat<Scalar>::Identity();
    s.s1 = s.s2 = s.gI = s.qI * acc;
    s.r1 = s.r2 = s.r3 = s.qI.toRotationMatrix();
    for (int j = 0; j < 3; ++j) { s.phi[j].setZero(); s.phiV[j].setZero(); }
    // Butterworth at steady state for a constant input x: bw1 = (1 - b0) x ... set from the DC gain (1)
    s.bw1 = (1 - b0_) * s.gI;
    s.bw2 = (b2_ - a2_) * s.gI;
    s.rw1 = (1 - b0_) * s.r3;
    s.rw2 = (b2_ - a2_) * s.r3;
    s.refVariance = Scalar(1e6) * ts_;
    if (p_.refType >= 3) {
      Eigen::Matrix<Scalar, 12, 1> x;
      x.template head<3>() = s.gI;
      for (int c = 0; c < 9; ++c) x(3 + c) = s.r3.data()[c];
      int sec = 0;
      if (p_.refType == 3) { s.z[0] = (1 - f1b_) * x; sec = 1; }
      for (int j = 0; j < nBiquad_; ++j) {
        s.z[sec] = (1 - bq_[j].b0) * x;
        s.z[sec + 1] = (bq_[j].b2 - bq_[j].a2) * x;
        sec += 2;
      }
    }
    s.gf1 = s.gf2 = s.restGyro = gyro;
    s.af1 = s.af2 = s.restAcc = acc;
    s.biasVariance = p_.offsetSigma * p_.offsetSigma;
    // the gyro noise at rest is not known yet: start from the largest deviation rest allows
    s.gyroVar = p_.restGyroThreshold * p_.restGyroThreshold;
    if (p_.startRest) {
      // a recording starts at rest (the protocol's calibration window): rest until the first sample that is not still
      s.restTime = p_.restMinTime;
      s.rest = true;
    }
    s.P = Mat3<Scalar>::Identity() * s.biasVariance;
    s.initialised = true;
  }

  Params p_;
  Scalar ts_;
  Scalar kLevel_{}, kYVar_{};
  Scalar rMotion_{}, rRest_{}, invRateRef_{}, kRest_{}, kTremor_{}, kBiasRest_{}, qBias_{};
  Scalar b0_{}, b1_{}, b2_{}, a1_{}, a2_{};
  struct Biquad { Scalar b0, b1, b2, a1, a2; };
  Biquad bq_[2]{};
  int nBiquad_ = 0;
  Scalar f1b_{}, f1a_{};
  State s_;
};

}  // namespace imujoint::detail
