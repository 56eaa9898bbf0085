// segment.organized: the CAPE/PEAC-style fast path. No kd-tree: planes by the algorithm of PCL's
// OrganizedMultiPlaneSegmentation on the precomputed normals (PlaneRegionsOwn, or PCL's class
// itself with plane_regions = pcl), the rest by connected parts of the
// non-plane pixels (ConnectedParts, a pixel flood fill with a depth-dependent distance). Planes do
// not grow across preprocess.colour_edges: a marked pixel joins no plane region by itself, and the
// refinement (PCL's, with the rule of GatedRefinementComparator) then gives it to a plane on either
// side whose model it fits, without growing the plane any further from there.
#include <pcl/segmentation/organized_multi_plane_segmentation.h>
#include <pcl/segmentation/plane_coefficient_comparator.h>
#include <pcl/segmentation/plane_refinement_comparator.h>

#include <pcl/common/centroid.h>
#include <pcl/common/eigen.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "primscene/perception/core/select.h"
#include "primscene/perception/segment/plane_joins.h"
#include "primscene/perception/segment/segmentation.h"
#include "primscene/perception/segment/sensor_frame.h"

namespace primscene::perception {
namespace {

// PCL's plane-region rule (normal angle and plane offset between neighbouring pixels), except that
// no pixel on a colour edge connects to anything.
class EdgeCutPlaneComparator : public pcl::PlaneCoefficientComparator<pcl::PointXYZ, pcl::Normal> {
 public:
  explicit EdgeCutPlaneComparator(const std::vector<uint8_t>* edge) : edge_(edge) {}
  bool compare(int idx1, int idx2) const override {
    if ((*edge_)[static_cast<size_t>(idx1)] || (*edge_)[static_cast<size_t>(idx2)]) return false;
    return pcl::PlaneCoefficientComparator<pcl::PointXYZ, pcl::Normal>::compare(idx1, idx2);
  }

 private:
  const std::vector<uint8_t>* edge_;
};

// Our refinement rule (PCL's: a pixel next to a plane joins it when it lies within a distance of
// the plane's model) with a depth-dependent distance, a normal check, and no growth out of a
// colour-edge pixel. PCL's own rule takes everything within a fixed 2 cm of the plane, wherever it
// is reached from: a plane grew through the edge line between two drawer fronts into the next front
// (too small to be a plane region of its own), and along the line into every front of the run.
// Read by GatedRefinementComparator and PlaneRegionsOwn alike.
struct RefinementRule {
  RefinementRule(const OrganizedConfig& config, const std::vector<uint8_t>* edge)
      : distance_m(static_cast<float>(config.refine_distance_m)),
        per_m2(static_cast<float>(config.refine_distance_per_m2)),
        min_cos(static_cast<float>(std::cos(config.refine_max_normal_deg * M_PI / 180.0))),
        check_normal(config.refine_max_normal_deg < 90),
        stop(config.refine_stops_at_colour_edges ? edge : nullptr) {}
  // A plane takes the first pixel of an edge band from either side and grows no further. The
  // middle of a band 3 px wide is left to the rest's parts, which often is a face of its own: the
  // band along a drawer front's top edge covers the 2 cm top face (kitchen run: letting a plane
  // take the whole band instead gave OverlappingIndex 0.692, not 0.730).
  bool GrowsFrom(size_t from) const { return !(stop && (*stop)[from]); }
  // Whether point x with normal n joins the plane with PCL's model m (n_s, d).
  template <typename Model>
  bool Takes(const Model& m, const Eigen::Vector3f& x, const Eigen::Vector3f& n) const {
    const float distance = std::abs(m[0] * x.x() + m[1] * x.y() + m[2] * x.z() + m[3]);
    if (!(distance < distance_m + per_m2 * x.z() * x.z())) return false;
    if (!check_normal) return true;
    return std::abs(m[0] * n.x() + m[1] * n.y() + m[2] * n.z()) >= min_cos;
  }
  float distance_m, per_m2, min_cos;
  bool check_normal;
  const std::vector<uint8_t>* stop;
};

// PCL's refinement with RefinementRule.
class GatedRefinementComparator : public pcl::PlaneRefinementComparator<pcl::PointXYZ, pcl::Normal, pcl::Label> {
 public:
  GatedRefinementComparator(const OrganizedConfig& config, const std::vector<uint8_t>* edge) : rule_(config, edge) {}
  bool compare(int idx1, int idx2) const override {
    const int current = static_cast<int>((*labels_)[idx1].label), next = static_cast<int>((*labels_)[idx2].label);
    // PCL hands the labels to grow over as a std::vector<bool>, set once per refine() before its
    // passes; bytes are read without the bit arithmetic (5 % of the segment stage's instructions).
    if (refine_labels_.get() != grows_from_) {
      grows_.assign(refine_labels_->begin(), refine_labels_->end());
      grows_from_ = refine_labels_.get();
    }
    if (!(grows_[static_cast<size_t>(current)] && !grows_[static_cast<size_t>(next)])) return false;
    if (!rule_.GrowsFrom(static_cast<size_t>(idx1))) return false;
    // PCL's right-to-left pass also asks about (row r, column 0) and (row r - 1, last column), two
    // pixels at opposite sides of the image: no neighbours.
    const int w = static_cast<int>(input_->width);
    if (std::abs(idx1 % w - idx2 % w) > 1) return false;
    return rule_.Takes((*models_)[(*label_to_model_)[current]].values, (*input_)[idx2].getVector3fMap(),
                       (*normals_)[idx2].getNormalVector3fMap());
  }

