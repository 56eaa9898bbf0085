// Per-frame check of primitive extraction against labelled ground truth (the perception issue's
// acceptance rule): a ground-truth surface with at least `min_points` visible points is matched
// when at least `min_fraction` of its points are inliers of ONE primitive of the right type, whose
// parameters are close to the truth (plane normals within max_normal_deg, radii within
// max_radius_m, cone half-angles within max_half_angle_deg).
// That rule does not see under-segmentation: one plane over three coplanar drawer fronts matches
// each of them. So each judged surface also gets its best intersection over union with a single
// primitive, |S ∩ P| / |S ∪ P| counted over the frame's points (a primitive's points of any label
// count towards the union); the mean over the judged surfaces falls when parts are merged.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <vector>

#include "primscene/perception/core/intrinsics.h"
#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/core/primitive.h"

namespace primscene::perception {

struct SurfaceTruth {
  PrimitiveType type = PrimitiveType::kNone;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // plane normal (either sign)
  double radius_m = 0;                               // cylinder / sphere radius
  double half_angle_rad = 0;                         // cone
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();    // cylinder: unit axis (OwnRadii only)
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // cylinder: a point on the axis; sphere: centre
};

struct SurfaceMatchConfig {
  int min_points = 500;             // surfaces with fewer visible points are not judged
  double min_fraction = 0.5;        // share of the surface's points among one primitive's inliers
  double max_normal_deg = 2.0;      // plane normal tolerance [deg]
  double max_radius_m = 0.005;      // cylinder / sphere radius tolerance [m]
  double max_half_angle_deg = 3.0;  // cone half-angle tolerance [deg] (the issue names none for cones)
};

struct SurfaceMatch {
  uint32_t label = 0;
  int points = 0;          // visible points of the surface in the frame
  int best_primitive = -1;  // index into the primitives holding most of its points, -1 none
  int best_count = 0;
  bool right_type = false;
  bool parameters_ok = false;
  bool matched = false;
  double iou = 0;          // best |S ∩ P| / |S ∪ P| over the primitives, 0 when none holds a point
};

struct SurfaceMatchResult {
  int judged = 0;   // surfaces with >= min_points
  int matched = 0;
  std::vector<SurfaceMatch> surfaces;  // ascending label
  double iou_sum = 0;  // sum of the judged surfaces' iou
  double Rate() const { return judged > 0 ? static_cast<double>(matched) / judged : 0.0; }
  double MeanIou() const { return judged > 0 ? iou_sum / judged : 0.0; }
};

// point_labels[i]: ground-truth surface of input point i (0 = none; labels missing from `truth`
// are ignored); point_primitive[i]: index into `primitives` of the primitive owning point i, -1 none.
SurfaceMatchResult MatchSurfaces(const std::vector<uint32_t>& point_labels, const std::vector<int>& point_primitive,
                                 const std::vector<Primitive>& primitives,
                                 const std::map<uint32_t, SurfaceTruth>& truth, const SurfaceMatchConfig& config = {});

// What the sensor saw of each labelled surface in one frame, from the covariance of its finite
// points in `cloud` (point i has label point_labels[i]; label 0 is skipped):
// - width_m = sqrt(12 * lambda_2), lambda_2 the middle eigenvalue. A uniformly seen strip of width
//   w has lambda_2 = w^2 / 12, so this is the width of the part the sensor saw: a plinth's 2 cm
//   above the floor where the cabinet hides the rest, a handle's 2 cm face; for a curved surface,
//   the chord across its narrower visible side.
// - plane_normal: the eigenvector of the smallest eigenvalue, the least-squares plane of the
//   surface's own points. For a plane surface, its angle to the true normal is what the frame's
//   data allow a fit that knew the surface's points exactly (no segmentation, no normals, no
//   outlier rejection): the sensor's noise alone.
// - trimmed_plane_normal: the same plane refitted three times on the points within trim_sigmas
//   robust standard deviations (1.4826 x the median absolute distance) of the last one (0: no
//   trimming, the least-squares normal): a fit that may also drop the outliers (a depth edge's
//   pixels, the lateral noise's strays across a crease).
// - range_plane_normal (with `sensor_centre`, the sensor's position in the cloud's frame): the
//   plane fitted by linear least squares in inverse range, m . t_i = 1 / r_i for each point's unit
//   ray t_i and range r_i from the sensor (m = n / h, InverseRangePlane). A structured-light
//   sensor's depth noise lies along the ray, with about the same spread in disparity (1 / range) at
//   every range: in those terms the rays are exact and only 1 / r_i is noisy, so this fit is
//   unbiased, where the orthogonal fit above tilts a strip hardly wider than the noise towards the
//   rays (its scatter adds the noise along them).
// Surfaces with fewer than 3 finite points get width 0 and zero normals.
struct VisibleShape {
  int points = 0;  // finite points
  double width_m = 0;
  Eigen::Vector3d plane_normal = Eigen::Vector3d::Zero();          // unit, either sign
  Eigen::Vector3d trimmed_plane_normal = Eigen::Vector3d::Zero();  // unit, either sign
  Eigen::Vector3d range_plane_normal = Eigen::Vector3d::Zero();   // unit, either sign; zero without sensor_centre
};
std::map<uint32_t, VisibleShape> VisibleShapes(const std::vector<uint32_t>& point_labels, const LabelledCloud& cloud,
                                               double trim_sigmas = 2.5,
                                               const Eigen::Vector3d* sensor_centre = nullptr);

// The plane n . x = d through points seen from `sensor_centre`, fitted in inverse range (see
// VisibleShape::range_plane_normal): returns (n, d), n unit and facing away from the sensor, or
// zeros when the points do not fix a plane (fewer than 3, in one line, or one at the centre).
Eigen::Vector4d InverseRangePlane(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_centre);

// One pixel of a plane surface in an organized depth image, for ShiftCorrectedPlane: its place,
// its depth along the optical axis, and the variance of its lateral shift in u and in v (each).
struct ShiftedPixel {
  double u_px = 0, v_px = 0;
  double depth_m = 0;
  double shift_variance_px2 = 0;  // E[delta^2] of the shift in u (and, the same, in v) [px^2], >= 0
};
// The plane n . x = d (camera optical frame; n unit, facing away from the camera, d > 0) through
// the pixels of one surface, fitted in inverse depth with the lateral noise's errors in variables
// taken out. For a plane, 1 / z is affine in the pixel: 1 / z = m . x with x = K^-1 (u, v, 1) and
// m = n / d. A structured-light sensor's lateral noise (sensor_model.h) gives pixel p the depth of
// a source pixel s = p + delta along p's own ray, and the surface's label with it; so the pixels
// that show a surface are those whose source lies on it, and the source s, not p, is where its
// inverse depth holds. Over such a set, delta is independent of s (each source has on average one
// pixel that reads it, whatever its place): p is the regressor s measured with an error of known
// variance, the classic errors-in-variables model, whose least-squares slope is attenuated by
// var(s) / (var(s) + var(delta)). A strip a few pixels wide seen at a slant then comes out turned
// towards the camera (its depth slope flattened), by degrees. The method-of-moments estimator
// removes that: m = (sum x x^T - sum diag(var / fx^2, var / fy^2, 0))^-1 sum x / z. It needs the
// set to be what the sensor selected (every pixel whose source is on the surface, which the
// observed labels are); a set cut at fixed pixels (eroded, or a segmentation's blocks) has no such
// attenuation, and the correction then overshoots. With every variance 0 it is the plain
// least-squares fit in inverse depth. Returns zeros when the pixels do not fix a plane: fewer than
// 3, in one line, a non-finite or non-positive depth, or a strip no wider than its shifts' spread
// (the corrected second moments not positive definite).
Eigen::Vector4d ShiftCorrectedPlane(const std::vector<ShiftedPixel>& pixels, const Intrinsics& K);

// The radius of a geometric least-squares fit (Gauss-Newton on point-to-surface distances) to
// exactly the finite points of each cylinder and sphere surface of `truth` that has at least
// `min_points` of them, starting at the truth: a cylinder's circle across its TRUE axis (the axis's
// position and the radius free), a sphere's centre and radius. With the axis given, this asks less
// of the data than a fit must: a radius this fit misses, no method finds from the frame alone.
// Surfaces whose fit diverges (a non-finite or non-positive radius) are left out.
std::map<uint32_t, double> OwnRadii(const std::vector<uint32_t>& point_labels, const LabelledCloud& cloud,
                                    const std::map<uint32_t, SurfaceTruth>& truth, int min_points = 3);

}  // namespace primscene::perception
