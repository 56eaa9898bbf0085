// Reads TUM RGB-D sequences (https://cvg.cit.tum.de/data/datasets/rgbd-dataset/file_formats):
// rgb.txt / depth.txt ("timestamp filename" lines, '#' comments), groundtruth.txt
// ("timestamp tx ty tz qx qy qz qw", camera in world), 16-bit depth PNGs in units of
// 1 / depth_scale metres (0 = invalid). Optional: labels.txt (16-bit label PNGs, as primscene writes,
// or 8-bit ones)
// and arm_boxes.txt, the robot's arm-link boxes per frame for preprocess.arm_boxes:
//   timestamp tx ty tz qx qy qz qw hx hy hz [name]
// one line per box: its centre and axes in the camera optical frame (what the robot's kinematics
// gives, independent of the world pose), its half extents [m] (>= 0); anything after the eleventh
// number is a comment (primscene's render writes the link's name there). A depth frame takes every
// box of the nearest timestamp within max_time_difference_s, placed in the world by the frame's pose.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "primscene/perception/core/config.h"
#include "primscene/perception/core/rgbd_frame.h"
#include "primscene/perception/preprocess/preprocess.h"

namespace primscene::perception {

struct TumReaderConfig {
  std::string camera_file;       // intrinsics YAML (fx fy cx cy width height [depth_scale]); default
                                 // <folder>/camera.yaml
  double depth_scale = 5000.0;   // depth PNG units per metre (TUM: 5000); camera.yaml may set it,
                                 // and a config that sets it too must agree (an error otherwise)
  bool depth_scale_given = false;  // set by Read when the config gives depth_scale
  std::string pose_file = "groundtruth.txt";  // relative to the folder
  double max_time_difference_s = 0.02;        // association tolerance (TUM's associate.py default)
  // Arm-link boxes, relative to the folder; "" = the folder's arm_boxes.txt when it has one (none
  // otherwise). A file named here must exist.
  std::string arm_boxes_file;
};
void Read(ConfigReader& reader, TumReaderConfig* config);

// Reads fx fy cx cy width height (and depth_scale when present) from a camera YAML file: every
// number finite, the sides whole pixels, the principal point on the image, depth_scale in the
// config's range; any other key is an error (a misspelt depth_scale was ignored). Throws
// std::runtime_error naming the file and field.
Intrinsics ReadCameraYaml(const std::string& path, double* depth_scale = nullptr);

// The arm boxes of one recorded cloud from an arm-boxes file in the format above, whose lines all
// share one timestamp, placed in the world by T_world_camera (a PCD's VIEWPOINT). Throws
// std::runtime_error naming the file (and line and field) when it cannot be read, holds no box or
// holds more than one timestamp.
std::vector<ArmBox> ReadCloudArmBoxes(const std::string& path, const Eigen::Isometry3d& T_world_camera);

class TumSequence {
 public:
  // Reads the index files and associates depth, rgb, labels, poses and arm boxes by timestamp.
  // Throws std::runtime_error naming the file, line and field that cannot be read (a number that
  // is not one or not finite, a zero quaternion, a negative half extent, a frame with no pose or,
  // when the sequence has arm boxes, no boxes within max_time_difference_s).
  static TumSequence Open(const std::string& folder, const TumReaderConfig& config = {});

  size_t size() const { return entries_.size(); }
  const Intrinsics& intrinsics() const { return K_; }
  double depth_scale() const { return depth_scale_; }
  const std::string& folder() const { return folder_; }
  // A label image for every depth frame (labels.txt, within max_time_difference_s).
  bool has_labels() const { return has_labels_; }
  // The first depth frame (its depth.txt file name) that labels.txt has no image for; "" when
  // every frame has one or there is no labels.txt.
  const std::string& frame_without_labels() const { return frame_without_labels_; }
  // An rgb.txt with at least one image (a depth-only recording has none).
  bool has_colour() const { return has_colour_; }
  bool has_arm_boxes() const { return has_arm_boxes_; }
  // Depth frames with no colour image within max_time_difference_s although the folder has an
  // rgb.txt: they are processed without colour (no colour edges), which the commands say.
  size_t frames_without_colour() const { return frames_without_colour_; }
  // Frame i's arm-link boxes in the world frame (empty without an arm-boxes file).
  const std::vector<ArmBox>& ArmBoxes(size_t i) const { return entries_.at(i).arm_boxes; }

  // Loads frame i: depth (metres, NaN where the PNG is 0), colour if present, pose, stamp.
  // `labels` (CV_16UC1) is filled when the sequence has labels and the pointer is given.
  RgbdFrame Load(size_t i, cv::Mat* labels = nullptr) const;

 private:
  struct Entry {
    double stamp_s = 0;
    std::string depth, rgb, labels;  // absolute paths; rgb/labels may be empty
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
    std::vector<ArmBox> arm_boxes;  // world frame
  };
  std::string folder_;
  Intrinsics K_;
  double depth_scale_ = 5000;
  bool has_labels_ = false;
  std::string frame_without_labels_;
  bool has_arm_boxes_ = false;
  size_t frames_without_colour_ = 0;
  bool has_colour_ = false;
  std::vector<Entry> entries_;
};

}  // namespace primscene::perception