 private:
  RefinementRule rule_;
  mutable const std::vector<bool>* grows_from_ = nullptr;  // the refine_labels_ that grows_ copies
  mutable std::vector<uint8_t> grows_;
};

// The plane regions in the sensor frame: each plane's PCL model (n_s, d) and its pixels.
struct PlaneRegions {
  std::vector<Eigen::Vector4f> models;
  std::vector<std::vector<int>> inliers;
};

// segment.organized.plane_regions = pcl: PCL's OrganizedMultiPlaneSegmentation (segment, then
// refine) with the two comparators above. The reference for PlaneRegionsOwn.
PlaneRegions PlaneRegionsPcl(const pcl::PointCloud<pcl::PointXYZ>::Ptr& xyz,
                             const pcl::PointCloud<pcl::Normal>::Ptr& normals, const std::vector<uint8_t>* edges,
                             const OrganizedConfig& config) {
  pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> mps;
  mps.setMinInliers(static_cast<unsigned>(config.min_plane_points));
  mps.setAngularThreshold(static_cast<float>(config.angular_threshold_deg * M_PI / 180.0));
  mps.setDistanceThreshold(static_cast<float>(config.distance_threshold_m));
  mps.setMaximumCurvature(config.maximum_curvature);
  mps.setInputNormals(normals);
  mps.setInputCloud(xyz);
  if (edges) mps.setComparator(std::make_shared<EdgeCutPlaneComparator>(edges));
  std::vector<pcl::ModelCoefficients> coefficients;
  std::vector<pcl::PointIndices> inliers, label_indices;
  std::vector<Eigen::Vector4f, Eigen::aligned_allocator<Eigen::Vector4f>> centroids;
  std::vector<Eigen::Matrix3f, Eigen::aligned_allocator<Eigen::Matrix3f>> covariances;
  pcl::PointCloud<pcl::Label>::Ptr labels(new pcl::PointCloud<pcl::Label>);
  mps.segment(coefficients, inliers, centroids, covariances, *labels, label_indices);
  // Grow each plane to adjacent pixels that fit its model although their normals disagree
  // (noisy normals at range, depth-edge bands): PCL's plane refinement, our rule.
  if (config.refine_planes && !inliers.empty()) {
    auto refinement = std::make_shared<GatedRefinementComparator>(config, edges);
    refinement->setInputNormals(normals);
    mps.setRefinementComparator(refinement);
    mps.refine(coefficients, inliers, labels, label_indices);
  }
  PlaneRegions out;
  for (size_t k = 0; k < inliers.size(); ++k) {
    const auto& v = coefficients[k].values;
    out.models.emplace_back(v[0], v[1], v[2], v[3]);
    out.inliers.emplace_back(inliers[k].indices.begin(), inliers[k].indices.end());
  }
  return out;
}

// segment.organized.plane_regions = own (default): the same regions, computed the same way over
// plain arrays with both comparators inline. PCL calls a virtual comparator per pixel pair and
// pass; this stage was then a quarter of the fast path's instructions. Every float operation,
// every scan order and PCL's quirks are kept, so the result is PCL's to the bit
// (OrganizedPlanes.OwnRegionsArePcls checks it on rendered frames):
//  - connected components: 4-neighbour runs in raster order joined by union-find (PCL's
//    OrganizedConnectedComponentSegmentation), one extra, empty region at the end;
//  - a region is a plane when it has more than min_plane_points pixels and the curvature of its
//    covariance is below maximum_curvature; its normal is turned against a viewpoint that PCL
//    never resets between regions (the negated sum of the centroids so far);
//  - refinement: a pass left to right and down, one right to left and up, labels changed in
//    place as they go; a pass skips the vertical test of a pixel whose horizontal neighbour is
//    invalid, and the second pass's first column pairs with the previous row's last pixel.
// Kept out of line (GCC inlined it into its one caller once that shrank) so that
// scripts/profile_extract.sh can still count it as a stage.
__attribute__((noinline)) PlaneRegions PlaneRegionsOwn(const pcl::PointCloud<pcl::PointXYZ>& xyz,
                                                       const pcl::PointCloud<pcl::Normal>& normals,
                                                       const std::vector<uint8_t>* edges, const OrganizedConfig& config) {
  const int w = static_cast<int>(xyz.width), h = static_cast<int>(xyz.height);
  const size_t n = xyz.size();
  std::vector<float> plane_d(n);
  for (size_t i = 0; i < n; ++i) plane_d[i] = xyz[i].getVector3fMap().dot(normals[i].getNormalVector3fMap());
  const float distance_threshold = static_cast<float>(config.distance_threshold_m);
  const float cos_threshold = std::cos(static_cast<float>(config.angular_threshold_deg * M_PI / 180.0));
  // PlaneCoefficientComparator (depth-dependent), no pixel on a colour edge joining anything.
  // Plain pointers: through the vectors, the loops below reloaded each one's data from memory at
  // every pixel (the label and run stores might have changed them, for all the compiler knew).
  const uint8_t* const edge = edges ? edges->data() : nullptr;
  const float* const pd = plane_d.data();
  const pcl::PointXYZ* const pt = xyz.points.data();
  const pcl::Normal* const nr = normals.points.data();
  const PlaneJoinRule join_rule{distance_threshold, cos_threshold};
  // Each row's join flags with the left and the upper neighbour (RowPlaneJoins, four pixels at a
  // time), taken before the row is labelled: tested pixel by pixel inside the labelling, each
  // short-circuited test was a branch to mispredict at a region's border and in noise.
  std::vector<uint8_t> join_left(static_cast<size_t>(w)), join_up(static_cast<size_t>(w));

  constexpr unsigned kInvalid = std::numeric_limits<unsigned>::max();
  std::vector<unsigned> label(n, kInvalid), run_root;
  auto root_of = [&](unsigned r) {
    while (run_root[r] != r) r = run_root[r];
    return r;
  };
  unsigned* const lab = label.data();
  auto new_run = [&](size_t i) {
    lab[i] = static_cast<unsigned>(run_root.size());
    run_root.push_back(lab[i]);
  };
  for (int v = 0; v < h; ++v) {
    RowPlaneJoins(pt, nr, pd, edge, w, v, join_rule, join_left.data(), join_up.data());
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!std::isfinite(pt[i].x)) continue;
      // The left neighbour's run if it joins, else the upper one's; where both join with runs
      // apart, their regions merge (union by the lower root). A neighbour that joins has a run.
      // Selected without branches but for the merge and a new run. On the first row nothing
      // joins up, in the first column nothing joins left.
      const size_t up = i - static_cast<size_t>(w);
      const unsigned left = join_left[static_cast<size_t>(u)] ? lab[i - 1] : kInvalid;
      const unsigned above = join_up[static_cast<size_t>(u)] ? lab[up] : kInvalid;
      if (left != kInvalid && above != kInvalid && left != above) {
        const unsigned a = root_of(left), b = root_of(above);
        if (a < b) run_root[b] = a;
        else run_root[a] = b;
      }
      lab[i] = left != kInvalid ? left : above;
      if (lab[i] == kInvalid) new_run(i);
    }
  }
  // Runs to regions, numbered in the order of their first pixel.
  std::vector<unsigned> region_of_run(run_root.size());
  unsigned regions = 0;
  for (unsigned r = 0; r < run_root.size(); ++r)
    region_of_run[r] = run_root[r] == r ? regions++ : region_of_run[root_of(r)];
  // Most regions are a few pixels; only those large enough to be planes get their pixel lists.
  const size_t region_count = regions + 1;
  std::vector<unsigned> region_size(region_count, 0);
  for (size_t i = 0; i < n; ++i) {
    if (label[i] == kInvalid) continue;
    label[i] = region_of_run[label[i]];
    ++region_size[label[i]];
  }
  auto large = [&](size_t r) {
    return static_cast<unsigned>(region_size[r]) > static_cast<unsigned>(config.min_plane_points);
  };
  std::vector<std::vector<int>> region_pixels(region_count);
  for (size_t r = 0; r < region_count; ++r)
    if (large(r)) region_pixels[r].reserve(region_size[r]);
  for (size_t i = 0; i < n; ++i)
    if (label[i] != kInvalid && large(label[i])) region_pixels[label[i]].push_back(static_cast<int>(i));

