// Every perception front-end stage, declared once: name, unit, range, doc. Reading a config and
// listing the stages both walk these declarations, so they cannot drift apart.
#include "primscene/perception/segment/registry.h"

#include <cstdio>
#include <functional>
#include <limits>
#include <sstream>

#include "primscene/perception/fit/extraction.h"

namespace primscene::perception {
namespace {

constexpr int kIntMax = std::numeric_limits<int>::max();
constexpr double kInf = std::numeric_limits<double>::infinity();

class Fields {
 public:
  virtual ~Fields() = default;
  virtual void Bool(bool* v, const char* name, const char* doc) = 0;
  virtual void Int(int* v, const char* name, const char* unit, int min, int max, const char* doc) = 0;
  virtual void Double(double* v, const char* name, const char* unit, double min, double max, const char* doc) = 0;
  virtual void Choice(std::string* v, const char* name, const std::vector<std::string>& choices, const char* doc) = 0;
};

struct StageDef {
  const char* key;
  const char* doc;
  std::function<void(Fields&, ExtractionConfig&)> visit;
};

const std::vector<std::string> kSegmenters = {"segment.organized", "segment.lccp", "segment.region_growing",
                                              "segment.euclidean", "segment.supports", "segment.labels"};

const std::vector<StageDef>& Stages() {
  static const std::vector<StageDef> stages = {
      {"perception", "top-level keys of the perception section",
       [](Fields& f, ExtractionConfig& c) {
         int seed = static_cast<int>(c.seed);
         f.Int(&seed, "seed", "", 0, kIntMax, "seed of every random choice (fit sampling, support RANSAC)");
         c.seed = static_cast<uint64_t>(seed);
         f.Choice(&c.segmenter, "segmenter", kSegmenters, "part segmentation backend");
       }},
      {"preprocess.subsample", "one point per step x step block of an organized cloud (its first pixel, or the mean of its pixels near it)",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.preprocess.subsample;
         f.Int(&s.step_px, "step_px", "px", 1, 16, "subsampling step; 1 = off");
         f.Double(&s.map_back_distance_m, "map_back_distance_m", "m", 0, 1,
                  "an input pixel takes its block's labels only within this distance");
         f.Double(&s.map_back_per_m2, "map_back_per_m2", "1/m", 0, 1, "... plus this times the squared range");
         f.Bool(&s.map_back_neighbours, "map_back_neighbours",
                "a pixel too far from its block's point takes the nearest neighbouring block's within that distance");
         f.Bool(&s.block_mean, "block_mean", "each block's point is the mean of its pixels when all lie near its first one");
         f.Double(&s.mean_distance_m, "mean_distance_m", "m", 0, 1, "block mean: every mapped pixel within this distance of the first");
         f.Double(&s.mean_per_m2, "mean_per_m2", "1/m", 0, 1, "... plus this times the squared range");
       }},
      {"preprocess.crop_sphere", "keep points within a (semi-)sphere around the sensor",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.preprocess.crop_sphere;
         f.Bool(&s.enabled, "enabled", "run this step");
         f.Double(&s.radius_m, "radius_m", "m", 0.01, 100, "sphere radius around the sensor");
         f.Bool(&s.front_half_only, "front_half_only", "keep only points in front of the sensor (semi-sphere)");
       }},
      {"preprocess.arm_boxes", "remove points inside the robot's arm-link boxes (point in parallelepiped)",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.preprocess.arm_boxes;
         f.Bool(&s.enabled, "enabled", "run this step (no effect without boxes)");
         f.Double(&s.margin_m, "margin_m", "m", 0, 1, "grow every box by this much");
       }},
      {"preprocess.voxel_grid", "voxel-grid downsampling (makes the cloud unorganized)",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.preprocess.voxel_grid;
         f.Bool(&s.enabled, "enabled", "run this step");
         f.Double(&s.leaf_size_m, "leaf_size_m", "m", 1e-4, 1, "voxel edge length");
       }},
      {"preprocess.normals", "normals: mean 3D gradient (or PCL's integral image) on organized clouds, kd-tree otherwise",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.preprocess.normals;
         f.Bool(&s.enabled, "enabled", "run this step (fit.ransac and most segmenters need normals)");
         f.Choice(&s.method, "method", {"auto", "gradient", "integral_image", "kdtree", "file"},
                  "auto = gradient when organized; integral_image = PCL's estimator (same rule, slower); file = the PCD/PLY input's own normal_x/y/z");
         f.Choice(&s.integral_method, "integral_method", {"covariance_matrix", "average_3d_gradient", "average_depth_change"},
                  "integral_image's estimator (only covariance_matrix gives curvature)");
         f.Double(&s.max_depth_change_factor, "max_depth_change_factor", "m", 1e-4, 1,
                  "organized: depth change that stops smoothing");
         f.Double(&s.smoothing_size_px, "smoothing_size_px", "px", 1, 100, "organized: smoothing window");
         f.Double(&s.fine_smoothing_size_px, "fine_smoothing_size_px", "px", 0, 100,
                  "gradient: a finer window's normals for the fit's plane inlier test (0 = none)");
         f.Double(&s.min_edge_distance_px, "min_edge_distance_px", "px", 0, 100,
                  "gradient: pixels this close to an occluder's edge (nearer side of a depth jump) get no normal (2 = PCL's rule)");
         f.Double(&s.min_far_edge_distance_px, "min_far_edge_distance_px", "px", 0, 100,
                  "gradient: ... this close to the far side of a jump or to invalid pixels (2 = PCL's rule)");
         f.Bool(&s.mirror_border, "mirror_border", "integral image: mirror the image at its border (else no normals there)");
         f.Double(&s.search_radius_m, "search_radius_m", "m", 1e-3, 1, "kd-tree: neighbourhood radius");
       }},
      {"preprocess.colour_edges", "mark the points on a Canny edge of the colour image (organized clouds; read by segment.organized, fit.coplanar)",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.preprocess.colour_edges;
         f.Bool(&s.enabled, "enabled", "run this step (separates coplanar parts with a thin gap between them)");
         f.Double(&s.low_threshold, "low_threshold", "", 0, 2000, "Canny: lower hysteresis threshold (8-bit grey, L2)");
         f.Double(&s.high_threshold, "high_threshold", "", 0, 2000, "Canny: upper hysteresis threshold");
         f.Int(&s.dilate_px, "dilate_px", "px", 0, 10, "3x3 dilations of the edge image (closes breaks in a line)");
       }},
      {"segment.organized", "kd-tree free: organized multi-plane segmentation + connected components",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.organized;
         f.Int(&s.min_plane_points, "min_plane_points", "", 3, kIntMax, "smallest plane (preprocessed points)");
         f.Double(&s.angular_threshold_deg, "angular_threshold_deg", "deg", 0.01, 90, "normal agreement within a plane");
         f.Double(&s.distance_threshold_m, "distance_threshold_m", "1/m", 1e-4, 1,
                  "plane offset agreement, times the squared depth (PCL's rule: 0.02 = 8 cm at 2 m)");
         f.Bool(&s.refine_planes, "refine_planes", "grow planes to adjacent pixels on their model");
         f.Double(&s.refine_distance_m, "refine_distance_m", "m", 0, 1, "refinement: point-to-plane distance ...");
         f.Double(&s.refine_distance_per_m2, "refine_distance_per_m2", "1/m", 0, 1, "... plus this times the squared depth");
         f.Double(&s.refine_max_normal_deg, "refine_max_normal_deg", "deg", 0, 90,
                  "refinement: the pixel's normal within this of the plane's (90 = any)");
         f.Bool(&s.refine_stops_at_colour_edges, "refine_stops_at_colour_edges",
                "refinement: a colour-edge pixel joins a plane but grows it no further");
         f.Double(&s.maximum_curvature, "maximum_curvature", "", 0, 1, "plane pixels must have lower curvature");
         f.Double(&s.cluster_distance_threshold_m, "cluster_distance_threshold_m", "m", 1e-4, 1,
                  "neighbouring pixels closer than this join one component");
         f.Bool(&s.cluster_depth_dependent, "cluster_depth_dependent",
                "scale that threshold by the squared depth (threshold * z^2, z in m)");
         f.Double(&s.cluster_min_distance_m, "cluster_min_distance_m", "m", 0, 1,
                  "... but never below this (0 = PCL's rule; near the sensor z^2 falls below the pixels' spacing)");
         f.Int(&s.min_cluster_points, "min_cluster_points", "", 1, kIntMax, "smaller non-planar components are dropped");
         f.Choice(&s.plane_regions, "plane_regions", {"own", "pcl"},
                  "own = PCL's plane-region algorithm rewritten over plain arrays (same regions, faster); pcl = "
                  "OrganizedMultiPlaneSegmentation itself");
       }},
      {"segment.lccp", "supervoxels + locally convex connected patches (the first paper)",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.lccp;
         f.Double(&s.voxel_resolution_m, "voxel_resolution_m", "m", 1e-4, 1, "supervoxel voxel size");
         f.Double(&s.seed_resolution_m, "seed_resolution_m", "m", 1e-4, 10, "supervoxel seed spacing");
         f.Double(&s.color_importance, "color_importance", "", 0, kInf, "colour weight in supervoxel distance");
         f.Double(&s.spatial_importance, "spatial_importance", "", 0, kInf, "spatial weight in supervoxel distance");
         f.Double(&s.normal_importance, "normal_importance", "", 0, kInf, "normal weight in supervoxel distance");
         f.Bool(&s.use_supervoxel_refinement, "use_supervoxel_refinement", "two refinement passes of the supervoxels");
         f.Bool(&s.use_input_normals, "use_input_normals",
                "supervoxel normals from preprocess.normals, averaged per voxel (false: PCL estimates them)");
         f.Double(&s.concavity_tolerance_deg, "concavity_tolerance_deg", "deg", 0, 90, "concave edges below this are convex");
         f.Double(&s.smoothness_threshold, "smoothness_threshold", "", 1e-3, 1, "smoothness check threshold");
         f.Bool(&s.use_smoothness_check, "use_smoothness_check", "invalidate steps between supervoxels");
         f.Bool(&s.use_extended_convexity, "use_extended_convexity", "extended convexity criterion (k = 1)");
         f.Bool(&s.use_sanity_criterion, "use_sanity_criterion", "sanity criterion on singular edges");
         f.Int(&s.min_segment_size, "min_segment_size", "", 0, kIntMax, "LCCP merges smaller segments (supervoxels)");
         f.Int(&s.min_points, "min_points", "", 1, kIntMax, "segments with fewer points are dropped");
         f.Choice(&s.supervoxels, "supervoxels", {"own", "pcl"},
                  "own = PCL's supervoxel algorithm rewritten over flat arrays (faster; the same supervoxels with "
                  "clustering_normals smoothed); pcl = SupervoxelClustering itself");
         f.Choice(&s.clustering_normals, "clustering_normals", {"fine", "smoothed"},
                  "normals the voxels grow into supervoxels by (own, input normals): fine = preprocess.normals' "
                  "fine window where there is one (less blended across creases); smoothed = PCL's one set. The "
                  "supervoxels' normals, which LCCP tests, are the smoothed ones' means either way");
       }},
      {"segment.region_growing", "normal-based region growing (kd-tree)",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.region_growing;
         f.Int(&s.neighbours, "neighbours", "", 3, 1000, "k nearest neighbours");
         f.Double(&s.smoothness_threshold_deg, "smoothness_threshold_deg", "deg", 0.01, 90, "max neighbour normal angle");
         f.Double(&s.curvature_threshold, "curvature_threshold", "", 0, kInf, "seeds must have lower curvature");
         f.Int(&s.min_cluster_points, "min_cluster_points", "", 1, kIntMax, "smallest region");
         f.Int(&s.max_cluster_points, "max_cluster_points", "", 1, kIntMax, "largest region");
       }},
      {"segment.euclidean", "Euclidean cluster extraction (kd-tree)",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.euclidean;
         f.Double(&s.tolerance_m, "tolerance_m", "m", 1e-4, 10, "neighbour distance");
         f.Int(&s.remove_planes, "remove_planes", "", 0, 100, "dominant planes removed (as segments) before clustering");
         f.Double(&s.plane_distance_threshold_m, "plane_distance_threshold_m", "m", 1e-4, 1, "their inlier band");
         f.Int(&s.plane_iterations, "plane_iterations", "", 1, 1000000, "RANSAC iterations per plane");
         f.Int(&s.min_plane_points, "min_plane_points", "", 3, kIntMax, "smaller planes are kept for clustering");
         f.Int(&s.min_cluster_points, "min_cluster_points", "", 1, kIntMax, "smallest cluster");
         f.Int(&s.max_cluster_points, "max_cluster_points", "", 1, kIntMax, "largest cluster");
       }},
      {"segment.supports", "recursive RANSAC for horizontal supports, then Euclidean clusters above them (second paper)",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.supports;
         f.Double(&s.distance_threshold_m, "distance_threshold_m", "m", 1e-4, 1, "support plane inlier band");
         f.Double(&s.up_tolerance_deg, "up_tolerance_deg", "deg", 0, 90, "support normal vs world +z");
         f.Int(&s.max_iterations, "max_iterations", "", 1, 1000000, "RANSAC iterations per support");
         f.Int(&s.min_support_points, "min_support_points", "", 3, kIntMax, "smaller planes end the recursion");
         f.Int(&s.max_supports, "max_supports", "", 1, 100, "most supports");
         f.Double(&s.min_height_m, "min_height_m", "m", 0, 10, "objects start this far above the support");
         f.Double(&s.max_height_m, "max_height_m", "m", 0, 10, "objects end this far above the support");
         f.Double(&s.footprint_margin_m, "footprint_margin_m", "m", 0, 10, "grow the support's xy box by this");
         f.Double(&s.cluster_tolerance_m, "cluster_tolerance_m", "m", 1e-4, 10, "object clustering distance");
         f.Int(&s.min_cluster_points, "min_cluster_points", "", 1, kIntMax, "smallest object cluster");
       }},
      {"segment.labels", "the points' own label field as the segments (ground truth or an annotation): a ceiling, not a method",
       [](Fields& f, ExtractionConfig& c) {
         f.Int(&c.labels.min_points, "min_points", "", 1, kIntMax, "labels with fewer valid points are dropped");
       }},
      {"fit.ransac", "iterative RANSAC with normals: plane, cylinder, sphere, cone; selection by support",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.fit;
         f.Bool(&s.fit_planes, "fit_planes", "try planes");
         f.Bool(&s.fit_cylinders, "fit_cylinders", "try cylinders");
         f.Bool(&s.fit_spheres, "fit_spheres", "try spheres");
         f.Bool(&s.fit_cones, "fit_cones", "try cones");
         f.Double(&s.distance_threshold_m, "distance_threshold_m", "m", 1e-5, 1, "inlier band");
         f.Double(&s.distance_threshold_per_m2, "distance_threshold_per_m2", "1/m", 0, 1,
                  "final inlier band grows by this times range^2");
         f.Choice(&s.scoring, "scoring", {"msac", "normal_weighted"},
                  "hypothesis ranking: msac = final inlier rule, weight 1 - (d/band)^2; normal_weighted = PCL's count");
         f.Double(&s.finish_share, "finish_share", "", 0, 1,
                  "msac: hypotheses scoring at least this share of the best are refit and compete");
         f.Double(&s.normal_distance_weight, "normal_distance_weight", "", 0, 1,
                  "normal_weighted: weight of the normal angle [rad]");
         f.Double(&s.max_normal_angle_deg, "max_normal_angle_deg", "deg", 0, 90, "final inliers: normal vs surface normal");
         f.Double(&s.fine_normal_veto_deg, "fine_normal_veto_deg", "deg", 0, 90,
                  "planes' final inliers, with fine normals: a point whose fine normal is further off is out (0 = no veto)");
         f.Int(&s.max_iterations, "max_iterations", "", 1, 1000000, "hypotheses per model type and round");
         f.Double(&s.probability, "probability", "", 0.5, 0.999999, "adaptive stopping probability");
         f.Int(&s.max_sample_points, "max_sample_points", "", 10, kIntMax, "hypotheses are scored on this many points");
         f.Int(&s.min_inliers, "min_inliers", "", 3, kIntMax, "smaller fits are rejected");
         f.Double(&s.min_inlier_ratio, "min_inlier_ratio", "", 0, 1, "fits covering less of the rest are rejected");
         f.Double(&s.min_radius_m, "min_radius_m", "m", 0, 100, "smallest cylinder / sphere radius");
         f.Double(&s.max_radius_m, "max_radius_m", "m", 1e-4, 100, "largest cylinder / sphere radius");
         f.Double(&s.min_cone_half_angle_deg, "min_cone_half_angle_deg", "deg", 0, 90, "smallest cone half-angle");
         f.Double(&s.max_cone_half_angle_deg, "max_cone_half_angle_deg", "deg", 0, 90, "largest cone half-angle");
         f.Double(&s.complexity_margin, "complexity_margin", "", 0, 10,
                  "model selection: support margin per extra degree of freedom (0 = support alone, the second paper's)");
         f.Double(&s.finish_complexity_margin, "finish_complexity_margin", "", 0, 10,
                  "msac: the same margin in ranking the hypotheses worth finishing (with finish_share)");
         f.Int(&s.max_primitives_per_segment, "max_primitives_per_segment", "", 1, 1000, "primitives per segment");
         f.Bool(&s.refit, "refit", "least-squares refit on the inliers");
         f.Bool(&s.hinted_plane_ransac, "hinted_plane_ransac",
                "segmenter planes: start from a plane RANSAC over the region when it beats least squares");
         f.Bool(&s.hinted_planes_final, "hinted_planes_final", "segmenter planes: least-squares refit, no curved models");
         f.Double(&s.hinted_plane_max_normal_deg, "hinted_plane_max_normal_deg", "deg", 0, 90,
                  "segmenter planes whose normals' RMS angle to the plane exceeds this are fitted as any part (0 = off)");
         f.Double(&s.plane_accept_support, "plane_accept_support", "", 1e-3, 1,
                  "a plane whose score on the scoring subset (msac: mean weight; normal_weighted: inlier fraction) reaches this skips the curved models");
         f.Int(&s.min_curved_points, "min_curved_points", "", 3, kIntMax, "curved models only on parts this large");
         f.Double(&s.min_leftover_ratio, "min_leftover_ratio", "", 0, 1, "rest fitted again only above this fraction");
         f.Double(&s.min_plane_aspect, "min_plane_aspect", "", 0, 1000,
                  "planes: in-plane spread must be this many times the thickness (strips are rejected)");
         f.Bool(&s.robust_refit, "robust_refit", "refit weights inliers by Tukey's biweight about the start model");
         f.Bool(&s.skip_wider_than_part, "skip_wider_than_part",
                "spheres and cylinders wider than their part (box diagonal) are not refitted");
         f.Double(&s.min_arc_deg, "min_arc_deg", "deg", 0, 360, "cylinder / cone inliers must cover this arc");
         f.Double(&s.plane_trim_sigmas, "plane_trim_sigmas", "", 0, 100,
                  "plane refit: only inliers within this many robust sigmas of the start plane (0 = all)");
         f.Int(&s.max_refit_points, "max_refit_points", "", 10, kIntMax,
               "geometric refit: every k-th point, k = the count over this rounded down (under twice this many)");
         f.Double(&s.curved_normal_tol_deg, "curved_normal_tol_deg", "deg", 0, 90, "curved fits: normal agreement angle");
         f.Double(&s.min_curved_normal_agreement, "min_curved_normal_agreement", "", 0, 1,
                  "curved fits: fraction of inliers whose normals agree");
         f.Int(&s.border_px, "border_px", "px", 0, 100, "organized: normal-less edge points this close may join");
         f.Double(&s.border_max_step_per_m2, "border_max_step_per_m2", "1/m", 0, 10,
                  "organized: ... each at most this times range^2 behind the pixel it grew from (0 = any)");
         f.Double(&s.border_finish_ratio, "border_finish_ratio", "", 0, 1000,
                  "organized: parts with this many border points per own point finish every type's best hypothesis (0 = off)");
         f.Int(&s.refit_iterations, "refit_iterations", "", 1, 1000, "Levenberg-Marquardt iterations of the refit");
         f.Bool(&s.refit_first_with_normals, "refit_first_with_normals",
                "curved refit: first round on the inliers with normals when they are at least half");
         f.Choice(&s.cone_start, "cone_start", {"sampled", "normals", "both"},
                  "cone hypotheses: sampled = PCL's three-point cones; normals = one from all of a part's normals (msac)");
         f.Choice(&s.cylinder_start, "cylinder_start", {"sampled", "normals", "both"},
                  "cylinder hypotheses: sampled = PCL's two-point cylinders; normals = one from all of a part's normals (msac)");
       }},
      {"fit.residual", "fit the points no primitive took again, split into connected parts",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.residual;
         f.Bool(&s.enabled, "enabled", "run this pass");
         f.Double(&s.distance_threshold_m, "distance_threshold_m", "m", 1e-4, 1,
                  "neighbouring points closer than this (times z^2 in m when depth_dependent) join one part");
         f.Bool(&s.depth_dependent, "depth_dependent", "organized: scale that threshold by the squared depth");
         f.Double(&s.min_distance_m, "min_distance_m", "m", 0, 1, "... but never below this (0 = the plain z^2 rule)");
         f.Int(&s.min_points, "min_points", "", 3, kIntMax, "smallest part fitted, and its primitive's fewest inliers (preprocessed points)");
         f.Int(&s.rounds, "rounds", "", 1, 100, "fit the points parts with a primitive left again, split anew, up to this many passes in all");
         f.Bool(&s.curved_models, "curved_models", "try curved models on the parts too (else planes only)");
         f.Bool(&s.curved_from_curved_segments, "curved_from_curved_segments",
                "... and on parts mostly from segments that were not a segmenter's plane region (or from none, when it marked no plane)");
         f.Double(&s.curved_border_ratio, "curved_border_ratio", "", 0, 1000,
                  "organized: ... and on parts with this many border points per own point even so (0 = never)");
       }},
      {"fit.coplanar", "merge a frame's plane primitives that lie on one plane (a wall around cabinets)",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.coplanar;
         f.Bool(&s.enabled, "enabled", "run this pass");
         f.Double(&s.max_angle_deg, "max_angle_deg", "deg", 0, 90, "normals within this angle");
         f.Double(&s.max_offset_m, "max_offset_m", "m", 0, 1, "each inlier centroid within this of the other's plane");
         f.Double(&s.angle_sigmas, "angle_sigmas", "", 0, 100,
                  "... or within this many combined standard deviations of the two fits' normals (0 = off)");
         f.Double(&s.max_sigma_angle_deg, "max_sigma_angle_deg", "deg", 0, 90, "... but never beyond this angle");
         f.Bool(&s.keep_apart_across_recess, "keep_apart_across_recess",
                "planes stay apart when the image line between them crosses more recess than occluder");
       }},
      {"fit.shift_refit",
       "refit narrow planes at full resolution with the sensor's lateral shifts as a latent variable (organized clouds; off)",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.shift_refit;
         f.Bool(&s.enabled, "enabled", "run this pass");
         f.Double(&s.lateral_sigma_px, "lateral_sigma_px", "px", 1e-3, 5, "the sensor's lateral noise sigma_L");
         f.Double(&s.axial_a_m, "axial_a_m", "m", 0, 1, "axial noise sigma_z(z) = a + b (z - c)^2: a");
         f.Double(&s.axial_b, "axial_b", "1/m", 0, 1, "... b");
         f.Double(&s.axial_c_m, "axial_c_m", "m", 0, 10, "... c");
         f.Double(&s.baseline_m, "baseline_m", "m", 1e-3, 1, "camera-projector baseline (the disparity step's size in 1 / z)");
         f.Double(&s.disparity_step_px, "disparity_step_px", "px", 0, 1, "disparity quantisation step");
         f.Int(&s.reach_px, "reach_px", "px", 1, 5, "sources considered within this many pixels in u and in v");
         f.Double(&s.outlier_weight, "outlier_weight", "", 0, 1,
                  "chance of a pixel showing none of the planes, relative to an unshifted source's prior");
         f.Double(&s.max_width_px, "max_width_px", "px", 1e-3, 1e6, "refit only planes narrower than this in the image");
         f.Double(&s.max_change_deg, "max_change_deg", "deg", 1e-3, 90, "a refit turning the normal further is dropped");
       }},
      {"fit.gravity_prior", "align near-horizontal and near-vertical planes with gravity where the data allow (a world prior; off)",
       [](Fields& f, ExtractionConfig& c) {
         auto& s = c.gravity_prior;
         f.Bool(&s.enabled, "enabled", "run this pass (needs a world frame whose `up` axis points up)");
         f.Choice(&s.up, "up", {"+x", "-x", "+y", "-y", "+z", "-z"}, "the world axis that points up");
         f.Double(&s.max_angle_deg, "max_angle_deg", "deg", 0.001, 45, "a plane within this of horizontal or vertical");
         f.Double(&s.sigmas, "sigmas", "", 0, 100,
                  "... and within this many standard deviations of its fit's normal (0 = the angle alone)");
         f.Bool(&s.manhattan, "manhattan",
                "a vertical plane also takes the nearest of the frame's dominant horizontal directions at right angles");
         f.Double(&s.manhattan_anchor_sigma_deg, "manhattan_anchor_sigma_deg", "deg", 0.001, 10,
                  "vertical planes whose normal is known this well set those directions");
       }},
  };
  return stages;
}

