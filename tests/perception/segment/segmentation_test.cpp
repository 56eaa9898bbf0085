// Every segmentation backend on the analytic tabletop (floor, two boxes, a cylinder), through the
// whole Extract() path: each object must end up in its own segment(s) and fitting must recover
// the right primitive types. Timings are printed, never asserted.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <set>

#include "primscene/perception/fit/extraction.h"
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
  return c;
}

void CheckScene(const std::string& segmenter, const LabelledCloud& cloud, const ExtractionResult& r) {
  ASSERT_EQ(r.status, ExtractionStatus::kOk) << segmenter << ": " << r.reason;
  SceneCheck check;
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (cloud[i].label == 0) continue;
    if (r.point_segment[i] >= 0) {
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
                                           "segment.euclidean", "segment.supports"),
                         [](const auto& info) { return info.param.substr(8); });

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
