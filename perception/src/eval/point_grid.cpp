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
  auto cell_of = [&](int i) -> std::array<int64_t, 3> {
    return {Cell(points(0, i)), Cell(points(1, i)), Cell(points(2, i))};
  };
  std::vector<std::tuple<uint64_t, int, int>> keyed;  // cell key, group (0 without groups), point
  keyed.reserve(points.cols());
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (!points.col(i).allFinite()) continue;
    const std::array<int64_t, 3> c = cell_of(static_cast<int>(i));
    keyed.emplace_back(Key(c[0], c[1], c[2]), groups ? (*groups)[i] : 0, static_cast<int>(i));
  }
  std::sort(keyed.begin(), keyed.end());
  order_.reserve(keyed.size());
  if (groups) order_group_.reserve(keyed.size());
  for (size_t s = 0; s < keyed.size();) {
    size_t e = s;
    while (e < keyed.size() && std::get<0>(keyed[e]) == std::get<0>(keyed[s])) ++e;
    // Cells 2^21 apart on an axis share a key (cell_key.h): a run of one key then holds several
    // cells, which are split apart here, each keeping its (group, point) order. Within 2^20 cells
    // of the origin every run is one cell, and this costs a point's cell computed again.
    const std::array<int64_t, 3> first = cell_of(std::get<2>(keyed[s]));
    bool one_cell = true;
    for (size_t k = s + 1; k < e && one_cell; ++k) one_cell = cell_of(std::get<2>(keyed[k])) == first;
    if (!one_cell)
      std::stable_sort(keyed.begin() + static_cast<std::ptrdiff_t>(s), keyed.begin() + static_cast<std::ptrdiff_t>(e),
                       [&](const auto& a, const auto& b) { return cell_of(std::get<2>(a)) < cell_of(std::get<2>(b)); });
    for (size_t b = s; b < e;) {  // each cell of the run: [b, c)
      const std::array<int64_t, 3> cell = one_cell ? first : cell_of(std::get<2>(keyed[b]));
      size_t c = b + 1;
      while (c < e && (one_cell || cell_of(std::get<2>(keyed[c])) == cell)) ++c;
      for (size_t k = b; k < c; ++k) {
        order_.push_back(std::get<2>(keyed[k]));
        if (groups) order_group_.push_back(std::get<1>(keyed[k]));
      }
      if (groups) {
        run_end_.resize(c);
        for (size_t k = c; k-- > b;)
          run_end_[k] = k + 1 < c && order_group_[k + 1] == order_group_[k] ? run_end_[k + 1] : static_cast<int>(k + 1);
      }
      const std::pair<int, int> range(static_cast<int>(b), static_cast<int>(c));
      cells_.emplace(cell, range);
      occupied_.emplace_back(cell, range);
      b = c;
    }
    s = e;
  }
  if (occupied_.empty()) return;
  // Dense buckets when the box is small: cells outside it hold no point, so Find answers as the
  // hash map does.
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
