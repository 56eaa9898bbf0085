// Ground-truth surfaces: what a perfect primitive extractor would output. Every pixel's label is
// a surface: one face of a box, a cylinder's side or one of its caps, a sphere, a plane geom, a
// cone's side or its base. Coplanar faces of one object that touch share one surface.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "primscene/perception/core/primitive_type.h"

namespace primscene::sim {

inline constexpr uint16_t kNoLabel = 0;     // nothing hit, or invalid depth
inline constexpr uint16_t kRobotLabel = 1;  // any of the robot's own links
inline constexpr uint16_t kFirstSurfaceLabel = 2;

struct Surface {
  uint16_t label = kNoLabel;
  std::string object;        // annotated object (MuJoCo body name, or geom name on the world body)
  std::string object_class;  // semantic class from the annotation sidecar
  std::vector<std::string> geoms;  // MuJoCo geoms contributing (several when faces merged)
  std::string part;                // e.g. "+z", "side", "cap+", "base"
  perception::PrimitiveType type = perception::PrimitiveType::kNone;

  // World-frame parameters; which are meaningful depends on `type`.
  // plane:    normal . x = offset_m (normal points out of the solid); `outline` lists the corners of
  //           each contributing rectangle (4 per face) — empty for an unbounded plane geom; a disk
  //           (cylinder cap, cone base) has `center` and `radius_m` instead.
  // cylinder: axis from axis_start to axis_end (unit `axis`), radius_m.
  // sphere:   center, radius_m.
  // cone:     apex, unit `axis` from the apex to the centre of the base, height_m, radius_m (of
  //           the base), half_angle_rad = atan(radius / height).
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double offset_m = 0;
  std::vector<Eigen::Vector3d> outline;
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_start = Eigen::Vector3d::Zero(), axis_end = Eigen::Vector3d::Zero();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d apex = Eigen::Vector3d::Zero();
  double radius_m = 0, height_m = 0, half_angle_rad = 0;

  // Signed distance of a world point from the ideal surface (plane: along the normal; cylinder,
  // sphere: radial; cone: perpendicular to the side). Used by tests and the label table checks.
  double Distance(const Eigen::Vector3d& p_world) const;
};

nlohmann::json ToJson(const Surface& s);
Surface SurfaceFromJson(const nlohmann::json& j);

}  // namespace primscene::sim
