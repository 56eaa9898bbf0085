// Writes a simulated sequence in the TUM RGB-D layout, plus primscene's ground truth:
//   rgb/ depth/ labels/  (PNG; depth 16-bit, metres x depth_scale, 0 = invalid; labels 16-bit)
//   rgb.txt depth.txt labels.txt groundtruth.txt (true camera pose: t x y z qx qy qz qw)
//   reported_poses.txt (the pose perception is given, when pose noise is on)
//   arm_boxes.txt (the robot's arm-link boxes per frame, in the camera frame; when it has arms)
//   camera.yaml surfaces.json gt_cloud.pcd coverage.csv config.yaml [clouds/<stamp>.pcd]
// Everything goes into a staging folder beside the target that is renamed into place by Commit(),
// so an interrupted or failed run never leaves a half-written result folder.
#pragma once

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "primscene/perception/core/staging_dir.h"
#include "primscene/sim/ground_truth_cloud.h"
#include "primscene/sim/simulator.h"

namespace primscene::sim {

inline constexpr double kTumDepthScale = 5000.0;  // depth PNG units per metre

// Depth in metres -> the 16-bit value the PNG stores (0 for NaN or out of range).
uint16_t EncodeDepth(float z_m, double depth_scale = kTumDepthScale);

class TumWriter {
 public:
  // Creates the staging folder. Throws SimError if it cannot.
  TumWriter(std::string out_dir, bool frame_pcds, bool write_reported_poses);

  void Add(const SimFrame& frame);
  // Writes the sequence-level files and renames the staging folder to out_dir (replacing an
  // existing result folder).
  void Commit(const Scene& scene, const GroundTruthCloud& gt, const YAML::Node& resolved_config);

  const std::string& staging_dir() const { return dir_.path(); }

 private:
  StagingDir dir_;  // removed unless committed
  bool frame_pcds_, reported_;
  std::ofstream rgb_txt_, depth_txt_, labels_txt_, gt_txt_, reported_txt_, arm_txt_;
  bool has_rgb_ = false;
};

// Stamp formatted as file name stem: "%.6f".
std::string StampName(double stamp_s);

}  // namespace primscene::sim
