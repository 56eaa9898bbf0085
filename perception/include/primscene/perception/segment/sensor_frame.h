// An organized cloud and its normals carried into the sensor frame, where segment.organized's plane
// regions run (OrganizedMultiPlaneSegmentation's rule scales its threshold by the depth z).
#pragma once

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "primscene/perception/core/labelled_cloud.h"

namespace primscene::perception {

// Each point i of `cloud` (world frame) with a finite x and a finite normal_x in `normals` becomes
// T_sw * p in `xyz`, its normal R_sw * n in `sensor_normals` (R_sw = T_sw's rotation); the others
// NaN in both. Every normal keeps its curvature. `xyz` and `sensor_normals` take the cloud's size,
// width and height. With SSE2 and four_at_a_time, four points at a time: each float lane Eigen's
// products as Eigen sums them (a point's row ((m0 p0 + m1 p1) + m2 p2) + t, a normal's
// m0 n0 + (m1 n1 + m2 n2)), so the same values (false: Eigen's own, which
// SensorFrame.FourAtATimeIsEigensProduct compares them with).
// Throws std::invalid_argument when `normals` and `cloud` differ in size.
void ToSensorFrame(const LabelledCloud& cloud, const pcl::PointCloud<pcl::Normal>& normals, const Eigen::Isometry3f& T_sw,
                   pcl::PointCloud<pcl::PointXYZ>* xyz, pcl::PointCloud<pcl::Normal>* sensor_normals,
                   bool four_at_a_time = true);

}  // namespace primscene::perception
