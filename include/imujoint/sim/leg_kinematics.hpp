#pragma once
/// \file
/// Two-link leg closing on the pedal: the simulator's kinematic model of the right leg
/// of a cyclist, as a function of the crank angle only (docs/simulator.md).
///
/// Lab frame (docs/file-formats.md): x forward, z up, crank axis along y (y to the rider's left,
/// so the right leg sits at negative y). Crank angle ψ in the pedal-marker convention of
/// the paper (eq. 16): ψ = atan2(x − x0, z − z0), 0 = pedal at the top, 90° = forward;
/// pedalling forward makes ψ increase.
///
/// Segment frames (body → lab), the same convention for thigh and shank so that a
/// straight vertical leg has identical frames:
///   x along the segment, pointing up the leg (thigh: knee → hip, shank: ankle → knee),
///   z lateral (normal of the hip–knee–ankle plane, pointing to the rider's right),
///   y = z × x (posterior in the sagittal plane).
/// With these, eqs. 2–3 of the paper evaluate to β = thigh angle from the vertical and
/// γ = signed backward tilt of the shank, and α = π − β − γ (eq. 1) is the inner knee
/// angle. For a pure hinge knee eqs. 1–3 are exact even when the leg plane tilts (they
/// are in-plane angles); the tibial rotation below (and the IMU mounting error) is what
/// makes them approximate. The true knee angle is 180° minus the rotation angle between
/// the two segment frames (the paper's reference definition, eqs. 8–10).
#include <cmath>

#include "imujoint/core/error.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/sim/random.hpp"

namespace imujoint::sim {

/// Geometry of bicycle and leg. Every length in metres, angles in degrees.
struct LegGeometry {
  /// [m] crank axis position in the lab (the axis runs along lab y). Default (0.35, 0, 0.30).
  Vec3<double> crankCentre{0.35, 0.0, 0.30};
  /// [m] crank length, axis to pedal spindle. Default 0.1725.
  double crankLength = 0.1725;
  /// [m] lateral (y) position of the right pedal spindle relative to the crank centre. Default -0.15.
  double pedalLateral = -0.15;
  /// [m] hip joint relative to the crank centre (x forward, y lateral, z up). Default (-0.18, -0.13, 0.68).
  Vec3<double> hip{-0.18, -0.13, 0.68};
  /// [m] thigh length, hip to knee joint. Default 0.42.
  double thighLength = 0.42;
  /// [m] shank length, knee to ankle joint. Default 0.42.
  double shankLength = 0.42;
  /// [m] ankle joint relative to the pedal spindle at zero foot pitch, in the sagittal
  /// plane (x forward, z up). Default (-0.09, 0.06): behind and above the spindle.
  Eigen::Vector2d footOffset{-0.09, 0.06};
  /// [deg] amplitude of the foot pitch ("ankling"), pitch = amplitude·sin(ψ). Default 10.
  double anklingDeg = 10.0;
  /// [deg] out-of-plane knee sway: the knee turns about the hip–ankle line by
  /// amplitude·sin(ψ) (≈ 1.5 cm lateral knee motion with the defaults). Default 3.
  double kneeSwayDeg = 3.0;
  /// [deg] axial rotation of the shank about its own long axis relative to the knee
  /// hinge, amplitude·cos(ψ) (tibial rotation: the knee is not a pure hinge). Default 4.
  double tibialRotationDeg = 4.0;
  /// [m] pelvis motion: hip offset (x·sin 2ψ, y·sin ψ, z·cos 2ψ) — a vertical bob twice
  /// and a lateral rock once per revolution. Default (0.003, 0.004, 0.003).
  Vec3<double> pelvisAmplitude{0.003, 0.004, 0.003};

