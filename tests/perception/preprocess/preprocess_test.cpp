#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "primscene/perception/preprocess/preprocess.h"

namespace primscene::perception {
namespace {

// An organized w x h "wall" (spacing in m, centred) at z = 1 in front of a sensor at the origin
// looking along +z; 40 x 30 at 1 cm by default.
LabelledCloud Wall(int w = 40, int h = 30, float spacing = 0.01f) {
  LabelledCloud c;
  c.width = w;
  c.height = h;
  c.resize(static_cast<size_t>(w) * h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      auto& p = c[static_cast<size_t>(v) * w + u];
      p.x = spacing * (u - w / 2);
      p.y = spacing * (v - h / 2);
      p.z = 1.0f;
    }
  c.is_dense = false;
  return c;
}

TEST(Preprocess, CropArmBoxesSubsampleAndNormals) {
  LabelledCloud c = Wall();
  c[0].x = c[0].y = c[0].z = NAN;
  PreprocessConfig config;
  config.subsample.step_px = 1;
  config.crop_sphere.enabled = true;
  config.crop_sphere.radius_m = 1.01;  // drops the wall's outer corners
  ArmBox arm;
  arm.T_world_box.translation() = Eigen::Vector3d(0.1, 0.0, 1.0);
  arm.half_extents_m = Eigen::Vector3d(0.02, 0.02, 0.02);
  const auto out = Preprocess(c, Eigen::Isometry3d::Identity(), {arm}, config);
  ASSERT_TRUE(out.organized);
  EXPECT_GT(out.removed_by_crop, 0);
  EXPECT_GT(out.removed_by_arm, 0);
  for (int i : out.valid) {
    const auto& p = (*out.cloud)[i];
    EXPECT_LE(p.getVector3fMap().norm(), 1.01f);
    EXPECT_FALSE(std::abs(p.x - 0.1f) < 0.029f && std::abs(p.y) < 0.029f);
    EXPECT_LT((*out.normals)[i].normal_z, -0.99f) << "normals face the sensor";
  }
  EXPECT_EQ(out.from_input[0], -1);
  config.subsample.step_px = 2;
  const auto half = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  EXPECT_EQ(half.cloud->width, 20u);
  EXPECT_EQ(half.cloud->height, 15u);
}

// The block mean at step 2 on a wall at 1 m with the sensor's pixel spacing there (2 mm): a block
// whose pixels all lie within the mean's distance of its first one (1 cm at 1 m) becomes their
// mean (the wall's depth noise, here +-4 mm per pixel, averages out; a NaN pixel is left out); a
// block with one pixel 1.5 cm behind keeps its first pixel, all or none, though that pixel still
// maps back to it (2.5 cm); a block whose first pixel is NaN stays NaN. With block_mean off each
// block is its first pixel, and the map-back is the same.
TEST(Preprocess, BlockMeanAveragesSmoothBlocksOnly) {
  LabelledCloud c = Wall(40, 30, 0.002f);
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 40; ++u) c[v * 40 + u].z += ((u + v) % 2 ? 0.004f : -0.004f);
  c[1 * 40 + 1].x = c[1 * 40 + 1].y = c[1 * 40 + 1].z = NAN;  // block (0, 0): three finite pixels
  c[0 * 40 + 5].z += 0.015f;                                   // block (2, 0): one pixel behind
  c[2 * 40 + 4].x = c[2 * 40 + 4].y = c[2 * 40 + 4].z = NAN;  // block (2, 1): its first pixel NaN
  PreprocessConfig config;
  config.subsample.step_px = 2;
  ASSERT_TRUE(config.subsample.block_mean);  // the default
  const auto out = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  ASSERT_EQ(out.cloud->width, 20u);
  auto block = [](const PreprocessedCloud& o, int bu, int bv) -> Eigen::Vector3f {
    return (*o.cloud)[bv * 20 + bu].getVector3fMap();
  };
  auto pixel = [&](int u, int v) -> Eigen::Vector3f { return c[v * 40 + u].getVector3fMap(); };
  EXPECT_LT((block(out, 0, 0) - (pixel(0, 0) + pixel(1, 0) + pixel(0, 1)) / 3.f).norm(), 1e-6f);
  const Eigen::Vector3f mean = (pixel(10, 10) + pixel(11, 10) + pixel(10, 11) + pixel(11, 11)) / 4.f;
  EXPECT_LT((block(out, 5, 5) - mean).norm(), 1e-6f);
  EXPECT_NEAR(block(out, 5, 5).z(), 1.0f, 1e-6f);
  EXPECT_LT((block(out, 2, 0) - pixel(4, 0)).norm(), 1e-7f);
  EXPECT_EQ(out.from_input[0 * 40 + 5], 2) << "the pixel behind maps back to its block";
  EXPECT_FALSE(std::isfinite(block(out, 2, 1).z()));
  // Pixel (5, 2), in block (2, 1) whose point is NaN: the nearest of the neighbouring blocks on its
  // side (right: (3, 1); above: (2, 0); both: (3, 0)) takes it (subsample.map_back_neighbours).
  const int right = 1 * 20 + 3, above = 0 * 20 + 2, both = 0 * 20 + 3;
  const int taken = out.from_input[2 * 40 + 5];
  EXPECT_TRUE(taken == right || taken == above || taken == both) << taken;
  for (int k : {right, above, both})
    EXPECT_LE((pixel(5, 2) - (*out.cloud)[taken].getVector3fMap()).norm(),
              (pixel(5, 2) - (*out.cloud)[k].getVector3fMap()).norm() + 1e-7f);
  config.subsample.block_mean = false;
  const auto first = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  EXPECT_LT((block(first, 5, 5) - pixel(10, 10)).norm(), 1e-7f);
  EXPECT_LT((block(first, 0, 0) - pixel(0, 0)).norm(), 1e-7f);
  EXPECT_EQ(first.from_input[0 * 40 + 5], 2);
  EXPECT_EQ(first.from_input[2 * 40 + 5], taken) << "blocks (3, 1), (2, 0), (3, 0) are smooth: their first pixels";
  config.subsample.map_back_neighbours = false;
  const auto own = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  EXPECT_EQ(own.from_input[2 * 40 + 5], -1) << "without the neighbours a pixel takes its own block's point only";
  EXPECT_EQ(own.from_input[0 * 40 + 5], 2);
}

// Step 2's blocks to the bit, and the colour edges' grey image, against the rule written out plainly
// here: each block's point is its first pixel, or the mean of its pixels when every pixel within
// the map-back distance (2 cm + 5 mm/m^2 x range^2 of the first pixel) is also within the mean's
// distance (1 cm + 2.5 mm/m^2 x range^2), each row's pixels summed from 0 and then the rows; a pixel
// maps back to its block within the map-back distance. The grey value is (77 r + 150 g + 29 b + 128)
// >> 8, and the colour edges are Canny on it (25 / 50, L2 gradient), dilated once, marked on the
// block. Preprocess takes 2 x 2 blocks four pixels at a time (SumBlockOfFour, GreyOfFour); a noisy
// cloud with NaNs, steps and random colour tiles checks that path against the plain one.
TEST(Preprocess, StepTwoBlocksAndGreyAreThePlainRulesToTheBit) {
  const int w = 64, h = 48;
  LabelledCloud c = Wall(w, h, 0.003f);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> noise(-0.006f, 0.006f);
  std::uniform_int_distribution<int> colour(0, 255), one_in(0, 9);
  std::vector<std::array<int, 3>> tiles(static_cast<size_t>((w / 8) * (h / 8)));  // random 8 x 8 colour tiles
  for (auto& t : tiles) t = {colour(rng), colour(rng), colour(rng)};
  std::uniform_int_distribution<int> grain(-6, 6);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      auto& p = c[v * w + u];
      p.z += noise(rng) + (one_in(rng) == 0 ? 0.02f : 0.f);  // some pixels behind their block's first
      p.x += 0.5f * noise(rng);
      const auto& t = tiles[static_cast<size_t>((v / 8) * (w / 8) + u / 8)];
      p.r = static_cast<uint8_t>(std::clamp(t[0] + grain(rng), 0, 255));
      p.g = static_cast<uint8_t>(std::clamp(t[1] + grain(rng), 0, 255));
      p.b = static_cast<uint8_t>(std::clamp(t[2] + grain(rng), 0, 255));
      if (one_in(rng) == 0) p.x = p.y = p.z = NAN;
    }
  for (int v = 0; v < h; ++v)  // a 3 cm step in depth across the middle, through blocks
    for (int u = w / 2 + 1; u < w; ++u) c[v * w + u].z += 0.03f;
  PreprocessConfig config;
  config.subsample.step_px = 2;
  config.subsample.map_back_neighbours = false;
  const auto out = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  ASSERT_EQ(out.cloud->width, static_cast<uint32_t>(w / 2));

