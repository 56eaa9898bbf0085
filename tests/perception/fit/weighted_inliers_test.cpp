// NormalWeightedInliers against PCL's own SampleConsensusModelCylinder / Cone::selectWithinDistance:
// the same inliers, in the same order, for models near and off noisy cylinders and cones whose
// normals straddle the angle limit (and some that point inwards), so that both the bounds and
// the exact acos path decide points.
#include "primscene/perception/fit/weighted_inliers.h"

#include <gtest/gtest.h>

#include <pcl/sample_consensus/sac_model_cone.h>
#include <pcl/sample_consensus/sac_model_cylinder.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <vector>

namespace primscene::perception {
namespace {

constexpr double kThreshold = 0.006, kWeight = 0.1;  // fit.ransac's defaults

struct Scene {
  pcl::PointCloud<pcl::PointXYZ>::Ptr points{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::PointCloud<pcl::Normal>::Ptr normals{new pcl::PointCloud<pcl::Normal>};
  std::vector<int> all;
};

// A cylinder (radius 0.05) or a cone (half-angle 0.4 rad) along z through (0.1, -0.2, 1), sampled
// with 2 mm noise; each normal the true one turned by up to 0.12 rad (the weighted angle limit is
// 0.06 rad), a tenth of them flipped; plus clutter round it.
Scene MakeScene(PrimitiveType type, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.002);
  Scene s;
  const Eigen::Vector3d base(0.1, -0.2, 1.0);
  for (int j = 0; j < 4000; ++j) {
    const double phi = 2 * M_PI * u(rng), t = 0.02 + 0.2 * u(rng);
    const Eigen::Vector3d radial(std::cos(phi), std::sin(phi), 0);
    Eigen::Vector3d p, n;
    if (type == PrimitiveType::kCylinder) {
      p = base + t * Eigen::Vector3d::UnitZ() + 0.05 * radial;
      n = radial;
    } else {
      const double h = 0.4;
      p = base + t * Eigen::Vector3d::UnitZ() + t * std::tan(h) * radial;
      n = (std::cos(h) * radial - std::sin(h) * Eigen::Vector3d::UnitZ()).normalized();
    }
    if (j % 10 == 9) p = base + Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng)) * 0.4;  // clutter
    p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    const Eigen::Vector3d turn_axis = n.unitOrthogonal();
    n = Eigen::AngleAxisd(0.12 * u(rng), Eigen::AngleAxisd(2 * M_PI * u(rng), n) * turn_axis) * n;
    if (j % 10 == 3) n = -n;
    pcl::PointXYZ q;
    q.getVector3fMap() = p.cast<float>();
    pcl::Normal m;
    m.getNormalVector3fMap() = n.cast<float>();
    m.curvature = 0;
    s.points->push_back(q);
    s.normals->push_back(m);
    s.all.push_back(j);
  }
  return s;
}

template <typename PclModel>
void ExpectSameAsPcl(PrimitiveType type, const Scene& s, const Eigen::VectorXf& k, int* total_inliers) {
  PclModel model(s.points);
  model.setInputNormals(s.normals);
  model.setNormalDistanceWeight(kWeight);
  model.setIndices(s.all);
  pcl::Indices pcl_inliers;
  model.selectWithinDistance(k, kThreshold, pcl_inliers);
  const std::vector<int> ours = NormalWeightedInliers(type, *s.points, *s.normals, k, s.all, kThreshold, kWeight);
  ASSERT_EQ(ours.size(), pcl_inliers.size()) << "model " << k.transpose();
  for (size_t j = 0; j < ours.size(); ++j) ASSERT_EQ(ours[j], pcl_inliers[j]) << "model " << k.transpose();
  *total_inliers += static_cast<int>(ours.size());
}

