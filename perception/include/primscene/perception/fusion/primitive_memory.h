// The robot's memory of fused primitives (the first paper's Psi, section III-C): stable ids, each
// primitive's history (Primitive::first_seen_s, last_seen_s, observation_count), and a uniform
// grid over the primitives' OBB bounding boxes, so that reading what is in view costs what is in
// view, not what is stored.
#pragma once

#include <map>
#include <vector>

#include "primscene/perception/core/primitive.h"
#include "primscene/perception/fusion/aabb_grid.h"
#include "primscene/perception/graph/frustum.h"

namespace primscene::perception {

class PrimitiveMemory {
 public:
  explicit PrimitiveMemory(double grid_cell_m = 1.0);  // grid cell edge [m], > 0

  // Stores a primitive under a fresh id (ids count up from 0 and are never reused) and returns it.
  // The primitive's own id is overwritten.
  int Add(Primitive primitive);
  // Replaces the stored primitive `id` (its geometry may have changed); false for an unknown id.
  bool Update(int id, Primitive primitive);
  bool Remove(int id);  // false for an unknown id
  void Clear();

  const Primitive* Find(int id) const;  // null for an unknown id
  size_t size() const { return primitives_.size(); }
  int next_id() const { return next_id_; }
  const std::map<int, Primitive>& primitives() const { return primitives_; }  // by id
  std::vector<Primitive> Snapshot() const;  // by ascending id

  // Ids (ascending) of the primitives whose OBBs, extended by margin_m, may be in the frustum:
  // grid candidates from the frustum's bounding box, then Frustum::MayIntersect.
  std::vector<int> InView(const Frustum& frustum, double margin_m = 0.0) const;
  // Ids (ascending) whose OBB bounding boxes overlap `box`.
  std::vector<int> Near(const Eigen::AlignedBox3d& box) const { return grid_.Query(box); }

  // Axis-aligned bounds of an OBB.
  static Eigen::AlignedBox3d Bounds(const Obb& box);

 private:
  std::map<int, Primitive> primitives_;
  AabbGrid grid_;
  int next_id_ = 0;
};

}  // namespace primscene::perception