  const float d0 = static_cast<float>(config.subsample.map_back_distance_m);
  const float k2 = static_cast<float>(config.subsample.map_back_per_m2);
  const float m0 = static_cast<float>(config.subsample.mean_distance_m);
  const float mk2 = static_cast<float>(config.subsample.mean_per_m2);
  int means = 0, firsts = 0, unmapped = 0;
  for (int bv = 0; bv < h / 2; ++bv)
    for (int bu = 0; bu < w / 2; ++bu) {
      const LabelledPoint& a = c[(2 * bv) * w + 2 * bu];
      const bool finite = std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
      float max_d2 = -1.f, mean_d2 = -1.f;
      if (finite) {
        const float range2 = a.getVector3fMap().squaredNorm();
        const float max_d = d0 + k2 * range2, mean_d = m0 + mk2 * range2;
        max_d2 = max_d * max_d;
        mean_d2 = std::min(mean_d * mean_d, max_d2);
      }
      const int index = max_d2 >= 0 ? bv * (w / 2) + bu : -1;
      float sx = 0, sy = 0, sz = 0, count = 0, mapped = 0;
      for (int r = 0; r < 2; ++r) {
        float rx = 0, ry = 0, rz = 0;
        for (int k = 0; k < 2; ++k) {
          const size_t i = static_cast<size_t>(2 * bv + r) * w + 2 * bu + k;
          const LabelledPoint& q = c[i];
          const float d2 = (q.x - a.x) * (q.x - a.x) + (q.y - a.y) * (q.y - a.y) + (q.z - a.z) * (q.z - a.z);
          const int expected = d2 <= max_d2 ? index : -1;
          EXPECT_EQ(out.from_input[i], expected) << "pixel " << i;
          unmapped += expected < 0;
          if (d2 <= mean_d2) {
            rx += q.x;
            ry += q.y;
            rz += q.z;
            ++count;
          }
          mapped += d2 <= max_d2;
        }
        sx += rx;
        sy += ry;
        sz += rz;
      }
      Eigen::Vector3f expected = a.getVector3fMap();
      if (count > 1 && count == mapped) {
        expected = Eigen::Vector3f(sx / count, sy / count, sz / count);
        ++means;
      } else {
        ++firsts;
      }
      const Eigen::Vector3f got = (*out.cloud)[bv * (w / 2) + bu].getVector3fMap();
      for (int d = 0; d < 3; ++d) {
        if (std::isnan(expected[d])) {
          EXPECT_TRUE(std::isnan(got[d])) << "block " << bu << ", " << bv;
        } else {
          EXPECT_EQ(got[d], expected[d]) << "block " << bu << ", " << bv << " coordinate " << d;  // bit for bit
        }
      }
    }
  EXPECT_GT(means, 100);  // the cloud has blocks of every kind
  EXPECT_GT(firsts, 100);
  EXPECT_GT(unmapped, 100);
  // With the neighbours' map-back too, a pixel that is not finite takes no point (-1), and every
  // other entry is -1 or a processed point.
  config.subsample.map_back_neighbours = true;
  const auto with_neighbours = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  int not_finite = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const int j = with_neighbours.from_input[i];
    ASSERT_GE(j, -1) << "pixel " << i;
    ASSERT_LT(j, static_cast<int>(with_neighbours.cloud->size())) << "pixel " << i;
    if (!std::isfinite(c[i].x)) {
      EXPECT_EQ(j, -1) << "pixel " << i;
      ++not_finite;
    }
  }
  EXPECT_GT(not_finite, 100);
  config.subsample.map_back_neighbours = false;

  cv::Mat grey(h, w, CV_8UC1), edges;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const auto& p = c[v * w + u];
      grey.at<uint8_t>(v, u) = static_cast<uint8_t>((77u * p.r + 150u * p.g + 29u * p.b + 128u) >> 8);
    }
  cv::Canny(grey, edges, config.colour_edges.low_threshold, config.colour_edges.high_threshold, 3, true);
  cv::dilate(edges, edges, cv::Mat(), cv::Point(-1, -1), config.colour_edges.dilate_px);
  std::vector<uint8_t> marks(out.cloud->size(), 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      if (edges.at<uint8_t>(v, u)) marks[(v / 2) * (w / 2) + u / 2] = 1;
  EXPECT_EQ(out.colour_edge, marks);
  const auto marked = std::count(marks.begin(), marks.end(), 1);
  EXPECT_GT(marked, 0);
  EXPECT_LT(marked, static_cast<long>(marks.size()));
}