std::string Num(double v) {
  if (v == kInf) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

class InfoFields : public Fields {
 public:
  std::vector<ParamInfo> params;
  void Bool(bool* v, const char* name, const char* doc) override {
    params.push_back({name, "bool", "", *v ? "true" : "false", "", "", doc});
  }
  void Int(int* v, const char* name, const char* unit, int min, int max, const char* doc) override {
    params.push_back({name, "int", unit, std::to_string(*v), std::to_string(min), max == kIntMax ? "" : std::to_string(max), doc});
  }
  void Double(double* v, const char* name, const char* unit, double min, double max, const char* doc) override {
    params.push_back({name, "double", unit, Num(*v), Num(min), Num(max), doc});
  }
  void Choice(std::string* v, const char* name, const std::vector<std::string>& choices, const char* doc) override {
    std::string all;
    for (const auto& c : choices) all += (all.empty() ? "" : "|") + c;
    params.push_back({name, "string", "", *v, "", "", std::string(doc) + " (" + all + ")"});
  }
};

class ReaderFields : public Fields {
 public:
  explicit ReaderFields(ConfigReader r) : r_(std::move(r)) {}
  void Bool(bool* v, const char* name, const char*) override { r_.Read(name, v); }
  void Int(int* v, const char* name, const char*, int min, int max, const char*) override { r_.Read(name, v, min, max); }
  void Double(double* v, const char* name, const char*, double min, double max, const char*) override {
    r_.Read(name, v, min, max);
  }
  void Choice(std::string* v, const char* name, const std::vector<std::string>& choices, const char*) override {
    r_.ReadChoice(name, v, choices);
  }

 private:
  ConfigReader r_;
};

void Append(std::vector<std::string>* all, const std::vector<std::string>& more) {
  all->insert(all->end(), more.begin(), more.end());
}

}  // namespace

