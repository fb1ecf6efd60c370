// Built against an installed (or add_subdirectory'd) imujoint: proves the
// umbrella headers (parts, io, sim) compile with only Eigen, and that the parts work.
#include <imujoint/imujoint.hpp>
#include <imujoint/io.hpp>
#include <imujoint/sim.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

int main() {
  const Eigen::Vector3d omega(0.0, 0.0, imujoint::kPi / 2);  // 90 deg/s about z
  const Eigen::Matrix3d r = imujoint::SoraRotationd(omega, 1.0).matrix();
  const double err = (r * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm();
  std::printf("SORA 90 deg about z: error %.3g\n", err);
  imujoint::ErrorStateKalmand filter(imujoint::ErrorStateKalmand::Params{}, 0.01);
  for (int i = 0; i < 100; ++i) filter.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81));
  const double tilt = std::acos(std::min(1.0, filter.up().z()));
  std::printf("ErrorStateKalman at rest: tilt %.3g rad\n", tilt);
  return err < 1e-12 && tilt < 1e-6 ? 0 : 1;
}