// subsample.map_back_neighbours across a depth edge: a 2 x 2 block whose first pixel lies on the
// near surface and whose other pixels on the far one leaves those pixels to the far surface's
// neighbouring block; pixels beyond every candidate's map-back distance stay unmapped.
TEST(Preprocess, MapBackTakesTheNeighbouringBlockAcrossADepthEdge) {
  LabelledCloud c = Wall(8, 4, 0.002f);
  // Columns 0-2 at 1 m, columns 3-7 at 1.3 m: block (1, *) holds columns 2 and 3, its first pixel
  // (column 2) near, column 3 far.
  for (int v = 0; v < 4; ++v)
    for (int u = 3; u < 8; ++u) c[v * 8 + u].z = 1.3f;
  PreprocessConfig config;
  config.subsample.step_px = 2;
  const auto out = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  ASSERT_EQ(out.cloud->width, 4u);
  for (int v = 0; v < 4; ++v) {
    EXPECT_EQ(out.from_input[v * 8 + 2], (v / 2) * 4 + 1) << "column 2: its own block";
    EXPECT_EQ(out.from_input[v * 8 + 3], (v / 2) * 4 + 2) << "column 3: the far block to its right";
    EXPECT_EQ(out.from_input[v * 8 + 4], (v / 2) * 4 + 2);
  }
  config.subsample.map_back_neighbours = false;
  const auto own = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  for (int v = 0; v < 4; ++v) EXPECT_EQ(own.from_input[v * 8 + 3], -1);
  // Column 3 moved to 1.4 m: 10 cm behind the block to its right, 40 cm behind its own, beyond
  // every candidate's map-back distance (2 cm + 5 mm/m^2 x range^2, under 3 cm here): unmapped.
  for (int v = 0; v < 4; ++v) c[v * 8 + 3].z = 1.4f;
  const auto far = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  config.subsample.map_back_neighbours = true;
  const auto far_on = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  for (int v = 0; v < 4; ++v) {
    EXPECT_EQ(far.from_input[v * 8 + 3], -1);
    EXPECT_EQ(far_on.from_input[v * 8 + 3], -1) << "10 cm from every candidate";
  }
}

