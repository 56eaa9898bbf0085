// Uniform hash grid over axis-aligned boxes: the spatial index of PrimitiveMemory. A query costs
// the number of cells it covers (or, when that is more, the number of occupied cells) plus the
// entries found there — not the number of entries stored.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace primscene::perception {

class AabbGrid {
 public:
  // An entry covering more than this many cells goes to an overflow list that every query scans.
  static constexpr int64_t kMaxCellsPerEntry = 4096;

  explicit AabbGrid(double cell_m = 1.0);  // cell edge [m], > 0

  void Insert(int id, const Eigen::AlignedBox3d& box);  // replaces an existing entry with that id
  void Erase(int id);                                   // no-op for an unknown id
  void Clear();
  // Ids whose boxes overlap `box` (closed intervals), ascending, each once.
  std::vector<int> Query(const Eigen::AlignedBox3d& box) const;
  size_t size() const { return entries_.size(); }
  double cell_m() const { return cell_m_; }

 private:
  struct Range {
    Eigen::Vector3i lo, hi;  // cell indices, inclusive
    bool overflow = false;      // out of the index range, or more than kMaxCellsPerEntry cells
    bool out_of_range = false;  // a coordinate beyond the index range (or NaN): lo/hi unusable
  };
  struct Entry {
    Eigen::AlignedBox3d box;
    Range range;
  };
  Range CellRange(const Eigen::AlignedBox3d& box) const;
  static uint64_t Key(int x, int y, int z);
  static Eigen::Vector3i Unkey(uint64_t key);
  // Calls f(iterator into cells) for each occupied cell of r (r must not be out of range).
  template <typename Cells, typename F>
  static void ForEachOccupied(Cells& cells, const Range& r, F&& f);

  double cell_m_;
  std::unordered_map<uint64_t, std::vector<int>> cells_;
  std::unordered_map<int, Entry> entries_;
  std::vector<int> overflow_;
};

}  // namespace primscene::perception
