#include "primscene/perception/eval/noise_bound.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace primscene::perception {

Eigen::Matrix2d PlaneTiltCovariance(const std::vector<Eigen::Vector3d>& unit_rays, const std::vector<double>& sigma_m,
                                    const Eigen::Vector3d& unit_normal, double distance_m) {
  if (unit_rays.size() != sigma_m.size())
    throw std::invalid_argument("PlaneTiltCovariance: " + std::to_string(unit_rays.size()) + " rays but " +
                                std::to_string(sigma_m.size()) + " sigmas");
  const Eigen::Matrix2d unobservable = Eigen::Matrix2d::Constant(std::numeric_limits<double>::infinity());
  // The same plane with h >= 0.
  const Eigen::Vector3d n = distance_m < 0 ? Eigen::Vector3d(-unit_normal) : unit_normal;
  const double h = std::abs(distance_m);
  if (!(h > 0) || !std::isfinite(h) || !n.allFinite()) return unobservable;
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  int used = 0;
  for (size_t i = 0; i < unit_rays.size(); ++i) {
    const Eigen::Vector3d& t = unit_rays[i];
    const double c = n.dot(t), s = sigma_m[i];
    if (!(c > 0) || !(s > 0) || !std::isfinite(s) || !t.allFinite()) continue;
    const double r = h / c;
    const Eigen::Vector3d g = Eigen::Vector3d(-r * e1.dot(t) / c, -r * e2.dot(t) / c, 1 / c) / s;
    J += g * g.transpose();
    ++used;
  }
  if (used < 3) return unobservable;
  // Rays in one line leave J singular (to rounding): its smallest eigenvalue against its largest.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(J);
  const Eigen::Vector3d ev = eig.eigenvalues();  // ascending
  if (!(ev(0) > 1e-12 * ev(2))) return unobservable;
  const Eigen::Matrix3d C = eig.eigenvectors() * ev.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
  return C.topLeftCorner<2, 2>();
}

double ProbabilityWithinRadius(const Eigen::Matrix2d& covariance, double radius) {
  if (!covariance.allFinite()) return 0;
  if (!(radius > 0)) return 0;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(0.5 * (covariance + covariance.transpose()));
  const double small = std::max(0.0, eig.eigenvalues()(0)), large = std::max(0.0, eig.eigenvalues()(1));
  // Beyond 8 standard deviations of the wider axis the miss is below exp(-32) = 1.3e-14.
  if (radius * radius >= 64 * large) return 1;
  // Along the wider axis x = radius sin(t), t in (-pi/2, pi/2); across it, |y| <= radius cos(t):
  //   P = integral of N(x; 0, large) erf(radius cos(t) / sqrt(2 small)) radius cos(t) dt,
  // smooth and zero at both ends; the midpoint rule on 2048 nodes (a node per 1.5 mrad; the
  // Gaussian's width in t is at least 1/8 here).
  constexpr int kNodes = 2048;
  const double dt = M_PI / kNodes;
  const double norm = 1 / std::sqrt(2 * M_PI * large);
  const double across = std::sqrt(2 * small);
  double sum = 0;
  for (int k = 0; k < kNodes; ++k) {
    const double t = -0.5 * M_PI + (k + 0.5) * dt;
    const double x = radius * std::sin(t), half_chord = radius * std::cos(t);
    const double inside = across > 0 ? std::erf(half_chord / across) : 1.0;
    sum += norm * std::exp(-0.5 * x * x / large) * inside * half_chord;
  }
  return std::clamp(sum * dt, 0.0, 1.0);
}

}  // namespace primscene::perception
