// A plane fitted in inverse range: the least-squares fit for a sensor whose noise runs along its
// rays (a structured-light or time-of-flight camera), where an orthogonal fit is biased.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace primscene::perception {

// The plane n . x = d through points seen from `sensor_centre`, fitted by linear least squares in
// inverse range: m . t_i = 1 / r_i for each point's unit ray t_i and range r_i from the centre
// (m = n / h, h the plane's distance from the centre). A structured-light sensor's depth noise lies
// along the ray, with about the same spread in disparity (1 / range) at every range: in those terms
// the rays are exact and only 1 / r_i is noisy, so this fit is unbiased, where an orthogonal fit
// tilts a strip hardly wider than the noise towards the rays. Returns (n, d), n unit and facing
// away from the sensor, or zeros when the points do not fix a plane (fewer than 3, in one line, or
// one at the centre).
Eigen::Vector4d InverseRangePlane(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_centre);

}  // namespace primscene::perception
