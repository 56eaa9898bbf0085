// The perceive -> fuse loop shared by `primscene run` (simulated) and `primscene fuse` (recorded
// data): per frame, extract primitives, fuse them into the memory (Algorithm 1), and on request
// write the final model (primitives, scene graph, a .glb mesh).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "primscene/perception/core/config.h"
#include "primscene/perception/core/rgbd_frame.h"
#include "primscene/perception/core/staging_dir.h"
#include "primscene/perception/eval/metrics.h"
#include "primscene/perception/fit/extraction.h"
#include "primscene/perception/fusion/fusion.h"
#include "primscene/perception/fusion/primitive_memory.h"
#include "primscene/perception/graph/scene_graph.h"

namespace primscene::cli {

struct PerceptionSettings {
  perception::ExtractionConfig extraction;  // `perception`
  perception::FusionConfig fusion;          // `fusion`
  perception::SceneGraphConfig graph;       // `graph`
  perception::MetricsConfig metrics;        // `eval`
  double view_near_m = 0.45;  // `frustum.near_m`: frustum culling range [m] (the Xtion's 0.45-4.5 m)
  double view_far_m = 4.5;    // `frustum.far_m`
};
// Reads the sections perception, fusion, graph, eval and frustum of a document. `seed` is the
// document's top-level seed: perception.seed defaults to it. Throws ConfigError.
void Read(ConfigReader& root, uint64_t seed, PerceptionSettings* settings);
// For the commands whose frames are depth images (rendered or a TUM folder), which carry no
// normals: throws ConfigError naming `source` (ConfigReader::Source of that key: the file, or the
// --set that chose it) when preprocess.normals.method is "file" (a PCD/PLY input's own normals,
// `extract` only).
void RequireComputedNormals(const PerceptionSettings& settings, const std::string& source);

class PerceptionLoop {
 public:
  explicit PerceptionLoop(const PerceptionSettings& settings);

  struct Step {
    perception::ExtractionResult extraction;
    perception::FusionResult fusion;
    double cloud_ms = 0, fuse_ms = 0;
  };
  // One frame: organized cloud from the frame, Extract, Fuse. `labels` (the frame's ground-truth
  // label image) reach the cloud only when the segmenter is segment.labels, the ground-truth
  // ceiling; every other segmenter gets a cloud without them.
  Step Process(const perception::RgbdFrame& frame, const std::vector<perception::ArmBox>& arm_boxes,
               const cv::Mat* labels = nullptr);

  const perception::PrimitiveMemory& memory() const { return memory_; }
  const PerceptionSettings& settings() const { return settings_; }

  // primitives.json (no inliers), primitives_inliers.pcd (label = primitive id), scene_graph.json,
  // scene_graph.dot, primitives.glb. Throws std::runtime_error.
  void WriteModel(const StagingDir& dir) const;

 private:
  PerceptionSettings settings_;
  perception::PrimitiveMemory memory_;
};

// Peak resident set size of this process [MiB].
double PeakRssMiB();

}  // namespace primscene::cli
