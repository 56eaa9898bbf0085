#include "primscene/perception/preprocess/organized_normals.h"

#include <gtest/gtest.h>
#include <pcl/features/integral_image_normal.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "../segment/synthetic_scene.h"

namespace primscene::perception {
namespace {

double AngleDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::min(1.0, static_cast<double>(std::abs(a.normalized().dot(b.normalized()))))) * 180.0 / M_PI;
}
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
}

// The analytic tabletop (floor, two boxes, a cylinder) at 320 x 240 with 2 mm depth noise.
struct Frame {
  Eigen::Isometry3d T = test::DefaultCamera();
  LabelledCloud::Ptr cloud = test::RenderScene(test::SyntheticScene{}, T, 320, 240, 0.002, 7);
};

TEST(OrganizedNormals, FloorNormalsAreAccurateAndFaceTheSensor) {
  Frame f;
  pcl::PointCloud<pcl::Normal> normals;
  OrganizedGradientNormals(*f.cloud, f.T, {}, &normals);
  ASSERT_EQ(normals.size(), f.cloud->size());
  std::vector<double> err;
  for (size_t i = 0; i < f.cloud->size(); ++i) {
    const auto& p = (*f.cloud)[i];
    const auto& n = normals[i];
    if (p.label != test::kFloor || !std::isfinite(n.normal_x)) continue;
    EXPECT_NEAR(n.getNormalVector3fMap().norm(), 1.f, 1e-4f);
    EXPECT_GT(n.getNormalVector3fMap().dot(f.T.translation().cast<float>() - p.getVector3fMap()), 0.f)
        << "faces the sensor";
    err.push_back(AngleDeg(n.getNormalVector3fMap(), Eigen::Vector3f::UnitZ()));
  }
  ASSERT_GT(err.size(), 20000u);
  EXPECT_LT(Quantile(err, 0.5), 1.0);
  EXPECT_LT(Quantile(err, 0.9), 2.5);
}

// Same estimator as PCL's AVERAGE_3D_GRADIENT (run in the sensor frame as PCL needs): the same
// pixels get normals, and the normals agree; ours clamps the window at the image border where
// PCL mirrors the image, so they are close there, not equal.
TEST(OrganizedNormals, AgreesWithPclIntegralImageNormals) {
  Frame f;
  OrganizedNormalsParams params;
  pcl::PointCloud<pcl::Normal> ours;
  OrganizedGradientNormals(*f.cloud, f.T, params, &ours);

  pcl::PointCloud<pcl::PointXYZ>::Ptr sensor(new pcl::PointCloud<pcl::PointXYZ>);
  sensor->resize(f.cloud->size());
  sensor->width = f.cloud->width;
  sensor->height = f.cloud->height;
  sensor->is_dense = false;
  const Eigen::Isometry3f T_sw = f.T.inverse().cast<float>();
  for (size_t i = 0; i < f.cloud->size(); ++i) (*sensor)[i].getVector3fMap() = T_sw * (*f.cloud)[i].getVector3fMap();
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.AVERAGE_3D_GRADIENT);
  ne.setMaxDepthChangeFactor(static_cast<float>(params.max_depth_change_factor));
  ne.setNormalSmoothingSize(static_cast<float>(params.smoothing_size_px));
  ne.setBorderPolicy(ne.BORDER_POLICY_MIRROR);
  ne.setInputCloud(sensor);
  pcl::PointCloud<pcl::Normal> pcl_normals;
  ne.compute(pcl_normals);

  const Eigen::Matrix3f R = f.T.rotation().cast<float>();
  size_t both = 0, only_one = 0;
  std::vector<double> diff;
  for (size_t i = 0; i < ours.size(); ++i) {
    const bool a = std::isfinite(ours[i].normal_x), b = std::isfinite(pcl_normals[i].normal_x);
    if (a != b) ++only_one;
    if (!a || !b) continue;
    ++both;
    diff.push_back(AngleDeg(ours[i].getNormalVector3fMap(), R * pcl_normals[i].getNormalVector3fMap()));
  }
  ASSERT_GT(both, 40000u);
  EXPECT_LT(static_cast<double>(only_one), 0.005 * static_cast<double>(both)) << "the same depth-edge bands";
  EXPECT_LT(Quantile(diff, 0.5), 0.05);
  EXPECT_LT(Quantile(diff, 0.95), 0.5);
  EXPECT_LT(Quantile(diff, 0.99), 3.0);
  std::printf("ours vs PCL: median %.2f, p95 %.2f, p99 %.2f deg\n", Quantile(diff, 0.5), Quantile(diff, 0.95), Quantile(diff, 0.99));
}

