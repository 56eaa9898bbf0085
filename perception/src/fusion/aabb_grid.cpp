#include "primscene/perception/fusion/aabb_grid.h"

#include <algorithm>
#include <cmath>

namespace primscene::perception {
namespace {
constexpr int kBits = 21;
constexpr int kBias = 1 << (kBits - 1);  // cell indices in [-2^20, 2^20)
constexpr uint64_t kMask = (uint64_t{1} << kBits) - 1;
}  // namespace

AabbGrid::AabbGrid(double cell_m) : cell_m_(cell_m > 0 ? cell_m : 1.0) {}

template <typename Cells, typename F>
void AabbGrid::ForEachOccupied(Cells& cells, const Range& r, F&& f) {
  for (int x = r.lo.x(); x <= r.hi.x(); ++x)
    for (int y = r.lo.y(); y <= r.hi.y(); ++y)
      for (int z = r.lo.z(); z <= r.hi.z(); ++z) {
        const auto c = cells.find(Key(x, y, z));
        if (c != cells.end()) f(c);
      }
}

uint64_t AabbGrid::Key(int x, int y, int z) {
  return (static_cast<uint64_t>(x + kBias) << (2 * kBits)) | (static_cast<uint64_t>(y + kBias) << kBits) |
         static_cast<uint64_t>(z + kBias);
}

Eigen::Vector3i AabbGrid::Unkey(uint64_t k) {
  return {static_cast<int>((k >> (2 * kBits)) & kMask) - kBias, static_cast<int>((k >> kBits) & kMask) - kBias,
          static_cast<int>(k & kMask) - kBias};
}

AabbGrid::Range AabbGrid::CellRange(const Eigen::AlignedBox3d& box) const {
  Range r;
  const double limit = kBias - 2;
  for (int a = 0; a < 3; ++a) {
    const double lo = std::floor(box.min()[a] / cell_m_), hi = std::floor(box.max()[a] / cell_m_);
    if (!(lo >= -limit && hi <= limit)) {  // also catches NaN
      r.overflow = r.out_of_range = true;
      return r;
    }
    r.lo[a] = static_cast<int>(lo);
    r.hi[a] = static_cast<int>(hi);
  }
  const int64_t cells = int64_t{r.hi.x() - r.lo.x() + 1} * (r.hi.y() - r.lo.y() + 1) * (r.hi.z() - r.lo.z() + 1);
  r.overflow = cells > kMaxCellsPerEntry;
  return r;
}

void AabbGrid::Insert(int id, const Eigen::AlignedBox3d& box) {
  Erase(id);
  Entry e{box, CellRange(box)};
  if (e.range.overflow) {
    overflow_.push_back(id);
  } else {
    for (int x = e.range.lo.x(); x <= e.range.hi.x(); ++x)
      for (int y = e.range.lo.y(); y <= e.range.hi.y(); ++y)
        for (int z = e.range.lo.z(); z <= e.range.hi.z(); ++z) cells_[Key(x, y, z)].push_back(id);
  }
  entries_.emplace(id, e);
}

void AabbGrid::Erase(int id) {
  auto it = entries_.find(id);
  if (it == entries_.end()) return;
  const Range& r = it->second.range;
  auto drop = [id](std::vector<int>& v) {
    auto pos = std::find(v.begin(), v.end(), id);
    if (pos != v.end()) {
      *pos = v.back();
      v.pop_back();
    }
  };
  if (r.overflow) {
    drop(overflow_);
  } else {
    ForEachOccupied(cells_, r, [&](auto c) {
      drop(c->second);
      if (c->second.empty()) cells_.erase(c);
    });
  }
  entries_.erase(it);
}

void AabbGrid::Clear() {
  cells_.clear();
  entries_.clear();
  overflow_.clear();
}

std::vector<int> AabbGrid::Query(const Eigen::AlignedBox3d& box) const {
  std::vector<int> hits;
  auto consider = [&](int id) {
    const Entry& e = entries_.at(id);
    if (e.box.intersects(box)) hits.push_back(id);
  };
  for (int id : overflow_) consider(id);
  const Range r = CellRange(box);
  const bool huge = r.out_of_range;
  const double span = huge ? 0.0
                           : static_cast<double>(r.hi.x() - r.lo.x() + 1) * (r.hi.y() - r.lo.y() + 1) *
                                 (r.hi.z() - r.lo.z() + 1);
  if (huge || span > static_cast<double>(cells_.size())) {
    // Cheaper to walk the occupied cells than the query's cells.
    for (const auto& [key, ids] : cells_) {
      if (!huge) {
        const Eigen::Vector3i c = Unkey(key);
        if ((c.array() < r.lo.array()).any() || (c.array() > r.hi.array()).any()) continue;
      }
      for (int id : ids) consider(id);
    }
  } else {
    ForEachOccupied(cells_, r, [&](auto c) {
      for (int id : c->second) consider(id);
    });
  }
  std::sort(hits.begin(), hits.end());
  hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
  return hits;
}

}  // namespace primscene::perception
