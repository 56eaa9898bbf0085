#include "primscene/perception/eval/surface_match.h"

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

}  // namespace primscene::perception
