// Spatial hash grid over a fixed point set for radius and box queries (no kd-tree, no PCL).
// Points are bucketed by cell, each bucket in ascending point order, so queries are deterministic.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace primscene::perception {

class PointGrid {
 public:
  // cell_m > 0 [m]; non-finite points are left out. `points` must outlive the grid. With `groups`
  // (one non-negative group per point, e.g. a ground-truth segment) each cell keeps its points
  // sorted by group, for ForEachGroupWithin.
  PointGrid(const Eigen::Matrix3Xf& points, double cell_m, const std::vector<int>* groups = nullptr);

  // Calls f(index) for every point with squared distance (in double) <= radius_m^2.
  template <typename F>
  void ForEachWithin(const Eigen::Vector3d& q, double radius_m, F&& f) const;
  // True when some point lies within radius_m (squared distance <= radius_m^2, as above); stops at
  // the first one.
  bool AnyWithin(const Eigen::Vector3d& q, double radius_m) const;
  // Calls hit(g) for each group g not yet found(g) that has a point within radius_m of q (as
  // ForEachWithin); hit is expected to make found(g) true, so the rest of g's points in a cell are
  // skipped. Needs the grid made with groups.
  template <typename Found, typename Hit>
  void ForEachGroupWithin(const Eigen::Vector3d& q, double radius_m, Found&& found, Hit&& hit) const;
  // Calls f(index) for every point in the axis-aligned box (the caller refines).
  template <typename F>
  void ForEachInBox(const Eigen::AlignedBox3d& box, F&& f) const;

  // Batched forms of the radius queries, for many query points at once: the same answers as one
  // query per point, but the cells around the queries are looked up once per cell of queries, not
  // once per query point (the queries of one cell share the cells their radii reach).
  //
  // f(index) for every point of this grid in `box` (as ForEachInBox) that `other` has a point
  // within radius_m of (as other.AnyWithin).
  template <typename F>
  void ForEachInBoxNear(const Eigen::AlignedBox3d& box, const PointGrid& other, double radius_m, F&& f) const;
  // For every point q of `queries`, as ForEachGroupWithin(queries' point q, ...) on this grid,
  // with found(q, g) and hit(q, g). Needs this grid made with groups.
  template <typename Found, typename Hit>
  void ForEachGroupWithinOf(const PointGrid& queries, double radius_m, Found&& found, Hit&& hit) const;

  double cell_m() const { return cell_m_; }

 private:
  static uint64_t Key(int64_t x, int64_t y, int64_t z);
  int64_t Cell(double v) const;
  // Calls f(begin, end), a range of order_, for each occupied cell the ball (q, r) reaches, until f
  // returns true; returns whether one did.
  template <typename F>
  bool ForEachCellNear(const Eigen::Vector3d& q, double r, F&& f) const;
  bool Within(const Eigen::Vector3d& q, int i, double r2) const {
    const double dx = q.x() - points_(0, i), dy = q.y() - points_(1, i), dz = q.z() - points_(2, i);
    return dx * dx + dy * dy + dz * dz <= r2;
  }

