// Every segmentation backend on the analytic tabletop (floor, two boxes, a cylinder), through the
// whole Extract() path: each object must end up in its own segment(s) and fitting must recover
// the right primitive types. Timings are printed, never asserted.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "primscene/perception/fit/extraction.h"
#include "primscene/perception/segment/segmentation.h"
#include "synthetic_scene.h"

namespace primscene::perception {
namespace {

constexpr double kMinPurity = 0.8;     // a segment's points mostly from one object
constexpr double kMinCoverage = 0.6;   // an object's points mostly in segments that are its own
constexpr double kRadiusTolRel = 0.1;  // cylinder radius from a single noisy view
constexpr double kFloorTiltTolDeg = 2.0;

struct SceneCheck {
  std::map<int, std::map<std::uint32_t, int>> segment_labels;  // segment -> label -> count
  std::map<std::uint32_t, int> label_points;
};

ExtractionConfig ConfigFor(const std::string& segmenter) {
  ExtractionConfig c;
  c.segmenter = segmenter;
  c.preprocess.crop_sphere.enabled = true;
  c.preprocess.crop_sphere.radius_m = 3.0;
  // Region growing keeps PCL's normal-less band along depth edges (2 px): with the default 0.5 the
  // cylinder's grazing silhouette pixels get normals noisy beyond its 3 deg smoothness rule, and it
  // falls apart into planes (no cylinder found). See PreprocessConfig's normals.
  if (segmenter == "segment.region_growing")
    c.preprocess.normals.min_edge_distance_px = c.preprocess.normals.min_far_edge_distance_px = 2.0;
  return c;
}

void CheckScene(const std::string& segmenter, const LabelledCloud& cloud, const ExtractionResult& r) {
  ASSERT_EQ(r.status, ExtractionStatus::kOk) << segmenter << ": " << r.reason;
  SceneCheck check;
  // The segmenter's segments are judged here; the residual pass's parts (the last ids) gather the
  // points no segment had, fringes between objects among them, and are judged by their primitives.
  const int segmenter_segments = r.segment_count - r.residual_segments;
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (cloud[i].label == 0) continue;
    if (r.point_segment[i] >= 0 && r.point_segment[i] < segmenter_segments) {
      check.segment_labels[r.point_segment[i]][cloud[i].label]++;
      check.label_points[cloud[i].label]++;
    }
  }
  std::map<std::uint32_t, int> own;  // label -> points in segments whose majority it is
  std::map<std::uint32_t, int> segments_of;
  for (const auto& [seg, counts] : check.segment_labels) {
    int total = 0, best = 0;
    std::uint32_t best_label = 0;
    for (const auto& [label, n] : counts) {
      total += n;
      if (n > best) {
        best = n;
        best_label = label;
      }
    }
    if (total < 50) continue;
    EXPECT_GE(static_cast<double>(best) / total, kMinPurity)
        << segmenter << ": segment " << seg << " mixes objects (majority " << best_label << ")";
    own[best_label] += best;
    segments_of[best_label]++;
  }
  for (std::uint32_t label : {test::kFloor, test::kBoxA, test::kBoxB, test::kCylinder}) {
    const double coverage = check.label_points[label] ? static_cast<double>(own[label]) / check.label_points[label] : 0;
    std::printf("[figure] %s: object %u in %d segment(s), coverage %.2f\n", segmenter.c_str(), label, segments_of[label],
                coverage);
    EXPECT_GE(coverage, kMinCoverage) << segmenter << ": object " << label;
  }
  // Primitive types per object, from the per-point primitive ids.
  std::map<int, std::map<std::uint32_t, int>> prim_labels;
  for (size_t i = 0; i < cloud.size(); ++i)
    if (r.point_primitive[i] >= 0 && cloud[i].label) prim_labels[r.point_primitive[i]][cloud[i].label]++;
  std::map<std::uint32_t, std::multiset<std::string>> types;
  bool cylinder_ok = false, floor_ok = false;
  for (const auto& [pid, counts] : prim_labels) {
    std::uint32_t label = 0;
    int best = 0;
    for (const auto& [l, n] : counts)
      if (n > best) {
        best = n;
        label = l;
      }
    const Primitive& p = r.primitives[static_cast<size_t>(pid)];
    types[label].insert(ToString(p.type));
    if (label == test::kCylinder && p.type == PrimitiveType::kCylinder) {
      const double err = std::abs(p.Radius() - 0.06) / 0.06;
      std::printf("[figure] %s: cylinder radius %.4f m (error %.1f %%)\n", segmenter.c_str(), p.Radius(), err * 100);
      cylinder_ok |= err < kRadiusTolRel;
    }
    if (label == test::kFloor && p.type == PrimitiveType::kPlane) {
      const double tilt = std::acos(std::min(1.0, std::abs(p.PlaneNormal().z()))) * 180 / M_PI;
      floor_ok |= tilt < kFloorTiltTolDeg;
    }
  }
  for (const auto& [label, ts] : types) {
    std::string s;
    for (const auto& t : ts) s += t + " ";
    std::printf("[figure] %s: object %u primitives: %s\n", segmenter.c_str(), label, s.c_str());
  }
  EXPECT_TRUE(cylinder_ok) << segmenter << ": no cylinder of the right radius on the cylinder";
  EXPECT_TRUE(floor_ok) << segmenter << ": no horizontal plane on the floor";
  for (std::uint32_t box : {test::kBoxA, test::kBoxB}) {
    EXPECT_GE(types[box].count("plane"), 1u) << segmenter << ": box " << box << " has no plane";
    EXPECT_EQ(types[box].count("cylinder") + types[box].count("sphere") + types[box].count("cone"), 0u)
        << segmenter << ": box " << box << " has curved primitives";
  }
  std::printf("[figure] %s: %d segments, %zu primitives, preprocess %.1f ms, segment %.1f ms, fit %.1f ms\n",
              segmenter.c_str(), r.segment_count, r.primitives.size(), r.preprocess_ms, r.segment_ms, r.fit_ms);
}

class Backends : public ::testing::TestWithParam<std::string> {};

TEST_P(Backends, TabletopObjectsInOwnSegmentsWithRightTypes) {
  const test::SyntheticScene scene;
  const Eigen::Isometry3d T = test::DefaultCamera();
  const auto cloud = test::RenderScene(scene, T, 320, 240, 0.001, 5);
  ExtractionConfig config = ConfigFor(GetParam());
  config.preprocess.subsample.step_px = 1;  // 320 x 240 already
  const ExtractionResult r = Extract(*cloud, T, {}, config);
  CheckScene(GetParam(), *cloud, r);
}

INSTANTIATE_TEST_SUITE_P(All, Backends,
                         ::testing::Values("segment.organized", "segment.lccp", "segment.region_growing",
                                           "segment.euclidean", "segment.supports", "segment.labels"),
                         [](const auto& info) { return info.param.substr(8); });

// segment.labels: one segment per label over the valid points, ascending label, label 0 and labels
// under min_points left out; a cloud without labels is a status with a reason.
TEST(Labels, OneSegmentPerLabelOfTheValidPoints) {
  PreprocessedCloud in;
  in.cloud.reset(new LabelledCloud);
  const std::vector<uint32_t> labels = {7, 0, 3, 7, 3, 3, 9, 7, 3, 7};
  for (size_t i = 0; i < labels.size(); ++i) {
    LabelledPoint p;
    p.x = static_cast<float>(i);
    p.y = 0;
    p.z = 1;
    p.label = labels[i];
    in.cloud->push_back(p);
  }
  in.valid = {0, 1, 2, 3, 4, 6, 7, 8};  // points 5 and 9 invalid (no normal, say)
  LabelsConfig config;
  config.min_points = 2;
  const Segmentation s = SegmentLabels(in, config);
  ASSERT_TRUE(s.ok) << s.reason;
  ASSERT_EQ(s.segments.size(), 2u);  // label 9 has one valid point, label 0 is none
  EXPECT_EQ(s.segments[0].indices, (std::vector<int>{2, 4, 8}));     // label 3
  EXPECT_EQ(s.segments[1].indices, (std::vector<int>{0, 3, 7}));     // label 7
  for (const auto& seg : s.segments) EXPECT_EQ(seg.hint, PrimitiveType::kNone);

  for (auto& p : *in.cloud) p.label = 0;
  const Segmentation none = SegmentLabels(in, config);
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.reason.find("label"), std::string::npos) << none.reason;
}

