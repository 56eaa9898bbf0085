// Point-to-surface distances of the curved models and their local parametrisation, as the
// geometric least-squares refit (PrimitiveFitter, Levenberg-Marquardt) uses them. Coefficients in
// the canonical layout of primitive.h: sphere (centre, radius), cylinder (axis point, unit axis,
// radius), cone (apex, unit axis from the apex into the opening, half-angle).
#pragma once

#include <Eigen/Core>

#include "primscene/perception/core/primitive_type.h"

namespace primscene::perception {

// Degrees of freedom of the local update: sphere 4 (centre, radius), cylinder 5 (axis point across
// the axis (2), axis (2), radius), cone 6 (apex (3), axis (2), half-angle); 0 for other types.
int LocalDof(PrimitiveType type);

// Coefficients `k` moved by a local step `d` (LocalDof entries): the axis by a tangent-space step
// (u, v = a.unitOrthogonal(), a x u), renormalised so it stays a unit vector; the cylinder's point
// across the axis only (its one gauge freedom).
Eigen::VectorXd LocalStep(PrimitiveType type, const Eigen::VectorXd& k, const Eigen::VectorXd& d);

// Signed distance of p to the surface, smooth near it (cone: as if infinite both ways). cos_h and
// sin_h: of the cone's half-angle k[6] (ignored for the other types). For one point; many points of
// one model: SurfaceGradient::Distance, which this calls.
double SignedSurfaceDistance(PrimitiveType type, const Eigen::VectorXd& k, const Eigen::Vector3d& p, double cos_h,
                             double sin_h);

// The same distance and, in `gradient` (LocalDof entries), its derivative with respect to the local
// step d of LocalStep at d = 0, in closed form, for many points of one model (the axis's tangent
// basis is taken once). On the axis of a cylinder or cone (or at a sphere's centre), where the
// distance has no derivative, the direction terms are 0.
class SurfaceGradient {
 public:
  // cos_h, sin_h: of the cone's half-angle k[6] (ignored for the other types).
  SurfaceGradient(PrimitiveType type, const Eigen::VectorXd& k, double cos_h, double sin_h);
  double operator()(const Eigen::Vector3d& p, double* gradient) const;
  // The same for a type known at compile time (it must be the model's): a loop over many points
  // then carries no per-point dispatch. operator() calls it.
  template <PrimitiveType T>
  double Gradient(const Eigen::Vector3d& p, double* gradient) const;
  // The distance alone (SignedSurfaceDistance), with the model's terms taken once.
  double Distance(const Eigen::Vector3d& p) const;

 private:
  PrimitiveType type_;
  Eigen::Vector3d origin_, axis_, u_, v_;
  double radius_ = 0, cos_h_ = 1, sin_h_ = 0;
};

// Inline: the refit calls both once per point and iteration.
inline double SurfaceGradient::Distance(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = p - origin_;
  switch (type_) {
    case PrimitiveType::kSphere: return q.norm() - radius_;
    case PrimitiveType::kCylinder: return (q - q.dot(axis_) * axis_).norm() - radius_;
    case PrimitiveType::kCone: {
      const double t = q.dot(axis_), r = (q - t * axis_).norm();
      return r * cos_h_ - t * sin_h_;
    }
    default: return 0;
  }
}

// With q = p - (centre / axis point / apex), a the unit axis and w = q - (q . a) a its part across
// the axis (w_hat = w / |w|, perpendicular to a): moving the point by s changes |w| by -w_hat . s;
// turning the axis by the tangent step e (e perpendicular to a) changes w by -(q . e) a - (q . a) e,
// so |w| by -(q . a)(w_hat . e), and the cone's t = q . a by q . e.
template <PrimitiveType T>
inline double SurfaceGradient::Gradient(const Eigen::Vector3d& p, double* g) const {
  static_assert(T == PrimitiveType::kSphere || T == PrimitiveType::kCylinder || T == PrimitiveType::kCone);
  const Eigen::Vector3d q = p - origin_;
  if constexpr (T == PrimitiveType::kSphere) {
    const double n = q.norm();
    const Eigen::Vector3d dir = n > 0 ? Eigen::Vector3d(q / n) : Eigen::Vector3d::Zero();
    for (int j = 0; j < 3; ++j) g[j] = -dir[j];
    g[3] = -1;
    return n - radius_;
  } else {
    const double t = q.dot(axis_);
    const Eigen::Vector3d w = q - t * axis_;
    const double n = w.norm();
    const Eigen::Vector3d wh = n > 0 ? Eigen::Vector3d(w / n) : Eigen::Vector3d::Zero();
    const double wu = wh.dot(u_), wv = wh.dot(v_);
    if constexpr (T == PrimitiveType::kCylinder) {
      g[0] = -wu;
      g[1] = -wv;
      g[2] = -t * wu;
      g[3] = -t * wv;
      g[4] = -1;
      return n - radius_;
    } else {
      for (int j = 0; j < 3; ++j) g[j] = -cos_h_ * wh[j] + sin_h_ * axis_[j];
      g[3] = -cos_h_ * t * wu - sin_h_ * q.dot(u_);
      g[4] = -cos_h_ * t * wv - sin_h_ * q.dot(v_);
      g[5] = -n * sin_h_ - t * cos_h_;
      return n * cos_h_ - t * sin_h_;
    }
  }
}

inline double SurfaceGradient::operator()(const Eigen::Vector3d& p, double* g) const {
  switch (type_) {
    case PrimitiveType::kSphere: return Gradient<PrimitiveType::kSphere>(p, g);
    case PrimitiveType::kCylinder: return Gradient<PrimitiveType::kCylinder>(p, g);
    case PrimitiveType::kCone: return Gradient<PrimitiveType::kCone>(p, g);
    default: return 0;
  }
}

}  // namespace primscene::perception