// Two noise-free walls facing the sensor at the origin, z = 1 m left of image column 40 and 1.5 m
// from it on.
// A w x h cloud seen from the origin through pixels (u, v) on the rays ((u - 40) / 100,
// (v - 20) / 100, 1), at depth depth_of_column(u).
template <typename DepthOfColumn>
LabelledCloud Columns(int w, int h, DepthOfColumn&& depth_of_column) {
  LabelledCloud cloud;
  cloud.width = w;
  cloud.height = h;
  cloud.resize(static_cast<size_t>(w) * h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float z = depth_of_column(u);
      auto& p = cloud[static_cast<size_t>(v) * w + u];
      p.x = z * (u - 40) / 100.f;
      p.y = z * (v - 20) / 100.f;
      p.z = z;
    }
  return cloud;
}
LabelledCloud TwoWalls(int w, int h) {
  return Columns(w, h, [](int u) { return u < 40 ? 1.0f : 1.5f; });
}

// Two noise-free walls facing the sensor, 0.5 m apart in depth, meeting at image column 40: the
// window never reaches over the jump, so every normal is exact, and the pixels within 2 px of the
// jump get none (distance 2 or less: the jump's two columns and two more on each side).
TEST(OrganizedNormals, WindowStopsAtDepthEdges) {
  const int w = 80, h = 40;
  const LabelledCloud cloud = TwoWalls(w, h);
  pcl::PointCloud<pcl::Normal> normals;
  OrganizedGradientNormals(cloud, Eigen::Isometry3d::Identity(), {}, &normals);
  int with = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const auto& n = normals[static_cast<size_t>(v) * w + u];
      const bool near_edge = u >= 37 && u <= 42;
      if (near_edge) {
        EXPECT_FALSE(std::isfinite(n.normal_x)) << "u " << u << " v " << v;
        continue;
      }
      ASSERT_TRUE(std::isfinite(n.normal_x)) << "u " << u << " v " << v;
      EXPECT_LT(AngleDeg(n.getNormalVector3fMap(), Eigen::Vector3f::UnitZ()), 1e-3) << "u " << u << " v " << v;
      EXPECT_LT(n.normal_z, 0.f) << "faces the sensor at the origin";
      ++with;
    }
  EXPECT_EQ(with, (w - 6) * h);
}