  const Eigen::Matrix3Xf& points_;
  double cell_m_;
  std::vector<int> order_;                                    // point indices grouped by cell
  std::vector<int> order_group_;                              // group of order_[k] (with groups)
  std::vector<int> run_end_;                                  // end of order_[k]'s group run in its cell
  // The cell's packed key (cell_key.h) as its hash; cells whose keys collide stay apart.
  struct CellHash {
    size_t operator()(const std::array<int64_t, 3>& c) const { return static_cast<size_t>(Key(c[0], c[1], c[2])); }
  };
  std::unordered_map<std::array<int64_t, 3>, std::pair<int, int>, CellHash> cells_;  // cell -> [begin, end) in order_
  // The same buckets in a dense array over the occupied cells' bounding box, when that box is
  // small (at most 64 cells per occupied one, 4M in all): a look-up is then an index, not a hash.
  // Queries give the same results either way.
  std::vector<std::pair<int, int>> dense_;
  std::array<int64_t, 3> lo_{}, dim_{};
  // The bucket of cell (x, y, z); null when it holds no point.
  const std::pair<int, int>* Find(int64_t x, int64_t y, int64_t z) const {
    if (!dense_.empty()) {
      x -= lo_[0];
      y -= lo_[1];
      z -= lo_[2];
      if (x < 0 || y < 0 || z < 0 || x >= dim_[0] || y >= dim_[1] || z >= dim_[2]) return nullptr;
      const auto& r = dense_[static_cast<size_t>((x * dim_[1] + y) * dim_[2] + z)];
      return r.first < r.second ? &r : nullptr;
    }
    const auto it = cells_.find({x, y, z});
    return it == cells_.end() ? nullptr : &it->second;
  }
  // Every occupied cell: its coordinates and bucket (huge box queries, whole-grid passes).
  std::vector<std::pair<std::array<int64_t, 3>, std::pair<int, int>>> occupied_;
  // Calls f(bucket) for each occupied cell that overlaps the box.
  template <typename F>
  void ForEachBucketInBox(const Eigen::AlignedBox3d& box, F&& f) const;
  // The buckets of the cells that a ball of radius r around any point of `points` with indices
  // order[begin, end) reaches: Cell() is monotonic, so the cells from Cell(min - r) to Cell(max + r)
  // of their bounding box hold every cell each point's own query would visit.
  void BucketsNear(const Eigen::Matrix3Xf& points, const std::vector<int>& order, int begin, int end, double r,
                   std::vector<std::pair<int, int>>* out) const {
    out->clear();
    Eigen::Vector3d lo = points.col(order[begin]).cast<double>(), hi = lo;
    for (int k = begin + 1; k < end; ++k) {
      const Eigen::Vector3d q = points.col(order[k]).cast<double>();
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    const int64_t x0 = Cell(lo.x() - r), x1 = Cell(hi.x() + r), y0 = Cell(lo.y() - r), y1 = Cell(hi.y() + r),
                  z0 = Cell(lo.z() - r), z1 = Cell(hi.z() + r);
    for (int64_t x = x0; x <= x1; ++x)
      for (int64_t y = y0; y <= y1; ++y)
        for (int64_t z = z0; z <= z1; ++z)
          if (const auto* range = Find(x, y, z)) out->push_back(*range);
  }
};

// Squared Euclidean distance of two float points, computed in double (shared by fast and brute
// force paths so that both make the same decision at the eps boundary).
inline double SquaredDistance(const Eigen::Matrix3Xf& a, Eigen::Index i, const Eigen::Matrix3Xf& b, Eigen::Index j) {
  const double dx = static_cast<double>(a(0, i)) - b(0, j), dy = static_cast<double>(a(1, i)) - b(1, j),
               dz = static_cast<double>(a(2, i)) - b(2, j);
  return dx * dx + dy * dy + dz * dz;
}

template <typename F>
bool PointGrid::ForEachCellNear(const Eigen::Vector3d& q, double r, F&& f) const {
  const int64_t x0 = Cell(q.x() - r), x1 = Cell(q.x() + r), y0 = Cell(q.y() - r), y1 = Cell(q.y() + r),
                z0 = Cell(q.z() - r), z1 = Cell(q.z() + r);
  for (int64_t x = x0; x <= x1; ++x)
    for (int64_t y = y0; y <= y1; ++y)
      for (int64_t z = z0; z <= z1; ++z) {
        const auto* range = Find(x, y, z);
        if (range && f(range->first, range->second)) return true;
      }
  return false;
}

template <typename F>
void PointGrid::ForEachWithin(const Eigen::Vector3d& q, double r, F&& f) const {
  const double r2 = r * r;
  ForEachCellNear(q, r, [&](int begin, int end) {
    for (int k = begin; k < end; ++k)
      if (Within(q, order_[k], r2)) f(order_[k]);
    return false;
  });
}

inline bool PointGrid::AnyWithin(const Eigen::Vector3d& q, double r) const {
  const double r2 = r * r;
  return ForEachCellNear(q, r, [&](int begin, int end) {
    for (int k = begin; k < end; ++k)
      if (Within(q, order_[k], r2)) return true;
    return false;
  });
}

template <typename Found, typename Hit>
void PointGrid::ForEachGroupWithin(const Eigen::Vector3d& q, double r, Found&& found, Hit&& hit) const {
  const double r2 = r * r;
  ForEachCellNear(q, r, [&](int begin, int end) {
    for (int k = begin; k < end; ++k) {
      const int g = order_group_[k];
      if (found(g)) {
        k = run_end_[k] - 1;  // the rest of g's points in this cell
        continue;
      }
      if (Within(q, order_[k], r2)) {
        hit(g);
        k = run_end_[k] - 1;
      }
    }
    return false;
  });
}

template <typename F>
void PointGrid::ForEachBucketInBox(const Eigen::AlignedBox3d& box, F&& f) const {
  const int64_t x0 = Cell(box.min().x()), x1 = Cell(box.max().x()), y0 = Cell(box.min().y()),
                y1 = Cell(box.max().y()), z0 = Cell(box.min().z()), z1 = Cell(box.max().z());
  const double span = double(x1 - x0 + 1) * double(y1 - y0 + 1) * double(z1 - z0 + 1);
  if (span > static_cast<double>(occupied_.size())) {
    for (const auto& [c, range] : occupied_)
      if (c[0] >= x0 && c[0] <= x1 && c[1] >= y0 && c[1] <= y1 && c[2] >= z0 && c[2] <= z1) f(range);
    return;
  }
  for (int64_t x = x0; x <= x1; ++x)
    for (int64_t y = y0; y <= y1; ++y)
      for (int64_t z = z0; z <= z1; ++z) {
        if (const auto* range = Find(x, y, z)) f(*range);
      }
}

template <typename F>
void PointGrid::ForEachInBox(const Eigen::AlignedBox3d& box, F&& f) const {
  ForEachBucketInBox(box, [&](const std::pair<int, int>& range) {
    for (int k = range.first; k < range.second; ++k) f(order_[k]);
  });
}

template <typename F>
void PointGrid::ForEachInBoxNear(const Eigen::AlignedBox3d& box, const PointGrid& other, double r, F&& f) const {
  const double r2 = r * r;
  std::vector<std::pair<int, int>> near;
  ForEachBucketInBox(box, [&](const std::pair<int, int>& range) {
    other.BucketsNear(points_, order_, range.first, range.second, r, &near);
    if (near.empty()) return;
    for (int k = range.first; k < range.second; ++k) {
      const Eigen::Vector3d q = points_.col(order_[k]).cast<double>();
      bool hit = false;
      for (const auto& [begin, end] : near) {
        for (int m = begin; m < end && !hit; ++m) hit = other.Within(q, other.order_[m], r2);
        if (hit) break;
      }
      if (hit) f(order_[k]);
    }
  });
}

template <typename Found, typename Hit>
void PointGrid::ForEachGroupWithinOf(const PointGrid& queries, double r, Found&& found, Hit&& hit) const {
  const double r2 = r * r;
  std::vector<std::pair<int, int>> near;
  for (const auto& [coords, cell] : queries.occupied_) {
    BucketsNear(queries.points_, queries.order_, cell.first, cell.second, r, &near);
    for (int qk = cell.first; qk < cell.second; ++qk) {
      const int qi = queries.order_[qk];
      const Eigen::Vector3d q = queries.points_.col(qi).cast<double>();
      for (const auto& [begin, end] : near)
        for (int k = begin; k < end; ++k) {
          const int g = order_group_[k];
          if (found(qi, g)) {
            k = run_end_[k] - 1;  // the rest of g's points in this cell
            continue;
          }
          if (Within(q, order_[k], r2)) {
            hit(qi, g);
            k = run_end_[k] - 1;
          }
        }
    }
  }
}

}  // namespace primscene::perception
