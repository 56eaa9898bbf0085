#include "primscene/perception/fit/extraction.h"

#include <chrono>
#include <cmath>

#include "primscene/perception/fusion/fusion.h"

namespace primscene::perception {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// fit.coplanar (see CoplanarConfig): merges groups of plane primitives, renumbers the primitives
// 0..n-1 in order and maps `pre_primitive` (per preprocessed point) to the new ids.
void MergeCoplanar(const CoplanarConfig& config, std::vector<Primitive>* primitives, std::vector<int>* pre_primitive) {
  const size_t n = primitives->size();
  std::vector<int> parent(n);
  for (size_t i = 0; i < n; ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  const double min_cos = std::cos(config.max_angle_deg * M_PI / 180.0);
  auto on_plane = [&](const Primitive& plane, const Primitive& other) {
    const Eigen::Vector3d nrm = plane.PlaneNormal().normalized();
    return std::abs(nrm.dot(other.visual_centroid) + plane.coefficients(3) / plane.PlaneNormal().norm()) <=
           config.max_offset_m;
  };
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      const Primitive& a = (*primitives)[i];
      const Primitive& b = (*primitives)[j];
      if (a.type != PrimitiveType::kPlane || b.type != PrimitiveType::kPlane) continue;
      if (std::abs(a.PlaneNormal().normalized().dot(b.PlaneNormal().normalized())) < min_cos) continue;
      if (!on_plane(a, b) || !on_plane(b, a)) continue;
      parent[find(static_cast<int>(j))] = find(static_cast<int>(i));
    }
  std::vector<int> new_id(n, -1);
  std::vector<Primitive> out;
  for (size_t i = 0; i < n; ++i) {
    const int root = find(static_cast<int>(i));
    if (new_id[root] < 0) {
      new_id[root] = static_cast<int>(out.size());
      out.push_back((*primitives)[root]);
      out.back().id = new_id[root];
    }
    new_id[i] = new_id[root];
    if (root == static_cast<int>(i)) continue;
    Primitive& into = out[new_id[root]];
    const Primitive& from = (*primitives)[i];
    Eigen::Matrix3Xf both(3, into.inliers_world.cols() + from.inliers_world.cols());
    both << into.inliers_world, from.inliers_world;
    into.inliers_world = std::move(both);
  }
  // Least-squares plane of each merged union (the fusion's refit: PCA, the root's side kept).
  std::vector<int> members(out.size(), 0);
  for (size_t i = 0; i < n; ++i) ++members[new_id[i]];
  for (size_t k = 0; k < out.size(); ++k)
    if (members[k] > 1) RefitModel(&out[k]);
  for (int& j : *pre_primitive)
    if (j >= 0) j = new_id[j];
  primitives->swap(out);
}

}  // namespace

const char* ToString(ExtractionStatus s) {
  switch (s) {
    case ExtractionStatus::kOk: return "ok";
    case ExtractionStatus::kEmptyCloud: return "empty_cloud";
    case ExtractionStatus::kAllInvalid: return "all_invalid";
    case ExtractionStatus::kTooFewPoints: return "too_few_points";
    case ExtractionStatus::kSegmentationFailed: return "segmentation_failed";
    case ExtractionStatus::kNoPrimitives: return "no_primitives";
  }
  return "unknown";
}

