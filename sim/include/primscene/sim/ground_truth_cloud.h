// The ground-truth scene cloud of a trajectory: the union of the noise-free labelled points of all
// its views, voxelised, one surface label per voxel. Also tracks how much of it each view added,
// so the coverage of the final cloud can be reported per view.
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>
#include <limits>
#include <vector>

#include "primscene/perception/core/key_index.h"

#include "primscene/perception/core/intrinsics.h"

namespace primscene::sim {

class GroundTruthCloud {
 public:
  // Only points with min_range_m <= z <= max_range_m count: the sensor's range. Points it cannot
  // measure for other reasons (beyond its incidence limit, in the projector's shadow: about 0.4-1 %
  // of a view's pixels on the test scene) are in the cloud all the same, from the noise-free view.
  explicit GroundTruthCloud(double voxel_m = 0.01, double min_range_m = 0,
                            double max_range_m = std::numeric_limits<double>::infinity());

  // Adds the scene-surface pixels (labels >= kFirstSurfaceLabel) of one ideal view.
  void Add(const cv::Mat& ideal_depth_m, const cv::Mat& labels, const perception::Intrinsics& K,
           const Eigen::Isometry3d& T_world_camera);

  size_t size() const { return voxels_.size(); }
  // Number of voxels after each Add() call, in order.
  const std::vector<size_t>& history() const { return history_; }
  // Voxel centroids (mean of the points in each voxel) with their label, sorted by voxel key so
  // that the output is independent of hash-map order.
  pcl::PointCloud<pcl::PointXYZL> ToCloud() const;
  double voxel_m() const { return voxel_m_; }

 private:
  struct Voxel {
    double sx = 0, sy = 0, sz = 0;
    uint32_t n = 0;
    uint16_t label = 0;  // the first label seen in the voxel (views are added in order)
  };
  // The voxel of `key`, created empty when new (index_ gives voxels their indices).
  uint32_t Find(uint64_t key);
  double voxel_m_, min_range_m_, max_range_m_;
  std::vector<Voxel> voxels_;        // in order of creation
  perception::KeyIndex index_{16};   // voxel keys -> indices into voxels_
  std::vector<size_t> history_;
};

}  // namespace primscene::sim
