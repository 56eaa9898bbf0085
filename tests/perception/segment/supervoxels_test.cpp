// ExtractSupervoxels (segment.lccp's own supervoxels) against PCL's SupervoxelClustering on
// analytic clouds: the analytic tabletop, and sparse random clouds, whose isolated voxels, seeds
// thinned by PCL's min_points rule and seed cells that pick the same voxel exercise the corners of
// PCL's algorithm. The rendered frames' comparison is in rendered_frames_test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <string>

#include "primscene/perception/preprocess/preprocess.h"
#include "primscene/perception/segment/supervoxels.h"
#include "supervoxels_compare.h"
#include "synthetic_scene.h"

namespace primscene::perception {
namespace {

using Cloud = pcl::PointCloud<Supervoxels::Point>;

SupervoxelParams Params(float voxel, float seed, float colour = 0.f, bool refine = false) {
  SupervoxelParams p;
  p.voxel_resolution = voxel;
  p.seed_resolution = seed;
  p.color_importance = colour;
  p.refine = refine;
  return p;
}

void Compare(const SupervoxelInput& in, const SupervoxelParams& p, const std::string& where, size_t* supervoxels) {
  const Supervoxels own = ExtractSupervoxels(*in.cloud, in.normals.get(), p);
  const Supervoxels pcl = ExtractSupervoxelsPcl(in.cloud, in.normals, p);
  test::ExpectSameSupervoxels(own, pcl, where);
  *supervoxels += own.clusters.size();
}

TEST(OwnSupervoxels, ArePclsOnTheAnalyticTabletop) {
  const PreprocessedCloud pre = test::PreprocessedTabletop(0.002, 7);
  size_t supervoxels = 0;
  for (bool normals : {true, false}) {
    const SupervoxelInput in = SupervoxelInputOf(pre, normals);
    ASSERT_EQ(in.normals != nullptr, normals);
    const std::string with = normals ? "input normals" : "PCL's voxel normals";
    Compare(in, Params(0.0125f, 0.05f), "segment.lccp's resolutions, " + with, &supervoxels);
    Compare(in, Params(0.0075f, 0.03f), "PCL's example resolutions, " + with, &supervoxels);
    Compare(in, Params(0.004f, 0.05f, 0.5f), "fine voxels, colour, " + with, &supervoxels);
    Compare(in, Params(0.0125f, 0.05f, 0.f, true), "refined, " + with, &supervoxels);
  }
  std::printf("[figure] own supervoxels equal PCL's on the analytic tabletop: 8 variants, %zu supervoxels\n",
              supervoxels);
  EXPECT_GT(supervoxels, 8u * 50);
}

TEST(OwnSupervoxels, ArePclsOnSparseRandomClouds) {
  std::mt19937_64 rng(11);
  size_t supervoxels = 0;
  for (int trial = 0; trial < 20; ++trial) {
    std::uniform_real_distribution<float> coord(-0.2f + 0.01f * trial, 0.25f);
    std::uniform_int_distribution<int> channel(0, 255);
    std::normal_distribution<float> tilt(0.f, 0.3f);
    const SupervoxelInput in{Cloud::Ptr(new Cloud), pcl::PointCloud<pcl::Normal>::Ptr(new pcl::PointCloud<pcl::Normal>), nullptr};
    const int points = 100 + 40 * trial;
    for (int i = 0; i < points; ++i) {
      Supervoxels::Point p;
      p.x = coord(rng);
      p.y = coord(rng);
      p.z = coord(rng) * 0.5f;
      p.r = static_cast<std::uint8_t>(channel(rng));
      p.g = static_cast<std::uint8_t>(channel(rng));
      p.b = static_cast<std::uint8_t>(channel(rng));
      in.cloud->push_back(p);
      pcl::Normal n(tilt(rng), tilt(rng), 1.f);
      n.data_n[3] = 0.f;
      if (i % 17 == 0) n.normal_x = std::numeric_limits<float>::quiet_NaN();  // a voxel with no normal
      in.normals->push_back(n);
    }
    const std::string where = "random cloud " + std::to_string(trial);
    Compare(in, Params(0.0125f, 0.05f, 0.1f), where + ", input normals", &supervoxels);
    const SupervoxelInput bare{in.cloud, nullptr, nullptr};
    Compare(bare, Params(0.02f, 0.06f), where + ", PCL's voxel normals", &supervoxels);
    Compare(in, Params(0.0125f, 0.04f, 0.f, true), where + ", refined", &supervoxels);
  }
  std::printf("[figure] own supervoxels equal PCL's on 20 sparse random clouds x 3 variants: %zu supervoxels\n",
              supervoxels);
  EXPECT_GT(supervoxels, 40u);
}

// Cluster normals (segment.lccp's clustering_normals = fine): the voxels grow by them, so the
// partition is the one those normals alone give, and each supervoxel's normal is the mean of its
// voxels' own normals. Random tilts as cluster normals over a flat floor whose own normals are all
// straight up: the supervoxels then lie as the tilts put them and all point straight up.
TEST(ClusterNormals, GrowTheSupervoxelsWhileTheirNormalsStayTheOwnNormalsMean) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> coord(-0.3f, 0.3f);
  std::normal_distribution<float> tilt(0.f, 0.6f);
  const SupervoxelInput in{Cloud::Ptr(new Cloud), pcl::PointCloud<pcl::Normal>::Ptr(new pcl::PointCloud<pcl::Normal>),
                           pcl::PointCloud<pcl::Normal>::Ptr(new pcl::PointCloud<pcl::Normal>)};
  for (int i = 0; i < 6000; ++i) {
    Supervoxels::Point p;
    p.x = coord(rng);
    p.y = coord(rng);
    p.z = 0.f;
    in.cloud->push_back(p);
    pcl::Normal up(0.f, 0.f, 1.f), tilted(tilt(rng), tilt(rng), 1.f);
    up.data_n[3] = tilted.data_n[3] = 0.f;
    tilted.getNormalVector3fMap().normalize();
    in.normals->push_back(up);
    in.cluster_normals->push_back(tilted);
  }
  const SupervoxelParams p = Params(0.0125f, 0.05f);
  const Supervoxels split = ExtractSupervoxels(*in.cloud, in.normals.get(), p, in.cluster_normals.get());
  const Supervoxels by_tilts = ExtractSupervoxels(*in.cloud, in.cluster_normals.get(), p);
  const Supervoxels by_own = ExtractSupervoxels(*in.cloud, in.normals.get(), p);
  ASSERT_TRUE(split.ok && by_tilts.ok && by_own.ok) << split.reason << by_tilts.reason << by_own.reason;
  EXPECT_EQ(split.point_label, by_tilts.point_label);
  EXPECT_NE(split.point_label, by_own.point_label) << "the tilts must change the partition for the test to say anything";
  ASSERT_EQ(split.clusters.size(), by_tilts.clusters.size());
  int tilted = 0;
  for (const auto& [label, sv] : split.clusters) {
    EXPECT_EQ(sv->normal_.normal_x, 0.f) << label;
    EXPECT_EQ(sv->normal_.normal_y, 0.f) << label;
    EXPECT_EQ(sv->normal_.normal_z, 1.f) << label;
    const auto& t = by_tilts.clusters.at(label);
    EXPECT_EQ(sv->centroid_.x, t->centroid_.x) << label;
    EXPECT_EQ(sv->centroid_.y, t->centroid_.y) << label;
    tilted += t->normal_.normal_z < 0.999f;
  }
  EXPECT_GT(tilted, 0) << "the tilts' own supervoxel normals are not straight up";
  // Refined supervoxels take their normals from their own planes: cluster normals then only start the growth.
  const Supervoxels refined = ExtractSupervoxels(*in.cloud, in.normals.get(), Params(0.0125f, 0.05f, 0.f, true),
                                                 in.cluster_normals.get());
  EXPECT_TRUE(refined.ok) << refined.reason;
  // Without normals, or of another size, they are a reason, not a crash.
  const Supervoxels bare = ExtractSupervoxels(*in.cloud, nullptr, p, in.cluster_normals.get());
  EXPECT_FALSE(bare.ok);
  EXPECT_NE(bare.reason.find("cluster normals"), std::string::npos) << bare.reason;
  pcl::PointCloud<pcl::Normal> short_normals(*in.cluster_normals);
  short_normals.points.pop_back();
  const Supervoxels shorter = ExtractSupervoxels(*in.cloud, in.normals.get(), p, &short_normals);
  EXPECT_FALSE(shorter.ok);
  EXPECT_NE(shorter.reason.find("cluster normals"), std::string::npos) << shorter.reason;
}

// On the analytic tabletop the fine clustering normals leave fewer points in supervoxels of
// another object (the floor's supervoxels along a box's foot, a box's along the floor), and
// SupervoxelInputOf gives them only with fine normals in the cloud.
TEST(ClusterNormals, FineOnesMixFewerObjectsAtTheTabletopsContacts) {
  const PreprocessedCloud pre = test::PreprocessedTabletop(0.001, 5);
  ASSERT_EQ(pre.fine_normals.size(), pre.cloud->size());
  const SupervoxelInput fine = SupervoxelInputOf(pre, true, true);
  ASSERT_TRUE(fine.cluster_normals);
  EXPECT_FALSE(SupervoxelInputOf(pre, true, false).cluster_normals);
  EXPECT_FALSE(SupervoxelInputOf(pre, false, true).cluster_normals) << "no normals, no cluster normals";
  const SupervoxelParams p = Params(0.0125f, 0.05f);
  auto mixed_points = [&](const Supervoxels& s) {
    std::map<std::uint32_t, std::map<std::uint32_t, int>> labels;  // supervoxel -> object -> points
    for (size_t k = 0; k < pre.valid.size(); ++k)
      if (s.point_label[k]) labels[s.point_label[k]][(*pre.cloud)[static_cast<size_t>(pre.valid[k])].label]++;
    int mixed = 0;
    for (const auto& [sv, objects] : labels) {
      int total = 0, most = 0;
      for (const auto& [object, n] : objects) {
        total += n;
        most = std::max(most, n);
      }
      mixed += total - most;
    }
    return mixed;
  };
  const Supervoxels with_fine = ExtractSupervoxels(*fine.cloud, fine.normals.get(), p, fine.cluster_normals.get());
  const Supervoxels with_smoothed = ExtractSupervoxels(*fine.cloud, fine.normals.get(), p);
  ASSERT_TRUE(with_fine.ok && with_smoothed.ok);
  const int a = mixed_points(with_fine), b = mixed_points(with_smoothed);
  std::printf("[figure] points in supervoxels of another object: fine clustering normals %d, smoothed %d\n", a, b);
  EXPECT_LT(a, b * 3 / 4);
}

TEST(OwnSupervoxels, BadInputIsAReasonNotACrash) {
  const Cloud empty;
  Supervoxels s = ExtractSupervoxels(empty, nullptr, Params(0.0125f, 0.05f));
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.reason.find("no finite points"), std::string::npos) << s.reason;