// A 2 cm board lying on the floor: the organized segmenter's floor plane takes its top (within the
// plane band, which grows with depth), the 6 mm fit band then leaves it out, and only the residual
// pass gives it a plane of its own, at the board's height. Depth only: the scene paints the board
// in another colour than the floor, and the colour edges would already cut it out of the floor's
// region (with them on, the board top is 0.96 in one primitive with the residual pass off).
TEST(Residual, GivesABoardLyingOnTheFloorItsOwnPlane) {
  test::SyntheticScene scene;
  scene.box_a = {Eigen::Isometry3d(Eigen::Translation3d(-0.25, 0.0, 0.01)), {0.15, 0.15, 0.01}};
  const Eigen::Isometry3d T = test::DefaultCamera();
  const auto cloud = test::RenderScene(scene, T, 320, 240, 0.001, 5);
  auto board_share = [&](bool residual, double* board_height) {
    ExtractionConfig config = ConfigFor("segment.organized");
    config.preprocess.subsample.step_px = 1;
    config.preprocess.colour_edges.enabled = false;
    config.residual.enabled = residual;
    const ExtractionResult r = Extract(*cloud, T, {}, config);
    EXPECT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    // Board top points: label box A above 1.5 cm.
    std::map<int, int> owners;
    int top = 0;
    for (size_t i = 0; i < cloud->size(); ++i)
      if ((*cloud)[i].label == test::kBoxA && (*cloud)[i].z > 0.015f) {
        ++top;
        ++owners[r.point_primitive[i]];
      }
    int best = 0, best_id = -1;
    for (const auto& [id, n] : owners)
      if (id >= 0 && n > best) best = n, best_id = id;
    *board_height = NAN;
    if (best_id >= 0 && r.primitives[best_id].type == PrimitiveType::kPlane) {
      const Primitive& p = r.primitives[best_id];
      const Eigen::Vector3d n = p.PlaneNormal().normalized();
      if (std::abs(n.z()) > std::cos(2 * M_PI / 180)) *board_height = -p.coefficients(3) / p.coefficients(2);
    }
    std::printf("[figure] residual %s: %d board-top points, %.2f in one primitive (%s)\n", residual ? "on" : "off",
                top, top ? static_cast<double>(best) / top : 0.0, r.residual_segments ? "residual parts" : "no parts");
    EXPECT_GT(top, 1000);
    return top ? static_cast<double>(best) / top : 0.0;
  };
  double h_off = 0, h_on = 0;
  const double off = board_share(false, &h_off);
  const double on = board_share(true, &h_on);
  EXPECT_LT(off, 0.5) << "without the residual pass the board top is not one primitive's";
  EXPECT_GT(on, 0.9);
  EXPECT_NEAR(h_on, 0.02, 0.003) << "the board's plane sits at its top, 2 cm above the floor";
}

