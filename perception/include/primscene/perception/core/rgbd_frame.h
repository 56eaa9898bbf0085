// One registered RGB-D view: the sensor-agnostic input of the perception pipeline. It comes from
// the simulator or from recorded data (TUM RGB-D folders); ground truth never travels inside it.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "primscene/perception/core/intrinsics.h"

namespace primscene::perception {

struct RgbdFrame {
  cv::Mat depth_m;  // CV_32FC1, metres along the optical axis, NaN where invalid; height x width
  cv::Mat bgr;      // CV_8UC3 colour in OpenCV's BGR order, same size; may be empty
  Intrinsics K;
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();  // optical frame in the world
  double stamp_s = 0;  // acquisition time [s]
  int index = 0;       // position in its sequence

  int ValidDepthCount() const;
};

// Quaternion (qx qy qz qw) + translation, as TUM's groundtruth.txt writes a pose.
struct TumPose {
  double stamp_s = 0;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Isometry3d ToIsometry() const;
  static TumPose FromIsometry(double stamp_s, const Eigen::Isometry3d& T);
};

}  // namespace primscene::perception
