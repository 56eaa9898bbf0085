// Extract(): data problems give a status (never a crash), and one seed gives identical output.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "../segment/synthetic_scene.h"
#include "primscene/perception/fit/extraction.h"
#include "primscene/perception/fusion/fusion.h"

namespace primscene::perception {
namespace {

// segment.labels reads the points' label field: the edge cases carry none (a status, as for the
// others), the rendered scenes do.
const std::vector<std::string> kSegmenters = {"segment.organized", "segment.lccp", "segment.region_growing",
                                              "segment.euclidean", "segment.supports", "segment.labels"};

LabelledCloud Points(const std::vector<Eigen::Vector3f>& pts) {
  LabelledCloud c;
  for (const auto& p : pts) {
    LabelledPoint q;
    q.getVector3fMap() = p;
    c.push_back(q);
  }
  return c;
}

ExtractionResult RunOn(const LabelledCloud& c, const std::string& seg) {
  ExtractionConfig config;
  config.segmenter = seg;
  return Extract(c, Eigen::Isometry3d::Identity(), {}, config);
}

// The primitive holding most of the points i < n for which on(i) holds, and how many of them it
// holds: {-1, 0} when no primitive holds any.
template <typename On>
std::pair<int, int> HoldingMost(const ExtractionResult& r, size_t n, On on) {
  std::vector<int> held(r.primitives.size(), 0);
  for (size_t i = 0; i < n; ++i)
    if (r.point_primitive[i] >= 0 && on(i)) ++held[static_cast<size_t>(r.point_primitive[i])];
  if (held.empty()) return {-1, 0};
  const auto best = std::max_element(held.begin(), held.end());
  return *best > 0 ? std::pair<int, int>{static_cast<int>(best - held.begin()), *best} : std::pair<int, int>{-1, 0};
}

TEST(Extraction, EdgeCasesGiveStatusNotCrash) {
  LabelledCloud nan_cloud;
  nan_cloud.resize(64 * 48);
  nan_cloud.width = 64;
  nan_cloud.height = 48;
  for (auto& p : nan_cloud) p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
  std::vector<Eigen::Vector3f> line;
  for (int i = 0; i < 200; ++i) line.emplace_back(0.01f * i, 0.f, 1.f);
  for (const auto& seg : kSegmenters) {
    EXPECT_EQ(RunOn(LabelledCloud(), seg).status, ExtractionStatus::kEmptyCloud) << seg;
    EXPECT_EQ(RunOn(Points({{0, 0, 1}}), seg).status, ExtractionStatus::kTooFewPoints) << seg;
    EXPECT_EQ(RunOn(Points({{0, 0, 1}, {0.1f, 0, 1}}), seg).status, ExtractionStatus::kTooFewPoints) << seg;
    EXPECT_EQ(RunOn(nan_cloud, seg).status, ExtractionStatus::kAllInvalid) << seg;
    const ExtractionResult r = RunOn(Points(line), seg);  // collinear: no normals, no surface
    EXPECT_NE(r.status, ExtractionStatus::kOk) << seg;
    EXPECT_FALSE(r.reason.empty()) << seg;
    std::printf("[figure] %s on collinear points: %s (%s)\n", seg.c_str(), ToString(r.status), r.reason.c_str());
  }
}

// A stray point far away with the voxel grid on: PCL's VoxelGrid cannot number the voxels of the
// cloud's box, skipped the filter and left its leaf layout empty, and reading it crashed (SIGSEGV).
// Now a status naming the step; without the stray point the same cloud is extracted.
TEST(Extraction, VoxelGridOverAHugeBoxIsAStatus) {
  std::vector<Eigen::Vector3f> plane;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) plane.emplace_back(0.01f * i, 0.01f * j, 1.f);
  ExtractionConfig config;
  config.segmenter = "segment.euclidean";
  config.preprocess.voxel_grid.enabled = true;
  EXPECT_EQ(Extract(Points(plane), Eigen::Isometry3d::Identity(), {}, config).status, ExtractionStatus::kOk);
  plane.emplace_back(1e30f, 0.f, 1.f);
  const ExtractionResult r = Extract(Points(plane), Eigen::Isometry3d::Identity(), {}, config);
  EXPECT_EQ(r.status, ExtractionStatus::kPreprocessFailed);
  EXPECT_NE(r.reason.find("preprocess.voxel_grid: the cloud's box"), std::string::npos) << r.reason;
  EXPECT_STREQ(ToString(r.status), "preprocess_failed");
  EXPECT_TRUE(std::all_of(r.point_segment.begin(), r.point_segment.end(), [](int s) { return s < 0; }));
}

TEST(Extraction, SingleHugePlane) {
  // A 640 x 480 view of nothing but floor.
  test::SyntheticScene scene = test::FloorOnly();
  scene.floor_half_m = 100;
  const Eigen::Isometry3d T = test::DefaultCamera();
  const auto cloud = test::RenderScene(scene, T, 640, 480, 0.001, 1);
  for (const auto& seg : kSegmenters) {
    ExtractionConfig config;
    config.segmenter = seg;
    const ExtractionResult r = Extract(*cloud, T, {}, config);
    ASSERT_EQ(r.status, ExtractionStatus::kOk) << seg << ": " << r.reason;
    ASSERT_GE(r.primitives.size(), 1u) << seg;
    EXPECT_EQ(r.primitives[0].type, PrimitiveType::kPlane) << seg;
    EXPECT_GT(std::abs(r.primitives[0].PlaneNormal().z()), 0.999) << seg;
    std::printf("[figure] %s on one huge plane: %zu primitives, %d segments\n", seg.c_str(), r.primitives.size(),
                r.segment_count);
  }
}

// preprocess.normals.method file without the input's normals (or with normals of another size):
// no point has a normal, a status whose reason says why, not a crash.
TEST(Extraction, FileNormalsMissingGiveAStatusThatSaysSo) {
  test::SyntheticScene scene = test::FloorOnly();
  const Eigen::Isometry3d T = test::DefaultCamera();
  const auto cloud = test::RenderScene(scene, T, 64, 48, 0.001, 1);
  ExtractionConfig config;
  config.preprocess.normals.method = "file";
  const pcl::PointCloud<pcl::Normal> too_few(10, 1);
  for (const pcl::PointCloud<pcl::Normal>* normals : {static_cast<decltype(&too_few)>(nullptr), &too_few}) {
    const ExtractionResult r = Extract(*cloud, T, {}, config, 0, normals);
    EXPECT_EQ(r.status, ExtractionStatus::kTooFewPoints);
    EXPECT_NE(r.reason.find("preprocess.normals.method is file but the input has no normals"), std::string::npos)
        << r.reason;
  }
}

// segment.supports with no horizontal support in view (a wall seen head-on): no segments, and the
// residual pass still fits the wall; the frame is not a failure.
TEST(Extraction, SupportsWithoutASupportLeaveTheWallToTheResidualPass) {
  test::SyntheticScene scene;
  scene.floor_half_m = 0;
  scene.box_a = {Eigen::Isometry3d(Eigen::Translation3d(0.0, 1.5, 0.0)), {1.0, 0.5, 1.0}};  // front face at y = 1
  scene.box_b.half.setZero();
  scene.cylinder_radius_m = 0;
  const Eigen::Isometry3d T = test::LookAt({0.0, 0.0, 0.0}, {0.0, 1.0, 0.0});
  const auto cloud = test::RenderScene(scene, T, 160, 120, 0.001, 3);
  ExtractionConfig config;
  config.segmenter = "segment.supports";
  config.preprocess.subsample.step_px = 1;
  const ExtractionResult r = Extract(*cloud, T, {}, config);
  ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
  EXPECT_EQ(r.segment_count, r.residual_segments) << "every segment is a residual part";
  ASSERT_GE(r.primitives.size(), 1u);
  EXPECT_EQ(r.primitives[0].type, PrimitiveType::kPlane);
  EXPECT_GT(std::abs(r.primitives[0].PlaneNormal().y()), 0.999);
  config.residual.enabled = false;  // without the residual pass nothing is fitted: a status
  EXPECT_EQ(Extract(*cloud, T, {}, config).status, ExtractionStatus::kNoPrimitives);
}

// A small cone seen from one side, as on a table (5 cm base radius, 12 cm high, 1 m away, 40
// degrees from above; depth noise 1 mm), its own points as the segment: a cone within 0.5 degrees
// (the known-answer tolerance is 2). The band behind its silhouette, the floor cut off by it, lies
// within the inlier band of the cone's surface extended below its base; taken as border points it
// widens the fit (0.87 degrees, printed as "any border"). The figure with PCL's three-point cone
// hypotheses (cone_start: sampled) is printed too.
TEST(Extraction, SmallConeSeenFromOneSide) {
  test::SyntheticScene scene = test::FloorOnly();
  scene.cone_radius_m = 0.05;
  scene.cone_height_m = 0.12;
  const double half = std::atan(scene.cone_radius_m / scene.cone_height_m);
  const Eigen::Vector3d target = scene.cone_base + Eigen::Vector3d(0, 0, 0.05);
  const Eigen::Isometry3d T = test::LookAt(target + Eigen::Vector3d(0, -std::cos(0.7), std::sin(0.7)), target);
  const auto cloud = test::RenderScene(scene, T, 640, 480, 0.001, 5);
  for (const std::string start : {"normals", "sampled", "normals, any border"}) {
    ExtractionConfig config;
    config.segmenter = "segment.labels";  // the cone's own points: the fit alone is judged
    config.fit.cone_start = start == "sampled" ? "sampled" : "normals";
    if (start == "normals, any border") config.fit.border_max_step_per_m2 = 0;
    const ExtractionResult r = Extract(*cloud, T, {}, config);
    ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    const auto [best, held] = HoldingMost(r, cloud->size(), [&](size_t i) { return (*cloud)[i].label == test::kCone; });
    ASSERT_GE(best, 0);
    const Primitive& p = r.primitives[static_cast<size_t>(best)];
    const double err_deg = p.type == PrimitiveType::kCone ? std::abs(p.coefficients[6] - half) * 180 / M_PI : NAN;
    std::printf("[figure] small cone, cone_start %s: %s, half-angle error %.2f deg (true %.1f deg)\n", start.c_str(),
                ToString(p.type), err_deg, half * 180 / M_PI);
    if (start != "normals") continue;
    ASSERT_EQ(p.type, PrimitiveType::kCone);
    EXPECT_LT(err_deg, 0.5);
  }
}

// Every point in one primitive's inliers: a normal-less edge point is a border candidate of each
// part it touches (fit.ransac.border_px), and two primitives' bands can both take one; it goes to
// the nearer model, and its label with it. At subsample step 1 each input point is a processed
// point, so a primitive's inliers are exactly the points labelled with it. The tabletop's box
// edges and the cylinder's silhouette give such points (without the rule 2-6 points more in
// several primitives than their labels).
TEST(Extraction, EachPointIsInOnePrimitivesInliers) {
  const auto cloud = test::RenderScene(test::SyntheticScene{}, test::DefaultCamera(), 320, 240, 0.002, 3);
  for (const std::string segmenter : {"segment.organized", "segment.labels"}) {
    ExtractionConfig config;
    config.segmenter = segmenter;
    config.preprocess.subsample.step_px = 1;
    const ExtractionResult r = Extract(*cloud, test::DefaultCamera(), {}, config);
    ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    ASSERT_GE(r.primitives.size(), 5u) << segmenter;
    std::vector<Eigen::Index> labelled(r.primitives.size(), 0);
    for (int k : r.point_primitive)
      if (k >= 0) ++labelled[static_cast<size_t>(k)];
    for (const auto& p : r.primitives) {
      EXPECT_EQ(p.id, &p - r.primitives.data());
      EXPECT_EQ(p.inliers_world.cols(), labelled[static_cast<size_t>(p.id)])
          << segmenter << ", primitive " << p.id << " (" << ToString(p.type) << ")";
    }
  }
}

// A die-sized box (2 x 2 x 1.4 cm) on the floor 1.5 m from the sensor: no segment keeps its 62
// points (segment.organized drops components under min_cluster_points), so only the residual pass
// can give it a primitive. At 2 px subsampling it is a part of 8-19 preprocessed points:
// fit.residual.min_points 8 (the default) gives the box a plane of its own, 20 none.
TEST(Extraction, ResidualPassGivesASmallBoxItsOwnPlane) {
  test::SyntheticScene scene = test::FloorOnly();
  scene.box_a = {Eigen::Isometry3d(Eigen::Translation3d(0.1, 0.1, 0.007)), {0.01, 0.01, 0.007}};
  const Eigen::Isometry3d T = test::DefaultCamera();
  const auto cloud = test::RenderScene(scene, T, 640, 480, 0.001, 11);
  for (const int min_points : {8, 20}) {
    ExtractionConfig config;
    config.residual.min_points = min_points;
    const ExtractionResult r = Extract(*cloud, T, {}, config);
    ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    // Primitives lying mostly on the box, and the box points they hold.
    std::vector<int> on_box(r.primitives.size(), 0), all(r.primitives.size(), 0);
    int box_points = 0;
    for (size_t i = 0; i < cloud->size(); ++i) {
      const int k = r.point_primitive[i];
      if ((*cloud)[i].label == test::kBoxA) ++box_points;
      if (k < 0) continue;
      ++all[static_cast<size_t>(k)];
      if ((*cloud)[i].label == test::kBoxA) ++on_box[static_cast<size_t>(k)];
    }
    int box_planes = 0, held = 0;
    for (size_t k = 0; k < all.size(); ++k)
      if (on_box[k] > all[k] / 2) {
        ++box_planes;
        held += on_box[k];
      }
    std::printf("[figure] small box, fit.residual.min_points %d: %d box points, %d primitives on it holding %d\n",
                min_points, box_points, box_planes, held);
    if (min_points == 8) {
      EXPECT_GE(box_planes, 1);
      EXPECT_GE(held, box_points / 2);
    } else {
      EXPECT_EQ(box_planes, 0);
    }
  }
}

// fit.residual.curved_from_curved_segments: the analytic tabletop seen by segment.euclidean with no
// plane removed first is one cluster (the boxes and the cylinder stand on the floor; only the
// floor's farthest rows fall apart), and with one primitive per segment the floor's plane takes
// it, so the objects' points go to the residual pass. Their parts came from a segment the fit
// tried curved models on, so they are fitted with curved models too, and the cylinder's side is a
// cylinder of its radius; with the rule off the residual pass fits planes only. (In the kitchen
// this was Euclidean's cups, fruit and bottles: 58 frames, type misses 123 -> 26.)
TEST(Extraction, ResidualPartsOfCurvedSegmentsGetCurvedModels) {
  const test::SyntheticScene scene;
  const Eigen::Isometry3d T = test::DefaultCamera();
  const auto cloud = test::RenderScene(scene, T, 320, 240, 0.001, 13);
  for (const bool rule : {true, false}) {
    ExtractionConfig config;
    config.segmenter = "segment.euclidean";
    config.euclidean.remove_planes = 0;  // the floor stays: one cluster of it and all it carries
    config.preprocess.subsample.step_px = 1;
    config.fit.max_primitives_per_segment = 1;
    config.residual.curved_from_curved_segments = rule;
    const ExtractionResult r = Extract(*cloud, T, {}, config);
    ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    ASSERT_GE(r.residual_segments, 1) << "the objects are left to the residual pass";
    const auto on_cylinder = [&](size_t i) { return (*cloud)[i].label == test::kCylinder; };
    int cylinder_points = 0;
    for (size_t i = 0; i < cloud->size(); ++i) cylinder_points += on_cylinder(i);
    const auto [best, held] = HoldingMost(r, cloud->size(), on_cylinder);
    ASSERT_GE(best, 0);
    const Primitive& p = r.primitives[static_cast<size_t>(best)];
    int curved_primitives = 0;
    for (const auto& q : r.primitives) curved_primitives += q.type != PrimitiveType::kPlane;
    std::printf("[figure] euclidean, one primitive a segment, curved_from_curved_segments %d: %d curved primitives; the "
                "cylinder's %d points mostly in a %s holding %d%s\n",
                int(rule), curved_primitives, cylinder_points, ToString(p.type), held,
                p.type == PrimitiveType::kCylinder ? (" of radius " + std::to_string(p.coefficients[6])).c_str() : "");
    if (rule) {
      ASSERT_EQ(p.type, PrimitiveType::kCylinder);
      EXPECT_GE(p.segment_id, r.segment_count - r.residual_segments) << "a residual part's primitive";
      EXPECT_NEAR(p.coefficients[6], scene.cylinder_radius_m, 0.005);  // the rendered frames' radius tolerance
      EXPECT_GE(held, cylinder_points / 2);
    } else {
      EXPECT_EQ(curved_primitives, 0) << "planes only in the residual pass";
    }
  }
}

// The points no segment held count with the curved segments' when the segmenter marked no plane
// region: segment.labels on the analytic tabletop with the cylinder's labels removed leaves the
// cylinder's points in no segment, and nothing says they are planar (region growing leaves a cup's
// high-curvature points so: 58 kitchen frames, 901 -> 1022 / 1345 matched). The residual pass fits
// them with curved models, and the cylinder is found; with the rule off, planes only.
TEST(Extraction, UnsegmentedPointsGetCurvedModelsWhenNoPlaneRegionWasMarked) {
  const test::SyntheticScene scene;
  const Eigen::Isometry3d T = test::DefaultCamera();
  auto cloud = test::RenderScene(scene, T, 320, 240, 0.001, 17);
  int cylinder_points = 0;
  for (auto& p : *cloud)
    if (p.label == test::kCylinder) {
      p.label = 0;  // no segment
      ++cylinder_points;
    }
  ASSERT_GT(cylinder_points, 500);
  for (const bool rule : {true, false}) {
    ExtractionConfig config;
    config.segmenter = "segment.labels";
    config.preprocess.subsample.step_px = 1;
    config.residual.curved_from_curved_segments = rule;
    const ExtractionResult r = Extract(*cloud, T, {}, config);
    ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    const auto on_side = [&](size_t i) {  // the labels are gone: the side's points by their place
      const Eigen::Vector3f q = (*cloud)[i].getVector3fMap();
      return std::abs(Eigen::Vector2f(q.x() - scene.cylinder_base.x(), q.y() - scene.cylinder_base.y()).norm() -
                      scene.cylinder_radius_m) < 0.005 &&
             q.z() > 0.01 && q.z() < scene.cylinder_height_m - 0.01;
    };
    const auto [best, held] = HoldingMost(r, cloud->size(), on_side);
    ASSERT_GE(best, 0);
    const Primitive& p = r.primitives[static_cast<size_t>(best)];
    std::printf("[figure] labels without the cylinder's, curved_from_curved_segments %d: its side mostly in a %s (%d "
                "points) of segment %d (%d segments, %d residual)\n",
                int(rule), ToString(p.type), held, p.segment_id, r.segment_count, r.residual_segments);
    EXPECT_GE(p.segment_id, r.segment_count - r.residual_segments) << "a residual part's primitive";
    if (rule) {
      ASSERT_EQ(p.type, PrimitiveType::kCylinder);
      EXPECT_NEAR(p.coefficients[6], scene.cylinder_radius_m, 0.005);
    } else {
      EXPECT_EQ(p.type, PrimitiveType::kPlane);
    }
  }
}

// fit.residual.rounds: with no segment at all (segment.supports finding no support, as on a
// kitchen's walls and fronts) the analytic tabletop is one residual part, floor, boxes and cylinder together. Its first fit takes
// the floor; what it leaves is a handful of faces no hypothesis over the whole remainder covers a
// tenth of (fit.ransac.min_inlier_ratio), and the part's fit stops with 14 of the objects' 4846
// points explained. A second round splits those points into connected parts and fits each: 4674 of
// them, the cylinder's side as a cylinder.
TEST(Extraction, ResidualRoundsFitWhatAPartsFirstFitsLeft) {
  const test::SyntheticScene scene;
  const Eigen::Isometry3d T = test::DefaultCamera();
  const auto cloud = test::RenderScene(scene, T, 320, 240, 0.001, 19);
  struct Outcome {
    int primitives = 0, explained = 0, objects = 0, cylinder_in_cylinder = 0;
  };
  auto run = [&](int rounds) {
    ExtractionConfig config;
    config.segmenter = "segment.supports";
    config.supports.min_support_points = 1000000;  // no support, no segment
    config.preprocess.subsample.step_px = 1;
    config.residual.rounds = rounds;
    const ExtractionResult r = Extract(*cloud, T, {}, config);
    EXPECT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    EXPECT_EQ(r.segment_count, r.residual_segments) << "every segment is a residual part";
    Outcome o;
    o.primitives = static_cast<int>(r.primitives.size());
    for (size_t i = 0; i < cloud->size(); ++i) {
      const uint32_t truth = (*cloud)[i].label;
      if (truth == 0 || truth == test::kFloor) continue;
      ++o.objects;
      const int k = r.point_primitive[i];
      if (k < 0) continue;
      ++o.explained;
      o.cylinder_in_cylinder += truth == test::kCylinder && r.primitives[static_cast<size_t>(k)].type == PrimitiveType::kCylinder;
    }
    std::printf("[figure] one residual part, fit.residual.rounds %d: %d primitives, %d of the objects' %d points "
                "explained, %d of the cylinder's in a cylinder\n",
                rounds, o.primitives, o.explained, o.objects, o.cylinder_in_cylinder);
    return o;
  };
  const Outcome one = run(1), two = run(2);
  EXPECT_GT(two.primitives, one.primitives);
  EXPECT_LT(one.explained, one.objects / 2);
  EXPECT_GT(two.explained, two.objects * 9 / 10);
  EXPECT_GT(two.cylinder_in_cylinder, one.cylinder_in_cylinder);
}

TEST(Extraction, DeterministicForOneSeed) {
  const test::SyntheticScene scene;
  const Eigen::Isometry3d T = test::DefaultCamera();
  const auto cloud = test::RenderScene(scene, T, 320, 240, 0.002, 9);
  for (const auto& seg : kSegmenters) {
    ExtractionConfig config;
    config.segmenter = seg;
    config.preprocess.subsample.step_px = 1;
    config.seed = 42;
    const ExtractionResult a = Extract(*cloud, T, {}, config), b = Extract(*cloud, T, {}, config);
    ASSERT_EQ(a.primitives.size(), b.primitives.size()) << seg;
    for (size_t i = 0; i < a.primitives.size(); ++i) {
      ASSERT_EQ(a.primitives[i].type, b.primitives[i].type) << seg;
      ASSERT_EQ(a.primitives[i].coefficients.size(), b.primitives[i].coefficients.size());
      for (Eigen::Index k = 0; k < a.primitives[i].coefficients.size(); ++k)
        EXPECT_EQ(a.primitives[i].coefficients[k], b.primitives[i].coefficients[k]) << seg << " primitive " << i;
    }
    EXPECT_EQ(a.point_primitive, b.point_primitive) << seg;
    EXPECT_EQ(a.point_segment, b.point_segment) << seg;
  }
}

// fit.shift_refit in Extract: on an organized cloud it refits plane primitives' coefficients only
// (the same primitives, inliers and per-point ids), each within its max_change_deg of the fit's;
// off, or on an unorganized cloud, nothing changes. The synthetic frame has no lateral shifts, so
// this checks the wiring, not the gain (shift_refit_test and bench perception do that).
TEST(Extraction, ShiftRefitChangesOnlyPlaneCoefficientsOfOrganizedClouds) {
  const Eigen::Isometry3d T = test::DefaultCamera();
  const auto cloud = test::RenderScene(test::SyntheticScene(), T, 320, 240, 0.002, 9);
  ExtractionConfig config;
  config.preprocess.subsample.step_px = 1;  // 320 x 240 already
  const ExtractionResult plain = Extract(*cloud, T, {}, config);
  config.shift_refit.enabled = true;
  const ExtractionResult refit = Extract(*cloud, T, {}, config);
  ASSERT_EQ(plain.status, ExtractionStatus::kOk) << plain.reason;
  ASSERT_EQ(refit.primitives.size(), plain.primitives.size());
  EXPECT_EQ(plain.shift_refitted, 0);
  EXPECT_GT(refit.shift_refitted, 0);
  EXPECT_EQ(refit.point_primitive, plain.point_primitive);
  int changed = 0;
  for (size_t i = 0; i < plain.primitives.size(); ++i) {
    const Primitive &a = plain.primitives[i], &b = refit.primitives[i];
    ASSERT_EQ(a.type, b.type);
    EXPECT_EQ(a.inliers_world, b.inliers_world);
    if (a.coefficients == b.coefficients) continue;
    ++changed;
    ASSERT_EQ(a.type, PrimitiveType::kPlane);
    const double turn = std::acos(std::min(1.0, a.PlaneNormal().normalized().dot(b.PlaneNormal().normalized())));
    EXPECT_LE(turn, config.shift_refit.max_change_deg * M_PI / 180);
    EXPECT_NEAR(b.PlaneNormal().normalized().dot(b.visual_centroid) + b.coefficients[3] / b.PlaneNormal().norm(), 0, 1e-9);
  }
  EXPECT_EQ(changed, refit.shift_refitted);
  // The same points without their image grid: no pixels, no refit.
  LabelledCloud flat = *cloud;
  flat.width = static_cast<uint32_t>(flat.size());
  flat.height = 1;
  const ExtractionResult unorganized = Extract(flat, T, {}, config);
  EXPECT_EQ(unorganized.shift_refitted, 0);
}

TEST(Extraction, ArmBoxesRemovePoints) {
  const test::SyntheticScene scene;
  const Eigen::Isometry3d T = test::DefaultCamera();
  const auto cloud = test::RenderScene(scene, T, 320, 240, 0.0, 1);
  ExtractionConfig config;
  config.preprocess.subsample.step_px = 1;
  ArmBox arm;  // a "link" around the cylinder
  arm.T_world_box.translation() = Eigen::Vector3d(0.3, 0, 0.125);
  arm.half_extents_m = Eigen::Vector3d(0.07, 0.07, 0.13);
  const ExtractionResult r = Extract(*cloud, T, {arm}, config);
  ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
  for (size_t i = 0; i < cloud->size(); ++i)
    if ((*cloud)[i].label == test::kCylinder) {
      EXPECT_EQ(r.point_primitive[i], -1);
    }
  for (const auto& p : r.primitives) EXPECT_NE(p.type, PrimitiveType::kCylinder);
}

void Paint(LabelledPoint* p, uint8_t r, uint8_t g, uint8_t b) {
  p->r = r;
  p->g = g;
  p->b = b;
}

// A 320 x 240 organized view (f = 262.5 px, sensor at the origin looking along +z) of surfaces
// facing the sensor: column u at depth depth_of(u) plus 1 mm noise (one draw per pixel, row-major,
// from `seed`), coloured by paint(u, &point).
constexpr int kFrontalW = 320, kFrontalH = 240;
template <class DepthOf, class PaintOf>
LabelledCloud FrontalCloud(uint64_t seed, DepthOf depth_of, PaintOf paint) {
  const int w = kFrontalW, h = kFrontalH;
  const double f = 262.5, cx = (w - 1) / 2.0, cy = (h - 1) / 2.0;
  LabelledCloud cloud;
  cloud.width = w;
  cloud.height = h;
  cloud.resize(static_cast<size_t>(w) * h);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.001);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const double z = depth_of(u) + noise(rng);
      auto& p = cloud[static_cast<size_t>(v) * w + u];
      p.x = static_cast<float>(z * (u - cx) / f);
      p.y = static_cast<float>(z * (v - cy) / f);
      p.z = static_cast<float>(z);
      paint(u, &p);
    }
  return cloud;
}

