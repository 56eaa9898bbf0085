// segment.euclidean, segment.region_growing and segment.supports: the kd-tree backends; and
// ConnectedParts, the clustering shared by segment.organized and the residual fitting pass.
#include <pcl/sample_consensus/sac_model_plane.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/region_growing.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "primscene/perception/core/pixel_rows.h"
#include "primscene/perception/segment/segmentation.h"

namespace primscene::perception {
namespace {

using XyzCloud = pcl::PointCloud<pcl::PointXYZ>;

// The finite points as a dense cloud (kd-trees must never see a NaN).
XyzCloud::Ptr DenseXyz(const PreprocessedCloud& in, const std::vector<int>& indices) {
  XyzCloud::Ptr dense(new XyzCloud);
  dense->resize(indices.size());
  for (size_t k = 0; k < indices.size(); ++k) (*dense)[k].getVector3fMap() = (*in.cloud)[indices[k]].getVector3fMap();
  dense->is_dense = true;
  return dense;
}

std::vector<std::vector<int>> Euclidean(const XyzCloud::Ptr& dense, double tolerance_m, int min_points,
                                        int max_points) {
  std::vector<std::vector<int>> out;
  if (dense->empty()) return out;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  tree->setInputCloud(dense);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(tolerance_m);
  ec.setMinClusterSize(min_points);
  ec.setMaxClusterSize(max_points);
  ec.setSearchMethod(tree);
  ec.setInputCloud(dense);
  std::vector<pcl::PointIndices> clusters;
  ec.extract(clusters);
  for (const auto& c : clusters) out.emplace_back(c.indices.begin(), c.indices.end());
  return out;
}

// Seeded RANSAC for one plane among `remaining` (dense indices); `min_abs_nz` >= 0 demands a
// horizontal normal (|n.z| >= min_abs_nz). Refits by least squares and reselects the inliers.
bool RansacPlane(pcl::SampleConsensusModelPlane<pcl::PointXYZ>& model, const XyzCloud& dense,
                 const std::vector<int>& remaining, double threshold_m, int iterations, double min_abs_nz,
                 std::mt19937_64* rng, Eigen::VectorXf* plane, pcl::Indices* inliers) {
  if (remaining.size() < 3) return false;
  model.setIndices(remaining);
  std::uniform_int_distribution<size_t> pick(0, remaining.size() - 1);
  size_t best_count = 0;
  Eigen::VectorXf best;
  for (int it = 0; it < iterations; ++it) {
    pcl::Indices sample{remaining[pick(*rng)], remaining[pick(*rng)], remaining[pick(*rng)]};
    if (sample[0] == sample[1] || sample[1] == sample[2] || sample[0] == sample[2]) continue;
    const Eigen::Vector3f a = dense[sample[0]].getVector3fMap(), b = dense[sample[1]].getVector3fMap(),
                          c = dense[sample[2]].getVector3fMap();
    if ((b - a).cross(c - a).norm() < 1e-8f) continue;  // collinear
    Eigen::VectorXf coeff;
    if (!model.computeModelCoefficients(sample, coeff)) continue;
    if (min_abs_nz >= 0 && std::abs(coeff.head<3>().normalized().z()) < min_abs_nz) continue;
    const size_t count = model.countWithinDistance(coeff, threshold_m);
    if (count > best_count) {
      best_count = count;
      best = coeff;
    }
  }
  if (best_count < 3) return false;
  model.selectWithinDistance(best, threshold_m, *inliers);
  Eigen::VectorXf refined;
  model.optimizeModelCoefficients(*inliers, best, refined);
  if (refined.size() == 4 && refined.allFinite() &&
      (min_abs_nz < 0 || std::abs(refined.head<3>().normalized().z()) >= min_abs_nz)) {
    best = refined;
    model.selectWithinDistance(best, threshold_m, *inliers);
  }
  *plane = best;
  return true;
}

Segmentation TooFew(const std::string& stage) {
  Segmentation s;
  s.ok = false;
  s.reason = stage + ": fewer than 3 valid points";
  return s;
}

}  // namespace

std::vector<std::vector<int>> ConnectedParts(const PreprocessedCloud& in, const std::vector<int>& candidates,
                                             double threshold_m, bool depth_dependent, int min_points,
                                             double min_threshold_m) {
  std::vector<std::vector<int>> parts;
  if (!in.cloud || candidates.empty()) return parts;
  if (!(in.organized && in.cloud->height > 1)) {
    for (auto& c : Euclidean(DenseXyz(in, candidates), threshold_m, std::max(1, min_points), std::numeric_limits<int>::max())) {
      for (int& k : c) k = candidates[k];
      std::sort(c.begin(), c.end());
      parts.push_back(std::move(c));
    }
    std::sort(parts.begin(), parts.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });
    return parts;
  }
  const int w = static_cast<int>(in.cloud->width), h = static_cast<int>(in.cloud->height);
  std::vector<char> open(in.cloud->size(), 0);
  for (int i : candidates)
    if (i >= 0 && i < static_cast<int>(open.size()) && std::isfinite((*in.cloud)[i].x)) open[i] = 1;
  const Eigen::Vector3f eye = in.T_world_sensor.translation().cast<float>();
  const Eigen::Vector3f axis = in.T_world_sensor.rotation().col(2).cast<float>();
  const float floor_m = static_cast<float>(min_threshold_m);
  auto joined = [&](int a, int b) {
    const Eigen::Vector3f pa = (*in.cloud)[a].getVector3fMap(), pb = (*in.cloud)[b].getVector3fMap();
    float t = static_cast<float>(threshold_m);
    if (depth_dependent) {
      const float z = (pa - eye).dot(axis);
      t = std::max(t * z * z, floor_m);
    }
    return (pa - pb).squaredNorm() < t * t;
  };
  // Flood fills from the candidates in their order, each part's pixels tagged with its number
  // (the part's own list, in the order they were reached, is the fill's queue); then one raster
  // pass collects each kept part's pixels, ascending, with no sort (a sort per part took a third
  // of this function's time).
  const PixelRows rows(w);
  std::vector<int> part_of(in.cloud->size(), -1), reached;
  std::vector<int> kept_slot;  // per part: its place in `parts`, or -1 when too small
  int kept = 0;
  for (int seed : candidates) {
    if (seed < 0 || seed >= static_cast<int>(open.size()) || !open[seed]) continue;
    const int id = static_cast<int>(kept_slot.size());
    reached.assign(1, seed);
    open[seed] = 0;
    for (size_t q = 0; q < reached.size(); ++q) {
      const int i = reached[q];
      part_of[static_cast<size_t>(i)] = id;
      const int v = rows.Row(i), u = i - v * w;
      const int next[4] = {u > 0 ? i - 1 : -1, u + 1 < w ? i + 1 : -1, v > 0 ? i - w : -1, v + 1 < h ? i + w : -1};
      for (int j : next)
        if (j >= 0 && open[j] && joined(i, j)) {
          open[j] = 0;
          reached.push_back(j);
        }
    }
    const bool keep = static_cast<int>(reached.size()) >= min_points;
    kept_slot.push_back(keep ? kept++ : -1);
    if (keep) {
      parts.emplace_back();
      parts.back().reserve(reached.size());
    }
  }
  for (size_t i = 0; i < part_of.size(); ++i) {
    const int id = part_of[i];
    if (id >= 0 && kept_slot[static_cast<size_t>(id)] >= 0)
      parts[static_cast<size_t>(kept_slot[static_cast<size_t>(id)])].push_back(static_cast<int>(i));
  }
  return parts;
}

