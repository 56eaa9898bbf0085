#include "primscene/sim/simulator.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "primscene/sim/sim_error.h"

namespace primscene::sim {

void Read(ConfigReader& r, ExportConfig* c) {
  r.Read("frame_pcds", &c->frame_pcds);
  r.Read("gt_voxel_m", &c->gt_voxel_m, 1e-4, 1.0);
}

void Read(ConfigReader& r, SimConfig* c) {
  int seed = static_cast<int>(c->seed);
  r.Read("seed", &seed, 0);
  c->seed = static_cast<uint64_t>(seed);
  const std::string base_dir = std::filesystem::path(r.file()).parent_path().string();
  {
    ConfigReader s = r.Child("scene");
    Read(s, base_dir, &c->scene);
  }
  {
    ConfigReader s = r.Child("render");
    Read(s, &c->render);
  }
  {
    ConfigReader s = r.Child("sensor").Child("noise");
    Read(s, &c->noise);
  }
  {
    ConfigReader s = r.Child("trajectory");
    Read(s, &c->trajectory);
  }
  {
    ConfigReader s = r.Child("export");
    Read(s, &c->export_config);
  }
}

Simulator::Simulator(const SimConfig& config) : config_(config) {
  scene_ = Scene::Load(config_.scene);
  views_ = Expand(config_.trajectory);
  for (const auto& view : views_)
    for (const auto& [joint, value] : view.joints) {
      if (!scene_->HasJoint(joint))
        throw SimError(config_.scene.model_file + ": the trajectory sets joint '" + joint +
                       "', which the model does not have");
      // fixed_joints_deg and joints_deg give angles: a slide joint's 5 there (base_x) moved it 0.087 m.
      if (config_.trajectory.degree_joints.count(joint) && !scene_->IsHinge(joint))
        throw SimError(config_.scene.model_file + ": the trajectory sets joint '" + joint +
                       "' in degrees, but it is not a hinge (fixed_joints_deg and joints_deg take hinges only)");
      // A limited joint outside its range is a pose the robot cannot take (MuJoCo sets qpos as
      // given): the tolerance covers the interpolation's rounding between two keyframes at a limit.
      double lo = 0, hi = 0;
      if (scene_->JointRange(joint, &lo, &hi) && !(value >= lo - 1e-9 && value <= hi + 1e-9)) {
        const bool hinge = scene_->IsHinge(joint);
        const double unit = hinge ? 180.0 / M_PI : 1.0;
        char msg[256];
        std::snprintf(msg, sizeof msg, ": trajectory view %d sets joint '%s' to %g %s, outside its range [%g, %g]",
                      view.index, joint.c_str(), value * unit, hinge ? "deg" : "m", lo * unit, hi * unit);
        throw SimError(config_.scene.model_file + msg);
      }
    }
  renderer_ = std::make_unique<Renderer>(scene_.get(), config_.render);
  sensor_ = std::make_unique<SensorModel>(config_.noise, scene_->intrinsics(), config_.seed);
}

void Simulator::Render(size_t i, SimFrame* out) {
  const View& view = views_.at(i);
  Apply(view, scene_.get());
  renderer_->RenderLabelledDepth(&out->ideal, /*with_normals=*/true);
  out->frame.K = scene_->intrinsics();
  out->frame.stamp_s = view.stamp_s;
  out->frame.index = view.index;
  out->T_world_camera_true = scene_->CameraPose();
  out->frame.T_world_camera = sensor_->ApplyPose(out->T_world_camera_true);
  out->labels = out->ideal.labels.clone();
  sensor_->ApplyDepth(out->ideal.depth_m, out->ideal.normals, &out->frame.depth_m, &out->labels);
  if (config_.render.rgb) {
    renderer_->RenderRgb(&out->frame.bgr);
  } else {
    out->frame.bgr.release();
  }
  out->arm_boxes = scene_->ArmLinkBoxes();
}

std::vector<perception::ArmBox> SimFrame::ArmBoxes() const {
  // The robot knows its arm relative to its head: with pose noise the boxes move with the reported
  // camera pose, as the cloud does (the true one when there is none, unchanged to the bit).
  const bool drift = frame.T_world_camera.matrix() != T_world_camera_true.matrix();
  const Eigen::Isometry3d T_reported_true = frame.T_world_camera * T_world_camera_true.inverse();
  std::vector<perception::ArmBox> boxes;
  for (const auto& l : arm_boxes) boxes.push_back({drift ? T_reported_true * l.T_world_box : l.T_world_box, l.half_extents_m});
  return boxes;
}

GroundTruthCloud MakeGroundTruthCloud(const SimConfig& c) {
  if (!c.noise.enabled) return GroundTruthCloud(c.export_config.gt_voxel_m);
  return GroundTruthCloud(c.export_config.gt_voxel_m, c.noise.min_range_m, c.noise.max_range_m);
}

}  // namespace primscene::sim