// A wall 2 m in front of the sensor, seen left and right of a pillar 1.2 m away: the two wall
// parts are one surface. fit.coplanar gives them one primitive (and every wall pixel its id); off,
// each part has its own. The pillar, parallel but 0.8 m nearer, stays apart. The wall and the pillar
// have different colours, so the colour edges (on by default) run along the pillar's sides: the
// wall parts do not meet each other, and the line between them crosses the pillar, not the wall.
TEST(Coplanar, MergesAWallSeenAroundAPillar) {
  const int w = kFrontalW, h = kFrontalH;
  auto pillar = [](int u) { return u >= 130 && u < 190; };
  const LabelledCloud cloud = FrontalCloud(
      3, [&](int u) { return pillar(u) ? 1.2 : 2.0; },
      [&](int u, LabelledPoint* p) { pillar(u) ? Paint(p, 90, 90, 95) : Paint(p, 230, 225, 210); });
  for (const bool merge : {false, true}) {
    ExtractionConfig config;
    config.coplanar.enabled = merge;
    const ExtractionResult r = Extract(cloud, Eigen::Isometry3d::Identity(), {}, config);
    ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    int walls = 0, pillars = 0;
    for (const auto& p : r.primitives) {
      // A share of the points it was fitted to (with the pillar's edge bands, normal-less border
      // points, among them): never more than all of them.
      EXPECT_GT(p.inlier_ratio, 0) << "primitive " << p.id;
      EXPECT_LE(p.inlier_ratio, 1) << "primitive " << p.id;
      if (p.type != PrimitiveType::kPlane || std::abs(p.PlaneNormal().normalized().z()) < 0.999) continue;
      const double depth = -p.coefficients(3) / p.PlaneNormal().norm();
      if (std::abs(std::abs(depth) - 2.0) < 0.01) ++walls;
      if (std::abs(std::abs(depth) - 1.2) < 0.01) ++pillars;
    }
    EXPECT_EQ(walls, merge ? 1 : 2) << "coplanar " << merge;
    EXPECT_EQ(pillars, 1) << "coplanar " << merge;
    const int left = r.point_primitive[static_cast<size_t>(h / 2) * w + 40];
    const int right = r.point_primitive[static_cast<size_t>(h / 2) * w + 280];
    ASSERT_GE(left, 0);
    ASSERT_GE(right, 0);
    EXPECT_EQ(left == right, merge) << "coplanar " << merge;
  }
}