Segmentation SegmentEuclidean(const PreprocessedCloud& in, const EuclideanConfig& config, uint64_t seed) {
  if (!in.cloud || in.valid.size() < 3) return TooFew("segment.euclidean");
  Segmentation out;
  const auto dense = DenseXyz(in, in.valid);
  std::vector<int> remaining(dense->size());
  for (size_t k = 0; k < remaining.size(); ++k) remaining[k] = static_cast<int>(k);
  std::mt19937_64 rng(seed);
  auto model = std::make_shared<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>(dense);
  for (int n = 0; n < config.remove_planes && static_cast<int>(remaining.size()) >= config.min_plane_points; ++n) {
    Eigen::VectorXf plane;
    pcl::Indices inl;
    if (!RansacPlane(*model, *dense, remaining, config.plane_distance_threshold_m, config.plane_iterations, -1, &rng,
                     &plane, &inl) ||
        static_cast<int>(inl.size()) < config.min_plane_points)
      break;
    Segment seg;
    seg.hint = PrimitiveType::kPlane;
    seg.plane = plane.head<4>().cast<double>() / plane.head<3>().norm();
    std::vector<char> gone(dense->size(), 0);
    for (int k : inl) {
      seg.indices.push_back(in.valid[k]);
      gone[k] = 1;
    }
    out.segments.push_back(std::move(seg));
    std::vector<int> rest;
    for (int k : remaining)
      if (!gone[k]) rest.push_back(k);
    remaining.swap(rest);
  }
  auto rest_cloud = std::make_shared<XyzCloud>();
  for (int k : remaining) rest_cloud->push_back((*dense)[k]);
  for (auto& c : Euclidean(rest_cloud, config.tolerance_m, config.min_cluster_points, config.max_cluster_points)) {
    Segment seg;
    for (int k : c) seg.indices.push_back(in.valid[remaining[k]]);
    out.segments.push_back(std::move(seg));
  }
  return out;
}

