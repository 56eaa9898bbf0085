// segment.organized's plane-region rule between neighbouring pixels (PCL's
// PlaneCoefficientComparator with a depth-dependent threshold, no pixel on a colour edge joining
// anything), for a whole image row at once: the region labelling's most frequent test.
#pragma once

#include <pcl/point_types.h>

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace primscene::perception {

struct PlaneJoinRule {
  float distance_threshold = 0.02f;  // per m^2 of depth: |d_a - d_b| < distance_threshold z_a^2
  float cos_threshold = 0.98f;       // n_a . n_b > cos_threshold
};

// Whether pixel a joins its neighbour b: neither on a colour edge (`edge` null: no edges), their
// planes' offsets d = p . n (`plane_d`) closer than the rule's threshold at a's depth z, and their
// normals within its angle. Every test is taken (no short circuit): a NaN point or normal joins
// nothing.
inline bool PlaneJoins(const pcl::PointXYZ* pt, const pcl::Normal* nr, const float* plane_d, const uint8_t* edge,
                       const PlaneJoinRule& rule, size_t a, size_t b) {
  const bool on_edge = edge && (edge[a] | edge[b]);
  const float z = pt[a].z;
  const float threshold = rule.distance_threshold * (z * z);
  const bool near = std::fabs(plane_d[a] - plane_d[b]) < threshold;
  const bool parallel = nr[a].getNormalVector3fMap().dot(nr[b].getNormalVector3fMap()) > rule.cos_threshold;
  return !on_edge & near & parallel;
}

// Row v of a width-w organized image (points, normals, plane offsets and edge marks row-major):
// left[u] = PlaneJoins(pixel u, pixel u - 1) (0 at u = 0), up[u] = PlaneJoins(pixel u, the pixel
// above) (0 on row 0). With SSE2 four pixels at a time, each lane the same float operations as
// PlaneJoins, so the same flags.
void RowPlaneJoins(const pcl::PointXYZ* pt, const pcl::Normal* nr, const float* plane_d, const uint8_t* edge, int w,
                   int v, const PlaneJoinRule& rule, uint8_t* left, uint8_t* up);

}  // namespace primscene::perception