// 40 models in PCL's layout about the scene's true one: the first 20 near it (2 mm, 2 mrad), the
// rest off it (2 cm, 20 mrad). The cylinder's axis point may lie anywhere along the axis; every
// fourth cone's axis points the other way, as PCL's cones may.
template <typename PclModel>
int CompareOnModelsAbout(PrimitiveType type, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Scene s = MakeScene(type, rng);
  std::normal_distribution<double> off(0, 1);
  const bool cone = type == PrimitiveType::kCone;
  int total = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const double spread = trial < 20 ? 0.002 : 0.02;
    Eigen::Vector3f axis =
        (Eigen::Vector3d::UnitZ() + spread * Eigen::Vector3d(off(rng), off(rng), off(rng))).normalized().cast<float>();
    if (cone && trial % 4 == 1) axis = -axis;
    Eigen::VectorXf k(7);
    k << static_cast<float>(0.1 + spread * off(rng)), static_cast<float>(-0.2 + spread * off(rng)),
        static_cast<float>(1.0 + (cone ? spread : 0.05) * off(rng)), axis,
        static_cast<float>(cone ? 0.4 + 2 * spread * off(rng) : 0.05 + spread * off(rng));
    ExpectSameAsPcl<PclModel>(type, s, k, &total);
  }
  return total;
}

TEST(NormalWeightedInliers, SameAsPclForCylinders) {
  const int total = CompareOnModelsAbout<pcl::SampleConsensusModelCylinder<pcl::PointXYZ, pcl::Normal>>(PrimitiveType::kCylinder, 11);
  EXPECT_GT(total, 10000);  // about half of the 3,600 surface points are inliers of the near models
}

TEST(NormalWeightedInliers, SameAsPclForCones) {
  const int total = CompareOnModelsAbout<pcl::SampleConsensusModelCone<pcl::PointXYZ, pcl::Normal>>(PrimitiveType::kCone, 12);
  EXPECT_GT(total, 10000);
}

// A model outside the limits PCL's model was given gets no inliers from either; inside, the same.
TEST(NormalWeightedInliers, LimitsRefuseModelsAsPclDoes) {
  std::mt19937_64 rng(14);
  const Scene cylinder = MakeScene(PrimitiveType::kCylinder, rng), cone = MakeScene(PrimitiveType::kCone, rng);
  Eigen::VectorXf kc(7), kn(7);
  kc << 0.1f, -0.2f, 1.0f, 0.f, 0.f, 1.f, 0.05f;
  kn << 0.1f, -0.2f, 1.0f, 0.f, 0.f, 1.f, 0.4f;
  for (const double min_limit : {0.01, 0.06}) {  // the cylinder's radius 0.05 inside, then below
    pcl::SampleConsensusModelCylinder<pcl::PointXYZ, pcl::Normal> model(cylinder.points);
    model.setInputNormals(cylinder.normals);
    model.setNormalDistanceWeight(kWeight);
    model.setIndices(cylinder.all);
    model.setRadiusLimits(min_limit, 0.5);
    pcl::Indices pcl_inliers;
    model.selectWithinDistance(kc, kThreshold, pcl_inliers);
    AxialModelLimits limits;
    limits.min_radius_m = min_limit;
    limits.max_radius_m = 0.5;
    const auto ours = NormalWeightedInliers(PrimitiveType::kCylinder, *cylinder.points, *cylinder.normals, kc,
                                            cylinder.all, kThreshold, kWeight, limits);
    EXPECT_EQ(std::vector<int>(pcl_inliers.begin(), pcl_inliers.end()), ours) << "min radius " << min_limit;
    EXPECT_EQ(ours.empty(), min_limit > 0.05);
  }
  for (const double max_limit : {1.0, 0.3}) {  // the cone's half-angle 0.4 inside, then above
    pcl::SampleConsensusModelCone<pcl::PointXYZ, pcl::Normal> model(cone.points);
    model.setInputNormals(cone.normals);
    model.setNormalDistanceWeight(kWeight);
    model.setIndices(cone.all);
    model.setMinMaxOpeningAngle(0.1, max_limit);
    pcl::Indices pcl_inliers;
    model.selectWithinDistance(kn, kThreshold, pcl_inliers);
    AxialModelLimits limits;
    limits.min_half_angle_rad = 0.1;
    limits.max_half_angle_rad = max_limit;
    const auto ours =
        NormalWeightedInliers(PrimitiveType::kCone, *cone.points, *cone.normals, kn, cone.all, kThreshold, kWeight, limits);
    EXPECT_EQ(std::vector<int>(pcl_inliers.begin(), pcl_inliers.end()), ours) << "max half-angle " << max_limit;
    EXPECT_EQ(ours.empty(), max_limit < 0.4);
  }
}