Segmentation SegmentRegionGrowing(const PreprocessedCloud& in, const RegionGrowingConfig& config) {
  if (!in.cloud || in.valid.size() < 3) return TooFew("segment.region_growing");
  Segmentation out;
  if (!in.normals) {
    out.ok = false;
    out.reason = "segment.region_growing: needs normals (preprocess.normals.enabled)";
    return out;
  }
  const auto dense = DenseXyz(in, in.valid);
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  normals->resize(in.valid.size());
  for (size_t k = 0; k < in.valid.size(); ++k) (*normals)[k] = (*in.normals)[in.valid[k]];
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  pcl::RegionGrowing<pcl::PointXYZ, pcl::Normal> rg;
  rg.setMinClusterSize(config.min_cluster_points);
  rg.setMaxClusterSize(config.max_cluster_points);
  rg.setSearchMethod(tree);
  rg.setNumberOfNeighbours(static_cast<unsigned>(std::min<size_t>(config.neighbours, dense->size())));
  rg.setInputCloud(dense);
  rg.setInputNormals(normals);
  rg.setSmoothnessThreshold(static_cast<float>(config.smoothness_threshold_deg * M_PI / 180.0));
  rg.setCurvatureThreshold(static_cast<float>(config.curvature_threshold));
  std::vector<pcl::PointIndices> clusters;
  rg.extract(clusters);
  for (const auto& c : clusters) {
    Segment seg;
    for (int k : c.indices) seg.indices.push_back(in.valid[k]);
    out.segments.push_back(std::move(seg));
  }
  return out;
}