  PlaneRegions out;
  std::vector<int> model_of_region(region_count, 0);
  std::vector<uint8_t> grows(region_count, 0);
  Eigen::Vector4f viewpoint = Eigen::Vector4f::Zero();
  for (size_t r = 0; r < region_count; ++r) {
    if (!large(r)) continue;
    const auto& pixels = region_pixels[r];
    Eigen::Matrix3f cov;
    Eigen::Vector4f centroid;
    pcl::computeMeanAndCovarianceMatrix(xyz, pixels, cov, centroid);
    float eigen_value;
    Eigen::Vector3f eigen_vector;
    pcl::eigen33(cov, eigen_value, eigen_vector);
    Eigen::Vector4f plane(eigen_vector[0], eigen_vector[1], eigen_vector[2], 0.f);
    plane[3] = -1 * plane.dot(centroid);
    viewpoint -= centroid;
    if (viewpoint.dot(plane) < 0) {
      plane *= -1;
      plane[3] = 0;
      plane[3] = -1 * plane.dot(centroid);
    }
    const float trace = cov.coeff(0) + cov.coeff(4) + cov.coeff(8);
    const float curvature = trace != 0 ? std::abs(eigen_value / trace) : 0.f;
    if (!(curvature < config.maximum_curvature)) continue;
    model_of_region[r] = static_cast<int>(out.models.size());
    grows[r] = 1;
    out.models.push_back(plane);
    out.inliers.push_back(pixels);
  }
  if (!config.refine_planes || out.inliers.empty()) return out;