// Two 10 x 10 pixel patches side by side, `pitch` between neighbours, the left at depth `near`,
// the right 5 cm further away (the sensor at the origin, looking along +z).
PreprocessedCloud TwoPatches(float pitch, float near) {
  PreprocessedCloud in;
  in.cloud.reset(new LabelledCloud);
  in.cloud->resize(20 * 10);
  in.cloud->width = 20;
  in.cloud->height = 10;
  in.organized = true;
  for (int v = 0; v < 10; ++v)
    for (int u = 0; u < 20; ++u) {
      auto& p = (*in.cloud)[v * 20 + u];
      p.x = pitch * u;
      p.y = pitch * v;
      p.z = u < 10 ? near : near + 0.05f;
    }
  return in;
}

TEST(ConnectedParts, OrganizedAndUnorganizedAgree) {
  // At 1 m, 1 cm pixel pitch.
  PreprocessedCloud in = TwoPatches(0.01f, 1.0f);
  std::vector<int> all(200);
  for (int i = 0; i < 200; ++i) all[i] = i;
  auto sizes = [](const std::vector<std::vector<int>>& parts) {
    std::vector<size_t> s;
    for (const auto& p : parts) s.push_back(p.size());
    return s;
  };
  EXPECT_EQ(sizes(ConnectedParts(in, all, 0.02, false, 1)), (std::vector<size_t>{100, 100}));
  EXPECT_EQ(sizes(ConnectedParts(in, all, 0.1, false, 1)), (std::vector<size_t>{200}));
  // Depth dependent: 0.02 per m^2 at z = 1 m is 2 cm, still two parts.
  EXPECT_EQ(sizes(ConnectedParts(in, all, 0.02, true, 1)), (std::vector<size_t>{100, 100}));
  // Parts below min_points are dropped; points not among the candidates never join.
  std::vector<int> some;
  for (int i : all)
    if (i % 20 != 3) some.push_back(i);  // column 3 removed: the left patch splits 30 + 60
  EXPECT_EQ(sizes(ConnectedParts(in, some, 0.02, false, 50)), (std::vector<size_t>{60, 100}));
  // The kd-tree path (unorganized) gives the same parts.
  in.organized = false;
  EXPECT_EQ(sizes(ConnectedParts(in, all, 0.02, false, 1)), (std::vector<size_t>{100, 100}));
  EXPECT_EQ(sizes(ConnectedParts(in, some, 0.02, false, 50)), (std::vector<size_t>{60, 100}));
  EXPECT_TRUE(ConnectedParts(in, {}, 0.02, false, 1).empty());
}

