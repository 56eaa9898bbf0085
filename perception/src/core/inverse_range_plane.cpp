#include "primscene/perception/core/inverse_range_plane.h"

#include <Eigen/Eigenvalues>

#include <cmath>

namespace primscene::perception {

Eigen::Vector4d InverseRangePlane(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_centre) {
  // Normal equations of m . t_i = 1 / r_i; the rays of a patch seen from afar are nearly parallel,
  // so A is ill-conditioned (1e4-1e6 for a few cm at 2 m), which double precision takes.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  int used = 0;
  for (const auto& p : points) {
    const Eigen::Vector3d q = p - sensor_centre;
    const double r = q.norm();
    if (!(r > 0) || !std::isfinite(r)) continue;
    const Eigen::Vector3d t = q / r;
    A += t * t.transpose();
    b += t / r;
    ++used;
  }
  if (used < 3) return Eigen::Vector4d::Zero();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  const Eigen::Vector3d ev = eig.eigenvalues();  // ascending
  if (!(ev(0) > 1e-14 * ev(2))) return Eigen::Vector4d::Zero();  // rays in one plane: points in a line
  const Eigen::Vector3d m = eig.eigenvectors() * (eig.eigenvectors().transpose() * b).cwiseQuotient(ev);
  const double norm = m.norm();
  if (!(norm > 0) || !m.allFinite()) return Eigen::Vector4d::Zero();
  Eigen::Vector4d plane;
  plane.head<3>() = m / norm;  // n . (x - c) = 1 / |m|
  plane(3) = plane.head<3>().dot(sensor_centre) + 1 / norm;
  return plane;
}

}  // namespace primscene::perception
