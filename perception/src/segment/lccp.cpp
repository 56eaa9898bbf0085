// segment.lccp: the first paper's choice. A fresh SupervoxelClustering per call (it keeps state).
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "primscene/perception/segment/segmentation.h"

namespace primscene::perception {

Segmentation SegmentLccp(const PreprocessedCloud& in, const LccpConfig& config) {
  Segmentation out;
  if (!in.cloud || in.valid.size() < 3) {
    out.ok = false;
    out.reason = "segment.lccp: fewer than 3 valid points";
    return out;
  }
  using SvPoint = pcl::PointXYZRGBA;
  pcl::PointCloud<SvPoint>::Ptr dense(new pcl::PointCloud<SvPoint>);
  dense->reserve(in.valid.size());
  for (int i : in.valid) {  // NaNs stripped: only finite points reach the octree
    const auto& p = (*in.cloud)[i];
    SvPoint q;
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    q.r = p.r;
    q.g = p.g;
    q.b = p.b;
    q.a = 255;
    dense->push_back(q);
  }
  dense->width = static_cast<std::uint32_t>(dense->size());
  dense->height = 1;
  dense->is_dense = true;

  pcl::SupervoxelClustering<SvPoint> super(static_cast<float>(config.voxel_resolution_m),
                                           static_cast<float>(config.seed_resolution_m));
  super.setUseSingleCameraTransform(false);  // world-frame cloud: no camera-at-origin transform
  super.setInputCloud(dense);
  super.setColorImportance(static_cast<float>(config.color_importance));
  super.setSpatialImportance(static_cast<float>(config.spatial_importance));
  super.setNormalImportance(static_cast<float>(config.normal_importance));
  if (config.use_input_normals && in.normals) {
    // The preprocessed normals, averaged per voxel, instead of PCL's estimate over each voxel's
    // neighbours' neighbours (the larger part of the supervoxel time).
    pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
    normals->reserve(in.valid.size());
    // PCL sums the 4-vector normal_x, normal_y, normal_z, data_n[3] per voxel and normalises it:
    // the padding must be 0 (the normal estimators leave it uninitialised).
    for (int i : in.valid) {
      const auto& src = (*in.normals)[i];
      pcl::Normal n(src.normal_x, src.normal_y, src.normal_z);
      n.data_n[3] = 0.f;
      n.curvature = std::isfinite(src.curvature) ? src.curvature : 0.f;
      normals->push_back(n);
    }
    super.setNormalCloud(normals);
  }
  std::map<std::uint32_t, pcl::Supervoxel<SvPoint>::Ptr> clusters;
  super.extract(clusters);
  if (config.use_supervoxel_refinement) super.refineSupervoxels(2, clusters);
  if (clusters.empty()) {
    out.ok = false;
    out.reason = "segment.lccp: no supervoxels";
    return out;
  }
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
  super.getSupervoxelAdjacency(adjacency);

  pcl::LCCPSegmentation<SvPoint> lccp;
  lccp.setConcavityToleranceThreshold(static_cast<float>(config.concavity_tolerance_deg));
  lccp.setSanityCheck(config.use_sanity_criterion);
  lccp.setSmoothnessCheck(config.use_smoothness_check, static_cast<float>(config.voxel_resolution_m),
                          static_cast<float>(config.seed_resolution_m),
                          static_cast<float>(config.smoothness_threshold));
  lccp.setKFactor(config.use_extended_convexity ? 1 : 0);
  lccp.setInputSupervoxels(clusters, adjacency);
  lccp.setMinSegmentSize(static_cast<unsigned>(config.min_segment_size));
  lccp.segment();

  pcl::PointCloud<pcl::PointXYZL>::Ptr labelled = super.getLabeledCloud();  // per input point
  lccp.relabelCloud(*labelled);
  std::map<std::uint32_t, std::vector<int>> by_label;
  for (size_t k = 0; k < labelled->size() && k < in.valid.size(); ++k) {
    const std::uint32_t l = (*labelled)[k].label;
    if (l == 0) continue;  // not in any supervoxel
    by_label[l].push_back(in.valid[k]);
  }
  for (auto& [label, indices] : by_label) {
    if (static_cast<int>(indices.size()) < config.min_points) continue;
    Segment seg;
    seg.indices = std::move(indices);
    out.segments.push_back(std::move(seg));
  }
  // PCL's supervoxel label values are not stable from one process to the next (the partition is):
  // order the segments by their first point, so segment ids, and the fit's per-segment seeds, are.
  std::sort(out.segments.begin(), out.segments.end(),
            [](const Segment& a, const Segment& b) { return a.indices.front() < b.indices.front(); });
  return out;
}

}  // namespace primscene::perception