// The four-at-a-time path against the scalar loop: the same inliers in the same order, for models
// near and off the scene's surface (every index count modulo 4, down to none), with NaN points
// and normals among them, and with a normal weight at which every point's angle needs PCL's own
// terms (weight 0.5: the bounds then rarely decide).
TEST(NormalWeightedInliers, FourAtATimeIsTheScalarLoop) {
  std::mt19937_64 rng(15);
  std::normal_distribution<double> off(0, 1);
  long compared = 0, kept = 0;
  for (const PrimitiveType type : {PrimitiveType::kCylinder, PrimitiveType::kCone}) {
    Scene s = MakeScene(type, rng);
    for (int j = 0; j < 4000; j += 97) (*s.points)[j].x = std::numeric_limits<float>::quiet_NaN();
    for (int j = 5; j < 4000; j += 89) (*s.normals)[j].normal_y = std::numeric_limits<float>::quiet_NaN();
    const bool cone = type == PrimitiveType::kCone;
    for (int trial = 0; trial < 30; ++trial) {
      const double spread = trial < 15 ? 0.002 : 0.02;
      const Eigen::Vector3f axis =
          (Eigen::Vector3d::UnitZ() + spread * Eigen::Vector3d(off(rng), off(rng), off(rng))).normalized().cast<float>();
      Eigen::VectorXf k(7);
      k << static_cast<float>(0.1 + spread * off(rng)), static_cast<float>(-0.2 + spread * off(rng)),
          static_cast<float>(1.0 + (cone ? spread : 0.05) * off(rng)), (trial % 4 == 1 && cone ? -axis : axis),
          static_cast<float>(cone ? 0.4 + 2 * spread * off(rng) : 0.05 + spread * off(rng));
      for (const double weight : {kWeight, 0.5}) {
        const size_t count = static_cast<size_t>(trial) < 8 ? static_cast<size_t>(trial) : s.all.size() - trial % 4;
        const std::vector<int> part(s.all.begin(), s.all.begin() + static_cast<std::ptrdiff_t>(count));
        const auto four = NormalWeightedInliers(type, *s.points, *s.normals, k, part, kThreshold, weight, {}, true);
        const auto plain = NormalWeightedInliers(type, *s.points, *s.normals, k, part, kThreshold, weight, {}, false);
        ASSERT_EQ(four, plain) << ToString(type) << " model " << k.transpose() << " weight " << weight << " count " << count;
        compared += static_cast<long>(count);
        kept += static_cast<long>(plain.size());
      }
    }
  }
  std::printf("[figure] %ld points compared, %ld inliers\n", compared, kept);
  EXPECT_GT(kept, 8000);
}

TEST(NormalWeightedInliers, OtherTypesAndBadCoefficientsGiveNone) {
  std::mt19937_64 rng(13);
  const Scene s = MakeScene(PrimitiveType::kCylinder, rng);
  Eigen::VectorXf k(7);
  k << 0.1f, -0.2f, 1.0f, 0.f, 0.f, 1.f, 0.05f;
  EXPECT_TRUE(NormalWeightedInliers(PrimitiveType::kPlane, *s.points, *s.normals, k, s.all, kThreshold, kWeight).empty());
  EXPECT_TRUE(NormalWeightedInliers(PrimitiveType::kCylinder, *s.points, *s.normals, Eigen::VectorXf::Zero(4), s.all,
                                    kThreshold, kWeight).empty());
  EXPECT_FALSE(NormalWeightedInliers(PrimitiveType::kCylinder, *s.points, *s.normals, k, s.all, kThreshold, kWeight).empty());
}

}  // namespace
}  // namespace primscene::perception
