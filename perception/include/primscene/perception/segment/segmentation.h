// Part segmentation backends. Each takes a preprocessed cloud (world frame) and returns segments as
// index lists into that cloud. Data problems (too few points, no normals) give ok = false and a
// reason, never an exception.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

#include "primscene/perception/core/primitive_type.h"
#include "primscene/perception/preprocess/preprocess.h"

namespace primscene::perception {

struct Segment {
  std::vector<int> indices;                  // into PreprocessedCloud::cloud
  PrimitiveType hint = PrimitiveType::kNone;  // kPlane when the backend already found a plane
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();  // n, d (n.x + d = 0) when hint == kPlane
  int support = -1;                          // segment.supports: index of the supporting segment
};

struct Segmentation {
  std::vector<Segment> segments;
  bool ok = true;
  std::string reason;  // why ok is false
};

// segment.lccp: supervoxels + locally convex connected patches (Stein et al. 2014); defaults of
// PCL's example_lccp_segmentation except the two resolutions, tuned on the 58 kitchen frames
// (`primscene bench perception --backend segment.lccp --set perception.segment.lccp....`, noise on,
// 320 x 240 after preprocess.subsample; times with PCL's supervoxels, before the own ones):
// voxel / seed 0.0075 / 0.03 m (PCL's) 295 ms per frame and
// 57.3 % matched surfaces; 0.01 / 0.04 228 ms, 59.1 %; 0.0125 / 0.05 158 ms, 60.8 %; 0.015 / 0.06
// 130 ms, 61.0 %. At 2 m the subsampled points are 7.6 mm apart, so PCL's 7.5 mm voxels hold
// single points there; the seed stays 4 voxels, as in PCL's example. On the small analytic
// tabletop (segmentation_test, an open test for LCCP) the coarser supervoxels merge the floor into
// 8 parts instead of 33 but lose box A to it (PCL's values already lost box B).
// use_sanity_criterion is on (PCL's example: off): LCCP then also cuts the edges that its
// convexity test cannot judge (the vector between two supervoxels' centroids nearly parallel to the
// line where their surfaces meet); without it both boxes of the analytic tabletop join the floor.
// On 2026-12-17: analytic tabletop, box A / box B coverage 0.00 / 0.00 -> 0.96 / 0.96 (two small
// contact segments still mix floor and box, so the test stays open); bench matched 62.4 % (839) ->
// 64.5 % (867), mean IoU 0.486 -> 0.487; LCCP kitchen run 0.975 / 0.766 / 2025 primitives ->
// 0.970 / 0.775 / 2149. With use_extended_convexity as well: 0.967 / 0.803 but 3,051 primitives (over-
// segmented), and min_segment_size 3: 0.971 / 0.740 / 1468.
struct LccpConfig {
  double voxel_resolution_m = 0.0125;   // supervoxel voxel size [m], > 0
  double seed_resolution_m = 0.05;      // supervoxel seed spacing [m], > voxel_resolution_m
  double color_importance = 0.0;        // >= 0
  double spatial_importance = 1.0;      // >= 0
  double normal_importance = 4.0;       // >= 0
  bool use_supervoxel_refinement = false;
  bool use_input_normals = true;        // supervoxel normals from preprocess.normals (false: PCL's own)
  double concavity_tolerance_deg = 10.0;  // [deg], [0, 90]
  double smoothness_threshold = 0.1;      // smoothness check, relative to seed size, (0, 1]
  bool use_smoothness_check = true;
  bool use_extended_convexity = false;    // k = 1 neighbours when on
  bool use_sanity_criterion = true;       // PCL's example: false (see above)
  int min_segment_size = 0;   // LCCP merges segments smaller than this many supervoxels, >= 0
  int min_points = 30;        // segments with fewer points are dropped, >= 1
  // own: ExtractSupervoxels (supervoxels.h), PCL's algorithm over flat arrays (PCL's result to the
  // bit with clustering_normals smoothed); pcl: PCL's SupervoxelClustering itself.
  std::string supervoxels = "own";
  // The normals the voxels grow into supervoxels by (with use_input_normals and supervoxels own):
  // fine = preprocess.normals' fine window (fine_smoothing_size_px) where a point has one, which
  // blends less across a crease, so fewer supervoxels straddle a box's contact with the floor;
  // smoothed = the preprocessed normals, PCL's one set. The supervoxels' normals, which LCCP's
  // convexity and smoothness tests read, are the means of the smoothed ones either way (with the
  // fine ones there too the kitchen lost 13 matched surfaces). Thirty-fifth session, bench kitchen
  // LCCP matched smoothed -> fine: 1077 -> 1092 (seed 1), 1076 -> 1086 (seed 2), 1083 -> 1088
  // (seed 3); tabletop 222 -> 227, 217 -> 219; tabletop_close 163 -> 163, 164 -> 162.
  std::string clustering_normals = "fine";
};

// segment.region_growing: normal-based region growing (PCL RegionGrowing, tutorial values).
struct RegionGrowingConfig {
  int neighbours = 30;                 // k of the kNN graph, >= 3
  double smoothness_threshold_deg = 3.0;  // max normal angle between neighbours [deg]
  double curvature_threshold = 1.0;    // seeds must have lower curvature, >= 0
  int min_cluster_points = 50;         // >= 1
  int max_cluster_points = 1000000;    // >= min_cluster_points
};

// segment.euclidean: Euclidean cluster extraction on a kd-tree. Objects standing on a floor touch
// it, so the largest planes are first removed by seeded RANSAC (each becomes its own segment).
struct EuclideanConfig {
  double tolerance_m = 0.02;        // neighbour distance [m], > 0
  int remove_planes = 1;            // dominant planes removed before clustering, >= 0
  double plane_distance_threshold_m = 0.01;  // their inlier band [m]
  int plane_iterations = 300;       // RANSAC iterations per plane, >= 1
  int min_plane_points = 1000;      // smaller planes are not removed, >= 3
  int min_cluster_points = 100;     // >= 1
  int max_cluster_points = 1000000; // >= min_cluster_points
};

// Connected parts of the points `candidates` (indices into in.cloud). Organized clouds: 4-neighbour
// pixel connectivity, two neighbours join when they are closer than threshold_m (times the squared
// depth z along the sensor's optical axis when depth_dependent, but never less than
// min_threshold_m); no kd-tree. Unorganized clouds:
// Euclidean clusters on a kd-tree of the candidates with the plain threshold. Parts with fewer
// than min_points are dropped; order: by the first candidate each part contains.
std::vector<std::vector<int>> ConnectedParts(const PreprocessedCloud& in, const std::vector<int>& candidates,
                                             double threshold_m, bool depth_dependent, int min_points,
                                             double min_threshold_m = 0);

// segment.organized: integral-image normals (from preprocessing) + OrganizedMultiPlaneSegmentation
// for planes + OrganizedConnectedComponentSegmentation (Euclidean comparator) for the rest.
// kd-tree free; needs an organized cloud with normals.
struct OrganizedConfig {
  int min_plane_points = 800;             // >= 3 (in the preprocessed, possibly subsampled, cloud)
  double angular_threshold_deg = 3.0;     // normal agreement within a plane [deg]
  double distance_threshold_m = 0.02;     // plane offset agreement, times the squared depth (PCL's
                                          // depth-dependent rule: 5 mm at 0.5 m, 8 cm at 2 m) [1/m]
  double maximum_curvature = 0.01;        // points with higher curvature cannot seed planes
  bool refine_planes = true;              // grow planes to adjacent pixels on their model (PCL refine)
  // Refinement rule (ours; PCL's is 0.02 / 0 / 90 / false): a pixel joins a neighbouring plane when
  // its distance to the plane's model is below refine_distance_m + refine_distance_per_m2 * z^2
  // (z its depth; the sensor's noise grows with z^2), its normal is within refine_max_normal_deg of
  // the plane's, and the neighbour it is reached from is not on a colour edge. Kitchen figures in
  // experiments/MEASUREMENTS.md.
  double refine_distance_m = 0.01;        // [m], >= 0
  double refine_distance_per_m2 = 0.005;  // [1/m], >= 0
  double refine_max_normal_deg = 90;      // [deg], 90 = any normal
  bool refine_stops_at_colour_edges = true;  // a colour-edge pixel joins a plane but grows it no further
  double cluster_distance_threshold_m = 0.01;  // neighbouring pixels of one object [m]
  bool cluster_depth_dependent = true;    // the threshold above is per m^2 of depth: d * z^2 (PCL's option)
  // ... but never below this [m], >= 0 (0 = PCL's rule). Ours: d * z^2 models the axial noise,
  // which grows with z^2 at range, but neighbours 2 px apart on a slanted surface lie further
  // apart than that near the sensor (d * z^2 = 2.5 mm at 0.5 m), where PCL's rule broke the
  // robot's arms and a table's objects seen at 0.6-0.9 m into parts smaller than
  // min_cluster_points. The default is the threshold's own value at 1 m: below 1 m the distance
  // stays 1 cm. bench perception, organized, matched with this and fit.residual.min_distance_m
  // alike (2026-12-24), tabletop_close.yaml / tabletop / kitchen: 0: 147 / 223 / 1062 of 176 /
  // 230 / 1345; 0.005: 148 / 223 / 1062; 0.0075: 163 / 223 / 1063; 0.01: 165 / 223 / 1065;
  // 0.015: 165 / 223 / 1069; 0.02: 165 / 221 / 1067 (either key alone at 0.015: 165 / 223 / 1068
  // and 1064). Not 0.015: the open rendered-frames test's kitchen views fell 74 -> 72 of 95 and the
  // regression run's OverlappingIndex 0.818 -> 0.816 (at 0.01 both the same). Every backend at
  // 0.01, tabletop_close: organized 147 -> 165, LCCP 158 -> 163, region growing 118 -> 129,
  // Euclidean 148 -> 154, supports 156 -> 166 (the residual pass); kitchen organized 1062 -> 1065,
  // the rest unchanged; tabletop region growing 153 -> 156, the rest unchanged. Kitchen run
  // 0.988151 / 0.898014 / 1283 -> 0.988151 / 0.897311 / 1286; the regression run unchanged.
  double cluster_min_distance_m = 0.01;
  int min_cluster_points = 50;            // non-planar components smaller than this are dropped
  // own: the plane regions computed in organized.cpp (PCL's algorithm over plain arrays, the same
  // regions to the bit, a third of the stage's instructions); pcl: PCL's
  // OrganizedMultiPlaneSegmentation itself, the reference.
  std::string plane_regions = "own";
};

// segment.supports: recursive RANSAC for horizontal support planes (normal within a tolerance of
// world up = +z of the cloud's frame), then Euclidean clusters of the points above each support.
struct SupportsConfig {
  double distance_threshold_m = 0.01;   // plane inlier band [m]
  double up_tolerance_deg = 10.0;       // support normal vs +z [deg]
  int max_iterations = 500;             // RANSAC iterations per support, >= 1
  int min_support_points = 500;         // smaller planes stop the recursion, >= 3
  int max_supports = 5;                 // >= 1
  double min_height_m = 0.01;           // objects start this far above the support; points lower
                                        // than that are in no cluster (nor in the support) [m]
  double max_height_m = 0.6;            // points higher above it are ignored [m]
  double footprint_margin_m = 0.02;     // points must lie over the support's xy box grown by this
  double cluster_tolerance_m = 0.02;    // Euclidean clustering of the objects [m]
  int min_cluster_points = 50;          // >= 1
};

// segment.labels: the cloud's own per-point `label` field as the part segmentation, one segment per
// label (0 = no label): the simulator's ground-truth surfaces, or an annotation of recorded data
// (a PCD with a `label` field). Not a perception method but a ceiling: the fit then works on
// perfect parts, and `primscene bench perception` shows how much of the matched-surface gap is
// segmentation and how much is fitting and sensor noise. A label whose visible points fall apart
// (a wall on both sides of a cabinet) stays one segment; the fit may take several primitives from
// it. With preprocess.voxel_grid on, PCL averages the labels within a voxel: use it off.
struct LabelsConfig {
  int min_points = 20;  // labels with fewer valid points are not segments, >= 1
};
Segmentation SegmentLabels(const PreprocessedCloud& in, const LabelsConfig& config);
// Whether `segmenter` reads the points' label field: callers holding ground truth (the simulator's
// label image) put it into the cloud for this segmenter only, never for a perception method.
inline bool ReadsPointLabels(const std::string& segmenter) { return segmenter == "segment.labels"; }

std::vector<std::string> Validate(const LccpConfig&);
std::vector<std::string> Validate(const RegionGrowingConfig&);
std::vector<std::string> Validate(const EuclideanConfig&);
std::vector<std::string> Validate(const OrganizedConfig&);
std::vector<std::string> Validate(const SupportsConfig&);

Segmentation SegmentLccp(const PreprocessedCloud& in, const LccpConfig& config);
Segmentation SegmentRegionGrowing(const PreprocessedCloud& in, const RegionGrowingConfig& config);
Segmentation SegmentEuclidean(const PreprocessedCloud& in, const EuclideanConfig& config, uint64_t seed);
Segmentation SegmentOrganized(const PreprocessedCloud& in, const OrganizedConfig& config);
Segmentation SegmentSupports(const PreprocessedCloud& in, const SupportsConfig& config, uint64_t seed);

}  // namespace primscene::perception