  /// Throws imujoint::Error for non-positive or non-finite lengths, negative amplitudes,
  /// and a leg that cannot reach the pedal (or would have to straighten fully) somewhere
  /// on the crank circle.
  void validate() const;
};

/// The leg at one crank angle.
struct LegPose {
  Vec3<double> hip, knee, ankle, pedal;  ///< [m] lab positions (pedal = spindle = marker)
  Mat3<double> thigh, shank;             ///< segment frames, body → lab (columns x, y, z)
};

namespace detail {
/// Pedal, ankle and hip (lab frame, m) at the crank angle with sin ψ = s1,
/// cos ψ = c1; ankling: ankle pitch amplitude (rad). The one place this
/// geometry is written, shared by LegModel and LegGeometry::validate().
inline void legEndpoints(const LegGeometry& g, double ankling, double s1, double c1, Vec3<double>& hip,
                         Vec3<double>& ankle, Vec3<double>& pedal) {
  const double s2 = 2.0 * s1 * c1, c2 = c1 * c1 - s1 * s1;
  pedal = g.crankCentre + Vec3<double>(g.crankLength * s1, g.pedalLateral, g.crankLength * c1);
  const double pitch = ankling * s1;
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  const double fx = g.footOffset.x(), fz = g.footOffset.y();
  ankle = pedal + Vec3<double>(fx * cp - fz * sp, 0.0, fx * sp + fz * cp);
  hip = g.crankCentre + g.hip +
        Vec3<double>(g.pelvisAmplitude.x() * s2, g.pelvisAmplitude.y() * s1, g.pelvisAmplitude.z() * c2);
}
}  // namespace detail

/// Evaluates the leg as a function of the crank angle.
class LegModel {
public:
  explicit LegModel(const LegGeometry& geometry) : g_(geometry) {
    g_.validate();
    ankling_ = g_.anklingDeg * kRadPerDeg;
    sway_ = g_.kneeSwayDeg * kRadPerDeg;
    tibial_ = g_.tibialRotationDeg * kRadPerDeg;
  }

  const LegGeometry& geometry() const { return g_; }

  /// Hip, ankle and pedal positions only (what decides whether the leg reaches).
  void hipAndAnkle(double psi, Vec3<double>& hip, Vec3<double>& ankle, Vec3<double>& pedal) const {
    hipAndAnkle(std::sin(psi), std::cos(psi), hip, ankle, pedal);
  }

  /// The whole pose: the knee closes the hip–knee–ankle triangle (law of cosines), on
  /// the forward side, turned out of plane by the knee sway.
  LegPose pose(double psi) const {
    LegPose p;
    const double s1 = std::sin(psi), c1 = std::cos(psi);
    hipAndAnkle(s1, c1, p.hip, p.ankle, p.pedal);
    const Vec3<double> d = p.ankle - p.hip;
    const double dist = d.norm();
    const Vec3<double> u = d / dist;  // hip → ankle
    const double l1 = g_.thighLength, l2 = g_.shankLength;
    const double along = (l1 * l1 - l2 * l2 + dist * dist) / (2.0 * dist);
    const double height = std::sqrt(std::max(l1 * l1 - along * along, 0.0));
    // Forward direction perpendicular to the hip–ankle line: the knee points forward.
    Vec3<double> w = Vec3<double>::UnitX() - u.x() * u;
    w.normalize();
    const double kappa = sway_ * s1;
    const Vec3<double> side = u.cross(w);  // unit, lateral (rider's right)
    const Vec3<double> wk = std::cos(kappa) * w + std::sin(kappa) * side;
    p.knee = p.hip + along * u + height * wk;
    const Vec3<double> z = u.cross(wk);  // leg-plane normal = knee hinge axis, unit since u ⟂ wk
    const Vec3<double> xt = (p.hip - p.knee) / l1;
    const Vec3<double> xs = (p.knee - p.ankle) / l2;
    p.thigh.col(0) = xt;
    p.thigh.col(1) = z.cross(xt);
    p.thigh.col(2) = z;
    // Tibial rotation turns the shank frame about its own x axis, off the hinge.
    const double tau = tibial_ * c1;
    const Vec3<double> ys = z.cross(xs);
    p.shank.col(0) = xs;
    p.shank.col(1) = std::cos(tau) * ys + std::sin(tau) * z;
    p.shank.col(2) = std::cos(tau) * z - std::sin(tau) * ys;
    return p;
  }