// Two coplanar fronts 2 m in front of the sensor, one colour, with a recess between them: 10 columns
// (7.6 cm) 4 cm deeper, the carcass seen through the gap between two cabinets. The fronts do not
// touch and no third coplanar plane lies between them, so only the recess tells them apart from a
// wall seen around a pillar (the test above): with coplanar.keep_apart_across_recess they stay
// two planes, without it fit.coplanar makes them one.
TEST(Coplanar, KeepsFrontsApartAcrossARecess) {
  const int w = kFrontalW, h = kFrontalH;
  auto recess = [](int u) { return u >= 155 && u < 165; };
  const LabelledCloud cloud = FrontalCloud(
      4, [&](int u) { return recess(u) ? 2.04 : 2.0; }, [](int, LabelledPoint* p) { Paint(p, 200, 158, 107); });
  for (const bool keep_apart : {false, true}) {
    ExtractionConfig config;
    config.coplanar.keep_apart_across_recess = keep_apart;
    const ExtractionResult r = Extract(cloud, Eigen::Isometry3d::Identity(), {}, config);
    ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    int fronts = 0;
    for (const auto& p : r.primitives) {
      if (p.type != PrimitiveType::kPlane || std::abs(p.PlaneNormal().normalized().z()) < 0.999) continue;
      if (std::abs(std::abs(p.coefficients(3) / p.PlaneNormal().norm()) - 2.0) < 0.01) ++fronts;
    }
    const int left = r.point_primitive[static_cast<size_t>(h / 2) * w + 60];
    const int right = r.point_primitive[static_cast<size_t>(h / 2) * w + 260];
    ASSERT_GE(left, 0);
    ASSERT_GE(right, 0);
    EXPECT_EQ(fronts, keep_apart ? 2 : 1) << "keep apart " << keep_apart;
    EXPECT_EQ(left != right, keep_apart) << "keep apart " << keep_apart;
    // The evidence travels with the primitives (fusion.respect_frame_splits reads it).
    const auto& apart = r.primitives[static_cast<size_t>(left)].kept_apart_from;
    EXPECT_EQ(std::count(apart.begin(), apart.end(), right), keep_apart ? 1 : 0);
  }
}

