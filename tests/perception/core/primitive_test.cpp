#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "primscene/perception/core/primitive.h"
#include "primscene/perception/core/cell_key.h"
#include "primscene/perception/core/key_index.h"

namespace primscene::perception {
namespace {

constexpr double kExtentTolM = 0.005;

Obb MakeBox(const Eigen::Vector3d& c, const Eigen::Matrix3d& R, const Eigen::Vector3d& h) {
  Obb b;
  b.centre = c;
  b.rotation = R;
  b.half_extents_m = h;
  return b;
}

TEST(Obb, PcaBoxOfRotatedBoxPoints) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 1, 0).normalized())).toRotationMatrix();
  const Eigen::Vector3d c(0.5, -0.2, 0.8), h(0.3, 0.2, 0.1);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix3Xf pts(3, 20000);
  for (int i = 0; i < pts.cols(); ++i)
    pts.col(i) = (c + R * Eigen::Vector3d(u(rng) * h.x(), u(rng) * h.y(), u(rng) * h.z())).cast<float>();
  const Obb b = Obb::FromPoints(pts);
  const double cerr = (b.centre - c).norm();
  const double herr = (b.half_extents_m - h).cwiseAbs().maxCoeff();
  double axis_err = 0;
  for (int k = 0; k < 3; ++k) axis_err = std::max(axis_err, 1 - std::abs(b.rotation.col(k).dot(R.col(k))));
  std::printf("[figure] PCA obb: centre error %.2f mm, half-extent error %.2f mm, axis 1-|cos| %.2e\n", cerr * 1e3,
              herr * 1e3, axis_err);
  EXPECT_LT(cerr, kExtentTolM);
  EXPECT_LT(herr, kExtentTolM);
  EXPECT_LT(axis_err, 1e-3);
  EXPECT_NEAR(b.rotation.determinant(), 1.0, 1e-9);
  for (int i = 0; i < pts.cols(); i += 97) EXPECT_TRUE(b.Contains(pts.col(i).cast<double>(), 1e-6));
}

TEST(Obb, EmptyPointsGiveZeroBox) {
  const Obb b = Obb::FromPoints(Eigen::Matrix3Xf(3, 0));
  EXPECT_EQ(b.half_extents_m, Eigen::Vector3d::Zero());
}

TEST(Obb, RotatedBoxesTouchMissByLessAndMoreThanEps) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d ha(0.1, 0.2, 0.3), hb(0.05, 0.05, 0.05);
  const Obb a = MakeBox({1, 2, 3}, R, ha);
  auto b_at = [&](double gap) { return MakeBox(a.centre + R.col(0) * (ha.x() + hb.x() + gap), R, hb); };
  EXPECT_TRUE(a.Intersects(b_at(0.0), 0.0));         // touching faces
  EXPECT_TRUE(a.Intersects(b_at(-0.01), 0.0));       // overlapping
  EXPECT_FALSE(a.Intersects(b_at(0.01), 0.0));       // apart, no eps
  EXPECT_TRUE(a.Intersects(b_at(0.008), 0.005));     // gap < 2 eps: both boxes grow by eps
  EXPECT_FALSE(a.Intersects(b_at(0.05), 0.005));     // gap > 2 eps
  EXPECT_EQ(a.Intersects(b_at(0.008), 0.005), b_at(0.008).Intersects(a, 0.005));  // symmetric
}

TEST(Obb, VertexTowardsFace) {
  // B turned 45 degrees about z: its vertical edge points at A's +x face.
  const Obb a = MakeBox({0, 0, 0}, Eigen::Matrix3d::Identity(), {0.5, 0.5, 0.5});
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  auto b_at = [&](double gap) { return MakeBox({0.5 + 0.5 * std::sqrt(2.0) + gap, 0, 0}, R, {0.5, 0.5, 0.5}); };
  EXPECT_TRUE(a.Intersects(b_at(0.0), 0.0));
  EXPECT_TRUE(a.Intersects(b_at(0.02), 0.015));  // closes 0.015 + 0.015 * sqrt 2 > 0.02
  EXPECT_FALSE(a.Intersects(b_at(0.1), 0.01));
}

