#include "primitive_mesh.h"

#include <assimp/Exporter.hpp>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <utility>

namespace primscene::cli {
using perception::PrimitiveType;

Eigen::Vector3f TypeColour(PrimitiveType type) {
  switch (type) {
    case PrimitiveType::kPlane: return {0.55f, 0.65f, 0.85f};
    case PrimitiveType::kCylinder: return {0.35f, 0.75f, 0.35f};
    case PrimitiveType::kSphere: return {0.85f, 0.30f, 0.30f};
    case PrimitiveType::kCone: return {0.95f, 0.60f, 0.15f};
    default: return {0.7f, 0.7f, 0.7f};
  }
}

namespace {

// Two unit vectors completing `axis` to a right-handed frame.
void Basis(const Eigen::Vector3d& axis, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  const Eigen::Vector3d a = axis.normalized();
  const Eigen::Vector3d helper = std::abs(a.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  *u = a.cross(helper).normalized();
  *v = a.cross(*u);
}

// Extent of the inliers along `axis` measured from `origin`.
void Extent(const perception::Primitive& p, const Eigen::Vector3d& origin, const Eigen::Vector3d& axis, double* lo,
            double* hi) {
  *lo = std::numeric_limits<double>::infinity();
  *hi = -*lo;
  for (int i = 0; i < p.inliers_world.cols(); ++i) {
    const double t = (p.inliers_world.col(i).cast<double>() - origin).dot(axis);
    *lo = std::min(*lo, t);
    *hi = std::max(*hi, t);
  }
}

// A surface of revolution: radius r(t) along the axis from t0 to t1, `segments` around.
void Revolve(const Eigen::Vector3d& origin, const Eigen::Vector3d& axis, double t0, double t1, double r0, double r1,
             int segments, TriangleMesh* m) {
  Eigen::Vector3d u, v;
  Basis(axis, &u, &v);
  const int base = static_cast<int>(m->vertices.size());
  for (int ring = 0; ring < 2; ++ring) {
    const double t = ring == 0 ? t0 : t1, r = ring == 0 ? r0 : r1;
    for (int k = 0; k < segments; ++k) {
      const double a = 2 * M_PI * k / segments;
      m->vertices.push_back((origin + t * axis + r * (std::cos(a) * u + std::sin(a) * v)).cast<float>());
    }
  }
  for (int k = 0; k < segments; ++k) {
    const int k1 = (k + 1) % segments;
    m->triangles.emplace_back(base + k, base + k1, base + segments + k1);
    m->triangles.emplace_back(base + k, base + segments + k1, base + segments + k);
  }
}

}  // namespace

TriangleMesh MeshOf(const perception::Primitive& p, int segments) {
  TriangleMesh m;
  m.rgb = TypeColour(p.type);
  m.name = std::string(perception::ToString(p.type)) + "_" + std::to_string(p.id);
  if (p.inliers_world.cols() == 0) return m;
  const Eigen::VectorXd& c = p.coefficients;
  switch (p.type) {
    case PrimitiveType::kPlane: {
      // The rectangle spanned by the OBB's two largest axes, at the OBB centre projected on the plane.
      const Eigen::Vector3d n = c.head<3>().normalized();
      const Eigen::Vector3d centre = p.obb.centre - (n.dot(p.obb.centre) + c(3)) * n;
      int thin = 0;
      p.obb.half_extents_m.minCoeff(&thin);
      std::vector<int> axes;
      for (int k = 0; k < 3; ++k)
        if (k != thin) axes.push_back(k);
      Eigen::Vector3d a = p.obb.rotation.col(axes[0]) * p.obb.half_extents_m(axes[0]);
      Eigen::Vector3d b = p.obb.rotation.col(axes[1]) * p.obb.half_extents_m(axes[1]);
      // The quad faces where the fitted normal points (towards the sensor): a PCA axis's sign is
      // arbitrary, and half the planes faced away (a viewer that culls back faces hid them).
      if (a.cross(b).dot(n) < 0) std::swap(a, b);
      const Eigen::Vector3d corners[4] = {centre - a - b, centre + a - b, centre + a + b, centre - a + b};
      for (const Eigen::Vector3d& corner : corners) m.vertices.push_back(corner.cast<float>());
      m.triangles = {{0, 1, 2}, {0, 2, 3}};
      break;
    }
    case PrimitiveType::kCylinder: {
      const Eigen::Vector3d origin = c.head<3>(), axis = c.segment<3>(3).normalized();
      double lo, hi;
      Extent(p, origin, axis, &lo, &hi);
      Revolve(origin, axis, lo, hi, c(6), c(6), segments, &m);
      break;
    }
    case PrimitiveType::kCone: {
      const Eigen::Vector3d apex = c.head<3>(), axis = c.segment<3>(3).normalized();
      double lo, hi;
      Extent(p, apex, axis, &lo, &hi);
      lo = std::max(lo, 0.0);
      Revolve(apex, axis, lo, hi, lo * std::tan(c(6)), hi * std::tan(c(6)), segments, &m);
      break;
    }
    case PrimitiveType::kSphere: {
      const Eigen::Vector3d centre = c.head<3>();
      const double r = c(3);
      const int stacks = segments / 2;
      for (int i = 0; i <= stacks; ++i) {
        const double phi = M_PI * i / stacks;
        for (int k = 0; k < segments; ++k) {
          const double a = 2 * M_PI * k / segments;
          m.vertices.push_back(
              (centre + r * Eigen::Vector3d(std::sin(phi) * std::cos(a), std::sin(phi) * std::sin(a), std::cos(phi)))
                  .cast<float>());
        }
      }
      for (int i = 0; i < stacks; ++i)
        for (int k = 0; k < segments; ++k) {
          const int k1 = (k + 1) % segments;
          const int a = i * segments + k, b = i * segments + k1, cc = (i + 1) * segments + k1, d = (i + 1) * segments + k;
          // Counter-clockwise seen from outside (phi runs down from +z): the faces point outward.
          m.triangles.emplace_back(a, cc, b);
          m.triangles.emplace_back(a, d, cc);
        }
      break;
    }
    default:
      break;
  }
  return m;
}

bool WriteGlb(const std::vector<TriangleMesh>& meshes, const std::string& path, std::string* error) {
  std::vector<const TriangleMesh*> used;
  for (const auto& m : meshes)
    if (!m.triangles.empty()) used.push_back(&m);
  aiScene scene;  // owns everything assigned below; its destructor frees it
  scene.mRootNode = new aiNode("primitives");
  // glTF is y-up, the world z-up: the root turns z onto y (-90 degrees about x), so that viewers
  // stand the scene on its floor. The vertices stay in world coordinates.
  aiMatrix4x4::RotationX(static_cast<float>(-M_PI / 2), scene.mRootNode->mTransformation);
  const unsigned n = static_cast<unsigned>(std::max<size_t>(used.size(), 1));
  scene.mNumMaterials = n;
  scene.mMaterials = new aiMaterial*[n];
  scene.mNumMeshes = static_cast<unsigned>(used.size());
  scene.mMeshes = used.empty() ? nullptr : new aiMesh*[used.size()];
  // One child node per primitive, named as it is ("plane_12"): the exporter merges the meshes of
  // one node into one, and the primitives' names were lost.
  scene.mRootNode->mNumChildren = static_cast<unsigned>(used.size());
  scene.mRootNode->mChildren = used.empty() ? nullptr : new aiNode*[used.size()];
  if (used.empty()) scene.mMaterials[0] = new aiMaterial();
  for (unsigned i = 0; i < used.size(); ++i) {
    const TriangleMesh& src = *used[i];
    auto* material = new aiMaterial();
    const aiColor4D colour(src.rgb.x(), src.rgb.y(), src.rgb.z(), 1.0f);
    material->AddProperty(&colour, 1, AI_MATKEY_COLOR_DIFFUSE);
    material->AddProperty(&colour, 1, AI_MATKEY_BASE_COLOR);
    scene.mMaterials[i] = material;
    auto* mesh = new aiMesh();
    mesh->mName = src.name;
    mesh->mMaterialIndex = i;
    mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    mesh->mNumVertices = static_cast<unsigned>(src.vertices.size());
    mesh->mVertices = new aiVector3D[mesh->mNumVertices];
    for (unsigned k = 0; k < mesh->mNumVertices; ++k)
      mesh->mVertices[k] = aiVector3D(src.vertices[k].x(), src.vertices[k].y(), src.vertices[k].z());
    mesh->mNumFaces = static_cast<unsigned>(src.triangles.size());
    mesh->mFaces = new aiFace[mesh->mNumFaces];
    for (unsigned k = 0; k < mesh->mNumFaces; ++k) {
      mesh->mFaces[k].mNumIndices = 3;
      mesh->mFaces[k].mIndices = new unsigned[3]{static_cast<unsigned>(src.triangles[k].x()),
                                                 static_cast<unsigned>(src.triangles[k].y()),
                                                 static_cast<unsigned>(src.triangles[k].z())};
    }
    scene.mMeshes[i] = mesh;
    auto* node = new aiNode(src.name);
    node->mParent = scene.mRootNode;
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1]{i};
    scene.mRootNode->mChildren[i] = node;
  }
  Assimp::Exporter exporter;
  const std::string tmp = path + ".tmp";
  if (exporter.Export(&scene, "glb2", tmp) != AI_SUCCESS) {
    if (error) *error = std::string("assimp: ") + exporter.GetErrorString();
    return false;
  }
  std::filesystem::rename(tmp, path);
  return true;
}

}  // namespace primscene::cli
