// PCL's normal-weighted inliers of a cylinder or a cone (SampleConsensusModelCylinder and
// SampleConsensusModelCone::selectWithinDistance, PCL 1.13), computed the same way but quicker.
// PrimitiveFitter reads them for a curved hypothesis's canonical form (its axis extent, its nappe).
#pragma once

#include <Eigen/Core>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <limits>
#include <vector>

#include "primscene/perception/core/primitive_type.h"

namespace primscene::perception {

// PCL's model limits (setRadiusLimits, setMinMaxOpeningAngle); the defaults are PCL's: none.
struct AxialModelLimits {
  double min_radius_m = -std::numeric_limits<double>::max(), max_radius_m = std::numeric_limits<double>::max();
  double min_half_angle_rad = -std::numeric_limits<double>::max(), max_half_angle_rad = std::numeric_limits<double>::max();
};

// The points of `indices` whose PCL distance to the model `k` (PCL's layout: point, axis,
// radius or half-angle; the type kCylinder or kCone) is below `threshold`: (1 - weight) times the
// point's distance to the surface plus weight times the angle between its normal and the surface
// normal [rad]. The same float and double arithmetic in the same Eigen expressions as PCL's loop,
// so the same inliers in the same order; but the angle goes through acos only when bounds on it
// cannot decide: sqrt(2 (1 - c)) <= acos(c) <= (pi / 2) sqrt(1 - c) for c = |cos| in [0, 1]. In
// PCL's loop acos took a third of the time, and the loop itself half of a curved finish's time
// outside the refit. A model PCL's isModelValid refuses (wrong size, k[6] outside `limits`) gets
// no inliers, as from PCL. (PCL's axis constraint, which nothing here sets, is not replicated.)
// four_at_a_time: with SSE2, four points at once, each lane the scalar loop's float and double
// operations in their order (so the same inliers); false: the scalar loop alone (the reference
// the tests hold the vector path to).
std::vector<int> NormalWeightedInliers(PrimitiveType type, const pcl::PointCloud<pcl::PointXYZ>& points,
                                       const pcl::PointCloud<pcl::Normal>& normals, const Eigen::VectorXf& k,
                                       const std::vector<int>& indices, double threshold, double weight,
                                       const AxialModelLimits& limits = {}, bool four_at_a_time = true);

}  // namespace primscene::perception