// The same walls with lower edge distances: the near wall (u < 40) is the occluder's side of the
// jump, the far wall the cut-off side. With min_far_edge_distance_px 0.5 the far wall's pixels one
// and two columns from the jump get exact normals from their own small windows, which stay on their
// side, and the near wall's do not; with both at 0.5 (the pipeline's default) both sides do.
// The jump's two columns never get one. (On the first and last rows the clamped window has no
// vertical difference, as at the image border anywhere, so those are not checked.)
TEST(OrganizedNormals, PixelsNextToADepthEdgeGetNormalsFromTheirOwnSide) {
  const int w = 80, h = 40;
  const LabelledCloud cloud = TwoWalls(w, h);
  for (const bool near_too : {false, true}) {
    OrganizedNormalsParams params;
    params.min_far_edge_distance_px = 0.5;
    if (near_too) params.min_edge_distance_px = 0.5;
    pcl::PointCloud<pcl::Normal> normals;
    OrganizedGradientNormals(cloud, Eigen::Isometry3d::Identity(), params, &normals);
    for (int v = 1; v + 1 < h; ++v)
      for (int u = 36; u <= 43; ++u) {
        const auto& n = normals[static_cast<size_t>(v) * w + u];
        // 36: 3 px from the near wall's edge pixel (39); 37, 38: within 2 of it; 39, 40: the jump;
        // 41, 42, 43: the far wall, 1-3 px from its edge pixel (40).
        const bool expect = u == 36 || u >= 41 || (near_too && u <= 38);
        ASSERT_EQ(std::isfinite(n.normal_x), expect) << "near_too " << near_too << " u " << u << " v " << v;
        if (expect) {
          EXPECT_LT(AngleDeg(n.getNormalVector3fMap(), Eigen::Vector3f::UnitZ()), 1e-3) << "u " << u << " v " << v;
        }
      }
  }
}

// A noise-free crease seen from the origin: a wall at z = 1 m left of column 40 and, from it on, a
// face turning away at atan(1.5) = 56.3 deg (z = 1 + 1.5 x), the depth continuous across. The 10
// px window of a pixel 2-3 px right of the crease reaches over it and leans its normal towards
// the wall (7-12 deg); a 3 px window stays on the face and gives its normal exactly. Its normals
// (fine_normals) are written unnormalised, at the pixels that have a normal, zero elsewhere.
TEST(OrganizedNormals, FineWindowKeepsANarrowFaceNextToACrease) {
  const int w = 70, h = 40;
  const double k = 1.5;
  LabelledCloud cloud = Columns(w, h, [k](int u) {
    return u < 40 ? 1.0f : static_cast<float>(1.0 / (1.0 - k * (u - 40) / 100.0));
  });
  cloud[0].x = cloud[0].y = cloud[0].z = NAN;  // an invalid pixel: no normal of either kind
  const Eigen::Vector3f face = Eigen::Vector3f(static_cast<float>(k), 0, -1).normalized();
  OrganizedNormalsParams params;
  params.fine_smoothing_size_px = 3;
  pcl::PointCloud<pcl::Normal> normals;
  std::vector<Eigen::Vector3f> fine;
  OrganizedGradientNormals(cloud, Eigen::Isometry3d::Identity(), params, &normals, &fine);
  ASSERT_EQ(fine.size(), cloud.size());
  for (int u = 42; u <= 43; ++u) {
    const size_t i = static_cast<size_t>(20) * w + u;
    ASSERT_TRUE(std::isfinite(normals[i].normal_x));
    EXPECT_GT(AngleDeg(normals[i].getNormalVector3fMap(), face), 5.0) << "u " << u;
    ASSERT_GT(fine[i].norm(), 0.f);
    EXPECT_LT(AngleDeg(fine[i], face), 0.01) << "u " << u;
  }
  for (size_t i = 0; i < cloud.size(); ++i)
    EXPECT_EQ(fine[i].norm() > 0, std::isfinite(normals[i].normal_x)) << "pixel " << i;
  // The same normals with and without the fine ones; none asked for, none written.
  pcl::PointCloud<pcl::Normal> alone;
  OrganizedGradientNormals(cloud, Eigen::Isometry3d::Identity(), params, &alone);
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (std::isfinite(alone[i].normal_x)) {
      EXPECT_EQ(alone[i].getNormalVector3fMap(), normals[i].getNormalVector3fMap()) << "pixel " << i;
    }
  }
  std::vector<Eigen::Vector3f> untouched;
  params.fine_smoothing_size_px = 0;
  OrganizedGradientNormals(cloud, Eigen::Isometry3d::Identity(), params, &alone, &untouched);
  EXPECT_TRUE(untouched.empty());
}