TEST(Preprocess, ArmBoxesRemoveExactlyThePointsInsideRotatedBoxes) {
  // A 1 m x 1 m plane of 5 mm spacing at z = 1, three boxes: two rotated ones across it, one far
  // off. A point goes exactly when it lies in a box grown by the margin (its own frame's test).
  LabelledCloud c = Wall(200, 200, 0.005f);
  for (int i = 0; i < 200 * 200; ++i)
    c[static_cast<size_t>(i)].z += 0.0005f * static_cast<float>((i % 200 * 7 + i / 200 * 13) % 11);  // not one plane
  PreprocessConfig config;
  config.subsample.step_px = 1;
  config.normals.enabled = false;
  config.colour_edges.enabled = false;
  config.arm_boxes.margin_m = 0.01;
  std::vector<ArmBox> boxes(3);
  boxes[0].T_world_box = Eigen::Translation3d(0.1, -0.05, 1.0) *
                         Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX());
  boxes[0].half_extents_m = Eigen::Vector3d(0.04, 0.03, 0.15);
  boxes[1].T_world_box = Eigen::Translation3d(-0.25, 0.2, 1.02) * Eigen::AngleAxisd(-0.6, Eigen::Vector3d::UnitY());
  boxes[1].half_extents_m = Eigen::Vector3d(0.1, 0.02, 0.05);
  boxes[2].T_world_box = Eigen::Translation3d(0, 0, 5);
  boxes[2].half_extents_m = Eigen::Vector3d(0.1, 0.1, 0.1);
  const auto out = Preprocess(c, Eigen::Isometry3d::Identity(), boxes, config);
  int inside = 0, checked = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d q = c[i].getVector3fMap().cast<double>();
    double nearest_face = 1e9;  // distance to the nearest box face in the box's frame, signed (< 0 inside)
    bool in = false;
    for (const auto& b : boxes) {
      const Eigen::Array3d local = (b.T_world_box.inverse() * q).array().abs();
      const Eigen::Array3d half = b.half_extents_m.array() + config.arm_boxes.margin_m;
      in = in || (local <= half).all();
      nearest_face = std::min(nearest_face, std::abs((local - half).maxCoeff()));
    }
    if (nearest_face < 1e-4) continue;  // on a face: float rounding decides
    ++checked;
    inside += in;
    EXPECT_EQ(std::isfinite((*out.cloud)[i].x), !in) << "point " << i;
  }
  EXPECT_GT(inside, 500);
  EXPECT_GT(checked, 39000);
  // The count agrees: every point inside, and at most the unchecked ones on a face besides.
  EXPECT_GE(out.removed_by_arm, inside);
  EXPECT_LE(out.removed_by_arm, inside + static_cast<int>(c.size()) - checked);
}

