#include "primscene/perception/eval/surface_match.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace primscene::perception {

SurfaceMatchResult MatchSurfaces(const std::vector<uint32_t>& point_labels, const std::vector<int>& point_primitive,
                                 const std::vector<Primitive>& primitives,
                                 const std::map<uint32_t, SurfaceTruth>& truth, const SurfaceMatchConfig& config) {
  // Points per (surface, primitive).
  std::map<uint32_t, std::unordered_map<int, int>> counts;
  std::map<uint32_t, int> sizes;
  std::unordered_map<int, int> primitive_sizes;  // points per primitive, any label
  const size_t n = std::min(point_labels.size(), point_primitive.size());
  for (size_t i = 0; i < n; ++i) {
    if (point_primitive[i] >= 0) ++primitive_sizes[point_primitive[i]];
    const uint32_t label = point_labels[i];
    if (label == 0 || !truth.count(label)) continue;
    ++sizes[label];
    if (point_primitive[i] >= 0) ++counts[label][point_primitive[i]];
  }
  SurfaceMatchResult result;
  for (const auto& [label, size] : sizes) {
    if (size < config.min_points) continue;
    SurfaceMatch m;
    m.label = label;
    m.points = size;
    for (const auto& [j, c] : counts[label]) {
      if (c > m.best_count || (c == m.best_count && j < m.best_primitive)) {
        m.best_count = c;
        m.best_primitive = j;
      }
      m.iou = std::max(m.iou, static_cast<double>(c) / static_cast<double>(size + primitive_sizes[j] - c));
    }
    const SurfaceTruth& t = truth.at(label);
    if (m.best_primitive >= 0 && m.best_primitive < static_cast<int>(primitives.size())) {
      const Primitive& p = primitives[m.best_primitive];
      m.right_type = p.type == t.type;
      if (m.right_type) {
        switch (t.type) {
          case PrimitiveType::kPlane: {
            const double c = std::abs(p.PlaneNormal().normalized().dot(t.normal.normalized()));
            m.parameters_ok = std::acos(std::min(1.0, c)) <= config.max_normal_deg * M_PI / 180;
            break;
          }
          case PrimitiveType::kCylinder:
          case PrimitiveType::kSphere:
            m.parameters_ok = std::abs(p.Radius() - t.radius_m) <= config.max_radius_m;
            break;
          case PrimitiveType::kCone:
            m.parameters_ok = p.coefficients.size() == 7 &&
                              std::abs(p.coefficients(6) - t.half_angle_rad) <= config.max_half_angle_deg * M_PI / 180;
            break;
          default:
            break;
        }
      }
    }
    m.matched = m.best_count >= config.min_fraction * m.points && m.right_type && m.parameters_ok;
    ++result.judged;
    result.matched += m.matched ? 1 : 0;
    result.iou_sum += m.iou;
    result.surfaces.push_back(m);
  }
  return result;
}

std::map<uint32_t, double> VisibleWidths(const std::vector<uint32_t>& point_labels, const LabelledCloud& cloud) {
  // Shifted sums per label (about the label's first point, which keeps the second moments of a
  // surface metres from the origin well conditioned).
  struct Moments {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero(), sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    int n = 0;
  };
  std::map<uint32_t, Moments> moments;
  const size_t n = std::min(point_labels.size(), cloud.size());
  for (size_t i = 0; i < n; ++i) {
    const auto& p = cloud[i];
    if (point_labels[i] == 0 || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    Moments& m = moments[point_labels[i]];
    const Eigen::Vector3d x = p.getVector3fMap().cast<double>();
    if (m.n == 0) m.origin = x;
    const Eigen::Vector3d d = x - m.origin;
    m.sum += d;
    m.outer += d * d.transpose();
    ++m.n;
  }
  std::map<uint32_t, double> widths;
  for (const auto& [label, m] : moments) {
    double width = 0;
    if (m.n >= 3) {
      const Eigen::Vector3d mean = m.sum / m.n;
      const Eigen::Matrix3d cov = m.outer / m.n - mean * mean.transpose();
      const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov, Eigen::EigenvaluesOnly).eigenvalues();
      width = std::sqrt(12.0 * std::max(0.0, ev(1)));  // ascending: ev(1) is the middle one
    }
    widths[label] = width;
  }
  return widths;
}

}  // namespace primscene::perception
