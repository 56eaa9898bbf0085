// PCL labelled cloud -> GroundTruthCloud (finite points only, labels kept).
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/eval/metrics.h"

namespace primscene::perception {

GroundTruthCloud ToGroundTruth(const LabelledCloud& cloud);
GroundTruthCloud ToGroundTruth(const pcl::PointCloud<pcl::PointXYZL>& cloud);  // e.g. sim::GroundTruthCloud::ToCloud()

}  // namespace primscene::perception