// A wall 2 m in front of the sensor with a dark board leaning on it between columns 148 and 172: a
// plane tilted by about 4 degrees, touching the wall at its left edge and 12 mm in front of it at
// its right. The line between the two wall parts crosses only the board, all of it on the sensor's
// side of the wall and within fit.coplanar.max_offset_m: the foot of something standing on (or
// against) the plane, not a recess, so the two parts are one wall. (Points of another primitive
// within the band count as a recess only beyond the plane, as the top face of a lower fridge door
// seen through the gap under the upper one: KeepsFrontsApartAcrossARecess keeps that rule.)
TEST(Coplanar, MergesAWallAroundTheFootOfSomethingLeaningOnIt) {
  const int w = kFrontalW, h = kFrontalH;
  auto board = [](int u) { return u >= 148 && u < 172; };
  const LabelledCloud cloud = FrontalCloud(
      5, [&](int u) { return board(u) ? 2.0 - 0.012 * (u - 148) / 23.0 : 2.0; },
      [&](int u, LabelledPoint* p) { board(u) ? Paint(p, 60, 50, 45) : Paint(p, 230, 225, 210); });
  const ExtractionConfig config;
  const ExtractionResult r = Extract(cloud, Eigen::Isometry3d::Identity(), {}, config);
  ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
  const int left = r.point_primitive[static_cast<size_t>(h / 2) * w + 60];
  const int right = r.point_primitive[static_cast<size_t>(h / 2) * w + 260];
  const int on_board = r.point_primitive[static_cast<size_t>(h / 2) * w + 164];
  ASSERT_GE(left, 0);
  ASSERT_GE(right, 0);
  ASSERT_GE(on_board, 0);
  EXPECT_NE(on_board, left) << "the board is a primitive of its own";
  EXPECT_EQ(left, right) << "the wall's two parts are one primitive";
  int walls = 0;
  for (const auto& p : r.primitives)
    if (p.type == PrimitiveType::kPlane && std::abs(p.PlaneNormal().normalized().z()) > 0.999 &&
        std::abs(std::abs(p.coefficients(3) / p.PlaneNormal().norm()) - 2.0) < 0.01)
      ++walls;
  EXPECT_EQ(walls, 1);
}

