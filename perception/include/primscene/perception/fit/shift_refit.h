// fit.shift_refit: plane primitives refitted at full resolution with the sensor's lateral shifts
// as a latent variable (one expectation-maximisation round), for organized clouds.
//
// A structured-light sensor gives pixel p the depth of a source pixel s = p + delta along p's own
// ray, delta = round(N(0, sigma_L)) px in u and in v (Nguyen, Izadi & Lovell 2012; the simulator's
// sensor_model.h). For a plane, 1 / z is affine in the pixel (1 / z = m . K^-1 (u, v, 1), m = n / d),
// and it holds at s, not at p. Least squares over a narrow strip's pixels then flattens its depth
// slope: at its borders only the pixels whose source lies on it show it (errors in variables; see
// ShiftCorrectedPlane). Which pixels those are, the data do not say near a crease, where both faces
// give about the same depth. This refit does not decide: for each pixel near a plane's border it
// weighs every source within reach_px by the shift's prior and by how well the plane that holds
// the source (the frame's primitives at full resolution, their outline smoothed by a 3 x 3
// majority) predicts the pixel's inverse depth there, and regresses the inverse depth on the
// sources' rays with those weights (the M step); pixels whose every source within reach is on one
// plane count once, at their own ray. Wide planes (whose pixels' narrow image extent exceeds
// max_width_px) are left as they are: the shifts' share of their spread is too small to matter.
//
// Off by default: on the 58 kitchen frames (bench perception, 2026-12-24) it raises the matched
// surfaces of segment.organized from 1070 to 1090 and of segment.labels from 1157 to 1188 (every
// backend gains), but takes the organized path's time to 1.6-1.8 times (886M against 491M
// instructions on two views), which its 15 ms target cannot spare (see experiments/MEASUREMENTS.md).
#pragma once

#include <Eigen/Core>

#include <vector>

#include "primscene/perception/core/intrinsics.h"

namespace primscene::perception {

struct ShiftRefitConfig {
  bool enabled = false;
  // The sensor's noise (defaults: the Xtion / Kinect v1 model of Nguyen et al. 2012, as the
  // simulator's sensor.noise): lateral sigma_L [px]; axial sigma_z(z) = a + b (z - c)^2 [m]; the
  // disparity step [px] over fx * baseline, a uniform error in inverse depth.
  double lateral_sigma_px = 0.9;   // (0, 5]
  double axial_a_m = 0.0012;       // [0, 1]
  double axial_b = 0.0019;         // [1/m], [0, 1]
  double axial_c_m = 0.4;          // [m], [0, 10]
  double baseline_m = 0.075;       // [m], (0, 1]
  double disparity_step_px = 0.125;  // [px], [0, 1]
  int reach_px = 3;                // sources considered within this many px in u and in v, [1, 5]
  double outlier_weight = 0.01;    // a pixel's chance of showing none of the planes, relative to the
                                   // prior of an unshifted source, [0, 1]
  double max_width_px = 60;        // planes narrower than this in the image (sqrt(12 x smaller
                                   // eigenvalue of their pixels' spread)) are refitted [px], > 0
  double max_change_deg = 10;      // a refit turning the normal by more than this is dropped [deg], (0, 90]
};

// One frame's planes in the camera's optical frame and its pixels, for RefitPlanesForShifts.
struct ShiftRefitInput {
  Intrinsics K;                      // the rays: pixel (u, v) looks along K^-1 (u, v, 1)
  std::vector<float> inverse_depth;  // per pixel, row-major, 1 / z [1/m]; NaN = no depth
  std::vector<int> owner;            // per pixel: the plane holding it (index into planes), -1 none
  std::vector<Eigen::Vector3d> planes;  // m of each plane: m . K^-1 (u, v, 1) = 1 / z on it
};
// The refitted m of each plane (the input's where it was not refitted: too wide, too few
// pixels, a singular fit or a turn beyond max_change_deg; all of them when a value is NaN,
// reach_px is outside [1, 5], sigma_L or the baseline is not positive, or the images do not match
// K); `refitted` (optional) counts the refitted planes.
std::vector<Eigen::Vector3d> RefitPlanesForShifts(const ShiftRefitInput& in, const ShiftRefitConfig& config,
                                                  int* refitted = nullptr);

}  // namespace primscene::perception
