#include "perception_loop.h"

#include <sys/resource.h>

#include <chrono>
#include <fstream>
#include <stdexcept>

#include "primitive_mesh.h"
#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/fusion/primitive_json.h"
#include "primscene/perception/io/cloud_io.h"

namespace primscene::cli {
using Clock = std::chrono::steady_clock;

static double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

void RequireComputedNormals(const PerceptionSettings& settings, const std::string& source) {
  const auto& normals = settings.extraction.preprocess.normals;
  if (normals.enabled && normals.method == "file")
    throw ConfigError("perception.preprocess.normals.method: file reads a PCD/PLY input's own normals (extract); "
                      "depth frames have none (" + source + ")");
}

void Read(ConfigReader& root, uint64_t seed, PerceptionSettings* s) {
  s->extraction.seed = seed;
  Read(root, &s->extraction);  // reads the `perception` section itself
  // Unless the config gives it, perception.seed follows the top-level seed in the written config
  // too: written out, it pinned the fits' draws when a sweep set `seed` on a resolved config.
  root.OmitFromResolved("perception.seed");
  {
    ConfigReader r = root.Child("fusion");
    Read(r, &s->fusion);
  }
  {
    ConfigReader r = root.Child("graph");
    Read(r, &s->graph);
  }
  {
    ConfigReader r = root.Child("eval");
    r.Read("eps_m", &s->metrics.eps_m, 0, 1);
    r.Read("grid_cell_m", &s->metrics.grid_cell_m, 0, 10);
  }
  {
    ConfigReader r = root.Child("frustum");
    r.Read("near_m", &s->view_near_m, 1e-3, 100);
    r.Read("far_m", &s->view_far_m, 1e-3, 1000);
    if (s->view_far_m <= s->view_near_m) throw ConfigError(r.Where("far_m", "must be larger than near_m"));
  }
  std::vector<std::string> problems = perception::Validate(s->extraction);
  for (const auto& p : perception::Validate(s->fusion)) problems.push_back(p);
  for (const auto& p : perception::Validate(s->graph)) problems.push_back(p);
  for (const auto& p : perception::Validate(s->metrics)) problems.push_back(p);
  if (!problems.empty()) {
    std::string msg;
    for (const auto& p : problems) msg += (msg.empty() ? "" : "\n") + p + " (" + root.Origin() + ")";
    throw ConfigError(msg);
  }
}

PerceptionLoop::PerceptionLoop(const PerceptionSettings& settings)
    : settings_(settings), memory_(settings.fusion.grid_cell_m) {}

PerceptionLoop::Step PerceptionLoop::Process(const perception::RgbdFrame& frame,
                                             const std::vector<perception::ArmBox>& arm_boxes, const cv::Mat* labels) {
  Step step;
  const auto t0 = Clock::now();
  // No labels unless segment.labels asks for them: perception never sees ground truth otherwise.
  const bool ceiling = perception::ReadsPointLabels(settings_.extraction.segmenter);
  const auto cloud = perception::MakeOrganizedCloud(frame, ceiling ? labels : nullptr);
  const auto t1 = Clock::now();
  step.extraction = perception::Extract(*cloud, frame.T_world_camera, arm_boxes, settings_.extraction, frame.stamp_s);
  const auto t2 = Clock::now();
  perception::CameraView view;
  view.intrinsics = frame.K;
  view.T_world_camera = frame.T_world_camera;
  view.near_m = settings_.view_near_m;
  view.far_m = settings_.view_far_m;
  step.fusion = perception::Fuse(&memory_, step.extraction.primitives, view, settings_.fusion);
  const auto t3 = Clock::now();
  step.cloud_ms = Ms(t0, t1);
  step.fuse_ms = Ms(t2, t3);
  return step;
}

void PerceptionLoop::WriteModel(const StagingDir& dir) const {
  const std::vector<perception::Primitive> primitives = memory_.Snapshot();
  std::string error;
  if (!perception::SavePrimitives(dir.File("primitives.json"), primitives, /*with_inliers=*/false, &error))
    throw std::runtime_error(error);
  perception::LabelledCloud inliers;
  for (const auto& p : primitives)
    for (int i = 0; i < p.inliers_world.cols(); ++i) {
      perception::LabelledPoint q;
      q.x = p.inliers_world(0, i);
      q.y = p.inliers_world(1, i);
      q.z = p.inliers_world(2, i);
      q.label = static_cast<uint32_t>(p.id);
      inliers.push_back(q);
    }
  if (!inliers.empty()) perception::WritePcd(dir.File("primitives_inliers.pcd"), inliers);
  const auto graph = perception::SceneGraph::Build(primitives, settings_.graph);
  WriteTextFile(dir.File("scene_graph.json"), graph.ToJson().dump(1) + "\n");
  WriteTextFile(dir.File("scene_graph.dot"), graph.ToDot());
  std::vector<TriangleMesh> meshes;
  for (const auto& p : primitives) meshes.push_back(MeshOf(p));
  if (!WriteGlb(meshes, dir.File("primitives.glb"), &error)) throw std::runtime_error(error);
}

double PeakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // Linux reports KiB
}

}  // namespace primscene::cli
