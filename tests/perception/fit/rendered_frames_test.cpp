// Extract() on frames rendered by the simulator at test time (noise on): 3 kitchen views, 3
// tabletop views and the bench's 10-view tabletop sequence are rendered into a temporary folder
// with the primscene binary, then every
// ground-truth surface with >= 500 visible points must be matched (rendered_eval.h) by the default
// backend in >= kMinMatchedRate of cases. Every backend's figures are printed.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <unistd.h>

#include "../segment/supervoxels_compare.h"
#include "rendered_eval.h"

namespace primscene::perception {
namespace {
namespace fs = std::filesystem;

constexpr double kMinMatchedRate = 0.95;  // the issue's target for the default backend

std::string Binary() {
  const char* env = std::getenv("PRIMSCENE_BINARY");  // lets a build without sim/ point at one
  return env ? env : PRIMSCENE_BINARY;
}

const char* kKitchen = R"(seed: 1
scene:
  model: MODELS/kitchen.xml
  robot_base_body: armar_base
  camera: head_rgbd
sensor:
  noise:
    enabled: true
trajectory:
  keyframes:
    - {view: 0, base: [1.7, 1.5, 180], neck: [-50, 35, 0]}
    - {view: 1, base: [1.7, 2.3, 90], neck: [60, 35, 0]}
    - {view: 2, base: [2.0, 1.0, 30], neck: [-40, 25, 0]}
)";
const char* kTabletop = R"(seed: 1
scene:
  model: MODELS/tabletop.xml
sensor:
  noise:
    enabled: true
trajectory:
  keyframes:
    - {view: 0, neck: [-25, 40, 0]}
    - {view: 2, neck: [25, 40, 0]}
)";