  /// True knee angle (rad): π minus the rotation angle between the segment frames.
  static double kneeAngle(const LegPose& p) { return kPi - rotationAngle(p.thigh.transpose() * p.shank); }

private:
  void hipAndAnkle(double s1, double c1, Vec3<double>& hip, Vec3<double>& ankle, Vec3<double>& pedal) const {
    detail::legEndpoints(g_, ankling_, s1, c1, hip, ankle, pedal);
  }

  LegGeometry g_;
  double ankling_ = 0.0;
  double sway_ = 0.0;
  double tibial_ = 0.0;
};

inline void LegGeometry::validate() const {
  auto positive = [](double v, const char* name) {
    IMUJOINT_CHECK(std::isfinite(v) && v > 0.0, "LegGeometry.", name, " = ", v, " m: expected a finite length > 0");
  };
  positive(crankLength, "crankLength");
  positive(thighLength, "thighLength");
  positive(shankLength, "shankLength");
  IMUJOINT_CHECK(crankCentre.allFinite() && hip.allFinite() && footOffset.allFinite() && std::isfinite(pedalLateral),
                 "LegGeometry: crankCentre, hip, footOffset and pedalLateral must be finite");
  IMUJOINT_CHECK(std::isfinite(anklingDeg) && anklingDeg >= 0.0 && anklingDeg < 60.0, "LegGeometry.anklingDeg = ",
                 anklingDeg, ": expected 0 <= amplitude < 60 deg");
  IMUJOINT_CHECK(std::isfinite(kneeSwayDeg) && kneeSwayDeg >= 0.0 && kneeSwayDeg < 30.0, "LegGeometry.kneeSwayDeg = ",
                 kneeSwayDeg, ": expected 0 <= amplitude < 30 deg");
  IMUJOINT_CHECK(std::isfinite(tibialRotationDeg) && tibialRotationDeg >= 0.0 && tibialRotationDeg < 30.0,
                 "LegGeometry.tibialRotationDeg = ", tibialRotationDeg, ": expected 0 <= amplitude < 30 deg");
  IMUJOINT_CHECK(pelvisAmplitude.allFinite() && (pelvisAmplitude.array() >= 0.0).all() &&
                     pelvisAmplitude.maxCoeff() < 0.1,
                 "LegGeometry.pelvisAmplitude = (", pelvisAmplitude.x(), ", ", pelvisAmplitude.y(), ", ",
                 pelvisAmplitude.z(), ") m: expected each in [0, 0.1)");
  // Reach over the whole crank circle (the model is periodic in ψ): the hip–ankle
  // distance must stay strictly inside (|l1 − l2|, l1 + l2), with a margin that keeps
  // the knee bent by at least 1° (a fully straight knee has no defined closing side).
  const double l1 = thighLength, l2 = shankLength;
  const double maxReach = std::sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * std::cos(kRadPerDeg * 1.0));
  const double minReach = std::abs(l1 - l2) + 1e-3;
  const double ankling = anklingDeg * kRadPerDeg;
  for (int i = 0; i < 720; ++i) {
    const double psi = 2.0 * kPi * i / 720.0;
    Vec3<double> h, ankle, pedal;
    detail::legEndpoints(*this, ankling, std::sin(psi), std::cos(psi), h, ankle, pedal);
    const Vec3<double> d = ankle - h;
    const double dist = d.norm();
    IMUJOINT_CHECK(dist < maxReach, "LegGeometry: hip-to-ankle distance ", dist, " m at crank angle ", i * 0.5,
                   " deg exceeds what thigh ", l1, " m + shank ", l2,
                   " m reach with a bent knee; the leg cannot reach the pedal (lower the hip or lengthen the leg)");
    IMUJOINT_CHECK(dist > minReach, "LegGeometry: hip-to-ankle distance ", dist, " m at crank angle ", i * 0.5,
                   " deg is shorter than |thigh - shank| = ", std::abs(l1 - l2), " m; the leg cannot fold that far");
    const Vec3<double> u = d / dist;
    IMUJOINT_CHECK(std::abs(u.x()) < 0.95, "LegGeometry: the hip-ankle line at crank angle ", i * 0.5,
                   " deg points along lab x; expected the hip above the pedal");
  }
}

}  // namespace imujoint::sim
