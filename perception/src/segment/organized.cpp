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
  // OrganizedMultiPlaneSegmentation scales its distance threshold by z^2 of the point, taking z as
  // the depth: run it in the sensor frame (in the world frame a floor at z = 0 gets a zero threshold
  // and falls apart into fragments), and bring the planes back to the world afterwards.
  const Eigen::Isometry3f T_sw = in.T_world_sensor.inverse().cast<float>();
  const Eigen::Matrix3f R_sw = T_sw.linear();
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  xyz->resize(in.cloud->size());
  xyz->width = in.cloud->width;
  xyz->height = in.cloud->height;
  xyz->is_dense = false;
  normals->resize(in.cloud->size());
  normals->width = in.cloud->width;
  normals->height = in.cloud->height;
  for (size_t i = 0; i < in.cloud->size(); ++i) {
    const auto& n = (*in.normals)[i];
    auto& q = (*normals)[i];
    q.curvature = n.curvature;
    if (!std::isfinite(n.normal_x) || !std::isfinite((*in.cloud)[i].x)) {
      (*xyz)[i].x = (*xyz)[i].y = (*xyz)[i].z = NAN;
      q.normal_x = q.normal_y = q.normal_z = NAN;
      continue;
    }
    (*xyz)[i].getVector3fMap() = T_sw * (*in.cloud)[i].getVector3fMap();
    q.getNormalVector3fMap() = R_sw * n.getNormalVector3fMap();
  }

  pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> mps;
  mps.setMinInliers(static_cast<unsigned>(config.min_plane_points));
  mps.setAngularThreshold(static_cast<float>(config.angular_threshold_deg * M_PI / 180.0));
  mps.setDistanceThreshold(static_cast<float>(config.distance_threshold_m));
  mps.setMaximumCurvature(config.maximum_curvature);
  mps.setInputNormals(normals);
  mps.setInputCloud(xyz);
  std::vector<pcl::ModelCoefficients> coefficients;
  std::vector<pcl::PointIndices> inliers, label_indices;
  std::vector<Eigen::Vector4f, Eigen::aligned_allocator<Eigen::Vector4f>> centroids;
  std::vector<Eigen::Matrix3f, Eigen::aligned_allocator<Eigen::Matrix3f>> covariances;
  pcl::PointCloud<pcl::Label>::Ptr labels(new pcl::PointCloud<pcl::Label>);
  mps.segment(coefficients, inliers, centroids, covariances, *labels, label_indices);
  // Grow each plane to adjacent pixels that fit its model although their normals disagree
  // (noisy normals at range, depth-edge bands): PCL's plane refinement.
  if (config.refine_planes && !inliers.empty()) mps.refine(coefficients, inliers, labels, label_indices);

  // Our own label image: plane k -> k + 1, everything else 0; planes are excluded from clustering.
  pcl::PointCloud<pcl::Label>::Ptr plane_labels(new pcl::PointCloud<pcl::Label>);
  plane_labels->resize(xyz->size());
  plane_labels->width = xyz->width;
  plane_labels->height = xyz->height;
  for (auto& l : plane_labels->points) l.label = 0;
  // PCL's EuclideanClusterComparator joins two pixels only when both labels ARE in its
  // "exclude" set (the name is inverted in PCL 1.13): pass the non-plane label 0.
  auto exclude = std::make_shared<std::set<std::uint32_t>>();
  exclude->insert(0);
  for (size_t k = 0; k < inliers.size(); ++k) {
    Segment seg;
    seg.indices.assign(inliers[k].indices.begin(), inliers[k].indices.end());
    seg.hint = PrimitiveType::kPlane;
    const auto& v = coefficients[k].values;
    Eigen::Vector4d plane_s(v[0], v[1], v[2], v[3]);
    plane_s /= plane_s.head<3>().norm();
    // n_s.x_s + d = 0 with x_s = T_sw x_w: n_w = R_ws n_s, d_w = d + n_s.t_sw.
    Eigen::Vector4d plane;
    plane.head<3>() = in.T_world_sensor.linear() * plane_s.head<3>();
    plane[3] = plane_s[3] + plane_s.head<3>().dot(T_sw.translation().cast<double>());
    seg.plane = plane;
    for (int i : seg.indices) (*plane_labels)[i].label = static_cast<std::uint32_t>(k + 1);
    out.segments.push_back(std::move(seg));
  }

  auto comparator = std::make_shared<pcl::EuclideanClusterComparator<pcl::PointXYZ, pcl::Label>>();
  comparator->setInputCloud(xyz);
  comparator->setLabels(plane_labels);
  comparator->setExcludeLabels(exclude);
  comparator->setDistanceThreshold(static_cast<float>(config.cluster_distance_threshold_m), config.cluster_depth_dependent);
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