std::vector<std::string> Validate(const LccpConfig& c) {
  std::vector<std::string> e;
  if (c.seed_resolution_m <= c.voxel_resolution_m)
    e.push_back("segment.lccp: seed_resolution_m must be larger than voxel_resolution_m");
  if (c.supervoxels == "pcl" && c.clustering_normals == "fine")
    e.push_back("segment.lccp: clustering_normals fine needs supervoxels own (PCL's SupervoxelClustering takes one "
                "set of normals); set clustering_normals: smoothed with supervoxels: pcl");
  return e;
}
std::vector<std::string> Validate(const RegionGrowingConfig& c) {
  std::vector<std::string> e;
  if (c.max_cluster_points < c.min_cluster_points)
    e.push_back("segment.region_growing: max_cluster_points < min_cluster_points");
  return e;
}
std::vector<std::string> Validate(const EuclideanConfig& c) {
  std::vector<std::string> e;
  if (c.max_cluster_points < c.min_cluster_points) e.push_back("segment.euclidean: max_cluster_points < min_cluster_points");
  return e;
}
std::vector<std::string> Validate(const OrganizedConfig&) { return {}; }
std::vector<std::string> Validate(const SupportsConfig& c) {
  std::vector<std::string> e;
  if (c.max_height_m <= c.min_height_m) e.push_back("segment.supports: max_height_m must be > min_height_m");
  return e;
}

