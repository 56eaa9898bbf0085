// View-frustum culling (the first paper, section III-B: "we employ frustum culling and thus
// consider only primitives in the field of view"). A pinhole camera's frustum is six planes in the
// world frame; a box is culled when it lies entirely outside one of them or outside the frustum's
// bounding box. That test is conservative: a box near a frustum edge but outside it may be kept,
// a box that reaches into the frustum is never culled.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <vector>

#include "primscene/perception/core/intrinsics.h"
#include "primscene/perception/core/primitive.h"

namespace primscene::perception {

// What a camera sees: intrinsics (OpenCV convention: x right, y down, z forward), pose and range.
struct CameraView {
  Intrinsics intrinsics;                                             // must be Valid()
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();  // optical frame in the world
  double near_m = 0.1;  // nearest depth along the optical axis [m], > 0
  double far_m = 5.0;   // farthest depth along the optical axis [m], > near_m
};

class Frustum {
 public:
  // The image spans pixel centres 0..W-1, so its border is at u = -0.5 and u = W - 0.5.
  explicit Frustum(const CameraView& view);

  // False only when the box, extended by margin_m >= 0 along its axes, is entirely on the outer
  // side of one of the six planes (all eight corners outside it) or entirely outside the
  // frustum's axis-aligned bounding box. Conservative: never false for a box reaching inside.
  bool MayIntersect(const Obb& box, double margin_m = 0.0) const;
  bool Contains(const Eigen::Vector3d& p_world) const;
  // The eight corners (near plane first: (-,-), (+,-), (+,+), (-,+) in image x/y) [m], world frame.
  const std::array<Eigen::Vector3d, 8>& corners() const { return corners_; }
  // Axis-aligned world box around the frustum, for spatial-index queries.
  Eigen::AlignedBox3d WorldAabb() const;

 private:
  // Inside when normal.dot(p) + offset >= 0; normals are unit length, world frame.
  std::array<Eigen::Vector3d, 6> normals_;
  std::array<double, 6> offsets_{};
  std::array<Eigen::Vector3d, 8> corners_;
  Eigen::AlignedBox3d aabb_;  // bounds of corners_
};

// Indices of the primitives whose OBBs (extended by margin_m) may be in the view (see MayIntersect).
std::vector<int> CullToFrustum(const std::vector<Primitive>& primitives, const CameraView& view,
                               double margin_m = 0.0);

}  // namespace primscene::perception