TEST(ConnectedParts, DepthDependentThresholdHasAFloorNearTheSensor) {
  // The patches at 0.5 m, 4 mm between neighbours. 0.01 m per m^2 of depth is 2.5 mm there: every
  // point alone. A 1 cm floor joins each patch and keeps the two apart.
  PreprocessedCloud in = TwoPatches(0.004f, 0.5f);
  std::vector<int> all(200);
  for (int i = 0; i < 200; ++i) all[i] = i;
  EXPECT_TRUE(ConnectedParts(in, all, 0.01, true, 2).empty());
  EXPECT_TRUE(ConnectedParts(in, all, 0.01, true, 2, 0.0).empty());
  const auto parts = ConnectedParts(in, all, 0.01, true, 2, 0.01);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].size(), 100u);
  EXPECT_EQ(parts[1].size(), 100u);
  // Far away the z^2 term rules: at 2 m, 0.01 * 4 = 4 cm joins the patches 5 cm apart in depth
  // only when the floor is above that.
  for (auto& p : in.cloud->points) p.z += 1.5f;
  EXPECT_EQ(ConnectedParts(in, all, 0.01, true, 2, 0.01).size(), 2u);
  EXPECT_EQ(ConnectedParts(in, all, 0.01, true, 2, 0.06).size(), 1u);
}

// 640 x 480 frame: prints the per-stage time of the organized fast path and of LCCP.
TEST(Timing, FullFrame640x480PrintsTimes) {
  const test::SyntheticScene scene;
  const Eigen::Isometry3d T = test::DefaultCamera();
  const auto cloud = test::RenderScene(scene, T, 640, 480, 0.001, 6);
  for (const std::string seg : {"segment.organized", "segment.lccp"}) {
    for (int step : {2, 1}) {
      ExtractionConfig config = ConfigFor(seg);
      config.preprocess.subsample.step_px = step;
      Extract(*cloud, T, {}, config);  // warm-up
      double pre = 0, s = 0, fit = 0;
      const int runs = seg == "segment.organized" ? 5 : 1;
      ExtractionResult r;
      for (int k = 0; k < runs; ++k) {
        r = Extract(*cloud, T, {}, config);
        pre += r.preprocess_ms;
        s += r.segment_ms;
        fit += r.fit_ms;
      }
      std::printf("[timing] 640x480 %s step %d: preprocess %.2f ms, segment %.2f ms, fit %.2f ms, total %.2f ms "
                  "(%d segments, %zu primitives, status %s)\n",
                  seg.c_str(), step, pre / runs, s / runs, fit / runs, (pre + s + fit) / runs, r.segment_count,
                  r.primitives.size(), ToString(r.status));
      EXPECT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    }
  }
}

}  // namespace
}  // namespace primscene::perception