  Cloud nan_only;
  Supervoxels::Point p;
  p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
  nan_only.push_back(p);
  s = ExtractSupervoxels(nan_only, nullptr, Params(0.0125f, 0.05f));
  EXPECT_FALSE(s.ok);
  ASSERT_EQ(s.point_label.size(), 1u);
  EXPECT_EQ(s.point_label[0], 0u);

  Cloud one;
  p.x = p.y = p.z = 0.5f;
  one.push_back(p);
  one.push_back(p);  // two points, one voxel, one supervoxel
  s = ExtractSupervoxels(one, nullptr, Params(0.0125f, 0.05f));
  ASSERT_TRUE(s.ok) << s.reason;
  EXPECT_EQ(s.clusters.size(), 1u);
  EXPECT_TRUE(s.adjacency.empty());
  EXPECT_EQ(s.point_label, (std::vector<std::uint32_t>{1, 1}));

  pcl::PointCloud<pcl::Normal> short_normals;
  s = ExtractSupervoxels(one, &short_normals, Params(0.0125f, 0.05f));
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.reason.find("normal cloud size"), std::string::npos) << s.reason;

  s = ExtractSupervoxels(one, nullptr, Params(0.0125f, 0.05f, 0.f, true));  // refined: still one
  ASSERT_TRUE(s.ok) << s.reason;
  EXPECT_EQ(s.clusters.size(), 1u);
}

}  // namespace
}  // namespace primscene::perception
