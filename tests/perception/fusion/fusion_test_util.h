// Hand-made primitives for the graph / fusion / eval tests.
#pragma once

#include <random>

#include "primscene/perception/core/primitive.h"

namespace primscene::perception::testing {

// A rectangular plane patch: centre c, in-plane unit axes u, v (normal u x v), half sizes hu, hv,
// grid spacing `step` (offset by step/10 so grid points avoid voxel boundaries), normal noise sigma.
inline Primitive PlanePatch(const Eigen::Vector3d& c, const Eigen::Vector3d& u, const Eigen::Vector3d& v, double hu,
                            double hv, double step = 0.05, double sigma = 0.002, unsigned seed = 1, double stamp = 0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  const Eigen::Vector3d n = u.cross(v).normalized();
  std::vector<Eigen::Vector3f> pts;
  for (double a = -hu + 0.1 * step; a <= hu + 1e-9; a += step)
    for (double b = -hv + 0.1 * step; b <= hv + 1e-9; b += step)
      pts.push_back((c + a * u + b * v + (sigma > 0 ? noise(rng) : 0.0) * n).cast<float>());
  Primitive p;
  p.type = PrimitiveType::kPlane;
  p.coefficients.resize(4);
  p.coefficients << n, -n.dot(c);
  p.inliers_world.resize(3, static_cast<Eigen::Index>(pts.size()));
  for (size_t i = 0; i < pts.size(); ++i) p.inliers_world.col(static_cast<Eigen::Index>(i)) = pts[i];
  p.stamp_s = p.first_seen_s = p.last_seen_s = stamp;
  FinalizeGeometry(&p);
  return p;
}

// A patch of the wall x = wall_x (normal -x, towards a camera at x < wall_x) over y in [y0, y1],
// z in [z0, z1].
inline Primitive WallPatch(double y0, double y1, double z0 = 0.4, double z1 = 2.0, unsigned seed = 1, double stamp = 0,
                           double wall_x = 2.01) {
  return PlanePatch({wall_x, 0.5 * (y0 + y1), 0.5 * (z0 + z1)}, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(),
                    0.5 * (z1 - z0), 0.5 * (y1 - y0), 0.05, 0.002, seed, stamp);
}

inline Obb MakeObb(const Eigen::Vector3d& c, const Eigen::Matrix3d& R, const Eigen::Vector3d& h) {
  Obb b;
  b.centre = c;
  b.rotation = R;
  b.half_extents_m = h;
  return b;
}

}  // namespace primscene::perception::testing
