#include "primscene/sim/surfaces.h"

#include <nlohmann/json.hpp>

#include <cmath>

namespace primscene::sim {

using perception::PrimitiveType;

double Surface::Distance(const Eigen::Vector3d& p) const {
  switch (type) {
    case PrimitiveType::kPlane:
      return normal.dot(p) - offset_m;
    case PrimitiveType::kCylinder: {
      const Eigen::Vector3d d = p - axis_start;
      return (d - d.dot(axis) * axis).norm() - radius_m;
    }
    case PrimitiveType::kSphere:
      return (p - center).norm() - radius_m;
    case PrimitiveType::kCone: {
      const Eigen::Vector3d d = p - apex;
      const double along = d.dot(axis);
      const double radial = (d - along * axis).norm();
      // Distance from the side's generating line in the (along, radial) half-plane.
      return radial * std::cos(half_angle_rad) - along * std::sin(half_angle_rad);
    }
    default:
      return std::numeric_limits<double>::quiet_NaN();
  }
}

static nlohmann::json Vec(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }
static Eigen::Vector3d Vec(const nlohmann::json& j) {
  return Eigen::Vector3d(j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>());
}

nlohmann::json ToJson(const Surface& s) {
  nlohmann::json j;
  j["label"] = s.label;
  j["object"] = s.object;
  j["class"] = s.object_class;
  j["geoms"] = s.geoms;
  j["part"] = s.part;
  j["type"] = perception::ToString(s.type);
  switch (s.type) {
    case PrimitiveType::kPlane: {
      j["normal"] = Vec(s.normal);
      j["offset_m"] = s.offset_m;
      if (!s.outline.empty()) {
        nlohmann::json outline = nlohmann::json::array();
        for (const auto& c : s.outline) outline.push_back(Vec(c));
        j["outline"] = outline;
      }
      if (s.radius_m > 0) {
        j["center"] = Vec(s.center);
        j["radius_m"] = s.radius_m;
      }
      break;
    }
    case PrimitiveType::kCylinder:
      j["axis"] = Vec(s.axis);
      j["axis_start"] = Vec(s.axis_start);
      j["axis_end"] = Vec(s.axis_end);
      j["radius_m"] = s.radius_m;
      break;
    case PrimitiveType::kSphere:
      j["center"] = Vec(s.center);
      j["radius_m"] = s.radius_m;
      break;
    case PrimitiveType::kCone:
      j["apex"] = Vec(s.apex);
      j["axis"] = Vec(s.axis);
      j["height_m"] = s.height_m;
      j["radius_m"] = s.radius_m;
      j["half_angle_rad"] = s.half_angle_rad;
      break;
    default:
      break;
  }
  return j;
}

Surface SurfaceFromJson(const nlohmann::json& j) {
  Surface s;
  s.label = j.at("label").get<uint16_t>();
  s.object = j.at("object");
  s.object_class = j.at("class");
  s.geoms = j.at("geoms").get<std::vector<std::string>>();
  s.part = j.at("part");
  perception::ParsePrimitiveType(j.at("type"), &s.type);
  if (j.contains("normal")) s.normal = Vec(j["normal"]);
  if (j.contains("offset_m")) s.offset_m = j["offset_m"];
  if (j.contains("outline"))
    for (const auto& c : j["outline"]) s.outline.push_back(Vec(c));
  if (j.contains("axis")) s.axis = Vec(j["axis"]);
  if (j.contains("axis_start")) s.axis_start = Vec(j["axis_start"]);
  if (j.contains("axis_end")) s.axis_end = Vec(j["axis_end"]);
  if (j.contains("center")) s.center = Vec(j["center"]);
  if (j.contains("apex")) s.apex = Vec(j["apex"]);
  if (j.contains("radius_m")) s.radius_m = j["radius_m"];
  if (j.contains("height_m")) s.height_m = j["height_m"];
  if (j.contains("half_angle_rad")) s.half_angle_rad = j["half_angle_rad"];
  return s;
}

}  // namespace primscene::sim
