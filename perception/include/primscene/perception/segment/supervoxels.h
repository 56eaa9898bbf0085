// Supervoxels (VCCS, Papon et al. 2013) for segment.lccp, in two implementations with one output:
// PCL 1.13's SupervoxelClustering itself, and the same algorithm over flat arrays
// (ExtractSupervoxels). Given one set of normals the flat one reproduces PCL's result exactly,
// float for float (the same octree keys and leaf order, seeds, expansion order and arithmetic);
// its cluster normals (segment.lccp's default, see ExtractSupervoxels) are its one departure. It
// avoids PCL's octree, its per-leaf neighbour lists and its std::set per supervoxel, which take
// most of the LCCP path's time. It covers what segment.lccp uses, refinement passes included; not
// PCL's single-camera transform. The bit-identity rests on this build's float arithmetic being that of PCL's library
// (both SSE2 without fused multiply-adds): supervoxels_test, RenderedFrames.OwnSupervoxelsArePcls
// and `primscene bench supervoxels` (every kitchen frame) check it.
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "primscene/perception/preprocess/preprocess.h"
#include "primscene/perception/segment/segmentation.h"

namespace primscene::perception {

struct SupervoxelParams {
  float voxel_resolution = 0.0125f;  // [m], > 0
  float seed_resolution = 0.05f;     // [m], > voxel_resolution
  float color_importance = 0.f;
  float spatial_importance = 1.f;
  float normal_importance = 4.f;
  bool refine = false;  // PCL's refineSupervoxels(2): normals from each supervoxel, reseeded, grown again
};

// segment.lccp's supervoxel values, as PCL takes them (float).
SupervoxelParams SupervoxelParamsOf(const LccpConfig& config);

struct Supervoxels {
  using Point = pcl::PointXYZRGBA;
  bool ok = true;
  std::string reason;  // why ok is false
  // Label -> supervoxel; only centroid_ and normal_ are filled (all that LCCP reads): voxels_ and
  // normals_ stay empty.
  std::map<std::uint32_t, pcl::Supervoxel<Point>::Ptr> clusters;
  std::multimap<std::uint32_t, std::uint32_t> adjacency;  // label -> neighbouring label, both ways
  std::vector<std::uint32_t> point_label;                 // per input point; 0: in no supervoxel
};

// segment.lccp's input: the valid points of `in` (NaNs stripped) with their colours and, when
// `with_normals` and `in` has them, their preprocessed normals (null otherwise). With
// `fine_cluster_normals` as well, `cluster_normals` holds each point's fine normal
// (PreprocessedCloud::fine_normals, unit, turned to its normal's side; its normal where it has
// none), null when `in` has no fine normals.
struct SupervoxelInput {
  pcl::PointCloud<Supervoxels::Point>::Ptr cloud;
  pcl::PointCloud<pcl::Normal>::Ptr normals;
  pcl::PointCloud<pcl::Normal>::Ptr cluster_normals;
};
SupervoxelInput SupervoxelInputOf(const PreprocessedCloud& in, bool with_normals, bool fine_cluster_normals = false);

// `normals`: one per point, averaged per voxel (PCL's setNormalCloud); null: PCL's own estimate
// (a plane through each voxel's neighbours and theirs). Points must be finite (others get label 0).
// `cluster_normals` (with `normals`; null: none): the voxels grow into supervoxels by these
// instead, and each supervoxel's normal is then the mean of its voxels' `normals` (without
// refinement, whose normals are the supervoxels' own): segment.lccp's clustering_normals = fine.
// Without them the result is PCL's.
Supervoxels ExtractSupervoxels(const pcl::PointCloud<Supervoxels::Point>& cloud,
                               const pcl::PointCloud<pcl::Normal>* normals, const SupervoxelParams& params,
                               const pcl::PointCloud<pcl::Normal>* cluster_normals = nullptr);
// The same through pcl::SupervoxelClustering (the reference).
Supervoxels ExtractSupervoxelsPcl(const pcl::PointCloud<Supervoxels::Point>::ConstPtr& cloud,
                                  const pcl::PointCloud<pcl::Normal>::ConstPtr& normals, const SupervoxelParams& params);

// "" when `a` and `b` are the same to the bit (labels, centroids, normals, NaN equal to NaN,
// adjacency, every point's label); otherwise the first difference, in words.
std::string SupervoxelDifference(const Supervoxels& a, const Supervoxels& b);

}  // namespace primscene::perception
