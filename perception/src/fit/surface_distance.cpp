#include "primscene/perception/fit/surface_distance.h"

#include <Eigen/Geometry>

#include <cmath>

namespace primscene::perception {

int LocalDof(PrimitiveType type) {
  switch (type) {
    case PrimitiveType::kSphere: return 4;
    case PrimitiveType::kCylinder: return 5;
    case PrimitiveType::kCone: return 6;
    default: return 0;
  }
}

Eigen::VectorXd LocalStep(PrimitiveType type, const Eigen::VectorXd& k, const Eigen::VectorXd& d) {
  Eigen::VectorXd out = k;
  if (type == PrimitiveType::kSphere) return k + d;
  const Eigen::Vector3d a = k.segment<3>(3), u = a.unitOrthogonal(), v = a.cross(u);
  if (type == PrimitiveType::kCylinder) {
    out.head<3>() += d[0] * u + d[1] * v;
    out.segment<3>(3) = (a + d[2] * u + d[3] * v).normalized();
    out[6] += d[4];
  } else {
    out.head<3>() += d.head<3>();
    out.segment<3>(3) = (a + d[3] * u + d[4] * v).normalized();
    out[6] += d[5];
  }
  return out;
}

double SignedSurfaceDistance(PrimitiveType type, const Eigen::VectorXd& k, const Eigen::Vector3d& p, double cos_h,
                             double sin_h) {
  return SurfaceGradient(type, k, cos_h, sin_h).Distance(p);
}

SurfaceGradient::SurfaceGradient(PrimitiveType type, const Eigen::VectorXd& k, double cos_h, double sin_h)
    : type_(type), cos_h_(cos_h), sin_h_(sin_h) {
  origin_ = k.head<3>();
  if (type == PrimitiveType::kSphere) {
    radius_ = k[3];
  } else if (type == PrimitiveType::kCylinder || type == PrimitiveType::kCone) {
    axis_ = k.segment<3>(3);
    u_ = axis_.unitOrthogonal();  // LocalStep's tangent basis
    v_ = axis_.cross(u_);
    radius_ = k[6];
  }
}

}  // namespace primscene::perception
