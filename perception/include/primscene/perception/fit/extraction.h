// The per-frame entry point of the perception front end: preprocess -> segment -> fit.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

#include "primscene/perception/core/config.h"
#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/core/primitive.h"
#include "primscene/perception/fit/ransac_fit.h"
#include "primscene/perception/fit/shift_refit.h"
#include "primscene/perception/preprocess/preprocess.h"
#include "primscene/perception/segment/segmentation.h"

namespace primscene::perception {

// fit.residual: after every segment is fitted, the valid points no primitive took (a segment's
// leftovers: a board lying on a counter top inside the counter's plane segment, a thin edge strip
// between two planes) are split into connected parts (ConnectedParts) and each part is fitted like
// a segment of its own. Off: the points stay unexplained, as with a segmenter alone.
struct ResidualConfig {
  bool enabled = true;
  double distance_threshold_m = 0.01;  // neighbour distance [m] (per m^2 of depth when depth_dependent)
  bool depth_dependent = true;
  double min_distance_m = 0.01;        // ... the depth-dependent distance never below this [m], >= 0
                                       // (0 = the plain z^2 rule); why and the sweep:
                                       // OrganizedConfig::cluster_min_distance_m
  int min_points = 8;                  // smallest part fitted, and the fewest inliers of its primitive
                                       // (preprocessed points), >= 3; not fit.ransac.min_inliers,
                                       // which holds for the segments. Not in the papers. At 2 px
                                       // subsampling 8 points stand for 32 sensor pixels: 1-4 cm^2 of
                                       // surface at 1-2 m, a handle's face or a bottle's cap. Kitchen
                                       // run (Inlier / Overlap / fused primitives / share that is some
                                       // segment's best match), 2026-12-17, with fit.coplanar's
                                       // angle_sigmas: 20: 0.981 / 0.827 / 817 / 32 %; 10: 0.981 /
                                       // 0.853 / 1119 / 25 %; 8: 0.981 / 0.865 / 1234 / 23 %; the gain
                                       // is on the small surfaces (handles' faces, caps, a pot's
                                       // rim) that had no primitive of their own. Older sweep (both
                                       // keys alike, before the normal-based starts): 50: 0.974 /
                                       // 0.730 / 480 / 49 %; 30: 0.977 / 0.782 / 611; 20: 0.983 /
                                       // 0.808 / 767; 15: 0.981 / 0.821 / 902
  int rounds = 2;                      // the points left by parts that gave a primitive are split into
                                       // connected parts and fitted again, up to this many rounds in
                                       // all, >= 1 (1 = one pass): a part over many faces (a row of
                                       // cabinet fronts) whose first fits leave pieces no hypothesis
                                       // over the whole remainder covers a tenth of
                                       // (fit.ransac.min_inlier_ratio). Ours. 2026-12-25, bench
                                       // perception (58 kitchen frames), matched 1 -> 2 rounds:
                                       // supports 1020 -> 1093 / 1345 (its kitchen is mostly walls and
                                       // fronts above no support: split 217 -> 122), region growing
                                       // 1022 -> 1028, Euclidean 1092 -> 1094, organized (1073), LCCP
                                       // (1094) and labels (1157) the same; 3 rounds: supports 1094,
                                       // the rest the same. Tabletop: region growing 199 -> 200, the
                                       // rest the same. Kitchen run 0.988 / 0.897 / 1275 -> 0.988 /
                                       // 0.897 / 1285 fused; organized total 1.007-1.039 side by side
  bool curved_models = false;          // also try cylinders, spheres, cones on the parts (off: the
                                       // fringes of boxes, rounded by normal smoothing, become cylinders)
  bool curved_from_curved_segments = true;  // ... and on a part more than half of whose points lay in
                                       // segments the fit tried curved models on (every segment but a
                                       // segmenter's plane region, Segment::hint kPlane) or, when the
                                       // segmenter marked no plane region in the frame (LCCP, region
                                       // growing), in no segment: an object's points left over when its
                                       // segment's primitives (fit.ransac.max_primitives_per_segment)
                                       // went to the surface it stands on, a cup's high-curvature
                                       // points region growing left out. The fringes of the plane
                                       // regions, and the points between them, stay planes. Ours.
                                       // 2026-12-25, bench perception (58 kitchen frames, noise on),
                                       // matched false -> true: region growing 902 -> 1022 / 1345
                                       // (type misses 100 -> 33), Euclidean 962 -> 1092 (123 -> 26:
                                       // cups, apples, funnels, mugs, bottles), organized 1070 ->
                                       // 1073, LCCP 1092 -> 1094, supports 1017 -> 1020, labels 1157;
                                       // tabletop region growing 158 -> 199 / 230, Euclidean 184 ->
                                       // 219, the rest the same; kitchen run 0.988 / 0.897 / 1286 ->
                                       // 0.988 / 0.897 / 1275 fused. The no-segment points counted
                                       // as curved whatever the segmenter: organized the same 1073
                                       // for 0.3-0.7 ms more fit a frame (side by side)
  double curved_border_ratio = 1.0;    // ... but on an organized part with at least this many
                                       // normal-less border points (fit.ransac.border_px) per point
                                       // of its own, curved models are tried all the same, >= 0 (0 =
                                       // never): a small object's middle beside its edge bands.
                                       // 2026-12-23, bench perception (noise on), kitchen organized
                                       // 1000 -> 1003 / 1345 (apple_3 in views 2 and 42, the kettle
                                       // in view 41; 0.5: 1003 with more curved fits finished),
                                       // tabletop 224 -> 224 / 230
};

// fit.coplanar: plane primitives of one frame on one plane (normals within max_angle_deg, each
// one's inlier centroid within max_offset_m of the other's plane) become one primitive: a wall
// seen around the cabinets in front of it, a counter top around its sink. Least-squares refit on
// the union; the merged primitive keeps the lowest id's segment. Not in the papers (their
// primitives are one per segment; the first paper merges across frames only). On the 58 kitchen
// frames (`primscene bench perception`) it raised the matched surfaces from 63.8 to 65.7 %
// (surfaces split over primitives 162 -> 134); in the kitchen run InlierIndex 0.966 -> 0.971,
// OverlappingIndex 0.647 -> 0.642, 440 -> 420 fused primitives (depth-only build). With colour
// edges (preprocess.colour_edges) two coplanar planes stay apart when they meet mostly along an
// edge or have a third coplanar plane between them in the image (drawer fronts; see
// MergeCoplanar). enabled: false restores the one-primitive-per-segment pipeline.
struct CoplanarConfig {
  bool enabled = true;
  double max_angle_deg = 2.0;   // [deg], [0, 90]
  double max_offset_m = 0.015;  // [m], >= 0
  // Beyond max_angle_deg, two normals may also differ by angle_sigmas combined standard deviations
  // of the fits (fusion's PlaneNormalSigma: sqrt(sa^2 + sb^2)), at most max_sigma_angle_deg; 0 =
  // max_angle_deg alone. The same rule as fusion.tolerances.plane_angle_sigmas: a residual part's
  // plane from a few dozen points of a handle's face is known to several degrees, and without it
  // stays apart from the face's own plane in the same frame (2026-12-17, 58 kitchen frames,
  // `primscene bench perception`, matched surfaces with fit.residual.min_points 8: organized
  // 66.8 -> 67.4 %; the kitchen run's OverlappingIndex 0.868 -> 0.865).
  double angle_sigmas = 3.0;            // >= 0
  double max_sigma_angle_deg = 28.6;    // [deg], [0, 90] (0.5 rad, as fusion's plane_angle_max_rad)
  // Two planes stay apart when the image line between them crosses more recess than occluder (see
  // MergeCoplanar; 2026-12-17, kitchen run OverlappingIndex 0.828 -> 0.831, labels 0.875 -> 0.877).
  // false: only colour edges and a third coplanar plane keep them apart.
  bool keep_apart_across_recess = true;
};

// fit.gravity_prior: a world prior for scenes whose pose is known with gravity (a robot's head
// from its kinematics, the simulator), off by default. A plane primitive whose normal lies within
// max_angle_deg of the up axis (a floor, a counter top, a drawer's top edge) takes the up axis as
// its normal; one within max_angle_deg of horizontal (a wall, a door, a board's side) loses its
// normal's vertical component. Only when the data cannot tell the two apart: the angle to the
// aligned normal must also be within `sigmas` standard deviations of the fit's own normal
// (fusion's PlaneNormalSigma, from the inliers' spread; 0 = max_angle_deg alone). The plane then
// passes through its inliers' centroid, and its patch centre and rms follow it. Applied
// after fit.coplanar, so that pass still sees the data's normals. Not in the papers (the second
// paper's supports search horizontal planes only). A 2 cm strip's tilt across its width is known
// to a few degrees at best, and the sensor's lateral shifts bias it further; this prior is what
// settles it in a gravity-aligned world, and what misleads on truly tilted surfaces within the
// gate (a lid leaning by a few degrees, seen narrow). 2026-12-24, bench perception (58 kitchen
// frames, noise on), matched with the prior on: organized 1062 -> 1080 (sigmas 1 / 2 / 5: 1062 /
// 1066 / 1086; 0, the angle alone: 1110; max_angle_deg 5 / 10 / 25: 1079 / 1080 / 1080), LCCP 1072 -> 1087,
// labels 1151 -> 1181; the tabletop unchanged on every backend (organized 223). The kitchen run:
// 0.988 / 0.898 / 1283 fused -> 0.988 / 0.897 / 1220, the regression run's OverlappingIndex 0.818
// -> 0.810 (the kitchen run's best overlap falls on 11 faces and rises on 6; see MEASUREMENTS).
// Applied before fit.coplanar instead:
// organized 1078, the kitchen run's OverlappingIndex 0.894.
//
// manhattan (off): a vertical plane also takes the nearest of the frame's four dominant horizontal
// directions at right angles (a Manhattan world: walls, cabinet fronts and their sides), within
// the same max_angle_deg and sigmas gate, and is only levelled where that gate refuses. The
// direction is the frame's own, estimated from its well-determined vertical planes (normal
// standard deviation at most manhattan_anchor_sigma_deg, the largest group agreeing within 3 of
// those; see DominantAzimuth in extraction.cpp), not a world axis: a room turned by any angle
// keeps its own. A narrow vertical strip's normal is
// uncertain mostly about the vertical axis (its width is horizontal), where levelling cannot
// help. A frame without such a plane is only levelled. 2026-12-25, bench perception, seed 1,
// kitchen matched with the prior on (sigmas 3): organized 1091 -> 1102 with manhattan, labels
// 1188 -> 1201 (sigmas 0: 1122 -> 1142, 1215 -> 1235); see MEASUREMENTS for the spread over seeds and the run.
struct GravityPriorConfig {
  bool enabled = false;
  std::string up = "+z";        // the world axis that points up: +x | -x | +y | -y | +z | -z
  double max_angle_deg = 15.0;  // [deg], (0, 45]
  double sigmas = 3.0;          // >= 0; 0 = no statistical gate
  bool manhattan = false;
  double manhattan_anchor_sigma_deg = 1.0;  // [deg], (0, 10]
};

struct ExtractionConfig {
  PreprocessConfig preprocess;
  // segment.organized | segment.lccp | segment.region_growing | segment.euclidean | segment.supports
  // | segment.labels (the points' own labels: a ground-truth ceiling, not a perception method)
  std::string segmenter = "segment.organized";
  OrganizedConfig organized;
  LccpConfig lccp;
  RegionGrowingConfig region_growing;
  EuclideanConfig euclidean;
  SupportsConfig supports;
  LabelsConfig labels;
  FitConfig fit;
  ResidualConfig residual;
  CoplanarConfig coplanar;
  ShiftRefitConfig shift_refit;  // after coplanar, before the gravity prior; organized clouds only
  GravityPriorConfig gravity_prior;
  uint64_t seed = 1;  // drives every random choice (fit sampling, support RANSAC)
};
// One message per problem (cross-field checks; ranges are checked when reading).
std::vector<std::string> Validate(const ExtractionConfig& config);
// Reads the section "perception" (see registry.h for the layout); throws ConfigError.
void Read(ConfigReader& reader, ExtractionConfig* config);

enum class ExtractionStatus {
  kOk = 0,
  kEmptyCloud,
  kAllInvalid,
  kTooFewPoints,
  kSegmentationFailed,
  kNoPrimitives,
  kPreprocessFailed,  // a preprocessing step could not run on this cloud (the reason says which, why)
};
const char* ToString(ExtractionStatus status);

struct ExtractionResult {
  std::vector<Primitive> primitives;      // ids 0..n-1, in segment order
  std::vector<int> point_segment;         // per input point: segment id, -1 for none (the segmenter's
                                          // segment; a residual part's id only where it had none)
  std::vector<int> point_primitive;       // per input point: primitive id, -1 for none
  int segment_count = 0;                  // the segmenter's segments plus the residual parts
  int residual_segments = 0;              // of those, residual parts (the last ids)
  int valid_points = 0;                   // after preprocessing
  int removed_by_arm = 0;                 // preprocessed points in the arm boxes (preprocess.arm_boxes)
  int removed_by_crop = 0;                // ... outside the crop sphere (preprocess.crop_sphere)
  double preprocess_ms = 0, segment_ms = 0, fit_ms = 0;  // wall-clock timings [ms]
  FitCounts fit_counts;                   // how the fit's hypotheses ended (all segments and parts)
  int shift_refitted = 0;                 // plane primitives fit.shift_refit refitted
  int gravity_aligned = 0;                // plane primitives whose normal fit.gravity_prior aligned
  int manhattan_aligned = 0;              // ... of them, turned to the frame's dominant direction too
  ExtractionStatus status = ExtractionStatus::kOk;
  std::string reason;                     // why status != kOk; empty otherwise
};

// fit.gravity_prior on one frame's primitives (world frame); returns how many planes it aligned,
// and how many of them took the frame's dominant horizontal direction (manhattan) in
// *to_manhattan when given. Does nothing when the prior is disabled.
int ApplyGravityPrior(const GravityPriorConfig& config, std::vector<Primitive>* primitives, int* to_manhattan = nullptr);

// One frame. `cloud_world` is organized (width x height, NaN = invalid) or not; `T_world_sensor`
// places the sensor (crop centre, normal orientation, plane orientation); `arm_boxes` are the
// robot's links at this frame's time. Data problems give a status, never an exception.
// `input_normals`: the cloud's own normals (world frame), read only by preprocess.normals.method
// "file" (see Preprocess); with that method and none of the cloud's size, the status is
// kTooFewPoints and the reason says so.
ExtractionResult Extract(const LabelledCloud& cloud_world, const Eigen::Isometry3d& T_world_sensor,
                         const std::vector<ArmBox>& arm_boxes, const ExtractionConfig& config,
                         double stamp_s = 0, const pcl::PointCloud<pcl::Normal>* input_normals = nullptr);

}  // namespace primscene::perception
