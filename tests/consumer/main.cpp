// Built against an installed (or add_subdirectory'd) imujoint: proves the
// umbrella header compiles alone with only Eigen, and that the parts work.
#include <imujoint/imujoint.hpp>

#include <cmath>
#include <cstdio>

int main() {
  const Eigen::Vector3d omega(0.0, 0.0, imujoint::kPi / 2);  // 90 deg/s about z
  const Eigen::Matrix3d r = imujoint::SoraRotationd(omega, 1.0).matrix();
  const double err = (r * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm();
  std::printf("SORA 90 deg about z: error %.3g\n", err);
  return err < 1e-12 ? 0 : 1;
}
