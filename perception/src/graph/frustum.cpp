#include "primscene/perception/graph/frustum.h"

#include <cmath>

namespace primscene::perception {

Frustum::Frustum(const CameraView& view) {
  const Intrinsics& K = view.intrinsics;
  // Normalised image-plane bounds: x/z in [x0, x1], y/z in [y0, y1].
  const double x0 = (-0.5 - K.cx_px) / K.fx_px, x1 = (K.width_px - 0.5 - K.cx_px) / K.fx_px;
  const double y0 = (-0.5 - K.cy_px) / K.fy_px, y1 = (K.height_px - 0.5 - K.cy_px) / K.fy_px;
  // Camera-frame planes n.p + d >= 0 inside.
  std::array<Eigen::Vector3d, 6> n_cam = {
      Eigen::Vector3d(0, 0, 1),   Eigen::Vector3d(0, 0, -1),  // near, far
      Eigen::Vector3d(1, 0, -x0), Eigen::Vector3d(-1, 0, x1),  // x >= x0 z, x <= x1 z
      Eigen::Vector3d(0, 1, -y0), Eigen::Vector3d(0, -1, y1)};
  std::array<double, 6> d_cam = {-view.near_m, view.far_m, 0, 0, 0, 0};
  const Eigen::Matrix3d R = view.T_world_camera.linear();
  const Eigen::Vector3d t = view.T_world_camera.translation();
  for (int i = 0; i < 6; ++i) {
    const double len = n_cam[i].norm();
    const Eigen::Vector3d n = R * (n_cam[i] / len);
    normals_[i] = n;
    offsets_[i] = d_cam[i] / len - n.dot(t);  // n_c.p_c + d = n_w.(p_w - t) + d
  }
  const double zs[2] = {view.near_m, view.far_m};
  for (int k = 0; k < 2; ++k) {
    const double z = zs[k];
    const Eigen::Vector3d c[4] = {{x0 * z, y0 * z, z}, {x1 * z, y0 * z, z}, {x1 * z, y1 * z, z}, {x0 * z, y1 * z, z}};
    for (int i = 0; i < 4; ++i) corners_[4 * k + i] = view.T_world_camera * c[i];
  }
  for (const auto& c : corners_) aabb_.extend(c);
}

bool Frustum::MayIntersect(const Obb& box, double margin_m) const {
  const Eigen::Vector3d h = box.half_extents_m.array() + margin_m;
  // The world axes first (the frustum's bounding box): removes most false positives near the
  // frustum's corners that the six plane tests alone keep.
  const Eigen::Vector3d reach = box.rotation.cwiseAbs() * h;
  if (((box.centre + reach).array() < aabb_.min().array()).any() ||
      ((box.centre - reach).array() > aabb_.max().array()).any())
    return false;
  for (int i = 0; i < 6; ++i) {
    // Support of the box towards the inside of plane i: the corner with the largest n.p.
    const double r = h.x() * std::abs(normals_[i].dot(box.rotation.col(0))) +
                     h.y() * std::abs(normals_[i].dot(box.rotation.col(1))) +
                     h.z() * std::abs(normals_[i].dot(box.rotation.col(2)));
    if (normals_[i].dot(box.centre) + offsets_[i] + r < 0) return false;
  }
  return true;
}

bool Frustum::Contains(const Eigen::Vector3d& p) const {
  for (int i = 0; i < 6; ++i)
    if (normals_[i].dot(p) + offsets_[i] < 0) return false;
  return true;
}

Eigen::AlignedBox3d Frustum::WorldAabb() const { return aabb_; }

std::vector<int> CullToFrustum(const std::vector<Primitive>& primitives, const CameraView& view, double margin_m) {
  const Frustum frustum(view);
  std::vector<int> out;
  for (size_t i = 0; i < primitives.size(); ++i)
    if (frustum.MayIntersect(primitives[i].obb, margin_m)) out.push_back(static_cast<int>(i));
  return out;
}

}  // namespace primscene::perception