ExtractionResult Extract(const LabelledCloud& cloud_world, const Eigen::Isometry3d& T_world_sensor,
                         const std::vector<ArmBox>& arm_boxes, const ExtractionConfig& config, double stamp_s) {
  ExtractionResult r;
  r.point_segment.assign(cloud_world.size(), -1);
  r.point_primitive.assign(cloud_world.size(), -1);
  if (cloud_world.empty()) {
    r.status = ExtractionStatus::kEmptyCloud;
    r.reason = "the input cloud has no points";
    return r;
  }
  size_t finite = 0;
  for (const auto& p : cloud_world) finite += std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  if (finite == 0) {
    r.status = ExtractionStatus::kAllInvalid;
    r.reason = "every input point is NaN or infinite";
    return r;
  }

  auto t0 = std::chrono::steady_clock::now();
  const PreprocessedCloud pre = Preprocess(cloud_world, T_world_sensor, arm_boxes, config.preprocess);
  r.preprocess_ms = MsSince(t0);
  r.valid_points = static_cast<int>(pre.valid.size());
  const int min_points = std::max(3, config.fit.min_inliers);
  if (r.valid_points < min_points) {
    r.status = ExtractionStatus::kTooFewPoints;
    r.reason = std::to_string(r.valid_points) + " valid points after preprocessing (fit.ransac.min_inliers = " +
               std::to_string(config.fit.min_inliers) + ")";
    return r;
  }

  t0 = std::chrono::steady_clock::now();
  Segmentation seg;
  const std::string& s = config.segmenter;
  if (s == "segment.organized") seg = SegmentOrganized(pre, config.organized);
  else if (s == "segment.lccp") seg = SegmentLccp(pre, config.lccp);
  else if (s == "segment.region_growing") seg = SegmentRegionGrowing(pre, config.region_growing);
  else if (s == "segment.euclidean") seg = SegmentEuclidean(pre, config.euclidean, config.seed);
  else if (s == "segment.supports") seg = SegmentSupports(pre, config.supports, config.seed);
  else {
    seg.ok = false;
    seg.reason = "unknown segmenter '" + s + "'";
  }
  r.segment_ms = MsSince(t0);
  if (!seg.ok) {
    r.status = ExtractionStatus::kSegmentationFailed;
    r.reason = seg.reason;
    return r;
  }
  r.segment_count = static_cast<int>(seg.segments.size());

  t0 = std::chrono::steady_clock::now();
  std::vector<int> pre_segment(pre.cloud->size(), -1), pre_primitive(pre.cloud->size(), -1);
  {
    PrimitiveFitter fitter(pre, T_world_sensor.translation(), config.fit);
    // A point keeps the segmenter's segment; a residual part only labels the points no segment had.
    auto fit_segment = [&](const Segment& segment, int k, bool curved) {
      for (int i : segment.indices)
        if (pre_segment[i] < 0) pre_segment[i] = k;
      for (auto& fr : fitter.Fit(segment, k, config.seed, curved)) {
        fr.primitive.id = static_cast<int>(r.primitives.size());
        fr.primitive.stamp_s = fr.primitive.first_seen_s = fr.primitive.last_seen_s = stamp_s;
        fr.primitive.observation_count = 1;
        for (int i : fr.indices) pre_primitive[i] = fr.primitive.id;
        r.primitives.push_back(std::move(fr.primitive));
      }
    };
    for (size_t k = 0; k < seg.segments.size(); ++k) fit_segment(seg.segments[k], static_cast<int>(k), true);
    if (config.residual.enabled) {
      std::vector<int> rest;
      for (int i : pre.valid)
        if (pre_primitive[i] < 0) rest.push_back(i);
      const auto parts = ConnectedParts(pre, rest, config.residual.distance_threshold_m, config.residual.depth_dependent,
                                        std::max(config.residual.min_points, min_points));
      for (const auto& part : parts) {
        Segment segment;
        segment.indices = part;
        fit_segment(segment, r.segment_count + r.residual_segments++, config.residual.curved_models);
      }
      r.segment_count += r.residual_segments;
    }
    if (config.coplanar.enabled) MergeCoplanar(config.coplanar, &r.primitives, &pre_primitive);
  }
  for (size_t i = 0; i < pre.from_input.size(); ++i) {
    const int j = pre.from_input[i];
    if (j < 0) continue;
    r.point_segment[i] = pre_segment[j];
    r.point_primitive[i] = pre_primitive[j];
  }
  r.fit_ms = MsSince(t0);
  if (r.primitives.empty()) {
    r.status = ExtractionStatus::kNoPrimitives;
    r.reason = std::to_string(r.segment_count) + " segments, none gave an acceptable primitive";
  }
  return r;
}

}  // namespace primscene::perception
