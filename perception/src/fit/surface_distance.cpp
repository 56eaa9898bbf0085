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
  switch (type) {
    case PrimitiveType::kSphere: return (p - k.head<3>()).norm() - k[3];
    case PrimitiveType::kCylinder: {
      const Eigen::Vector3d a = k.segment<3>(3), q = p - k.head<3>();
      return (q - q.dot(a) * a).norm() - k[6];
    }
    case PrimitiveType::kCone: {
      const Eigen::Vector3d d = k.segment<3>(3), q = p - k.head<3>();
      const double t = q.dot(d), r = (q - t * d).norm();
      return r * cos_h - t * sin_h;
    }
    default: return 0;
  }
}

// With q = p - (centre / axis point / apex), a the unit axis and w = q - (q . a) a its part across
// the axis (w_hat = w / |w|, perpendicular to a): moving the point by s changes |w| by -w_hat . s;
// turning the axis by the tangent step e (e perpendicular to a) changes w by -(q . e) a - (q . a) e,
// so |w| by -(q . a)(w_hat . e), and the cone's t = q . a by q . e.
double SignedSurfaceDistanceGradient(PrimitiveType type, const Eigen::VectorXd& k, const Eigen::Vector3d& p,
                                     double cos_h, double sin_h, double* g) {
  switch (type) {
    case PrimitiveType::kSphere: {
      const Eigen::Vector3d q = p - k.head<3>();
      const double n = q.norm();
      const Eigen::Vector3d dir = n > 0 ? Eigen::Vector3d(q / n) : Eigen::Vector3d::Zero();
      for (int j = 0; j < 3; ++j) g[j] = -dir[j];
      g[3] = -1;
      return n - k[3];
    }
    case PrimitiveType::kCylinder: {
      const Eigen::Vector3d a = k.segment<3>(3), u = a.unitOrthogonal(), v = a.cross(u), q = p - k.head<3>();
      const double t = q.dot(a);
      const Eigen::Vector3d w = q - t * a;
      const double n = w.norm();
      const Eigen::Vector3d wh = n > 0 ? Eigen::Vector3d(w / n) : Eigen::Vector3d::Zero();
      g[0] = -wh.dot(u);
      g[1] = -wh.dot(v);
      g[2] = -t * wh.dot(u);
      g[3] = -t * wh.dot(v);
      g[4] = -1;
      return n - k[6];
    }
    case PrimitiveType::kCone: {
      const Eigen::Vector3d a = k.segment<3>(3), u = a.unitOrthogonal(), v = a.cross(u), q = p - k.head<3>();
      const double t = q.dot(a);
      const Eigen::Vector3d w = q - t * a;
      const double r = w.norm();
      const Eigen::Vector3d wh = r > 0 ? Eigen::Vector3d(w / r) : Eigen::Vector3d::Zero();
      for (int j = 0; j < 3; ++j) g[j] = -cos_h * wh[j] + sin_h * a[j];
      g[3] = -cos_h * t * wh.dot(u) - sin_h * q.dot(u);
      g[4] = -cos_h * t * wh.dot(v) - sin_h * q.dot(v);
      g[5] = -r * sin_h - t * cos_h;
      return r * cos_h - t * sin_h;
    }
    default: return 0;
  }
}

}  // namespace primscene::perception
