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
// sin_h: of the cone's half-angle k[6] (ignored for the other types).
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

 private:
  PrimitiveType type_;
  Eigen::Vector3d origin_, axis_, u_, v_;
  double radius_ = 0, cos_h_ = 1, sin_h_ = 0;
};

}  // namespace primscene::perception