// A wall 2 m in front of the sensor, one colour, given as three labelled parts (segment.labels):
// the left half, the right half, and a 20 x 20 px facet where they meet in the middle rows, tilted
// by about 4 degrees and up to 1 cm behind the wall. The halves touch above and below the facet
// without a colour edge: fragments of one face, so fit.coplanar merges them, although the line
// between their centroids crosses only the facet, another primitive within the band on the far
// side, which counts as a recess between two planes that do not touch.
TEST(Coplanar, MergesTouchingFragmentsWhateverTheirCentroidLineCrosses) {
  const int w = kFrontalW, h = kFrontalH;
  auto facet = [](int u, int v) { return u >= 150 && u < 170 && v >= 110 && v < 130; };
  LabelledCloud cloud = FrontalCloud(6, [](int) { return 2.0; }, [](int, LabelledPoint* p) { Paint(p, 200, 190, 170); });
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      LabelledPoint& p = cloud[static_cast<size_t>(v) * w + u];
      p.label = u < w / 2 ? 1 : 2;
      if (!facet(u, v)) continue;
      p.label = 3;
      p.getVector3fMap() *= static_cast<float>((2.0 + 0.01 * (u - 150) / 19.0) / 2.0);  // along its ray
    }
  ExtractionConfig config;
  config.segmenter = "segment.labels";
  const ExtractionResult r = Extract(cloud, Eigen::Isometry3d::Identity(), {}, config);
  ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
  const int left = r.point_primitive[static_cast<size_t>(h / 2) * w + 60];
  const int right = r.point_primitive[static_cast<size_t>(h / 2) * w + 260];
  const int on_facet = r.point_primitive[static_cast<size_t>(120) * w + 166];
  ASSERT_GE(left, 0);
  ASSERT_GE(right, 0);
  ASSERT_GE(on_facet, 0);
  EXPECT_NE(on_facet, left) << "the facet is a primitive of its own";
  EXPECT_EQ(left, right) << "the two halves are one primitive";
}