TEST(Obb, EdgeEdgeSeparation) {
  // Two long thin boxes crossing like an X in different heights: z separates them (a face axis of
  // both); and a skew pair separated along the rods' common normal, which is also one of B's face
  // axes (EdgeEdgeAxisAloneSeparates has a pair that only a cross-product axis separates).
  const Obb a = MakeBox({0, 0, 0}, Eigen::Matrix3d::Identity(), {1.0, 0.05, 0.05});
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(a.Intersects(MakeBox({0, 0, 0.09}, Rz, {1.0, 0.05, 0.05}), 0.0));
  EXPECT_FALSE(a.Intersects(MakeBox({0, 0, 0.11}, Rz, {1.0, 0.05, 0.05}), 0.0));
  // Skew rods: B along (0,1,1)/sqrt2, offset along x cross b = the common normal.
  const Eigen::Vector3d bdir = Eigen::Vector3d(0, 1, 1).normalized();
  Eigen::Matrix3d Rb;
  Rb.col(0) = bdir;
  Rb.col(1) = Eigen::Vector3d::UnitX();
  Rb.col(2) = Rb.col(0).cross(Rb.col(1));
  const Eigen::Vector3d n = Eigen::Vector3d::UnitX().cross(bdir).normalized();
  // Along n both rods' cross sections are diamonds/squares; half-thickness along n:
  const double ra = 0.05 * (std::abs(n.y()) + std::abs(n.z()));
  const double rb = 0.05 * std::abs(Rb.col(2).dot(n));
  EXPECT_TRUE(a.Intersects(MakeBox(n * (ra + rb - 0.001), Rb, {1.0, 0.05, 0.05}), 0.0));
  EXPECT_FALSE(a.Intersects(MakeBox(n * (ra + rb + 0.001), Rb, {1.0, 0.05, 0.05}), 0.0));
}

TEST(Obb, EdgeEdgeAxisAloneSeparates) {
  // Rods along x and along y, each turned 45 degrees about its own length, one above the other:
  // their nearest edges cross, and only x cross y = z separates them (each reaches
  // 0.05 sqrt 2 along z), which none of the six face axes does: a test of the face axes alone
  // would call them intersecting.
  const Eigen::Matrix3d Ra = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d Rb = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                             Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d h(1.0, 0.05, 0.05);  // long along each box's own first axis
  const Obb a = MakeBox({0, 0, 0}, Ra, h);
  auto b_at = [&](double dz) { return MakeBox({0, 0, dz}, Rb, h); };
  const double reach = 2 * 0.05 * std::sqrt(2.0);  // both rods' half-reach along z
  // The guard: no face axis separates the separated pair.
  const Obb b = b_at(reach + 0.01);
  auto face_separates = [&](const Eigen::Vector3d& axis) {
    auto radius = [&](const Obb& o) {
      return o.half_extents_m.x() * std::abs(o.rotation.col(0).dot(axis)) +
             o.half_extents_m.y() * std::abs(o.rotation.col(1).dot(axis)) +
             o.half_extents_m.z() * std::abs(o.rotation.col(2).dot(axis));
    };
    return std::abs((b.centre - a.centre).dot(axis)) > radius(a) + radius(b);
  };
  for (int i = 0; i < 3; ++i) {
    EXPECT_FALSE(face_separates(a.rotation.col(i))) << "a's face axis " << i;
    EXPECT_FALSE(face_separates(b.rotation.col(i))) << "b's face axis " << i;
  }
  EXPECT_FALSE(a.Intersects(b, 0.0));
  EXPECT_TRUE(a.Intersects(b_at(reach - 0.01), 0.0));
  EXPECT_TRUE(a.Intersects(b, 0.006));   // eps grows each cross section's half-diagonal by eps sqrt 2
  EXPECT_FALSE(a.Intersects(b, 0.003));
}

