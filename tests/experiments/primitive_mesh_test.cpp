// The .glb export of fitted primitives, read back with assimp: one named node per primitive, the
// root turning the z-up world onto glTF's y-up, and every face wound to face outward (spheres,
// cylinders, cones) or where the plane's fitted normal points.
#include "primitive_mesh.h"

#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace primscene::cli {
namespace {

using perception::Primitive;
using perception::PrimitiveType;

// A primitive of `type` and `coefficients` whose inliers are `points` (box and centroids filled).
Primitive Make(PrimitiveType type, const Eigen::VectorXd& coefficients, const std::vector<Eigen::Vector3f>& points,
               int id) {
  Primitive p;
  p.type = type;
  p.id = id;
  p.coefficients = coefficients;
  p.inliers_world.resize(3, static_cast<Eigen::Index>(points.size()));
  for (size_t i = 0; i < points.size(); ++i) p.inliers_world.col(static_cast<Eigen::Index>(i)) = points[i];
  perception::FinalizeGeometry(&p);
  return p;
}

// The share of a mesh's faces whose winding normal points along `outward(face centre)`, among
// those with an area (a UV sphere's pole rows have none).
template <typename Outward>
double FacingShare(const TriangleMesh& m, Outward&& outward) {
  int along = 0, faces = 0;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3f a = m.vertices[t.x()], b = m.vertices[t.y()], c = m.vertices[t.z()];
    const Eigen::Vector3f n = (b - a).cross(c - a);
    if (n.norm() < 1e-9f) continue;
    ++faces;
    along += n.dot(outward((a + b + c) / 3)) > 0;
  }
  return faces > 0 ? static_cast<double>(along) / faces : 0.0;
}

TEST(PrimitiveMesh, FacesPointOutwardAndPlanesAlongTheirNormal) {
  // A sphere of radius 0.1 at (1, 2, 0.5), its inliers a ring round it.
  std::vector<Eigen::Vector3f> ring, patch, wall;
  for (int k = 0; k < 36; ++k) {
    const double a = 2 * M_PI * k / 36;
    ring.emplace_back(1 + 0.1f * std::cos(a), 2 + 0.1f * std::sin(a), 0.5f);
  }
  Eigen::VectorXd sphere(4);
  sphere << 1, 2, 0.5, 0.1;
  const TriangleMesh s = MeshOf(Make(PrimitiveType::kSphere, sphere, ring, 0));
  ASSERT_FALSE(s.triangles.empty());
  EXPECT_EQ(FacingShare(s, [](const Eigen::Vector3f& x) { return Eigen::Vector3f(x - Eigen::Vector3f(1, 2, 0.5f)); }),
            1.0);
  // A floor patch with the normal up (towards a sensor above it) and the same patch's plane with
  // the normal down: each quad faces its own normal, whatever the sign of its box's axes.
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 6; ++j) patch.emplace_back(0.1f * i, 0.1f * j, 0.f);
  for (const double sign : {1.0, -1.0}) {
    Eigen::VectorXd plane(4);
    plane << 0, 0, sign, 0;
    const TriangleMesh q = MeshOf(Make(PrimitiveType::kPlane, plane, patch, 1));
    ASSERT_EQ(q.triangles.size(), 2u);
    EXPECT_EQ(FacingShare(q, [&](const Eigen::Vector3f&) { return Eigen::Vector3f(0, 0, static_cast<float>(sign)); }), 1.0)
        << "normal sign " << sign;
  }
  // A cylinder along z through (0, 0, 0), radius 0.05, its inliers on half its side.
  for (int k = 0; k < 20; ++k)
    for (int h = 0; h < 5; ++h) {
      const double a = M_PI * k / 19;
      wall.emplace_back(0.05f * std::cos(a), 0.05f * std::sin(a), 0.05f * h);
    }
  Eigen::VectorXd cylinder(7);
  cylinder << 0, 0, 0, 0, 0, 1, 0.05;
  const TriangleMesh c = MeshOf(Make(PrimitiveType::kCylinder, cylinder, wall, 2));
  ASSERT_FALSE(c.triangles.empty());
  EXPECT_EQ(FacingShare(c, [](const Eigen::Vector3f& x) { return Eigen::Vector3f(x.x(), x.y(), 0); }), 1.0);
}

TEST(PrimitiveMesh, GlbHasANamedNodePerPrimitiveAndStandsYUp) {
  std::vector<Eigen::Vector3f> patch;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 6; ++j) patch.emplace_back(0.1f * i, 0.1f * j, 0.9f);
  Eigen::VectorXd plane(4);
  plane << 0, 0, 1, -0.9;
  std::vector<TriangleMesh> meshes{MeshOf(Make(PrimitiveType::kPlane, plane, patch, 3)),
                                   MeshOf(Make(PrimitiveType::kPlane, plane, patch, 7))};
  const std::string path = (std::filesystem::temp_directory_path() / "primscene_mesh_test.glb").string();
  std::string error;
  ASSERT_TRUE(WriteGlb(meshes, path, &error)) << error;
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path, 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  ASSERT_EQ(scene->mNumMeshes, 2u);
  // Each primitive a node of its own, named as in primitives.json's ids.
  std::vector<std::string> names;
  const aiNode* root = scene->mRootNode;
  std::vector<const aiNode*> todo{root};
  while (!todo.empty()) {
    const aiNode* node = todo.back();
    todo.pop_back();
    if (node->mNumMeshes > 0) names.push_back(node->mName.C_Str());
    for (unsigned k = 0; k < node->mNumChildren; ++k) todo.push_back(node->mChildren[k]);
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"plane_3", "plane_7"}));
  // The world's up (z) is the file's up (y) once the nodes' transforms are applied.
  aiMatrix4x4 to_file;
  for (const aiNode* node = root; node; node = node->mNumChildren ? node->mChildren[0] : nullptr) {
    to_file = to_file * node->mTransformation;
    if (node->mNumMeshes) break;
  }
  const aiVector3D up = to_file * aiVector3D(0, 0, 1) - to_file * aiVector3D(0, 0, 0);
  EXPECT_NEAR(up.x, 0, 1e-5);
  EXPECT_NEAR(up.y, 1, 1e-5);
  EXPECT_NEAR(up.z, 0, 1e-5);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace primscene::cli