// Three coplanar fronts 2 m in front of the sensor, oak with a 1 px light gap line between them
// (a 4 mm gap: no depth edge, only a colour one; one line on a column the 2 px subsampling skips).
// With colour edges, segment.organized and fit.coplanar keep three front planes: the neighbours
// meet along an edge, the outer two have the middle one between them. Without, they are one plane.
// (With edges, the middle of each gap line's 3 px band is left to a thin plane of its own, not
// counted as a front: fewer than 1000 points.)
TEST(ColourEdges, KeepCoplanarFrontsApart) {
  const int w = kFrontalW, h = kFrontalH;
  const LabelledCloud cloud = FrontalCloud(
      5, [](int) { return 2.0; },
      [](int u, LabelledPoint* p) { u == 107 || u == 212 ? Paint(p, 240, 240, 230) : Paint(p, 200, 158, 107); });
  const auto at = [&](const ExtractionResult& r, int u) { return r.point_primitive[static_cast<size_t>(h / 2) * w + u]; };
  for (const bool edges : {false, true}) {
    ExtractionConfig config;
    config.preprocess.colour_edges.enabled = edges;
    const ExtractionResult r = Extract(cloud, Eigen::Isometry3d::Identity(), {}, config);
    ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    const int left = at(r, 50), middle = at(r, 160), right = at(r, 270);
    ASSERT_GE(left, 0);
    ASSERT_GE(middle, 0);
    ASSERT_GE(right, 0);
    int planes = 0;
    for (const auto& p : r.primitives)
      if (p.type == PrimitiveType::kPlane && std::abs(p.PlaneNormal().normalized().z()) > 0.999 &&
          p.inliers_world.cols() >= 1000)
        ++planes;
    if (edges) {
      EXPECT_EQ(planes, 3);
      const auto& apart = r.primitives[static_cast<size_t>(middle)].kept_apart_from;
      EXPECT_EQ(std::count(apart.begin(), apart.end(), left), 1);
      EXPECT_EQ(std::count(apart.begin(), apart.end(), right), 1);
      EXPECT_NE(left, middle);
      EXPECT_NE(middle, right);
      EXPECT_NE(left, right);
    } else {
      EXPECT_EQ(planes, 1);
      EXPECT_EQ(left, middle);
      EXPECT_EQ(middle, right);
    }
  }
}

// Share of the input pixels in columns [u0, u1) that the segmenter put in the segment of pixel
// (u_ref, middle row).
double ShareInSegmentOf(const ExtractionResult& r, int u_ref, int u0, int u1) {
  const int w = kFrontalW, h = kFrontalH;
  const int ref = r.point_segment[static_cast<size_t>(h / 2) * w + u_ref];
  int same = 0, all = 0;
  for (int v = 0; v < h; ++v)
    for (int u = u0; u < u1; ++u) {
      ++all;
      same += ref >= 0 && r.point_segment[static_cast<size_t>(v) * w + u] == ref;
    }
  return all ? static_cast<double>(same) / all : 0.0;
}

// A front and a coplanar panel 2 m away with a 1 px light gap line between them; the panel is too
// small to be a plane region (min_plane_points), so only refinement can give it to the front.
// PCL's rule grows the front through the line into the panel; ours stops at the line.
TEST(Refinement, StopsAtColourEdges) {
  const LabelledCloud cloud = FrontalCloud(
      7, [](int) { return 2.0; },
      [](int u, LabelledPoint* p) { u == 240 ? Paint(p, 240, 240, 230) : Paint(p, 200, 158, 107); });
  for (const bool stop : {false, true}) {
    ExtractionConfig config;
    config.organized.min_plane_points = 5000;  // the front (~14000 processed points) only
    config.organized.refine_stops_at_colour_edges = stop;
    const ExtractionResult r = Extract(cloud, Eigen::Isometry3d::Identity(), {}, config);
    ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    const double panel = ShareInSegmentOf(r, 100, 250, kFrontalW);
    std::printf("[figure] refinement stops at colour edges %d: %.2f of the panel in the front's segment\n", stop, panel);
    if (stop) EXPECT_LT(panel, 0.05);
    else EXPECT_GT(panel, 0.9);
  }
}

// A panel 18 mm proud of a front 1 m away (a handle's face stands 25 mm proud), one colour, too small
// to be a plane region: PCL's fixed 2 cm refinement distance gives the panel to the front; ours,
// 1 cm + 0.005 z^2 (1.5 cm at 1 m), leaves it out.
TEST(Refinement, DepthDependentDistanceLeavesAProudPanel) {
  const LabelledCloud cloud = FrontalCloud(
      9, [](int u) { return u >= 240 ? 0.982 : 1.0; }, [](int, LabelledPoint* p) { Paint(p, 200, 158, 107); });
  for (const bool pcl_rule : {true, false}) {
    ExtractionConfig config;
    config.organized.min_plane_points = 5000;
    if (pcl_rule) {
      config.organized.refine_distance_m = 0.02;
      config.organized.refine_distance_per_m2 = 0;
    }
    const ExtractionResult r = Extract(cloud, Eigen::Isometry3d::Identity(), {}, config);
    ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
    // The panel's columns away from the step, where its normals are its own.
    const double panel = ShareInSegmentOf(r, 100, 260, kFrontalW);
    std::printf("[figure] refinement %s: %.2f of the proud panel in the front's segment\n",
                pcl_rule ? "PCL's 2 cm" : "1 cm + 0.005 z^2", panel);
    if (pcl_rule) EXPECT_GT(panel, 0.9);
    else EXPECT_LT(panel, 0.05);
  }
}

// A wall 2 m away seen left and right of a nearer panel, the right part too small to be a plane
// region. PCL's refinement pass from right to left compares (row r, column 0) with (row r - 1, last
// column): the left wall's plane took the right part through the image's side. Ours does not.
TEST(Refinement, DoesNotWrapAroundTheImage) {
  const LabelledCloud cloud = FrontalCloud(
      11, [](int u) { return u >= 60 && u < 290 ? 1.0 : 2.0; }, [](int, LabelledPoint* p) { Paint(p, 200, 158, 107); });
  ExtractionConfig config;
  config.organized.min_plane_points = 3000;  // the left part (~3600 processed points), not the right (~1800)
  const ExtractionResult r = Extract(cloud, Eigen::Isometry3d::Identity(), {}, config);
  ASSERT_EQ(r.status, ExtractionStatus::kOk) << r.reason;
  const double right = ShareInSegmentOf(r, 20, 296, kFrontalW);
  std::printf("[figure] %.2f of the right wall part in the left part's segment\n", right);
  EXPECT_LT(right, 0.05);
}

