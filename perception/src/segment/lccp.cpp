// segment.lccp: the first paper's choice: supervoxels (supervoxels.h), then PCL's LCCP.
#include <pcl/segmentation/lccp_segmentation.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "primscene/perception/segment/segmentation.h"
#include "primscene/perception/segment/supervoxels.h"

namespace primscene::perception {

Segmentation SegmentLccp(const PreprocessedCloud& in, const LccpConfig& config) {
  Segmentation out;
  if (!in.cloud || in.valid.size() < 3) {
    out.ok = false;
    out.reason = "segment.lccp: fewer than 3 valid points";
    return out;
  }
  const SupervoxelInput input =
      SupervoxelInputOf(in, config.use_input_normals, config.clustering_normals == "fine" && config.supervoxels == "own");
  const SupervoxelParams params = SupervoxelParamsOf(config);
  Supervoxels sv = config.supervoxels == "pcl"
                       ? ExtractSupervoxelsPcl(input.cloud, input.normals, params)
                       : ExtractSupervoxels(*input.cloud, input.normals.get(), params, input.cluster_normals.get());
  if (!sv.ok) {
    out.ok = false;
    out.reason = "segment.lccp: " + sv.reason;
    return out;
  }
  if (sv.clusters.empty()) {
    out.ok = false;
    out.reason = "segment.lccp: no supervoxels";
    return out;
  }

  pcl::LCCPSegmentation<Supervoxels::Point> lccp;
  lccp.setConcavityToleranceThreshold(static_cast<float>(config.concavity_tolerance_deg));
  lccp.setSanityCheck(config.use_sanity_criterion);
  lccp.setSmoothnessCheck(config.use_smoothness_check, static_cast<float>(config.voxel_resolution_m),
                          static_cast<float>(config.seed_resolution_m),
                          static_cast<float>(config.smoothness_threshold));
  lccp.setKFactor(config.use_extended_convexity ? 1 : 0);
  lccp.setInputSupervoxels(sv.clusters, sv.adjacency);
  lccp.setMinSegmentSize(static_cast<unsigned>(config.min_segment_size));
  lccp.segment();

  // Each point's segment: its supervoxel's (what LCCP's relabelCloud gives a labelled cloud).
  std::map<std::uint32_t, std::uint32_t> segment_of;
  lccp.getSupervoxelToSegmentMap(segment_of);
  std::map<std::uint32_t, std::vector<int>> by_label;
  for (size_t k = 0; k < sv.point_label.size() && k < in.valid.size(); ++k) {
    const auto it = segment_of.find(sv.point_label[k]);
    if (it == segment_of.end() || it->second == 0) continue;  // not in any supervoxel
    by_label[it->second].push_back(in.valid[k]);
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
