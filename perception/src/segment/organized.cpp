// segment.organized: the CAPE/PEAC-style fast path. No kd-tree: planes by
// OrganizedMultiPlaneSegmentation on the precomputed normals, the rest by organized connected
// components with a Euclidean comparator that excludes plane pixels.
#include <pcl/segmentation/euclidean_cluster_comparator.h>
#include <pcl/segmentation/organized_connected_component_segmentation.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>

#include <cmath>

#include "primscene/perception/segment/segmentation.h"

namespace primscene::perception {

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
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz(new pcl::PointCloud<pcl::PointXYZ>);
  xyz->resize(in.cloud->size());
  xyz->width = in.cloud->width;
  xyz->height = in.cloud->height;
  xyz->is_dense = false;
  for (size_t i = 0; i < in.cloud->size(); ++i) {
    (*xyz)[i].getVector3fMap() = (*in.cloud)[i].getVector3fMap();
    if (!std::isfinite((*in.normals)[i].normal_x)) (*xyz)[i].x = (*xyz)[i].y = (*xyz)[i].z = NAN;
  }

  pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> mps;
  mps.setMinInliers(static_cast<unsigned>(config.min_plane_points));
  mps.setAngularThreshold(static_cast<float>(config.angular_threshold_deg * M_PI / 180.0));
  mps.setDistanceThreshold(static_cast<float>(config.distance_threshold_m));
  mps.setMaximumCurvature(config.maximum_curvature);
  mps.setInputNormals(in.normals);
  mps.setInputCloud(xyz);
  std::vector<pcl::ModelCoefficients> coefficients;
  std::vector<pcl::PointIndices> inliers, label_indices;
  std::vector<Eigen::Vector4f, Eigen::aligned_allocator<Eigen::Vector4f>> centroids;
  std::vector<Eigen::Matrix3f, Eigen::aligned_allocator<Eigen::Matrix3f>> covariances;
  pcl::PointCloud<pcl::Label>::Ptr labels(new pcl::PointCloud<pcl::Label>);
  mps.segment(coefficients, inliers, centroids, covariances, *labels, label_indices);

  // Our own label image: plane k -> k + 1, everything else 0; planes are excluded from clustering.
  pcl::PointCloud<pcl::Label>::Ptr plane_labels(new pcl::PointCloud<pcl::Label>);
  plane_labels->resize(xyz->size());
  plane_labels->width = xyz->width;
  plane_labels->height = xyz->height;
  for (auto& l : plane_labels->points) l.label = 0;
  auto exclude = std::make_shared<std::set<std::uint32_t>>();
  for (size_t k = 0; k < inliers.size(); ++k) {
    Segment seg;
    seg.indices.assign(inliers[k].indices.begin(), inliers[k].indices.end());
    seg.hint = PrimitiveType::kPlane;
    const auto& v = coefficients[k].values;
    Eigen::Vector4d plane(v[0], v[1], v[2], v[3]);
    plane /= plane.head<3>().norm();
    seg.plane = plane;
    for (int i : seg.indices) (*plane_labels)[i].label = static_cast<std::uint32_t>(k + 1);
    exclude->insert(static_cast<std::uint32_t>(k + 1));
    out.segments.push_back(std::move(seg));
  }

  auto comparator = std::make_shared<pcl::EuclideanClusterComparator<pcl::PointXYZ, pcl::Label>>();
  comparator->setInputCloud(xyz);
  comparator->setLabels(plane_labels);
  comparator->setExcludeLabels(exclude);
  comparator->setDistanceThreshold(static_cast<float>(config.cluster_distance_threshold_m), false);
  pcl::OrganizedConnectedComponentSegmentation<pcl::PointXYZ, pcl::Label> components(comparator);
  components.setInputCloud(xyz);
  pcl::PointCloud<pcl::Label> cluster_labels;
  std::vector<pcl::PointIndices> clusters;
  components.segment(cluster_labels, clusters);
  for (const auto& c : clusters) {
    if (static_cast<int>(c.indices.size()) < config.min_cluster_points) continue;
    // A component may start on an excluded (plane) pixel; keep only non-plane pixels.
    Segment seg;
    for (int i : c.indices)
      if ((*plane_labels)[i].label == 0 && std::isfinite((*xyz)[i].x)) seg.indices.push_back(i);
    if (static_cast<int>(seg.indices.size()) >= config.min_cluster_points) out.segments.push_back(std::move(seg));
  }
  return out;
}

}  // namespace primscene::perception