  // GatedRefinementComparator's test; a and b valid pixels.
  const RefinementRule rule(config, edges);
  auto takes = [&](size_t a, size_t b) {
    const unsigned from = label[a], to = label[b];
    if (!(grows[from] && !grows[to])) return false;
    if (!rule.GrowsFrom(a)) return false;
    return rule.Takes(out.models[static_cast<size_t>(model_of_region[from])], xyz[b].getVector3fMap(),
                      normals[b].getNormalVector3fMap());
  };
  auto give = [&](size_t a, size_t b) {
    label[b] = label[a];
    out.inliers[static_cast<size_t>(model_of_region[label[a]])].push_back(static_cast<int>(b));
  };
  for (int v = 0; v + 1 < h; ++v)
    for (int u = 0; u + 1 < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (label[i] == kInvalid || label[i + 1] == kInvalid) continue;
      if (takes(i, i + 1)) give(i, i + 1);
      const size_t below = i + static_cast<size_t>(w);
      if (label[below] == kInvalid) continue;
      if (takes(i, below)) give(i, below);
    }
  for (int v = h - 1; v >= 1; --v)
    for (int u = w - 1; u >= 0; --u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (label[i] == kInvalid || label[i - 1] == kInvalid) continue;
      // At u = 0 the pixel before is the last of the row above, no neighbour: PCL's pass asks
      // about that pair too (and its comparator refuses it), and skips the rest of the pixel's
      // tests when that pixel has no label, as here.
      if (u > 0 && takes(i, i - 1)) give(i, i - 1);
      const size_t above = i - static_cast<size_t>(w);
      if (label[above] == kInvalid) continue;
      if (takes(i, above)) give(i, above);
    }
  return out;
}

}  // namespace

