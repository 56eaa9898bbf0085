#include "primscene/perception/fit/weighted_inliers.h"

#include <pcl/common/distances.h>

#include <algorithm>
#include <cmath>

namespace primscene::perception {
namespace {

// PCL's rule, distance = |weight * d_normal + weighted_euclid_dist| < threshold with d_normal =
// min(acos(rad), pi - acos(rad)), decided from bounds on acos(|rad|) where they can; the margin
// covers the rounding of the bounds and of PCL's own terms (about 1e-16 of values near 0.01).
bool WithinWeighted(double rad, double weighted_euclid_dist, double threshold, double weight) {
  constexpr double kMargin = 1e-9;
  const double s = 1.0 - std::abs(rad);
  if (weight * (M_PI / 2) * std::sqrt(s) + weighted_euclid_dist < threshold - kMargin) return true;
  if (weight * std::sqrt(2.0 * s) + weighted_euclid_dist >= threshold + kMargin) return false;
  double d_normal = std::abs(std::acos(rad));  // PCL's getAngle3D and what follows it
  d_normal = std::min(d_normal, M_PI - d_normal);
  return std::abs(weight * d_normal + weighted_euclid_dist) < threshold;
}

// getAngle3D's cosine, clamped as there.
double ClampedCosine(const Eigen::Vector4f& a, const Eigen::Vector4f& b) {
  double rad = a.normalized().dot(b.normalized());
  if (rad < -1.0) rad = -1.0;
  else if (rad > 1.0) rad = 1.0;
  return rad;
}

}  // namespace

std::vector<int> NormalWeightedInliers(PrimitiveType type, const pcl::PointCloud<pcl::PointXYZ>& points,
                                       const pcl::PointCloud<pcl::Normal>& normals, const Eigen::VectorXf& k,
                                       const std::vector<int>& indices, double threshold, double weight,
                                       const AxialModelLimits& limits) {
  std::vector<int> inliers;
  if (k.size() != 7 || (type != PrimitiveType::kCylinder && type != PrimitiveType::kCone)) return inliers;
  // PCL's isModelValid: k[6] (float) against the limits (double).
  const double lo = type == PrimitiveType::kCone ? limits.min_half_angle_rad : limits.min_radius_m;
  const double hi = type == PrimitiveType::kCone ? limits.max_half_angle_rad : limits.max_radius_m;
  if (k[6] < lo || k[6] > hi) return inliers;
  inliers.reserve(indices.size());
  const Eigen::Vector4f line_pt(k[0], k[1], k[2], 0.0f);  // the cone's apex
  const Eigen::Vector4f line_dir(k[3], k[4], k[5], 0.0f);
  const float ptdotdir = line_pt.dot(line_dir);
  const float dirdotdir = 1.0f / line_dir.dot(line_dir);
  const double keep = 1.0 - weight;
  if (type == PrimitiveType::kCylinder) {
    for (int i : indices) {
      const Eigen::Vector4f pt(points[i].x, points[i].y, points[i].z, 0.0f);
      const double weighted_euclid_dist =
          keep * std::abs(std::sqrt(pcl::sqrPointToLineDistance(pt, line_pt, line_dir)) - k[6]);
      if (weighted_euclid_dist > threshold) continue;
      const float t = (pt.dot(line_dir) - ptdotdir) * dirdotdir;
      const Eigen::Vector4f pt_proj = line_pt + t * line_dir;
      Eigen::Vector4f dir = pt - pt_proj;
      dir.normalize();
      const Eigen::Vector4f n(normals[i].normal[0], normals[i].normal[1], normals[i].normal[2], 0.0f);
      if (WithinWeighted(ClampedCosine(n, dir), weighted_euclid_dist, threshold, weight)) inliers.push_back(i);
    }
    return inliers;
  }
  const float sin_opening_angle = std::sin(k[6]), cos_opening_angle = std::cos(k[6]),
              tan_opening_angle = std::tan(k[6]);
  for (int i : indices) {
    const Eigen::Vector4f pt(points[i].x, points[i].y, points[i].z, 0.0f);
    const float t = (pt.dot(line_dir) - ptdotdir) * dirdotdir;
    const Eigen::Vector4f pt_proj = line_pt + t * line_dir;
    Eigen::Vector4f height = line_pt - pt_proj;
    const double actual_cone_radius = tan_opening_angle * height.norm();
    const double weighted_euclid_dist =
        keep * std::abs(std::sqrt(pcl::sqrPointToLineDistance(pt, line_pt, line_dir)) - actual_cone_radius);
    if (weighted_euclid_dist > threshold) continue;
    Eigen::Vector4f pp_pt_dir = pt - pt_proj;
    pp_pt_dir.normalize();
    height.normalize();
    const Eigen::Vector4f cone_normal = sin_opening_angle * height + cos_opening_angle * pp_pt_dir;
    const Eigen::Vector4f n(normals[i].normal[0], normals[i].normal[1], normals[i].normal[2], 0.0f);
    if (WithinWeighted(ClampedCosine(n, cone_normal), weighted_euclid_dist, threshold, weight)) inliers.push_back(i);
  }
  return inliers;
}

}  // namespace primscene::perception
