// segment.lccp: the first paper's choice. A fresh SupervoxelClustering per call (it keeps state).
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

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
    for (int i : in.valid) normals->push_back((*in.normals)[i]);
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
  return out;
}

}  // namespace primscene::perception
