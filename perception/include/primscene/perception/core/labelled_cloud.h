// Labelled point clouds: PCL's XYZRGBL, where `label` is a surface label (0 = none).
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <opencv2/core.hpp>

#include "primscene/perception/core/rgbd_frame.h"

namespace primscene::perception {

using LabelledPoint = pcl::PointXYZRGBL;
using LabelledCloud = pcl::PointCloud<LabelledPoint>;

enum class CloudFrame { kWorld, kCamera };

// Organized cloud (width x height, is_dense = false) from a frame: NaN points where depth is
// invalid. `labels` (CV_16UC1, same size) is optional; without it every label is 0.
LabelledCloud::Ptr MakeOrganizedCloud(const RgbdFrame& frame, const cv::Mat* labels = nullptr,
                                      CloudFrame frame_id = CloudFrame::kWorld);

}  // namespace primscene::perception
