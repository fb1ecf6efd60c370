// Built against an installed (or add_subdirectory'd) imujoint: proves the
// umbrella headers (parts, io, sim) compile with only Eigen, and that the parts work.
#include <imujoint/imujoint.hpp>
#include <imujoint/io.hpp>
#include <imujoint/sim.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

int main() {
  const Eigen::Vector3d omega(0.0, 0.0, imujoint::kPi / 2);  // 90 deg/s about z
  const Eigen::Matrix3d r = imujoint::SoraRotationd(omega, 1.0).matrix();
  const double err = (r * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm();
  std::printf("SORA 90 deg about z: error %.3g\n", err);
  imujoint::ErrorStateKalmand filter(imujoint::ErrorStateKalmand::Params{}, 0.01);
  for (int i = 0; i < 100; ++i) filter.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81));
  const double tilt = std::acos(std::min(1.0, filter.up().z()));
  std::printf("ErrorStateKalman at rest: tilt %.3g rad\n", tilt);
  // Misalignment (eqs. 11-14) as an outside program calls it; bruteForce runs std::threads (Threads::Threads).
  const Eigen::Matrix3d m = imujoint::expMatrix(Eigen::Vector3d(0.02, -0.01, 0.03));
  std::vector<Eigen::Matrix3d> a, b;
  for (const Eigen::Vector3d& rv : {Eigen::Vector3d(1.0, 0.2, 0.0), Eigen::Vector3d(0.0, 0.9, 0.4)}) {
    b.push_back(imujoint::expMatrix(rv));
    a.push_back(m * b.back() * m.transpose());
  }
  imujoint::MisalignmentSearch<double> ms;
  const imujoint::MisalignmentResult<double> c = ms.closedForm(a, b);
  const imujoint::MisalignmentResult<double> g = ms.bruteForce(a, b);
  const double closedErr = (c.rotation - m).norm(), gridErr = (g.rotation - m).norm();
  std::printf("MisalignmentSearch: closed form error %.3g, brute force error %.3g\n", closedErr, gridErr);
  return err < 1e-12 && tilt < 1e-6 && closedErr < 1e-9 && gridErr < 2e-3 ? 0 : 1;
}
