// The geometric primitive types of both papers.
#pragma once

#include <string>

namespace primscene::perception {

enum class PrimitiveType { kNone = 0, kPlane, kCylinder, kSphere, kCone };

inline const char* ToString(PrimitiveType t) {
  switch (t) {
    case PrimitiveType::kPlane: return "plane";
    case PrimitiveType::kCylinder: return "cylinder";
    case PrimitiveType::kSphere: return "sphere";
    case PrimitiveType::kCone: return "cone";
    default: return "none";
  }
}

// Inverse of ToString; returns false for an unknown name.
inline bool ParsePrimitiveType(const std::string& s, PrimitiveType* t) {
  for (auto c : {PrimitiveType::kNone, PrimitiveType::kPlane, PrimitiveType::kCylinder,
                 PrimitiveType::kSphere, PrimitiveType::kCone})
    if (s == ToString(c)) {
      *t = c;
      return true;
    }
  return false;
}

}  // namespace primscene::perception