// fit.gravity_prior. A plane primitive fitted to `n` points of a `length` x `width` rectangle
// (axes `along` and `across`) through `centre`, each displaced along the true normal by Gaussian
// noise of `sigma_m`; the primitive's normal is the true normal turned by `tilt_deg` about
// `along`, as a biased fit's would be.
Primitive TiltedPlane(const Eigen::Vector3d& centre, const Eigen::Vector3d& along, const Eigen::Vector3d& across,
                      double length, double width, int n, double sigma_m, double tilt_deg, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::normal_distribution<double> noise(0, sigma_m);
  const Eigen::Vector3d normal = along.cross(across).normalized();
  Primitive p;
  p.type = PrimitiveType::kPlane;
  p.inliers_world.resize(3, n);
  for (int i = 0; i < n; ++i)
    p.inliers_world.col(i) = (centre + u(rng) * length * along + u(rng) * width * across + noise(rng) * normal).cast<float>();
  const Eigen::Vector3d tilted = Eigen::AngleAxisd(tilt_deg * M_PI / 180.0, along.normalized()) * normal;
  p.coefficients = Eigen::Vector4d(tilted.x(), tilted.y(), tilted.z(), -tilted.dot(centre));
  FinalizeGeometry(&p);
  return p;
}

TEST(GravityPrior, AlignsANarrowStripsNormalWithinItsUncertainty) {
  GravityPriorConfig config;
  config.enabled = true;
  // A board's 2 cm side seen at 1.5 m (a vertical face, normal +x), its fit tilted 5 degrees about
  // its long axis: across 2 cm, 3 mm of noise leaves the tilt uncertain by several degrees.
  const Eigen::Vector3d centre(1.5, 0.2, 0.9);
  std::vector<Primitive> planes = {TiltedPlane(centre, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), 0.5, 0.02,
                                               300, 0.003, 5.0, 1)};
  ASSERT_LE(5.0 * M_PI / 180.0, 3.0 * PlaneNormalSigma(planes[0])) << "the strip must be uncertain enough to align";
  EXPECT_EQ(ApplyGravityPrior(config, &planes), 1);
  const Primitive& p = planes[0];
  EXPECT_NEAR(p.coefficients[2], 0.0, 1e-12);            // the normal is horizontal now
  EXPECT_NEAR(p.coefficients.head<3>().norm(), 1.0, 1e-12);
  EXPECT_GT(p.coefficients[0], 0.999);                   // and still faces +x (its own side)
  EXPECT_NEAR(p.coefficients.head<3>().dot(p.visual_centroid) + p.coefficients[3], 0.0, 1e-12);
  // The geometry that depends on the model follows it: the patch centre lies on the new plane.
  EXPECT_NEAR(p.coefficients.head<3>().dot(p.geometric_centroid) + p.coefficients[3], 0.0, 1e-9);

  // The same 5 degrees on a wide, well-sampled face is evidence of a tilt, and stays.
  std::vector<Primitive> wide = {TiltedPlane(centre, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), 0.5, 0.5,
                                             2000, 0.001, 5.0, 2)};
  const Eigen::Vector4d before = wide[0].coefficients;
  EXPECT_EQ(ApplyGravityPrior(config, &wide), 0);
  EXPECT_EQ(wide[0].coefficients, before);
  // ... unless the statistical gate is off (sigmas 0: the angle alone).
  config.sigmas = 0;
  EXPECT_EQ(ApplyGravityPrior(config, &wide), 1);
  EXPECT_NEAR(wide[0].coefficients[2], 0.0, 1e-12);
}

TEST(GravityPrior, AlignsNearHorizontalPlanesWithTheUpAxisOfEitherSign) {
  GravityPriorConfig config;
  config.enabled = true;
  config.sigmas = 0;
  // A counter top (normal +z) and its underside (normal -z), 4 degrees off.
  std::vector<Primitive> planes = {
      TiltedPlane({0, 0, 0.9}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), 0.6, 0.4, 500, 0.002, 4.0, 3),
      TiltedPlane({0, 0, 0.86}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 0.6, 0.4, 500, 0.002, 4.0, 4)};
  ASSERT_GT(planes[0].coefficients[2], 0.99);
  ASSERT_LT(planes[1].coefficients[2], -0.99);
  EXPECT_EQ(ApplyGravityPrior(config, &planes), 2);
  EXPECT_EQ(planes[0].coefficients.head<3>(), Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(planes[1].coefficients.head<3>(), Eigen::Vector3d(0, 0, -1));
  EXPECT_NEAR(planes[0].coefficients[3], -planes[0].visual_centroid.z(), 1e-12);

  // Another world convention: y up (a camera-like frame would be -y). The same top, seen in a
  // frame whose y axis points up, is aligned with y; in the z-up reading it is a wall.
  config.up = "+y";
  std::vector<Primitive> y_up = {
      TiltedPlane({0, 0.9, 0}, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), 0.6, 0.4, 500, 0.002, 4.0, 5)};
  ASSERT_GT(y_up[0].coefficients[1], 0.99);
  EXPECT_EQ(ApplyGravityPrior(config, &y_up), 1);
  EXPECT_EQ(y_up[0].coefficients.head<3>(), Eigen::Vector3d(0, 1, 0));
}

// fit.gravity_prior.manhattan. A wall facing `azimuth_deg` (its normal's angle from +x about +z):
// 1.2 x 1 m, 3000 points, 1 mm of noise, so its normal is known to a few hundredths of a degree.
Primitive Wall(double azimuth_deg, uint64_t seed) {
  const double a = azimuth_deg * M_PI / 180.0;
  const Eigen::Vector3d normal(std::cos(a), std::sin(a), 0), along = Eigen::Vector3d::UnitZ().cross(normal);
  return TiltedPlane(-3.0 * normal + Eigen::Vector3d(0, 0, 1), along, Eigen::Vector3d::UnitZ(), 1.2, 1.0, 3000, 0.001, 0.0,
                     seed);
}

// A 2 cm vertical strip (a door's edge) facing `azimuth_deg`, its fit turned `turn_deg` about the
// vertical: across 2 cm, 3 mm of noise leaves that turn uncertain by several degrees.
Primitive VerticalStrip(double azimuth_deg, double turn_deg, uint64_t seed) {
  const double a = azimuth_deg * M_PI / 180.0;
  const Eigen::Vector3d normal(std::cos(a), std::sin(a), 0), across = normal.cross(Eigen::Vector3d::UnitZ());
  return TiltedPlane(1.5 * normal + Eigen::Vector3d(0, 0, 0.9), Eigen::Vector3d::UnitZ(), across, 0.5, 0.02, 300, 0.003,
                     turn_deg, seed);
}

double AzimuthDeg(const Primitive& p) { return std::atan2(p.coefficients[1], p.coefficients[0]) * 180.0 / M_PI; }

