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

// With q = p - (centre / axis point / apex), a the unit axis and w = q - (q . a) a its part across
// the axis (w_hat = w / |w|, perpendicular to a): moving the point by s changes |w| by -w_hat . s;
// turning the axis by the tangent step e (e perpendicular to a) changes w by -(q . e) a - (q . a) e,
// so |w| by -(q . a)(w_hat . e), and the cone's t = q . a by q . e.
double SurfaceGradient::operator()(const Eigen::Vector3d& p, double* g) const {
  const Eigen::Vector3d q = p - origin_;
  switch (type_) {
    case PrimitiveType::kSphere: {
      const double n = q.norm();
      const Eigen::Vector3d dir = n > 0 ? Eigen::Vector3d(q / n) : Eigen::Vector3d::Zero();
      for (int j = 0; j < 3; ++j) g[j] = -dir[j];
      g[3] = -1;
      return n - radius_;
    }
    case PrimitiveType::kCylinder:
    case PrimitiveType::kCone: {
      const double t = q.dot(axis_);
      const Eigen::Vector3d w = q - t * axis_;
      const double n = w.norm();
      const Eigen::Vector3d wh = n > 0 ? Eigen::Vector3d(w / n) : Eigen::Vector3d::Zero();
      const double wu = wh.dot(u_), wv = wh.dot(v_);
      if (type_ == PrimitiveType::kCylinder) {
        g[0] = -wu;
        g[1] = -wv;
        g[2] = -t * wu;
        g[3] = -t * wv;
        g[4] = -1;
        return n - radius_;
      }
      for (int j = 0; j < 3; ++j) g[j] = -cos_h_ * wh[j] + sin_h_ * axis_[j];
      g[3] = -cos_h_ * t * wu - sin_h_ * q.dot(u_);
      g[4] = -cos_h_ * t * wv - sin_h_ * q.dot(v_);
      g[5] = -n * sin_h_ - t * cos_h_;
      return n * cos_h_ - t * sin_h_;
    }
    default: return 0;
  }
}

}  // namespace primscene::perception
