#include "primscene/perception/segment/sensor_frame.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>

namespace primscene::perception {
namespace {

uint32_t Bits(float x) {
  uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}
// The same float, any NaN counting as the same (Eigen's and the lanes' NaNs may differ in sign).
void ExpectSameFloat(float a, float b, const char* what, size_t i) {
  if (std::isnan(a) || std::isnan(b)) {
    EXPECT_TRUE(std::isnan(a) && std::isnan(b)) << what << " of point " << i;
  } else {
    EXPECT_EQ(Bits(a), Bits(b)) << what << " of point " << i << ": " << a << " vs " << b;
  }
}

// A room-sized random cloud with unit normals, some points and normals not finite, seen from a
// tilted pose: the four-at-a-time path gives Eigen's products to the bit, for every count modulo 4.
TEST(SensorFrame, FourAtATimeIsEigensProduct) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> coordinate(-4.f, 4.f), unit(-1.f, 1.f);
  std::uniform_int_distribution<int> one_in(0, 15);
  const Eigen::Isometry3f T_ws = Eigen::Translation3f(0.7f, -1.3f, 1.55f) *
                                 Eigen::AngleAxisf(0.9f, Eigen::Vector3f(0.3f, -0.5f, 0.8f).normalized());
  const Eigen::Isometry3f T_sw = T_ws.inverse();
  size_t compared = 0, valid = 0;
  for (const size_t n : {0u, 1u, 2u, 3u, 4u, 5u, 7u, 64u, 4099u}) {
    LabelledCloud cloud;
    pcl::PointCloud<pcl::Normal> normals;
    for (size_t i = 0; i < n; ++i) {
      LabelledPoint p;
      p.x = coordinate(rng);
      p.y = coordinate(rng);
      p.z = coordinate(rng);
      pcl::Normal nn;
      Eigen::Vector3f v(unit(rng), unit(rng), unit(rng));
      nn.getNormalVector3fMap() = v.normalized();
      nn.curvature = unit(rng);
      switch (one_in(rng)) {
        case 0: p.x = std::numeric_limits<float>::quiet_NaN(); break;
        case 1: nn.normal_x = std::numeric_limits<float>::quiet_NaN(); break;
        case 2: p.x = std::numeric_limits<float>::infinity(); break;
        case 3: p.y = std::numeric_limits<float>::quiet_NaN(); break;  // x finite: still carried (as NaN)
        default: break;
      }
      cloud.push_back(p);
      normals.push_back(nn);
    }
    pcl::PointCloud<pcl::PointXYZ> lanes, one;
    pcl::PointCloud<pcl::Normal> lanes_n, one_n;
    ToSensorFrame(cloud, normals, T_sw, &lanes, &lanes_n, true);
    ToSensorFrame(cloud, normals, T_sw, &one, &one_n, false);
    ASSERT_EQ(lanes.size(), n);
    ASSERT_EQ(one.size(), n);
    ASSERT_EQ(lanes_n.size(), n);
    for (size_t i = 0; i < n; ++i) {
      for (int c = 0; c < 4; ++c) ExpectSameFloat(lanes[i].data[c], one[i].data[c], "coordinate", i);
      for (int c = 0; c < 4; ++c) ExpectSameFloat(lanes_n[i].data_n[c], one_n[i].data_n[c], "normal", i);
      // Every normal keeps its curvature (a float of its own after data_n's padding).
      EXPECT_EQ(lanes_n[i].curvature, normals[i].curvature) << "point " << i;
      EXPECT_EQ(one_n[i].curvature, normals[i].curvature) << "point " << i;
      ++compared;
      if (std::isfinite(cloud[i].x) && std::isfinite(normals[i].normal_x)) {
        ++valid;
        // And Eigen's own expressions, written here.
        ExpectSameFloat(one[i].z, (T_sw * cloud[i].getVector3fMap())[2], "Eigen's z", i);
        ExpectSameFloat(one_n[i].normal_y, (T_sw.linear() * normals[i].getNormalVector3fMap())[1], "Eigen's normal y", i);
        if (std::isfinite(cloud[i].y)) {
          const Eigen::Vector3f back = T_ws * one[i].getVector3fMap();
          EXPECT_LT((back - cloud[i].getVector3fMap()).norm(), 1e-5f) << "point " << i;
        }
      } else {
        EXPECT_TRUE(std::isnan(one[i].x)) << "point " << i;
        EXPECT_TRUE(std::isnan(one_n[i].normal_x)) << "point " << i;
      }
    }
  }
  EXPECT_GT(valid, 3000u);
  EXPECT_GT(compared, valid + 300);
}

TEST(SensorFrame, SizesMustAgree) {
  LabelledCloud cloud;
  cloud.resize(3);
  pcl::PointCloud<pcl::Normal> normals;
  normals.resize(2);
  pcl::PointCloud<pcl::PointXYZ> xyz;
  pcl::PointCloud<pcl::Normal> out;
  EXPECT_THROW(ToSensorFrame(cloud, normals, Eigen::Isometry3f::Identity(), &xyz, &out), std::invalid_argument);
}

}  // namespace
}  // namespace primscene::perception