// Two neighbouring pixels at a time (the default; the depth edges' marks four at a time) give the
// one-pixel loops' normals and fine normals to the bit: on the noisy tabletop (its boxes' depth
// jumps) with holes punched in it, cropped to widths of both parities (pairs across the image's
// last columns, windows clamped at its borders), with window sizes that let neighbours differ
// (the fine window larger than some edge-limited ones), with the two edge kinds apart and as one.
// (The box sums are exact in double for clouds like these, so their order does not show here;
// each lane's operations are the one-pixel code's anyway.)
TEST(OrganizedNormals, PixelPairsAreThePixelLoop) {
  Frame f;
  LabelledCloud holed = *f.cloud;
  std::mt19937 rng(11);
  std::uniform_int_distribution<size_t> pick(0, holed.size() - 1);
  for (int k = 0; k < 300; ++k) holed[pick(rng)].x = NAN;
  auto bits = [](float x) {
    uint32_t b;
    std::memcpy(&b, &x, sizeof b);
    return b;
  };
  size_t compared = 0, with_normal = 0;
  for (const int w : {320, 319, 37, 2, 1}) {
    LabelledCloud cloud;
    for (int v = 0; v < 240; ++v)
      for (int u = 0; u < w; ++u) cloud.push_back(holed[static_cast<size_t>(v) * 320 + u]);
    cloud.width = w;  // push_back left it one row
    cloud.height = 240;
    for (const double fine_size : {3.0, 4.5, 0.0}) {
      for (const double smoothing : {10.0, 7.0}) {
        OrganizedNormalsParams params;
        params.smoothing_size_px = smoothing;
        params.fine_smoothing_size_px = fine_size;
        params.min_edge_distance_px = 2;
        // The two edge kinds apart, and (with the larger windows) one kind as in PCL.
        params.min_far_edge_distance_px = smoothing == 10.0 ? 0.5 : 2.0;
        pcl::PointCloud<pcl::Normal> pairs, one;
        std::vector<Eigen::Vector3f> fine_pairs, fine_one;
        OrganizedGradientNormals(cloud, f.T, params, &pairs, &fine_pairs);
        params.pixel_pairs = false;
        OrganizedGradientNormals(cloud, f.T, params, &one, &fine_one);
        ASSERT_EQ(pairs.size(), one.size());
        ASSERT_EQ(fine_pairs.size(), fine_one.size());
        for (size_t i = 0; i < one.size(); ++i) {
          for (int c = 0; c < 4; ++c)
            ASSERT_EQ(bits(pairs[i].data_n[c]), bits(one[i].data_n[c]))
                << "w " << w << " fine " << fine_size << " smoothing " << smoothing << " pixel " << i << " entry " << c;
          with_normal += std::isfinite(one[i].normal_x) ? 1 : 0;
          ++compared;
        }
        for (size_t i = 0; i < fine_one.size(); ++i)
          for (int c = 0; c < 3; ++c)
            ASSERT_EQ(bits(fine_pairs[i][c]), bits(fine_one[i][c])) << "w " << w << " fine " << fine_size << " pixel " << i;
      }
    }
  }
  EXPECT_GT(with_normal, 200000u);
  EXPECT_GT(compared, with_normal);
}

TEST(OrganizedNormals, InvalidPixelsAndEmptyClouds) {
  LabelledCloud cloud;
  pcl::PointCloud<pcl::Normal> normals;
  OrganizedGradientNormals(cloud, Eigen::Isometry3d::Identity(), {}, &normals);
  EXPECT_TRUE(normals.empty());
  cloud.width = 20;
  cloud.height = 10;
  cloud.resize(200);
  for (auto& p : cloud) p.x = p.y = p.z = NAN;
  OrganizedGradientNormals(cloud, Eigen::Isometry3d::Identity(), {}, &normals);
  ASSERT_EQ(normals.size(), 200u);
  for (const auto& n : normals) EXPECT_FALSE(std::isfinite(n.normal_x));
}

}  // namespace
}  // namespace primscene::perception