class RenderedFrames : public ::testing::Test {
 protected:
  // Renders `config` into dir_/name (log beside it).
  static void Render(const std::string& config, const std::string& name) {
    const std::string cmd = "EGL_PLATFORM=surfaceless " + Binary() + " render " + config + " --out " +
                            (dir_ / name).string() + " --quiet > " + (dir_ / (name + ".log")).string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("primscene_rendered_frames_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    for (const auto& [name, text] : {std::pair{"kitchen", kKitchen}, std::pair{"tabletop", kTabletop}}) {
      std::string yaml = text;
      yaml.replace(yaml.find("MODELS"), 6, PRIMSCENE_MODELS_DIR);
      const fs::path config = dir_ / (std::string(name) + ".yaml");
      std::ofstream(config) << yaml;
      Render(config.string(), name);
      if (HasFatalFailure()) return;
    }
    // The bench's tabletop sequence itself (10 views, the extra box and cone, both hands raised).
    Render(std::string(PRIMSCENE_SOURCE_DIR) + "/experiments/configs/tabletop.yaml", "tabletop10");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  // Calls f(scene, frame index, frame, its organized cloud) on the 3 kitchen and 3 tabletop views;
  // returns how many it saw.
  static int ForEachTestFrame(
      const std::function<void(const char*, size_t, const RgbdFrame&, const LabelledCloud&)>& f) {
    int frames = 0;
    for (const char* scene : {"kitchen", "tabletop"}) {
      const TumSequence seq = TumSequence::Open((dir_ / scene).string());
      for (size_t i = 0; i < seq.size(); ++i, ++frames) {
        cv::Mat labels;
        const RgbdFrame frame = seq.Load(i, &labels);
        f(scene, i, frame, *MakeOrganizedCloud(frame, &labels));
      }
    }
    return frames;
  }
  static fs::path dir_;
};
fs::path RenderedFrames::dir_;

test::MatchCounts RunScene(const fs::path& folder, const std::string& segmenter, double* ms) {
  const TumSequence seq = TumSequence::Open(folder.string());
  const auto surfaces = test::ReadSurfaces((folder / "surfaces.json").string());
  ExtractionConfig config;
  if (!segmenter.empty()) config.segmenter = segmenter;
  test::MatchCounts total;
  *ms = 0;
  for (size_t i = 0; i < seq.size(); ++i) {
    std::vector<std::string> misses;
    const test::FrameRun fr = test::RunFrame(seq, i, surfaces, config, &misses);
    total.Add(fr.counts);
    *ms += (fr.preprocess_ms + fr.segment_ms + fr.fit_ms) / static_cast<double>(seq.size());
    if (segmenter.empty())
      for (const auto& m : misses) std::printf("[miss] %s frame %zu: %s\n", folder.filename().c_str(), i, m.c_str());
  }
  return total;
}

TEST_F(RenderedFrames, DefaultBackendMatchesSurfaces) {
  test::MatchCounts all;
  for (const char* scene : {"kitchen", "tabletop"}) {
    double ms = 0;
    const test::MatchCounts m = RunScene(dir_ / scene, "", &ms);
    std::printf("[figure] default backend, %s: %d / %d surfaces matched (%.1f %%), %.1f ms per frame\n", scene,
                m.matched, m.surfaces, 100 * m.Rate(), ms);
    all.Add(m);
  }
  ASSERT_GT(all.surfaces, 0);
  EXPECT_GE(all.Rate(), kMinMatchedRate) << all.matched << " / " << all.surfaces;
}

// The issue's rate on the tabletop alone (the second paper's objects, about 1 m away), over the
// 230 judged surfaces of the bench's 10-view tabletop sequence: met since 2026-12-17 (cones from all
// of a part's normals, no background band behind silhouettes, trimmed plane refits: 83.5 -> 96.1 %).
TEST_F(RenderedFrames, DefaultBackendMatchesTabletopSurfaces) {
  double ms = 0;
  const test::MatchCounts m = RunScene(dir_ / "tabletop10", "", &ms);
  std::printf("[figure] default backend, tabletop (10 views): %d / %d surfaces matched (%.1f %%), %.1f ms per frame\n",
              m.matched, m.surfaces, 100 * m.Rate(), ms);
  ASSERT_GT(m.surfaces, 200);
  EXPECT_GE(m.Rate(), kMinMatchedRate) << m.matched << " / " << m.surfaces;
}

// The same at manipulation range (tabletop_close.yaml: 10 views, the objects 0.6-0.9 m away, 176
// judged surfaces), rendered here only. Met since 2026-12-25 (fit.ransac.complexity_margin 0.05
// -> 0: the upright cone's visible side had been a cylinder tilted by its half-angle in every
// view, the 9 of the 11 misses; 93.8 -> 96.6 %). It fails with the old margin.
TEST_F(RenderedFrames, DefaultBackendMatchesTabletopSurfacesAtManipulationRange) {
  Render(std::string(PRIMSCENE_SOURCE_DIR) + "/experiments/configs/tabletop_close.yaml", "tabletop_close10");
  ASSERT_FALSE(HasFatalFailure());
  double ms = 0;
  const test::MatchCounts m = RunScene(dir_ / "tabletop_close10", "", &ms);
  std::printf("[figure] default backend, tabletop at manipulation range (10 views): %d / %d surfaces matched (%.1f %%), "
              "%.1f ms per frame\n",
              m.matched, m.surfaces, 100 * m.Rate(), ms);
  ASSERT_GT(m.surfaces, 150);
  EXPECT_GE(m.Rate(), kMinMatchedRate) << m.matched << " / " << m.surfaces;
}

TEST_F(RenderedFrames, EveryBackendPrintsFigures) {
  for (const std::string seg : {"segment.organized", "segment.lccp", "segment.region_growing", "segment.euclidean",
                                "segment.supports"})
    for (const char* scene : {"kitchen", "tabletop"}) {
      double ms = 0;
      const test::MatchCounts m = RunScene(dir_ / scene, seg, &ms);
      std::printf("[figure] %s, %s: %d / %d surfaces matched (%.1f %%), %.1f ms per frame\n", seg.c_str(), scene,
                  m.matched, m.surfaces, 100 * m.Rate(), ms);
      EXPECT_GT(m.surfaces, 0) << seg << " " << scene;
    }
}

// segment.organized's own plane regions (PlaneRegionsOwn) are PCL's OrganizedMultiPlaneSegmentation
// to the bit: the same segments, pixels in the same order and the same plane hints, on every rendered
// frame, with and without colour edges and the refinement's options.
TEST_F(RenderedFrames, OwnPlaneRegionsArePcls) {
  struct Variant {
    const char* name;
    bool colour_edges, refine, stops_at_edges;
    double refine_max_normal_deg;
    int min_plane_points;
  };
  const Variant variants[] = {{"default", true, true, true, 90, 800},
                              {"no colour edges", false, true, true, 90, 800},
                              {"no refinement", true, false, true, 90, 800},
                              {"normal check, edges do not stop", true, true, false, 45, 800},
                              {"small planes", true, true, true, 90, 50}};
  int planes = 0;
  const int frames = ForEachTestFrame([&](const char* scene, size_t i, const RgbdFrame& frame,
                                          const LabelledCloud& cloud) {
    for (const Variant& v : variants) {
      ExtractionConfig config;
      config.preprocess.colour_edges.enabled = v.colour_edges;
      const PreprocessedCloud pre = Preprocess(cloud, frame.T_world_camera, {}, config.preprocess);
      OrganizedConfig own = config.organized;
      own.refine_planes = v.refine;
      own.refine_stops_at_colour_edges = v.stops_at_edges;
      own.refine_max_normal_deg = v.refine_max_normal_deg;
      own.min_plane_points = v.min_plane_points;
      OrganizedConfig pcl_config = own;
      own.plane_regions = "own";
      pcl_config.plane_regions = "pcl";
      const Segmentation a = SegmentOrganized(pre, own), b = SegmentOrganized(pre, pcl_config);
      ASSERT_TRUE(a.ok && b.ok) << scene << " " << i << " " << v.name;
      ASSERT_EQ(a.segments.size(), b.segments.size()) << scene << " frame " << i << ", " << v.name;
      for (size_t k = 0; k < a.segments.size(); ++k) {
        const Segment& x = a.segments[k];
        const Segment& y = b.segments[k];
        EXPECT_EQ(x.hint, y.hint) << scene << " frame " << i << ", " << v.name << ", segment " << k;
        EXPECT_TRUE(x.indices == y.indices) << scene << " frame " << i << ", " << v.name << ", segment " << k << ": "
                                            << x.indices.size() << " vs " << y.indices.size() << " pixels";
        EXPECT_TRUE(x.plane == y.plane) << scene << " frame " << i << ", " << v.name << ", segment " << k << ": "
                                        << x.plane.transpose() << " vs " << y.plane.transpose();
        planes += x.hint == PrimitiveType::kPlane;
      }
    }
  });
  std::printf("[figure] own plane regions equal PCL's: %d frames x 5 variants, %d plane segments\n", frames, planes);
  EXPECT_EQ(frames, 6);  // 3 kitchen and 3 tabletop views
  EXPECT_GT(planes, 5 * 10);
}

// segment.lccp's own supervoxels (ExtractSupervoxels) are PCL's SupervoxelClustering to the bit on
// every rendered frame: the same labels, centroids, normals, adjacency and per-point labels, for
// segment.lccp's resolutions, PCL's example ones, PCL's own voxel normals, fine voxels with colour
// in the distance (where PCL's min_points rule thins the seeds), and refinement passes.
TEST_F(RenderedFrames, OwnSupervoxelsArePcls) {
  struct Variant {
    const char* name;
    float voxel, seed, colour;
    bool normals, refine;
  };
  const Variant variants[] = {{"segment.lccp's resolutions", 0.0125f, 0.05f, 0.f, true, false},
                              {"PCL's example resolutions", 0.0075f, 0.03f, 0.f, true, false},
                              {"PCL's voxel normals", 0.0125f, 0.05f, 0.f, false, false},
                              {"fine voxels, colour", 0.005f, 0.05f, 0.2f, true, false},
                              {"refined", 0.0125f, 0.05f, 0.f, true, true}};
  size_t supervoxels = 0;
  const int frames = ForEachTestFrame([&](const char* scene, size_t i, const RgbdFrame& frame,
                                          const LabelledCloud& cloud) {
    const PreprocessedCloud pre = Preprocess(cloud, frame.T_world_camera, {}, ExtractionConfig().preprocess);
    for (const Variant& v : variants) {
      const SupervoxelInput in = SupervoxelInputOf(pre, v.normals);
      SupervoxelParams p;
      p.voxel_resolution = v.voxel;
      p.seed_resolution = v.seed;
      p.color_importance = v.colour;
      p.refine = v.refine;
      const Supervoxels own = ExtractSupervoxels(*in.cloud, in.normals.get(), p);
      const Supervoxels pcl = ExtractSupervoxelsPcl(in.cloud, in.normals, p);
      test::ExpectSameSupervoxels(own, pcl, std::string(scene) + " frame " + std::to_string(i) + ", " + v.name);
      supervoxels += own.clusters.size();
    }
  });
  std::printf("[figure] own supervoxels equal PCL's: %d frames x 5 variants, %zu supervoxels\n", frames, supervoxels);
  EXPECT_EQ(frames, 6);  // 3 kitchen and 3 tabletop views
  EXPECT_GT(supervoxels, 6u * 5 * 100);
}

}  // namespace
}  // namespace primscene::perception
