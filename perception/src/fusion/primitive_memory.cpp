#include "primscene/perception/fusion/primitive_memory.h"

#include <cmath>

namespace primscene::perception {

PrimitiveMemory::PrimitiveMemory(double grid_cell_m) : grid_(grid_cell_m) {}

Eigen::AlignedBox3d PrimitiveMemory::Bounds(const Obb& b) {
  const Eigen::Vector3d r = b.rotation.cwiseAbs() * b.half_extents_m;
  return {b.centre - r, b.centre + r};
}

int PrimitiveMemory::Add(Primitive p) {
  const int id = next_id_++;
  p.id = id;
  grid_.Insert(id, Bounds(p.obb));
  primitives_.emplace(id, std::move(p));
  return id;
}

bool PrimitiveMemory::Update(int id, Primitive p) {
  auto it = primitives_.find(id);
  if (it == primitives_.end()) return false;
  p.id = id;
  grid_.Insert(id, Bounds(p.obb));
  it->second = std::move(p);
  return true;
}

bool PrimitiveMemory::Remove(int id) {
  auto it = primitives_.find(id);
  if (it == primitives_.end()) return false;
  grid_.Erase(id);
  primitives_.erase(it);
  return true;
}

void PrimitiveMemory::Clear() {
  primitives_.clear();
  grid_.Clear();
}

const Primitive* PrimitiveMemory::Find(int id) const {
  auto it = primitives_.find(id);
  return it == primitives_.end() ? nullptr : &it->second;
}

std::vector<Primitive> PrimitiveMemory::Snapshot() const {
  std::vector<Primitive> out;
  out.reserve(primitives_.size());
  for (const auto& [id, p] : primitives_) out.push_back(p);
  return out;
}

std::vector<int> PrimitiveMemory::InView(const Frustum& frustum, double margin_m) const {
  Eigen::AlignedBox3d box = frustum.WorldAabb();
  // MayIntersect grows a box along its own axes: its bounds grow by up to sqrt(3) * margin.
  box.min().array() -= std::sqrt(3.0) * margin_m;
  box.max().array() += std::sqrt(3.0) * margin_m;
  std::vector<int> out;
  for (int id : grid_.Query(box))
    if (frustum.MayIntersect(primitives_.at(id).obb, margin_m)) out.push_back(id);
  return out;
}

}  // namespace primscene::perception
