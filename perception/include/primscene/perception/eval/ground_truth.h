// PCL LabelledCloud -> GroundTruthCloud (finite points only, labels kept).
#pragma once

#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/eval/metrics.h"

namespace primscene::perception {

GroundTruthCloud ToGroundTruth(const LabelledCloud& cloud);

}  // namespace primscene::perception