// A colour step between columns 20 and 21 of the wall: Canny marks pixels next to it, and with a
// 2 px step each mark lands on the processed point of its block (columns 20-21 -> 10). A wall
// without colour has no edges; after the voxel grid nothing is marked.
TEST(Preprocess, ColourEdgesMarkTheirBlocks) {
  LabelledCloud c = Wall();
  PreprocessConfig config;
  config.subsample.step_px = 2;
  auto marked_columns = [](const PreprocessedCloud& out) {
    std::vector<int> cols;
    for (size_t i = 0; i < out.colour_edge.size(); ++i)
      if (out.colour_edge[i]) cols.push_back(static_cast<int>(i % out.cloud->width));
    return cols;
  };
  auto black = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  ASSERT_EQ(black.colour_edge.size(), black.cloud->size());
  EXPECT_TRUE(marked_columns(black).empty());
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 40; ++u) {
      auto& p = c[v * 40 + u];
      p.r = p.g = p.b = u <= 20 ? 60 : 200;
    }
  const auto out = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  const auto cols = marked_columns(out);
  ASSERT_FALSE(cols.empty());
  for (int col : cols) EXPECT_TRUE(col == 10 || col == 9) << col;
  EXPECT_NE(std::find(cols.begin(), cols.end(), 10), cols.end());
  config.colour_edges.enabled = false;
  EXPECT_TRUE(Preprocess(c, Eigen::Isometry3d::Identity(), {}, config).colour_edge.empty());
  config.colour_edges.enabled = true;
  config.voxel_grid.enabled = true;
  EXPECT_TRUE(Preprocess(c, Eigen::Isometry3d::Identity(), {}, config).colour_edge.empty());
}

TEST(Preprocess, VoxelGridMapsInputPoints) {
  LabelledCloud c = Wall();
  PreprocessConfig config;
  config.voxel_grid.enabled = true;
  config.voxel_grid.leaf_size_m = 0.05;
  const auto out = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  EXPECT_FALSE(out.organized);
  EXPECT_LT(out.cloud->size(), c.size() / 10);
  for (size_t i = 0; i < c.size(); ++i) {
    ASSERT_GE(out.from_input[i], 0);
    EXPECT_LT((c[i].getVector3fMap() - (*out.cloud)[out.from_input[i]].getVector3fMap()).norm(), 0.05f);
  }
}

