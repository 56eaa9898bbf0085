// The Cramér-Rao bound on a plane's normal fitted to range measurements: how close to the truth an
// unbiased estimator of the plane can get from a surface's pixels, whatever segments them. The
// bench turns it into the share of judged planes whose normal such an estimator would get within
// the match tolerance (an efficient estimator's error is Gaussian with the bound's covariance).
//
// Model: measurement i is the range r_i along the known unit ray t_i from the sensor's centre,
// with independent Gaussian noise of standard deviation sigma_i. The plane is n . x = h in the
// sensor-centred frame (h > 0: the distance from the centre), so r_i = h / (n . t_i). The
// parameters are the normal's tilt (a, b) about two tangents e1, e2 of the true normal, and h:
//   dr_i/da = -r_i (e1 . t_i) / (n . t_i),  dr_i/db = -r_i (e2 . t_i) / (n . t_i),  dr_i/dh = 1 / (n . t_i),
// the Fisher information is J = sum_i g_i g_i^T / sigma_i^2 over those gradients, and the tilt's
// covariance is the upper-left 2x2 block of J^-1 (h a nuisance parameter).
#pragma once

#include <Eigen/Core>

#include <vector>

namespace primscene::perception {

// The tilt's Cramér-Rao covariance [rad^2] of the plane n . x = h (unit `normal`, in the rays'
// frame, which is centred on the sensor) from ranges along `unit_rays` with the given standard
// deviations [m]. The tilt is about unit_normal.unitOrthogonal() and normal x that; the angle
// between the estimate's normal and the truth is the norm of the tilt (to first order). Rays the
// plane does not face (n . t_i of the wrong sign or zero) or with a non-positive or non-finite
// sigma are left out. Where the rest cannot fix the plane (fewer than 3 rays, all of them in one
// line), every entry is +infinity. Throws std::invalid_argument if the two vectors differ in size.
Eigen::Matrix2d PlaneTiltCovariance(const std::vector<Eigen::Vector3d>& unit_rays, const std::vector<double>& sigma_m,
                                    const Eigen::Vector3d& unit_normal, double distance_m);

// P(|x| <= radius) for a zero-mean 2D Gaussian x with the given covariance (positive
// semi-definite). An infinite or non-finite covariance gives 0; a zero covariance 1.
double ProbabilityWithinRadius(const Eigen::Matrix2d& covariance, double radius);

}  // namespace primscene::perception
