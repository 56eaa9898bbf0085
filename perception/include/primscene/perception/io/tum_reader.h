// Reads TUM RGB-D sequences (https://cvg.cit.tum.de/data/datasets/rgbd-dataset/file_formats):
// rgb.txt / depth.txt ("timestamp filename" lines, '#' comments), groundtruth.txt
// ("timestamp tx ty tz qx qy qz qw", camera in world), 16-bit depth PNGs in units of
// 1 / depth_scale metres (0 = invalid). Optional: labels.txt (16-bit label PNGs, as primscene writes).
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "primscene/perception/core/config.h"
#include "primscene/perception/core/rgbd_frame.h"

namespace primscene::perception {

struct TumReaderConfig {
  std::string camera_file;       // intrinsics YAML (fx fy cx cy width height [depth_scale]); default
                                 // <folder>/camera.yaml
  double depth_scale = 5000.0;   // depth PNG units per metre (TUM: 5000); camera.yaml may set it
  std::string pose_file = "groundtruth.txt";  // relative to the folder
  double max_time_difference_s = 0.02;        // association tolerance (TUM's associate.py default)
};
void Read(ConfigReader& reader, TumReaderConfig* config);

// Reads fx fy cx cy width height (and depth_scale when present) from a camera YAML file.
// Throws std::runtime_error naming the file and field.
Intrinsics ReadCameraYaml(const std::string& path, double* depth_scale = nullptr);

class TumSequence {
 public:
  // Reads the index files and associates depth, rgb, labels and poses by timestamp. Throws
  // std::runtime_error naming the file (and line) that cannot be read.
  static TumSequence Open(const std::string& folder, const TumReaderConfig& config = {});

  size_t size() const { return entries_.size(); }
  const Intrinsics& intrinsics() const { return K_; }
  double depth_scale() const { return depth_scale_; }
  bool has_labels() const { return has_labels_; }

  // Loads frame i: depth (metres, NaN where the PNG is 0), colour if present, pose, stamp.
  // `labels` (CV_16UC1) is filled when the sequence has labels and the pointer is given.
  RgbdFrame Load(size_t i, cv::Mat* labels = nullptr) const;

 private:
  struct Entry {
    double stamp_s = 0;
    std::string depth, rgb, labels;  // absolute paths; rgb/labels may be empty
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  };
  std::string folder_;
  Intrinsics K_;
  double depth_scale_ = 5000;
  bool has_labels_ = false;
  std::vector<Entry> entries_;
};

}  // namespace primscene::perception