TEST(Preprocess, KdTreeNormalsOnUnorganized) {
  LabelledCloud c = Wall();
  c.width = static_cast<std::uint32_t>(c.size());
  c.height = 1;
  PreprocessConfig config;
  const auto out = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config);
  EXPECT_FALSE(out.organized);
  EXPECT_GT(out.valid.size(), c.size() * 9 / 10);
  for (int i : out.valid) EXPECT_LT((*out.normals)[i].normal_z, -0.99f);
}

// normals.method "file": each processed point takes its input pixel's own normal (at step 2 the
// block's first pixel's), unit length and turned towards the sensor; a pixel whose normal is NaN
// or zero gives its point none, so it is not valid; without the input's normals no point is valid.
// Organized and not, and the voxel grid refused beside it.
TEST(Preprocess, FileNormalsAreTheInputPixelsOwn) {
  const LabelledCloud c = Wall(8, 6);
  pcl::PointCloud<pcl::Normal> normals;
  normals.resize(c.size());
  for (size_t i = 0; i < c.size(); ++i) {  // tilted by the pixel's index, half of them away from the sensor
    const float t = 0.01f * static_cast<float>(i);
    const float sign = i % 3 == 0 ? 1.f : -1.f;
    normals[i].getNormalVector3fMap() = sign * 2.f * Eigen::Vector3f(std::sin(t), 0.f, std::cos(t));
    normals[i].curvature = 0.5f;
  }
  auto FacingNormal = [](size_t i) {
    const float t = 0.01f * static_cast<float>(i);
    return Eigen::Vector3f(-std::sin(t), 0.f, -std::cos(t));
  };
  normals[2].normal_x = NAN;  // block (1, 0)'s first pixel
  normals[4].getNormalVector3fMap().setZero();  // block (2, 0)'s
  PreprocessConfig config;
  config.normals.method = "file";
  config.colour_edges.enabled = false;
  ASSERT_TRUE(Validate(config).empty());
  const auto out = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config, &normals);
  ASSERT_EQ(out.cloud->width, 4u);
  ASSERT_TRUE(out.normals);
  EXPECT_EQ(out.valid.size(), 4u * 3u - 2u);
  for (int bv = 0; bv < 3; ++bv)
    for (int bu = 0; bu < 4; ++bu) {
      const size_t i = static_cast<size_t>(bv) * 4 + bu, first = static_cast<size_t>(2 * bv) * 8 + 2 * bu;
      const Eigen::Vector3f n = (*out.normals)[i].getNormalVector3fMap();
      if (first == 2 || first == 4) {
        EXPECT_FALSE(n.allFinite()) << i;
        EXPECT_EQ(std::count(out.valid.begin(), out.valid.end(), static_cast<int>(i)), 0) << i;
        continue;
      }
      // Turned towards the sensor, every file normal here is -(sin t, 0, cos t).
      EXPECT_NEAR((n - FacingNormal(first)).norm(), 0.f, 1e-6f) << i;
      EXPECT_FLOAT_EQ((*out.normals)[i].curvature, 0.5f);
    }
  const auto none = Preprocess(c, Eigen::Isometry3d::Identity(), {}, config, nullptr);
  EXPECT_TRUE(none.valid.empty());
  LabelledCloud flat = c;
  flat.width = static_cast<std::uint32_t>(c.size());
  flat.height = 1;
  const auto unorganized = Preprocess(flat, Eigen::Isometry3d::Identity(), {}, config, &normals);
  EXPECT_EQ(unorganized.valid.size(), c.size() - 2);
  for (int i : unorganized.valid)
    EXPECT_NEAR(((*unorganized.normals)[i].getNormalVector3fMap() - FacingNormal(static_cast<size_t>(i))).norm(), 0.f, 1e-6f) << i;
  config.voxel_grid.enabled = true;
  EXPECT_FALSE(Validate(config).empty());
}

}  // namespace
}  // namespace primscene::perception
