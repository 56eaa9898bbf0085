#include "primscene/perception/eval/point_grid.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "primscene/perception/core/cell_key.h"

namespace primscene::perception {

uint64_t PointGrid::Key(int64_t x, int64_t y, int64_t z) { return PackCellKey(x, y, z); }

int64_t PointGrid::Cell(double v) const {
  const double c = std::floor(v / cell_m_);
  return static_cast<int64_t>(std::max(-1e15, std::min(1e15, c)));
}

PointGrid::PointGrid(const Eigen::Matrix3Xf& points, double cell_m, const std::vector<int>* groups)
    : points_(points), cell_m_(cell_m > 0 ? cell_m : 1.0) {
  std::vector<std::tuple<uint64_t, int, int>> keyed;  // cell key, group (0 without groups), point
  keyed.reserve(points.cols());
  std::unordered_map<uint64_t, std::array<int64_t, 3>> coords;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (!points.col(i).allFinite()) continue;
    const std::array<int64_t, 3> c{Cell(points(0, i)), Cell(points(1, i)), Cell(points(2, i))};
    const uint64_t k = Key(c[0], c[1], c[2]);
    keyed.emplace_back(k, groups ? (*groups)[i] : 0, static_cast<int>(i));
    coords.emplace(k, c);
  }
  std::sort(keyed.begin(), keyed.end());
  order_.reserve(keyed.size());
  if (groups) order_group_.reserve(keyed.size());
  for (size_t s = 0; s < keyed.size();) {
    size_t e = s;
    for (; e < keyed.size() && std::get<0>(keyed[e]) == std::get<0>(keyed[s]); ++e) {
      order_.push_back(std::get<2>(keyed[e]));
      if (groups) order_group_.push_back(std::get<1>(keyed[e]));
    }
    if (groups) {
      run_end_.resize(e);
      for (size_t k = e; k-- > s;)
        run_end_[k] = k + 1 < e && order_group_[k + 1] == order_group_[k] ? run_end_[k + 1] : static_cast<int>(k + 1);
    }
    cells_.emplace(std::get<0>(keyed[s]), std::make_pair(static_cast<int>(s), static_cast<int>(e)));
    occupied_.emplace_back(coords.at(std::get<0>(keyed[s])), std::make_pair(static_cast<int>(s), static_cast<int>(e)));
    s = e;
  }
  if (occupied_.empty()) return;
  // Dense buckets when the box is small. Within it (under 2^21 cells a side) no two cells share a
  // hash key, and cells outside hold no point, so Find answers as the hash map does.
  std::array<int64_t, 3> hi = occupied_.front().first;
  lo_ = hi;
  for (const auto& [c, range] : occupied_)
    for (int a = 0; a < 3; ++a) {
      lo_[a] = std::min(lo_[a], c[a]);
      hi[a] = std::max(hi[a], c[a]);
    }
  double cells = 1;
  for (int a = 0; a < 3; ++a) {
    dim_[a] = hi[a] - lo_[a] + 1;
    cells *= static_cast<double>(dim_[a]);
  }
  constexpr double kMaxDenseCells = 4.0 * 1024 * 1024;
  if (cells > kMaxDenseCells || cells > 64.0 * static_cast<double>(occupied_.size())) return;
  dense_.assign(static_cast<size_t>(cells), {0, 0});
  for (const auto& [c, range] : occupied_)
    dense_[static_cast<size_t>(((c[0] - lo_[0]) * dim_[1] + (c[1] - lo_[1])) * dim_[2] + (c[2] - lo_[2]))] = range;
}

}  // namespace primscene::perception