Segmentation SegmentOrganized(const PreprocessedCloud& in, const OrganizedConfig& config) {
  Segmentation out;
  if (!in.organized || !in.cloud || in.cloud->height < 2) {
    out.ok = false;
    out.reason = "segment.organized: the cloud is not organized (voxel grid on, or an unorganized input)";
    return out;
  }
  if (!in.normals) {
    out.ok = false;
    out.reason = "segment.organized: needs normals (preprocess.normals.enabled)";
    return out;
  }
  if (in.valid.size() < 3) {
    out.ok = false;
    out.reason = "segment.organized: fewer than 3 valid points";
    return out;
  }
  // OrganizedMultiPlaneSegmentation scales its distance threshold by z^2 of the point, taking z as
  // the depth: run it in the sensor frame (in the world frame a floor at z = 0 gets a zero threshold
  // and falls apart into fragments), and bring the planes back to the world afterwards.
  const Eigen::Isometry3f T_sw = in.T_world_sensor.inverse().cast<float>();
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  ToSensorFrame(*in.cloud, *in.normals, T_sw, xyz.get(), normals.get());

  const std::vector<uint8_t>* edges = in.colour_edge.size() == xyz->size() ? &in.colour_edge : nullptr;
  const PlaneRegions planes = config.plane_regions == "pcl" ? PlaneRegionsPcl(xyz, normals, edges, config)
                                                            : PlaneRegionsOwn(*xyz, *normals, edges, config);
  const auto& coefficients = planes.models;
  const auto& inliers = planes.inliers;

  std::vector<char> on_plane(xyz->size(), 0);  // pixels of a plane stay out of the rest's parts
  for (size_t k = 0; k < inliers.size(); ++k) {
    Segment seg;
    seg.indices = inliers[k];
    seg.hint = PrimitiveType::kPlane;
    const Eigen::Vector4f& v = coefficients[k];
    Eigen::Vector4d plane_s(v[0], v[1], v[2], v[3]);
    plane_s /= plane_s.head<3>().norm();
    // n_s.x_s + d = 0 with x_s = T_sw x_w: n_w = R_ws n_s, d_w = d + n_s.t_sw.
    Eigen::Vector4d plane;
    plane.head<3>() = in.T_world_sensor.linear() * plane_s.head<3>();
    plane[3] = plane_s[3] + plane_s.head<3>().dot(T_sw.translation().cast<double>());
    seg.plane = plane;
    for (int i : seg.indices) on_plane[i] = 1;
    out.segments.push_back(std::move(seg));
  }

  // The rest: connected parts of the valid non-plane pixels (the residual pass uses the same rule).
  const char* const planar = on_plane.data();
  const std::vector<int> rest = Selected(in.valid, [planar](int i) { return planar[i] == 0; });
  for (auto& part : ConnectedParts(in, rest, config.cluster_distance_threshold_m, config.cluster_depth_dependent,
                                   config.min_cluster_points, config.cluster_min_distance_m)) {
    Segment seg;
    seg.indices = std::move(part);
    out.segments.push_back(std::move(seg));
  }
  return out;
}

}  // namespace primscene::perception