Segmentation SegmentSupports(const PreprocessedCloud& in, const SupportsConfig& config, uint64_t seed) {
  if (!in.cloud || in.valid.size() < 3) return TooFew("segment.supports");
  Segmentation out;
  const auto dense = DenseXyz(in, in.valid);
  std::mt19937_64 rng(seed);
  auto model = std::make_shared<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>(dense);
  const double min_nz = std::cos(config.up_tolerance_deg * M_PI / 180.0);
  std::vector<int> remaining(dense->size());
  for (size_t k = 0; k < remaining.size(); ++k) remaining[k] = static_cast<int>(k);
  struct Support {
    Eigen::Vector4f plane;
    Eigen::Vector2f lo, hi;
    std::vector<int> members;  // dense indices
  };
  std::vector<Support> supports;
  std::vector<char> is_support(dense->size(), 0);
  int attempts = 0;
  while (static_cast<int>(supports.size()) < config.max_supports && attempts++ < 2 * config.max_supports &&
         static_cast<int>(remaining.size()) >= config.min_support_points) {
    Eigen::VectorXf best;
    pcl::Indices inl;
    if (!RansacPlane(*model, *dense, remaining, config.distance_threshold_m, config.max_iterations, min_nz, &rng,
                     &best, &inl) ||
        static_cast<int>(inl.size()) < config.min_support_points)
      break;
    // The largest connected piece is the support; a horizontal band through separate objects
    // (box tops at one height) should not become one table.
    auto piece_cloud = std::make_shared<XyzCloud>();
    for (int k : inl) piece_cloud->push_back((*dense)[k]);
    auto pieces = Euclidean(piece_cloud, config.cluster_tolerance_m, 1, static_cast<int>(inl.size()));
    if (pieces.empty()) break;
    const auto& biggest = *std::max_element(pieces.begin(), pieces.end(),
                                            [](const auto& a, const auto& b) { return a.size() < b.size(); });
    if (static_cast<int>(biggest.size()) < config.min_support_points) break;
    Support s;
    Eigen::Vector4f plane = best.head<4>();
    plane /= plane.head<3>().norm();
    if (plane.z() < 0) plane = -plane;  // normal up
    s.plane = plane;
    s.lo = Eigen::Vector2f::Constant(INFINITY);
    s.hi = -s.lo;
    for (int k : biggest) {
      const int d = inl[k];
      s.members.push_back(d);
      is_support[d] = 1;
      s.lo = s.lo.cwiseMin((*dense)[d].getVector3fMap().head<2>());
      s.hi = s.hi.cwiseMax((*dense)[d].getVector3fMap().head<2>());
    }
    supports.push_back(std::move(s));
    std::vector<int> rest;
    for (int k : remaining)
      if (!is_support[k]) rest.push_back(k);
    remaining.swap(rest);
  }
  // No horizontal support in view (a wall, the fronts of the upper cabinets): nothing stands on a
  // support, so there are no segments, which is no failure; the fit's residual pass (fit.residual)
  // still takes the points.
  if (supports.empty()) return out;
  // Each remaining point goes to the highest support below it whose footprint covers it.
  std::vector<std::vector<int>> above(supports.size());
  const float margin = static_cast<float>(config.footprint_margin_m);
  for (int k : remaining) {
    const Eigen::Vector3f p = (*dense)[k].getVector3fMap();
    int best = -1;
    float best_h = INFINITY;
    for (size_t s = 0; s < supports.size(); ++s) {
      const auto& sp = supports[s];
      const float h = sp.plane.head<3>().dot(p) + sp.plane[3];
      if (h < config.min_height_m || h > config.max_height_m) continue;
      if ((p.head<2>().array() < sp.lo.array() - margin).any() || (p.head<2>().array() > sp.hi.array() + margin).any())
        continue;
      if (h < best_h) {
        best_h = h;
        best = static_cast<int>(s);
      }
    }
    if (best >= 0) above[best].push_back(k);
  }
  for (size_t s = 0; s < supports.size(); ++s) {
    Segment seg;
    for (int k : supports[s].members) seg.indices.push_back(in.valid[k]);
    seg.hint = PrimitiveType::kPlane;
    seg.plane = supports[s].plane.cast<double>();
    out.segments.push_back(std::move(seg));
  }
  for (size_t s = 0; s < supports.size(); ++s) {
    auto cloud = std::make_shared<XyzCloud>();
    for (int k : above[s]) cloud->push_back((*dense)[k]);
    for (auto& c : Euclidean(cloud, config.cluster_tolerance_m, config.min_cluster_points,
                             std::max<int>(config.min_cluster_points, static_cast<int>(cloud->size())))) {
      Segment seg;
      for (int j : c) seg.indices.push_back(in.valid[above[s][j]]);
      seg.support = static_cast<int>(s);
      out.segments.push_back(std::move(seg));
    }
  }
  return out;
}

}  // namespace primscene::perception