TEST(Primitive, GeometricCentroids) {
  Eigen::Matrix3Xf pts(3, 2);
  pts.col(0) = Eigen::Vector3f(0, 0, 0.1);
  pts.col(1) = Eigen::Vector3f(0.2, 0, 0.3);
  Eigen::VectorXd plane(4);
  plane << 0, 0, 1, -0.2;  // z = 0.2
  EXPECT_NEAR((GeometricCentroid(PrimitiveType::kPlane, plane, pts) - Eigen::Vector3d(0.1, 0, 0.2)).norm(), 0, 1e-6);
  Eigen::VectorXd cyl(7);
  cyl << 0, 0, 0, 0, 0, 1, 0.1;
  EXPECT_NEAR((GeometricCentroid(PrimitiveType::kCylinder, cyl, pts) - Eigen::Vector3d(0, 0, 0.2)).norm(), 0, 1e-6);
  Eigen::VectorXd sph(4);
  sph << 1, 2, 3, 0.5;
  EXPECT_EQ(GeometricCentroid(PrimitiveType::kSphere, sph, pts), Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR(DistanceToModel(PrimitiveType::kCylinder, cyl, {0.3, 0, 5}), 0.2, 1e-12);
  Eigen::VectorXd cone(7);
  cone << 0, 0, 0, 0, 0, 1, M_PI / 4;
  EXPECT_NEAR(DistanceToModel(PrimitiveType::kCone, cone, {1, 0, 1}), 0, 1e-12);
  EXPECT_NEAR(DistanceToModel(PrimitiveType::kCone, cone, {0, 0, 1}), std::sqrt(0.5), 1e-12);
}


// FinalizeGeometry folds the box, both centroids and the RMS into three passes: each field is
// still exactly what its own function gives, for every type, on noisy points and on none.
TEST(Primitive, FinalizeGeometryEqualsTheSeparateFunctions) {
  std::mt19937_64 rng(11);
  std::normal_distribution<float> noise(0.f, 0.01f);
  Eigen::Matrix3Xf pts(3, 500);
  for (int i = 0; i < pts.cols(); ++i)
    pts.col(i) = Eigen::Vector3f(0.3f * std::cos(0.01f * i), 0.3f * std::sin(0.01f * i), 0.002f * i) +
                 Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
  Eigen::VectorXd plane(4), cyl(7), sph(4), cone(7), wrong(3);
  plane << 0, 0.6, 0.8, -0.2;
  cyl << 0.01, -0.02, 0.5, 0, 0, 1, 0.3;
  sph << 0.1, 0.2, 0.3, 0.4;
  cone << 0, 0, -0.4, 0, 0, 1, 0.6;
  wrong << 1, 2, 3;
  const std::vector<std::pair<PrimitiveType, Eigen::VectorXd>> models = {{PrimitiveType::kPlane, plane},
                                                                          {PrimitiveType::kCylinder, cyl},
                                                                          {PrimitiveType::kSphere, sph},
                                                                          {PrimitiveType::kCone, cone},
                                                                          {PrimitiveType::kCylinder, wrong}};
  for (const Eigen::Index n : {Eigen::Index{500}, Eigen::Index{1}, Eigen::Index{0}})
    for (const auto& [type, k] : models) {
      Primitive p;
      p.type = type;
      p.coefficients = k;
      p.inliers_world = pts.leftCols(n);
      FinalizeGeometry(&p);
      const Obb box = Obb::FromPoints(p.inliers_world);
      const std::string what = std::string(ToString(type)) + " with " + std::to_string(k.size()) +
                               " coefficients, " + std::to_string(n) + " points";
      EXPECT_EQ(p.obb.centre, box.centre) << what;
      EXPECT_EQ(p.obb.rotation, box.rotation) << what;
      EXPECT_EQ(p.obb.half_extents_m, box.half_extents_m) << what;
      EXPECT_EQ(p.obb.variance_m2, box.variance_m2) << what;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (Eigen::Index j = 0; j < n; ++j) mean += pts.col(j).cast<double>();
      if (n > 0) mean /= static_cast<double>(n);
      EXPECT_EQ(p.visual_centroid, mean) << what;
      EXPECT_EQ(p.geometric_centroid, GeometricCentroid(type, k, p.inliers_world)) << what;
      EXPECT_EQ(p.rms_error_m, RmsDistance(type, k, p.inliers_world)) << what;
    }
}
}  // namespace
}  // namespace primscene::perception

namespace primscene::perception {
namespace {

// KeyIndex: indices in order of first appearance, the same index on every later look-up, through
// many doublings of the table (from 2 slots to 2^15).
TEST(KeyIndex, DenseIndicesInOrderOfFirstAppearance) {
  KeyIndex index(1);
  std::vector<uint64_t> keys;
  for (uint64_t k = 0; k < 10000; ++k) keys.push_back(PackCellKey(static_cast<int64_t>(k % 97) - 40, k / 97, -3));
  for (size_t i = 0; i < keys.size(); ++i) {
    bool inserted = false;
    EXPECT_EQ(index.FindOrInsert(keys[i], &inserted), i);
    EXPECT_TRUE(inserted);
  }
  for (size_t i = keys.size(); i-- > 0;) {
    bool inserted = true;
    EXPECT_EQ(index.FindOrInsert(keys[i], &inserted), i);
    EXPECT_FALSE(inserted);
  }
  EXPECT_EQ(index.size(), keys.size());
  EXPECT_EQ(index.keys(), keys);
}

}  // namespace
}  // namespace primscene::perception
