// fit.lateral_shift: plane fits corrected for the lateral noise of a structured-light sensor.
//
// A Kinect- or Xtion-class sensor reports at pixel p the depth of a neighbouring pixel p + delta,
// delta ~ round(N(0, sigma_L)) in u and in v (Nguyen, Izadi & Lovell 2012: sigma_L = a + b theta /
// (pi/2 - theta) px at incidence theta). Inside a surface that is noise along the ray. At the
// surface's image border it is not: a pixel keeps the surface's depth only when its source lies on
// the surface, so the surface's border pixels read depths from further inside, and a narrow strip's
// depth slope comes out flat (its plane turned towards the sensor; the kitchen's plinths and
// drawer edges, 2-3 cm wide, a few degrees off).
//
// The correction: each pixel of a plane primitive is given the depth it reads along the ray of its
// expected source, p + E[delta | p], the expectation over the shifts whose source lies on the
// surface. The surface's own pixels are estimated as the majority (mask_window_px square) of the
// primitive's pixels, which removes the border's raggedness the shifts put there. Then the plane is
// refitted in inverse range (InverseRangePlane: the depth noise runs along the rays), trimmed.
// With the ground-truth labels of the kitchen's 58 frames (bench perception's prototype,
// 2026-12-24) this got 87.0 % of the 1,131 judged planes within 2 deg from the observed labels
// (94.0 % with the 5 px majority, 96.2 % with the noise-free labels) against 76.3 % without it.
//
// Rays: the camera-frame ray of a pixel of an organized cloud is exact whatever its depth noise
// (x / z and y / z of its point), and for a pinhole camera linear in u and v: 1 / fx and 1 / fy are
// read off the cloud itself. A cloud whose rays are not (an unorganized cloud, another projection)
// is left alone.
#pragma once

#include <Eigen/Geometry>

#include <vector>

#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/core/primitive.h"

namespace primscene::perception {

// Off by default: on the kitchen's 58 frames (bench perception, 2026-12-24) it matched 1046 -> 1049
// surfaces (organized; labels 1120 -> 1130) at max_width_m 0.12 for 3-4 ms more per frame.
struct LateralShiftConfig {
  bool enabled = false;
  // The sensor's lateral noise, sigma_L = a + b theta / (pi/2 - theta) [px]: Nguyen et al. 2012's
  // Kinect values (the simulator's sensor.noise.lateral_a_px / lateral_b_px defaults).
  double sigma_a_px = 0.8;   // [px], [0, 10]
  double sigma_b_px = 0.035; // [px], [0, 10]
  // Only planes whose box's middle extent (twice Obb::half_extents_m[1]) is below this are refitted;
  // 0: every plane. Wide planes' fits are hardly biased (their border pixels are few).
  double max_width_m = 0.0;  // [m], >= 0
  int mask_window_px = 5;    // odd, >= 1: majority window estimating the surface's own pixels
  double max_change_deg = 10.0;  // a refit further from the primitive's plane than this is not kept
  double trim_sigmas = 2.5;  // robust standard deviations kept in each of the 3 trimmed rounds (0: none)
  int min_pixels = 30;       // fewer input pixels: the plane stays as fitted
};

// Corrects the planes of `primitives` (world frame) from the input pixels each one owns
// (point_primitive, per point of the organized `cloud_world`, -1 none) seen from T_world_sensor.
// Keeps every primitive's inliers; a refitted plane gets new coefficients and FinalizeGeometry.
// Returns the number of planes refitted (0 for a cloud that is not organized with pinhole rays).
int CorrectPlanesForLateralShift(const LabelledCloud& cloud_world, const Eigen::Isometry3d& T_world_sensor,
                                 const std::vector<int>& point_primitive, const LateralShiftConfig& config,
                                 std::vector<Primitive>* primitives);

}  // namespace primscene::perception
