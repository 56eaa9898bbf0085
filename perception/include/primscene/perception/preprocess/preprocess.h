// Preprocessing (the second paper, section 2): organized subsampling, semi-sphere crop around the
// sensor, removal of points inside the robot's arm-link boxes, voxel-grid downsampling, normals,
// and colour edges (ours: the points on a Canny edge of the colour image are marked).
// Every step is optional. Removed points become NaN while the cloud stays organized, so the
// organized (kd-tree free) segmenter still sees an image; the voxel grid makes it unorganized.
#pragma once

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <string>
#include <vector>

#include "primscene/perception/core/labelled_cloud.h"

namespace primscene::perception {

// One robot link as a box: points inside (extended by the filter's margin) are removed.
struct ArmBox {
  Eigen::Isometry3d T_world_box = Eigen::Isometry3d::Identity();  // box centre and axes in the world
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();       // >= 0 [m]
};

// preprocess.subsample: one point per step x step block of an organized cloud (its first pixel, or the
// mean of the block's pixels near it).
struct SubsampleConfig {
  int step_px = 2;                     // 1 = off, >= 1
  double map_back_distance_m = 0.02;   // an input pixel inherits its block's result only within this
                                       // [m], >= 0 ...
  double map_back_per_m2 = 0.005;      // ... plus this times the squared range [1/m], >= 0 (depth noise)
  // A pixel too far from its own block's point (a block across a depth edge, its first pixel on
  // the other surface) takes the nearest of the three neighbouring blocks' points on its side within
  // that distance (ours): the per-pixel labels (ExtractionResult::point_segment, point_primitive,
  // segments.pcd) then follow a surface to its border; the primitives and their inliers do not
  // change. Bench (2026-12-24), matched with it / without: kitchen organized 1070 / 1065 (mean IoU
  // 0.741 / 0.728), labels 1157 / 1151; tabletop organized 223 / 223 (IoU 0.921 / 0.898);
  // tabletop_close 165 / 165; a surface's best primitive can only gain pixels, so no match is
  // lost. Preprocess +0.3-0.4 ms per kitchen frame. With all eight neighbouring blocks: the same
  // counts, IoU 0.743, +0.5-0.7 ms.
  bool map_back_neighbours = true;
  // Each block's point is the mean of its pixels when every pixel that maps back to it lies within
  // mean_distance_m + mean_per_m2 x range^2 of the block's first pixel (else, and without it, that
  // pixel alone; its colour and label stay the first pixel's): a quarter of the depth noise's
  // variance at step 2, which also shrinks the noise's bias on least-squares normals, without
  // averaging across a depth edge. Bench (2026-12-23):
  // kitchen organized 917 -> 967 / 1345 matched, labels 941 -> 1051; tabletop organized 223 -> 222
  // / 230; kitchen run OverlappingIndex 0.868 -> 0.864. At 1 cm + 5 mm/m^2: 968, tabletop 225, but
  // OverlappingIndex 0.851 (recesses of 2-3 cm between drawer fronts, seen at 2 m, averaged away);
  // a mean of just the pixels within 1 cm + 5 mm/m^2: 959 and 222 (it flattens slanted faces).
  bool block_mean = true;
  double mean_distance_m = 0.005;  // [m], >= 0
  double mean_per_m2 = 0.005;     // [1/m], >= 0 (the depth noise grows with the squared range)
};
// preprocess.crop_sphere: keep points within radius_m of the sensor (and in front of it).
struct CropSphereConfig {
  bool enabled = false;
  double radius_m = 3.0;        // > 0 [m]
  bool front_half_only = true;  // the semi-sphere: keep only z_sensor > 0
};
// preprocess.arm_boxes: point-in-parallelepiped removal of the robot's own links.
struct ArmFilterConfig {
  bool enabled = true;   // no effect when no boxes are given
  double margin_m = 0.01;  // boxes are grown by this much [m], >= 0
};
// preprocess.voxel_grid: centroid-per-voxel downsampling (makes the cloud unorganized).
struct VoxelGridConfig {
  bool enabled = false;
  double leaf_size_m = 0.01;  // > 0 [m]
};
// preprocess.normals: mean-3D-gradient normals on organized clouds (organized_normals.h; or PCL's
// integral-image estimator), kd-tree normals otherwise.
struct NormalsConfig {
  bool enabled = true;
  std::string method = "auto";          // auto (= gradient when organized, else kdtree) | gradient |
                                        // integral_image | kdtree | file: the input's own normals (a
                                        // PCD/PLY with normal_x/y/z), each processed point taking its
                                        // source pixel's (a subsampling block's first pixel); a point
                                        // whose normal is not finite has none; not with voxel_grid
  // integral_image's estimator: covariance_matrix | average_3d_gradient | average_depth_change.
  // Only covariance_matrix gives a curvature; the others (and gradient) give curvature 0 (PCL's
  // normal-weighted SAC distances and plane segmentation read it).
  std::string integral_method = "average_3d_gradient";
  double max_depth_change_factor = 0.02;  // organized: depth jump that breaks smoothing [m]
  // organized: smoothing window [px]. With the edge distances below at 0.5, 2026-12-24: `bench
  // perception` kitchen matched organized / LCCP / labels at 12: 1053 / - / 1150; 10: 1055 / 1072 /
  // 1151; 9: 1060 / 1069 / 1147; 8: 1070 / 1063 / 1149; 7: 1068 / 1079 / 1146; 6: 1077 / 1053 / 1144
  // (tabletop the same at 10 and 8); but at 8 the open rendered-frames test's kitchen views matched
  // 69 / 95 against 74 / 95 and the regression run's OverlappingIndex fell 0.811 -> 0.800 (the
  // 58-view run's rose 0.897 -> 0.898): the bench's gain did not hold off the frames it was read
  // on, so 10 stays.
  double smoothing_size_px = 10.0;
  // gradient: a second, finer window [px] whose normals (PreprocessedCloud::fine_normals) the
  // fit's plane inlier test reads beside the first's (FitConfig::fine_normal_veto_deg); 0: none.
  // A face 2-3 cm wide seen from 1-3 m is a few pixels of the subsampled grid: the 10 px window
  // turns its normals towards its neighbours across its creases, so its points fail its plane's
  // normal test and pass its neighbour's. Kitchen (bench perception) matched, organized / lccp /
  // labels: 0: 1003 / 985 / 1081; 3 px: 1046 / 1025 / 1120 (see FitConfig for the rule); with the
  // edge distances below at 0.5 (2026-12-24): 0: 1007 / 1017 / 1116; 3 px: 1055 / 1072 / 1151.
  double fine_smoothing_size_px = 3.0;
  // gradient: pixels this close to an edge pixel get no normal [px] (PCL's rule: 2 for both kinds;
  // see OrganizedNormalsParams): min_edge_distance_px on an occluder's side of a depth jump,
  // min_far_edge_distance_px on the far side and next to invalid pixels. Below 1 every pixel that
  // is not an edge pixel itself gets a normal from the largest window that reaches no edge, so a
  // strip 2-3 px wide next to an edge (a plinth under a cabinet, a drawer's top, a board's edge)
  // has normals and can join a segment. 2026-12-24, `bench perception` at 10 px smoothing, kitchen
  // matched / 1345 with PCL's rule -> both at 1 -> both at 0.5 (near 2 / far 0.5; near 1 / far 0.5):
  //   organized 1046 -> 1054 -> 1055 (1044; 1059), lccp 1025 -> 1058 -> 1072 (1063; 1074),
  //   labels 1120 -> 1132 -> 1151, supports 975 -> 1000 -> 1012, euclidean 965 -> 953 -> 961,
  //   region growing 932 -> 906 -> 895; tabletop / 230: organized 226 -> 224 -> 223, lccp 218 ->
  //   220 -> 222, region growing 170 -> 158 -> 153, euclidean 193 -> 180 -> 184; the kitchen run
  //   (InlierIndex / OverlappingIndex / fused) 0.977 / 0.863 / 1076 -> 0.983 / 0.882 / 1165 ->
  //   0.988 / 0.897 / 1287 (near 1 / far 0.5: 0.984 / 0.889 / 1250); the organized path 15.9-16.0
  //   -> 16.7-16.8 ms per frame (`--repeat 3`, alternating). Region growing loses: its 3 deg
  //   smoothness rule breaks at a curved object's silhouette, whose grazing pixels now get noisy
  //   normals (on the analytic tabletop it finds no cylinder): give it PCL's rule (2 and 2).
  double min_edge_distance_px = 0.5;
  double min_far_edge_distance_px = 0.5;
  bool mirror_border = true;              // integral image: mirror the image at its border; off, the
                                          // pixels within the window of the border get no normal
  double search_radius_m = 0.03;          // kd-tree: neighbourhood radius [m]
};

// preprocess.colour_edges: Canny edges of the input's colour image at full resolution, marked on
// every processed point whose subsampling block holds an edge pixel. Coplanar parts with a thin gap
// between them (drawer fronts 4 mm apart: 1 px at 1.5 m, skipped by a 2 px subsampling step) show
// no depth edge but a colour one. segment.organized does not grow a plane across a marked point and
// fit.coplanar does not merge planes that meet along one; the other segmenters ignore the marks.
// Organized clouds only (nothing is marked after the voxel grid); a cloud without colour (all
// black) has no edges. Not in the papers.
struct ColourEdgesConfig {
  bool enabled = true;
  double low_threshold = 25;    // Canny hysteresis thresholds on the 8-bit grey image's Sobel
  double high_threshold = 50;   // gradient magnitude (L2), 0 <= low <= high
  int dilate_px = 1;            // 3x3 dilations of the edge image, >= 0: closes the breaks that the
                                // unsmoothed rendering leaves in a thin gap line. Kitchen run
                                // OverlappingIndex 0 -> 0.696, 1 -> 0.730, 2 -> 0.736 (segments of
                                // >= 100 points 0.824 / 0.836 / 0.821); bench matched 63.6 / 64.0 /
                                // 63.2 %, mean IoU 0.648 / 0.649 / 0.623
};

struct PreprocessConfig {
  SubsampleConfig subsample;
  CropSphereConfig crop_sphere;
  ArmFilterConfig arm_boxes;
  VoxelGridConfig voxel_grid;
  NormalsConfig normals;
  ColourEdgesConfig colour_edges;
};
std::vector<std::string> Validate(const PreprocessConfig& config);

struct PreprocessedCloud {
  LabelledCloud::Ptr cloud;                     // world frame; NaN where invalid or removed
  pcl::PointCloud<pcl::Normal>::Ptr normals;    // same size, world frame, towards the sensor; NaN
                                                // where unknown; null when normals are off
  std::vector<int> valid;                       // indices of finite points (finite normals too when on)
  std::vector<int> from_input;                  // per input point: index in `cloud`, or -1
  bool organized = false;
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();  // the sensor pose it was made with
  int removed_by_crop = 0;
  int removed_by_arm = 0;
  std::vector<uint8_t> colour_edge;  // per point: 1 on a colour edge; empty when the step did not run
  // Per point, the normal of the finer window normals.fine_smoothing_size_px (gradient normals
  // only): unnormalised, of either sign, zero where there is none; empty without them.
  std::vector<Eigen::Vector3f> fine_normals;
  // Why a step could not run on this cloud (empty when every step ran); then nothing after it ran
  // and `valid` is empty. Extract reports it as its status (preprocess_failed).
  std::string error;
};

// Runs the enabled steps in the order subsample, crop, arm boxes, voxel grid, normals, colour edges.
// `input_normals`: the input's own normals (world frame, either orientation), one per input point,
// read by normals.method "file" alone; without them (null or of another size) that method leaves
// every point without a normal, so none is valid.
PreprocessedCloud Preprocess(const LabelledCloud& input, const Eigen::Isometry3d& T_world_sensor,
                             const std::vector<ArmBox>& arm_boxes, const PreprocessConfig& config,
                             const pcl::PointCloud<pcl::Normal>* input_normals = nullptr);

}  // namespace primscene::perception
