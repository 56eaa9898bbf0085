#include "primscene/sim/ground_truth_cloud.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "primscene/perception/core/cell_key.h"
#include "primscene/sim/surfaces.h"

namespace primscene::sim {
GroundTruthCloud::GroundTruthCloud(double voxel_m, double min_range_m, double max_range_m)
    : voxel_m_(voxel_m), min_range_m_(min_range_m), max_range_m_(max_range_m) {}

uint32_t GroundTruthCloud::Find(uint64_t key) {
  bool inserted = false;
  const uint32_t i = index_.FindOrInsert(key, &inserted);
  if (inserted) voxels_.emplace_back();
  return i;
}

void GroundTruthCloud::Add(const cv::Mat& depth, const cv::Mat& labels, const perception::Intrinsics& K,
                           const Eigen::Isometry3d& T) {
  const double inv = 1.0 / voxel_m_;
  // Neighbouring pixels mostly fall into the same voxel: keep the last one and, per column, the
  // one of the row above (indices, which stay valid as the voxels grow), which saves most of the
  // look-ups.
  constexpr uint32_t kNone = 0xFFFFFFFFu;
  uint64_t last_key = 0;
  uint32_t last = kNone;
  std::vector<std::pair<uint64_t, uint32_t>> above(static_cast<size_t>(depth.cols), {0, kNone});
  for (int v = 0; v < depth.rows; ++v) {
    const float* z_row = depth.ptr<float>(v);
    const uint16_t* l_row = labels.ptr<uint16_t>(v);
    for (int u = 0; u < depth.cols; ++u) {
      if (l_row[u] < kFirstSurfaceLabel || !(z_row[u] >= min_range_m_ && z_row[u] <= max_range_m_)) continue;
      const Eigen::Vector3d p = T * K.Backproject(u, v, z_row[u]);
      const uint64_t key = perception::PackCellKey(static_cast<int64_t>(std::floor(p.x() * inv)), static_cast<int64_t>(std::floor(p.y() * inv)),
                               static_cast<int64_t>(std::floor(p.z() * inv)));
      if (last == kNone || key != last_key) {
        const auto& up = above[static_cast<size_t>(u)];
        last = up.second != kNone && up.first == key ? up.second : Find(key);
        last_key = key;
      }
      above[static_cast<size_t>(u)] = {key, last};
      Voxel& vox = voxels_[last];
      if (vox.n == 0) vox.label = l_row[u];
      vox.sx += p.x();
      vox.sy += p.y();
      vox.sz += p.z();
      ++vox.n;
    }
  }
  history_.push_back(voxels_.size());
}

pcl::PointCloud<pcl::PointXYZL> GroundTruthCloud::ToCloud() const {
  std::vector<std::pair<uint64_t, const Voxel*>> sorted;
  sorted.reserve(voxels_.size());
  for (size_t i = 0; i < voxels_.size(); ++i) sorted.emplace_back(index_.keys()[i], &voxels_[i]);
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  pcl::PointCloud<pcl::PointXYZL> cloud;
  cloud.reserve(sorted.size());
  for (const auto& kv : sorted) {
    pcl::PointXYZL p;
    p.x = static_cast<float>(kv.second->sx / kv.second->n);
    p.y = static_cast<float>(kv.second->sy / kv.second->n);
    p.z = static_cast<float>(kv.second->sz / kv.second->n);
    p.label = kv.second->label;
    cloud.push_back(p);
  }
  return cloud;
}

}  // namespace primscene::sim
