// The simulator as one object: a configured scene, its renderer, the sensor model and the
// trajectory. It produces, per view, the perception input (RgbdFrame with noisy depth and the
// reported pose) and, beside it, the ground truth (ideal depth, labels, true pose).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "primscene/perception/core/config.h"
#include "primscene/perception/core/rgbd_frame.h"
#include "primscene/perception/preprocess/preprocess.h"
#include "primscene/sim/ground_truth_cloud.h"
#include "primscene/sim/renderer.h"
#include "primscene/sim/scene.h"
#include "primscene/sim/sensor_model.h"
#include "primscene/sim/trajectory.h"

namespace primscene::sim {

struct ExportConfig {
  bool frame_pcds = false;  // also write clouds/<stamp>.pcd per view (organized, world frame)
  double gt_voxel_m = 0.01;  // voxel size of the ground-truth scene cloud [m], (0, 1]
};
void Read(ConfigReader& reader, ExportConfig* config);

struct SimConfig {
  uint64_t seed = 1;  // drives every random choice of the simulator (sensor noise, pose drift)
  SceneConfig scene;
  RenderConfig render;
  SensorNoiseConfig noise;  // `sensor.noise`
  TrajectoryConfig trajectory;
  ExportConfig export_config;  // `export`
};

// Reads the simulator's sections (seed, scene, render, sensor, trajectory, export) of a config
// document; relative paths are resolved against the config file's folder. Does not call Finish():
// the caller reads its own sections first. Throws ConfigError.
void Read(ConfigReader& reader, SimConfig* config);

// One simulated view.
struct SimFrame {
  perception::RgbdFrame frame;   // what perception sees: noisy depth, rgb, K, reported pose
  cv::Mat labels;                // CV_16UC1 surface labels consistent with frame.depth_m
  LabelledDepth ideal;           // noise-free depth, labels and normals
  Eigen::Isometry3d T_world_camera_true = Eigen::Isometry3d::Identity();
  std::vector<LinkBox> arm_boxes;  // the robot's arm link boxes at this view (true world frame)

  // The arm boxes as the perception front end's robot-arm filter takes them: in the world frame of
  // the reported pose frame.T_world_camera (the boxes' true pose relative to the true camera, as
  // the robot's kinematics gives it), which is the cloud's frame.
  std::vector<perception::ArmBox> ArmBoxes() const;
};

// The ground-truth cloud a config asks for: export.gt_voxel_m, and with sensor noise on only the
// sensor's range (what it could measure at all).
GroundTruthCloud MakeGroundTruthCloud(const SimConfig& config);

class Simulator {
 public:
  // Loads the scene, checks every joint of the trajectory exists, creates the renderer.
  // Throws SimError / ConfigError before any frame is rendered.
  explicit Simulator(const SimConfig& config);

  size_t num_views() const { return views_.size(); }
  const std::vector<View>& views() const { return views_; }
  // Renders view i (views must be rendered in order for the pose drift's random walk).
  void Render(size_t i, SimFrame* out);

  Scene& scene() { return *scene_; }
  Renderer& renderer() { return *renderer_; }
  const SimConfig& config() const { return config_; }

 private:
  SimConfig config_;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<SensorModel> sensor_;
  std::vector<View> views_;
};

}  // namespace primscene::sim
