// A geometric primitive fitted to (part of) a segment: its model, its inliers, its oriented
// bounding box and its centroids. Eigen only, so fusion/graph code can use it without PCL.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "primscene/perception/core/primitive_type.h"

namespace primscene::perception {

// Oriented bounding box. A point p is inside when |rotation^T (p - centre)|_i <= half_extents_m_i.
struct Obb {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();            // world frame [m]
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();      // columns: box axes in world, right-handed
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();    // >= 0 [m], along the columns
  Eigen::Vector3d variance_m2 = Eigen::Vector3d::Zero();       // the points' variance along each column
                                                               // [m^2] (FromPoints; zero when unknown)

  // Separating-axis test (15 axes: 3 + 3 face normals, 9 edge cross products) on both boxes
  // extended by eps_m >= 0 along every axis. Touching boxes intersect.
  bool Intersects(const Obb& other, double eps_m = 0.0) const;
  // True when p lies in the box extended by eps_m.
  bool Contains(const Eigen::Vector3d& p, double eps_m = 0.0) const;
  double Volume() const { return 8.0 * half_extents_m.prod(); }

  // PCA box: axes = eigenvectors of the points' covariance (largest first), centred on the
  // middle of the extent along each axis; variance_m2 = the eigenvalues. An empty input gives a
  // zero box at the origin.
  static Obb FromPoints(const Eigen::Matrix3Xf& points);
};

// Number of model coefficients per type (plane 4, cylinder 7, sphere 4, cone 7, none 0).
int CoefficientCount(PrimitiveType type);

struct Primitive {
  int id = -1;                                   // unique within one extraction result
  PrimitiveType type = PrimitiveType::kNone;
  // Model coefficients, world frame, lengths in metres, angles in radians:
  //   plane    (4): nx ny nz d         unit normal n towards the sensor, n.x + d = 0
  //   cylinder (7): px py pz ax ay az r  p = axis point at the middle of the inliers' extent along
  //                                     the axis, a = unit axis, r = radius [m]
  //   sphere   (4): cx cy cz r         centre, radius [m]
  //   cone     (7): ax ay az dx dy dz h apex, unit axis d from the apex into the cone, h = half-angle [rad]
  Eigen::VectorXd coefficients;
  Eigen::Matrix3Xf inliers_world;                // 3 x N inlier points [m], world frame
  Obb obb;                                       // PCA box of the inliers
  Eigen::Vector3d visual_centroid = Eigen::Vector3d::Zero();     // mean of the inliers [m]
  Eigen::Vector3d geometric_centroid = Eigen::Vector3d::Zero();  // from the model, see GeometricCentroid
  double inlier_ratio = 0;     // inliers / points of the segment part it was fitted to, with the
                               // part's normal-less border points that were candidates, [0, 1]
  double rms_error_m = 0;      // RMS geometric distance of the inliers to the model [m]
  double stamp_s = 0;          // stamp of the frame it was extracted from [s]
  int segment_id = -1;         // segment of that frame it came from
  // Ids of the same extraction's planes that lie on this one's plane but that fit.coplanar kept
  // apart (a colour edge, a third coplanar plane or a recess between them in the image): the
  // frame's evidence that they are different faces, read by fusion.respect_frame_splits. Empty in
  // the memory (the ids are the frame's).
  std::vector<int> kept_apart_from;
  // Filled by fusion (extraction sets first = last = stamp_s, count = 1).
  double first_seen_s = 0;
  double last_seen_s = 0;
  int observation_count = 1;

  Eigen::Vector3d PlaneNormal() const { return coefficients.head<3>(); }  // plane only
  double Radius() const;     // cylinder / sphere radius [m]; 0 otherwise
  Eigen::Vector3d Axis() const;  // cylinder / cone unit axis; plane normal; zero for a sphere
};

// Geometric distance [m] of p to the model's surface (plane: |n.p + d|; cylinder: |dist to axis - r|;
// sphere: ||p - c| - r|; cone: distance to the (infinite, one-sided) cone surface).
double DistanceToModel(PrimitiveType type, const Eigen::VectorXd& coefficients, const Eigen::Vector3d& p);

// Root mean square of DistanceToModel over the columns of `points` (0 for none).
double RmsDistance(PrimitiveType type, const Eigen::VectorXd& coefficients, const Eigen::Matrix3Xf& points);

// DistanceToModel for many points of one model: the cone's cos / sin of its half-angle are taken
// once (they were most of a cone's per-point cost). Same values as DistanceToModel.
class ModelDistance {
 public:
  ModelDistance(PrimitiveType type, const Eigen::VectorXd& coefficients);
  double operator()(const Eigen::Vector3d& p) const;
  // Whether the coefficients are a model of the type (else every distance is infinite).
  bool valid() const { return valid_; }
  // The same for a type known at compile time, which must be the model's, with valid
  // coefficients: a loop over many points then carries no per-point dispatch. operator() calls it.
  template <PrimitiveType T>
  double At(const Eigen::Vector3d& p) const;

 private:
  PrimitiveType type_;
  bool valid_;
  Eigen::Vector3d a_ = Eigen::Vector3d::Zero(), b_ = Eigen::Vector3d::Zero();  // plane: n, -; others: point, axis
  double s_ = 0, cos_h_ = 1, sin_h_ = 0;                                       // plane d; radius
};

// Inline: the fit's inner loops call it once per point.
template <PrimitiveType T>
inline double ModelDistance::At(const Eigen::Vector3d& p) const {
  if constexpr (T == PrimitiveType::kPlane) {
    return std::abs(a_.dot(p) + s_);
  } else if constexpr (T == PrimitiveType::kSphere) {
    return std::abs((p - a_).norm() - s_);
  } else if constexpr (T == PrimitiveType::kCylinder) {
    const Eigen::Vector3d v = p - a_;
    return std::abs((v - v.dot(b_) * b_).norm() - s_);
  } else {
    static_assert(T == PrimitiveType::kCone);
    const Eigen::Vector3d v = p - a_;
    const double t = v.dot(b_), r = (v - t * b_).norm();
    // In the (t, r) half-plane the surface is the ray (cos h, sin h) from the apex.
    const double along = t * cos_h_ + r * sin_h_;
    if (along < 0) return v.norm();
    return std::abs(r * cos_h_ - t * sin_h_);
  }
}

inline double ModelDistance::operator()(const Eigen::Vector3d& p) const {
  if (!valid_) return std::numeric_limits<double>::infinity();
  switch (type_) {
    case PrimitiveType::kPlane: return At<PrimitiveType::kPlane>(p);
    case PrimitiveType::kSphere: return At<PrimitiveType::kSphere>(p);
    case PrimitiveType::kCylinder: return At<PrimitiveType::kCylinder>(p);
    default: return At<PrimitiveType::kCone>(p);
  }
}

// The model's centroid (the second paper's geometric centroid): sphere centre; middle of the
// cylinder's / cone's axis extent covered by the inliers; the plane patch's inlier centroid
// projected on the plane.
Eigen::Vector3d GeometricCentroid(PrimitiveType type, const Eigen::VectorXd& coefficients,
                                  const Eigen::Matrix3Xf& inliers);

// Fills obb, visual_centroid, geometric_centroid and rms_error_m from type, coefficients and inliers.
void FinalizeGeometry(Primitive* primitive);

}  // namespace primscene::perception