TEST(GravityPrior, ManhattanTurnsAVerticalStripToTheFramesOwnWalls) {
  GravityPriorConfig config;
  config.enabled = true;
  // A room turned 30 degrees from the world's axes: two walls at right angles (30 and 120
  // degrees) and a door edge facing 120 + 90 = 210 degrees whose fit is turned 5 degrees.
  std::vector<Primitive> frame = {Wall(30.0, 11), Wall(120.0, 12), VerticalStrip(210.0, 5.0, 13)};
  ASSERT_NEAR(AzimuthDeg(frame[2]), -145.0, 0.01);  // 215 degrees
  ASSERT_LE(5.0 * M_PI / 180.0, 3.0 * PlaneNormalSigma(frame[2])) << "the strip must be uncertain enough to turn";
  // Levelling alone cannot help: the strip's normal is horizontal already.
  std::vector<Primitive> levelled = frame;
  EXPECT_EQ(ApplyGravityPrior(config, &levelled), 3);
  EXPECT_NEAR(AzimuthDeg(levelled[2]), -145.0, 0.01);

  config.manhattan = true;
  int to_manhattan = -1;
  EXPECT_EQ(ApplyGravityPrior(config, &frame, &to_manhattan), 3);
  EXPECT_EQ(to_manhattan, 3);
  // The frame's own directions (30 + k 90), not the world's (k 90): 210 degrees is -150.
  EXPECT_NEAR(AzimuthDeg(frame[2]), -150.0, 0.05);
  EXPECT_NEAR(frame[2].coefficients.head<3>().norm(), 1.0, 1e-12);
  EXPECT_NEAR(frame[2].coefficients[2], 0.0, 1e-12);
  EXPECT_NEAR(frame[2].coefficients.head<3>().dot(frame[2].visual_centroid) + frame[2].coefficients[3], 0.0, 1e-12);
  // The walls take the directions they set, within 0.05 degrees of their own.
  EXPECT_NEAR(AzimuthDeg(frame[0]), 30.0, 0.05);
  EXPECT_NEAR(AzimuthDeg(frame[1]), 120.0, 0.05);

  // The same room in a y-up world (z turned onto y): the horizontal directions are then in the
  // x-z plane, and the door edge takes the turned room's direction all the same.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  ASSERT_TRUE((R * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitY()));
  auto rotated = [&](Primitive p) {
    p.inliers_world = R.cast<float>() * p.inliers_world;
    p.coefficients.head<3>() = R * p.coefficients.head<3>();
    FinalizeGeometry(&p);
    return p;
  };
  std::vector<Primitive> y_up = {rotated(Wall(30.0, 11)), rotated(Wall(120.0, 12)), rotated(VerticalStrip(210.0, 5.0, 13))};
  config.up = "+y";
  EXPECT_EQ(ApplyGravityPrior(config, &y_up, &to_manhattan), 3);
  EXPECT_EQ(to_manhattan, 3);
  const double a = -150.0 * M_PI / 180.0;
  const Eigen::Vector3d expected = R * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
  EXPECT_LT(std::acos(std::min(1.0, y_up[2].coefficients.head<3>().dot(expected))) * 180.0 / M_PI, 0.05);
}

TEST(GravityPrior, ManhattanLeavesWhatItsDirectionsCannotExplain) {
  GravityPriorConfig config;
  config.enabled = true;
  config.manhattan = true;
  int to_manhattan = -1;
  // No well-determined wall: the strips are only levelled, whatever their azimuth.
  std::vector<Primitive> strips = {VerticalStrip(0.0, 5.0, 21), VerticalStrip(90.0, 4.0, 22)};
  EXPECT_EQ(ApplyGravityPrior(config, &strips, &to_manhattan), 2);
  EXPECT_EQ(to_manhattan, 0);
  EXPECT_NEAR(AzimuthDeg(strips[0]), 5.0, 0.01);
  EXPECT_NEAR(AzimuthDeg(strips[1]), 94.0, 0.01);

  // A wall at 0 degrees sets the directions. A strip 25 degrees off them (a board set at an
  // angle) is beyond max_angle_deg (15): only levelled. A well-sampled face 5 degrees off (a
  // cabinet turned on purpose) is evidence of its turn, outside 3 sigmas: only levelled, and too
  // far from the wall (beyond 3 anchor sigmas) to pull the directions towards it, though its own
  // normal is as well known. A strip 5 degrees off is turned.
  const Primitive face = TiltedPlane(Eigen::Vector3d(1.5, 0.0, 1.0), Eigen::Vector3d::UnitZ(),
                                     Eigen::AngleAxisd(5.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * -Eigen::Vector3d::UnitY(),
                                     0.5, 0.5, 2000, 0.001, 0.0, 24);
  std::vector<Primitive> frame = {Wall(0.0, 25), VerticalStrip(25.0, 0.0, 23), face, VerticalStrip(-90.0, 5.0, 26)};
  ASSERT_NEAR(AzimuthDeg(frame[2]), 5.0, 0.01);
  ASSERT_LT(PlaneNormalSigma(frame[2]), config.manhattan_anchor_sigma_deg * M_PI / 180.0) << "the face must be an anchor";
  EXPECT_EQ(ApplyGravityPrior(config, &frame, &to_manhattan), 4);
  EXPECT_EQ(to_manhattan, 2);  // the wall and the last strip
  EXPECT_NEAR(AzimuthDeg(frame[0]), 0.0, 0.01);
  EXPECT_NEAR(AzimuthDeg(frame[1]), 25.0, 0.01);
  EXPECT_NEAR(AzimuthDeg(frame[2]), 5.0, 0.01);
  EXPECT_NEAR(AzimuthDeg(frame[3]), -90.0, 0.01);
  // Off by default, and nothing turned when the prior as a whole is off.
  EXPECT_FALSE(GravityPriorConfig{}.manhattan);
  config.enabled = false;
  std::vector<Primitive> off = {Wall(0.0, 27), VerticalStrip(90.0, 5.0, 28)};
  EXPECT_EQ(ApplyGravityPrior(config, &off, &to_manhattan), 0);
  EXPECT_EQ(to_manhattan, 0);
  EXPECT_NEAR(AzimuthDeg(off[1]), 95.0, 0.01);
}

TEST(GravityPrior, LeavesTiltedPlanesOtherModelsAndDisabledRunsAlone) {
  GravityPriorConfig config;
  config.enabled = true;
  config.sigmas = 0;
  // 30 degrees off the vertical and 60 off the up axis: neither horizontal nor vertical.
  std::vector<Primitive> prims = {
      TiltedPlane({1, 0, 1}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), 0.3, 0.02, 200, 0.003, 30.0, 6)};
  Primitive cylinder;
  cylinder.type = PrimitiveType::kCylinder;
  cylinder.coefficients.resize(7);
  cylinder.coefficients << 0, 0, 1, 0, 0.1, 0.995, 0.05;  // its axis 5.7 degrees off the up axis
  cylinder.inliers_world = prims[0].inliers_world;
  prims.push_back(cylinder);
  const std::vector<Primitive> before = prims;
  EXPECT_EQ(ApplyGravityPrior(config, &prims), 0);
  for (size_t k = 0; k < prims.size(); ++k) EXPECT_EQ(prims[k].coefficients, before[k].coefficients);
  // Disabled (the default), not even a near-vertical strip moves.
  std::vector<Primitive> strip = {
      TiltedPlane({1, 0, 1}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), 0.5, 0.02, 300, 0.003, 5.0, 7)};
  const Eigen::VectorXd strip_before = strip[0].coefficients;
  EXPECT_FALSE(GravityPriorConfig{}.enabled);
  EXPECT_EQ(ApplyGravityPrior(GravityPriorConfig{}, &strip), 0);
  EXPECT_EQ(strip[0].coefficients, strip_before);
}

}  // namespace
}  // namespace primscene::perception
