// Triangle meshes of fitted primitives, for the .glb export and the snapshot overlays: a plane as
// the rectangle of its inliers' extent in the plane, a cylinder or cone over its inliers' extent
// along the axis, a sphere as a UV sphere.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "primscene/perception/core/primitive.h"

namespace primscene::cli {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  Eigen::Vector3f rgb{0.7f, 0.7f, 0.7f};
  std::string name;
};

// Empty mesh for a primitive without inliers or of type none.
TriangleMesh MeshOf(const perception::Primitive& primitive, int segments = 32);

// Writes the meshes as a binary glTF (.glb) with assimp; false (and `error`) on failure.
bool WriteGlb(const std::vector<TriangleMesh>& meshes, const std::string& path, std::string* error);

// A colour per primitive type (planes grey-blue, cylinders green, spheres red, cones orange).
Eigen::Vector3f TypeColour(perception::PrimitiveType type);

}  // namespace primscene::cli