std::vector<std::string> Validate(const ExtractionConfig& c) {
  std::vector<std::string> e;
  Append(&e, Validate(c.preprocess));
  Append(&e, Validate(c.organized));
  Append(&e, Validate(c.lccp));
  Append(&e, Validate(c.region_growing));
  Append(&e, Validate(c.euclidean));
  Append(&e, Validate(c.supports));
  Append(&e, Validate(c.fit));
  bool known = false;
  for (const auto& s : kSegmenters) known |= s == c.segmenter;
  if (!known) e.push_back("perception.segmenter: unknown segmenter '" + c.segmenter + "'");
  if (!c.preprocess.normals.enabled) e.push_back("fit.ransac: needs preprocess.normals.enabled = true");
  if (c.residual.rounds < 1) e.push_back("fit.residual.rounds: " + std::to_string(c.residual.rounds) + " is below 1");
  if (c.segmenter == "segment.organized" && c.preprocess.voxel_grid.enabled)
    e.push_back("segment.organized: needs an organized cloud; disable preprocess.voxel_grid");
  if (c.segmenter == "segment.organized" && c.preprocess.normals.method == "kdtree")
    e.push_back("segment.organized: is kd-tree free; preprocess.normals.method must not be kdtree");
  return e;
}

void Read(ConfigReader& reader, ExtractionConfig* config) {
  ConfigReader section = reader.Child("perception");
  for (const auto& stage : Stages()) {
    const std::string key = stage.key;
    if (key == "perception") {
      ReaderFields f(section);
      stage.visit(f, *config);
      continue;
    }
    const auto dot = key.find('.');
    ConfigReader group = section.Child(key.substr(0, dot));
    ReaderFields f(group.Child(key.substr(dot + 1)));
    stage.visit(f, *config);
  }
  const auto errors = Validate(*config);
  if (!errors.empty()) {
    std::string msg;
    for (const auto& e : errors) msg += (msg.empty() ? "" : "\n") + e + " (" + reader.Origin() + ")";
    throw ConfigError(msg);
  }
}

std::vector<StageInfo> AllStages() {
  std::vector<StageInfo> out;
  for (const auto& stage : Stages()) {
    ExtractionConfig defaults;
    InfoFields f;
    stage.visit(f, defaults);
    out.push_back({stage.key, stage.doc, std::move(f.params)});
  }
  return out;
}

std::string FormatStages() {
  std::ostringstream os;
  for (const auto& s : AllStages()) {
    os << s.key << " — " << s.doc << "\n";
    for (const auto& p : s.params) {
      os << "  " << p.name << " (" << p.type << (p.unit.empty() ? "" : ", " + p.unit) << ") = " << p.default_value;
      if (!p.min.empty() || !p.max.empty()) os << "  [" << p.min << ", " << p.max << "]";
      os << "  " << p.doc << "\n";
    }
  }
  return os.str();
}

}  // namespace primscene::perception
