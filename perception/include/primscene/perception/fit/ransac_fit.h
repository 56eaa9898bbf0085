// fit.ransac: iterative RANSAC with normals per segment (PCL's minimal-sample solvers for plane,
// cylinder, sphere and cone inside our own seeded sampling loop, hypotheses scored on a seeded
// subset by MSAC on the final inlier rule, or by PCL's normal-weighted inlier count), purely
// geometric least-squares refit (normals are biased on small curved parts) with re-selected
// inliers, model selection among the finished fits by MSAC value (support alone by default, the
// second paper's rule; complexity_margin), rejection of degenerate, implausible or small fits.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "primscene/perception/core/primitive.h"
#include "primscene/perception/preprocess/preprocess.h"
#include "primscene/perception/segment/segmentation.h"

namespace primscene::perception {

struct FitConfig {
  bool fit_planes = true;
  bool fit_cylinders = true;
  bool fit_spheres = true;
  bool fit_cones = true;
  double distance_threshold_m = 0.006;  // inlier band [m], > 0: hypotheses are scored on it (msac:
                                        // the final inlier rule; normal_weighted: PCL's normal-
                                        // weighted distance), final inliers geometrically
                                        // (3 sigma of the Xtion's axial noise at 1 m, Nguyen 2012)
  double distance_threshold_per_m2 = 0.001;  // final inliers: the band grows by this times the squared
                                        // range to the sensor [1/m], >= 0 (depth noise grows with z^2):
                                        // 1 cm at 2 m, about 3 sigma of the kitchen's depth noise
                                        // after preprocess.subsample.block_mean (which halves it).
                                        // Bench, block mean on (2026-12-23), 0.003 -> 0.0015 ->
                                        // 0.001 -> 0.0005: kitchen organized 967 -> 989 -> 997 -> 995
                                        // / 1345, labels 1051 -> 1081 -> 1081 -> 1059; tabletop
                                        // 222 -> 222 -> 224 -> 224 / 230; fit +2 % at 0.001
  std::string scoring = "msac";         // how hypotheses are ranked: msac = the final inlier rule
                                        // (band at the point's range, normal within
                                        // max_normal_angle_deg) with the truncated quadratic weight
                                        // 1 - (d / band)^2; normal_weighted = PCL's normal-weighted
                                        // distance within distance_threshold_m, a count
  double finish_share = 0.7;            // msac: every hypothesis scoring at least this share of the
                                        // best one's score is finished (refit) and the finished fits
                                        // compete; the rest are dropped, [0, 1] (0.6-0.7 gave the same
                                        // matched rate on the 58 kitchen frames as finishing all)
  double normal_distance_weight = 0.1;  // normal_weighted: weight of the normal angle [rad], [0, 1]
  double max_normal_angle_deg = 45.0;   // final inliers: point normal vs surface normal [deg]
  // With the cloud's fine normals (preprocess.normals.fine_smoothing_size_px), a plane's final
  // inlier test reads both: a point whose fine normal is more than this off the plane's is out
  // (a neighbouring face's point, whose smoothed normal leans towards the plane), and one whose
  // smoothed normal fails max_normal_angle_deg is in when its fine normal passes it (a narrow
  // face's own point, whose smoothed normal leans away). [deg], [0, 90]; 0: no veto. Kitchen
  // organized matched with fine normals of 3 px: veto 0 (the second rule alone) 1007, 45: 1041,
  // 50: 1046, 55: 1038, 60: 1042, 70: 1022; the veto alone (60): 1025.
  double fine_normal_veto_deg = 50.0;
  int max_iterations = 100;             // RANSAC hypotheses per model type and round, >= 1
  double probability = 0.99;            // adaptive stop: P(at least one all-inlier sample), (0, 1)
  int max_sample_points = 300;          // hypotheses are scored on a seeded subset of this size, >= 10
  int min_inliers = 20;                 // smaller fits are rejected, >= 3 (was 50; see
                                        // ResidualConfig::min_points for the kitchen figures)
  double min_inlier_ratio = 0.1;        // ... as are fits covering less of the remaining points, [0, 1]
  double min_radius_m = 0.01;           // cylinder / sphere radius limits [m]
  double max_radius_m = 0.5;
  double min_cone_half_angle_deg = 5.0;   // cone half-angle limits [deg]
  double max_cone_half_angle_deg = 60.0;
  // Model selection: per extra degree of freedom (sphere 1, cylinder 2, cone 3 above a plane), a
  // finished fit must beat a simpler one by this fraction of its MSAC value, >= 0. 0 = support
  // alone, the second paper's rule ("the best fitting shape based on the relative number of points
  // belonging to those primitives"); a more complex fit must still fit its inliers at least as
  // closely as every simpler one (see PrimitiveFitter::Fit). Was 0.05 until 2026-12-25, which
  // kept a cone's visible side a cylinder tilted by its half-angle: 0.05 -> 0, paired over seeds
  // (scripts/bench_seeds.sh, kitchen 3 seeds, tabletops 5), tabletop_close.yaml +3.2 to +5.8 on
  // every backend, ahead on every seed (organized 165.4 -> 169.6 of 176, 94.0 -> 96.4 %),
  // tabletop.yaml organized +1.0, region growing +6.2, the kitchen within its noise (organized
  // +0.7, LCCP +1.0, supports -2.3, perfect segments -0.7); see MEASUREMENTS.
  double complexity_margin = 0.0;
  // msac: the hypotheses are ranked for finishing (with finish_share) by score discounted by this
  // per extra degree of freedom, >= 0: which are worth the refit, a budget, not the selection. At
  // complexity_margin's old 0.05, so that the curved hypotheses finished stay those finished
  // before (0 here too costs the organized path 1.6 % more instructions for the same selection).
  // With scoring normal_weighted the first in that order to survive its finish is kept, so that
  // order is the selection and takes complexity_margin.
  double finish_complexity_margin = 0.05;
  int max_primitives_per_segment = 4;   // >= 1
  bool refit = true;                    // least-squares refit on the inliers: planes by PCA, curved
                                        // models by Levenberg-Marquardt on geometric point-to-surface
                                        // distances (no normals), each followed by re-selecting inliers
  bool robust_refit = false;            // the refit weights each inlier by Tukey's biweight about the
                                        // model it starts from, (1 - (d / band)^2)^2. Off by default:
                                        // on the 58 kitchen frames it raised the matched-surface rate
                                        // from 66.7 to 67.7 % but lowered the kitchen run's final
                                        // OverlappingIndex from 0.648 to 0.637
  double plane_trim_sigmas = 3.0;       // a plane's least-squares refit reads only the inliers within
                                        // this many robust standard deviations (1.4826 x median
                                        // absolute distance) of the plane it starts from, >= 0 (0 =
                                        // every inlier): the inlier band (about 1 cm at 1 m) also
                                        // takes a strip of each face the plane meets at a crease,
                                        // which tilts a face a few cm wide by 2-3 degrees. 2026-12-17,
                                        // bench perception organized, kitchen / tabletop (noise on),
                                        // 0 -> 2 / 2.5 / 3: 65.9 -> 67.0 / 67.0 / 66.8 %, 91.7 -> 95.7 /
                                        // 96.1 / 96.1 % (labels as segments 96.1 -> 98.7 %), fit
                                        // about +2 ms per kitchen frame; kitchen run 0.980 / 0.835 /
                                        // 827 -> (2.5) 0.979 / 0.829 / 837, (3) 0.981 / 0.830 / 849
  int max_refit_points = 400;           // the curved refit uses every k-th point, k = the count over
                                        // this rounded down (so under twice this many), >= 10
  double curved_normal_tol_deg = 20.0;  // a curved fit needs min_curved_normal_agreement of its inliers
  double min_curved_normal_agreement = 0.6;  // that have normals within curved_normal_tol_deg [deg] of its
                                        // surface normal, [0, 1] (rejects cylinders round box edges)
  int border_px = 3;                    // organized clouds: points without normals (depth-edge bands)
                                        // within this many pixels of a segment may become its final
                                        // inliers, >= 0 (0 = off)
  double border_max_step_per_m2 = 0.02;  // ... each at most this times the squared range [1/m]
                                        // behind the pixel it was reached from, >= 0 (0 = any): the
                                        // far side of a depth jump is background. 2026-12-17, bench
                                        // perception organized, kitchen / tabletop (noise on), 0 ->
                                        // 0.005 / 0.01 / 0.02 / 0.03 / 0.05: 64.2 / 63.6 / 64.7 / 64.8 /
                                        // 64.7 / 64.5 % and 89.1 / 86.1 / 88.7 / 90.4 / 90.9 / 90.0 %
                                        // (labels as segments 91.3 -> 93.5 % at 0.02); kitchen run
                                        // 0.979 / 0.833 / 846 -> 0.980 / 0.834 / 827
  double border_finish_ratio = 0.5;     // organized clouds: on a part with at least this many
                                        // border points (above) per point of its own, the leading
                                        // hypothesis of every model type is finished (refit over the
                                        // part and its border, then ranked), not only those within
                                        // finish_share of the best score, >= 0 (0 = off). The scores
                                        // read the points with normals, the flat-looking middle of a
                                        // small cylinder whose edge bands hold its curvature: a
                                        // bottle's plane led its cylinder there 0.85 to 0.55 and the
                                        // cylinder was never refitted. 2026-12-23, bench perception
                                        // (noise on), kitchen matched, 0 -> 0.5: organized 997 ->
                                        // 1000 / 1345 (two oil bottles and an orange; 1 -> 999, 2 ->
                                        // 997), LCCP 985 -> 985, Euclidean 879 -> 876, supports 940
                                        // -> 942, labels 1081 -> 1081; tabletop organized 224 -> 224
                                        // / 230, LCCP 216 -> 217; organized total B / A
                                        // 1.014-1.034 side by side (fit 8.6 -> 8.8-9.0 ms)
  int refit_iterations = 15;            // Levenberg-Marquardt iterations per refit, >= 1
  bool refit_first_with_normals = true;  // a curved model's first refit reads only its inliers with
                                        // normals when they are at least half of them, not the
                                        // border points as well (PrimitiveFitter: FirstRefitPoints).
                                        // 2026-12-23, bench perception (noise on), kitchen / tabletop
                                        // matched, false -> true: organized 906 -> 915 / 221 -> 223,
                                        // labels as segments 938 -> 941 / 226 -> 226; kitchen run
                                        // 0.981 / 0.865 / 1236 -> 0.981 / 0.865 / 1242
  // Where the cone and cylinder hypotheses come from: sampled = PCL's models, a minimal sample of
  // points with their normals per hypothesis (three for a cone, two for a cylinder); normals = one
  // hypothesis from all of the part's points and normals (PrimitiveFitter: ConeStart,
  // CylinderFromNormals; msac scoring only), scored on the same subset and finished like the
  // sampled ones; both = the two. A minimal sample rests on a few smoothed normals, which bend on
  // small parts: PCL's three-point cones turned most small cones into cylinders. Measured
  // (2026-12-17, `primscene bench perception`, organized backend, kitchen 58 frames / tabletop 10
  // frames, noise on; fit ms per kitchen frame), with the leading plane always finished (see
  // PrimitiveFitter::Fit), before border_max_step_per_m2: cone and cylinder sampled: 63.6 % / 86.5
  // %, 17.5 ms; cone normals, cylinder both: 64.2 % / 89.1 %, 15.4 ms. With border_max_step_per_m2
  // and the cone from the normals always finished (the defaults): 65.9 % / 91.7 %, 18.1 ms (labels
  // as segments: 96.1 % on the tabletop; noise off 97.0 %, labels 98.7 %). Before the leading plane
  // rule: sampled 63.6 % / 83.5 %, 18.9 ms; cone normals 63.6 % / 86.5 %, 13.7 ms; cylinder
  // normals alone 60.4 % / 80.9 %.
  std::string cone_start = "normals";      // sampled | normals | both
  std::string cylinder_start = "both";     // sampled | normals | both
  // Cheap paths and guards against fitting curved models to fragments:
  bool hinted_plane_ransac = false;     // a segmenter's plane starts from a plane RANSAC over its
                                        // region when that has more support than the region's
                                        // least-squares plane (a parallel surface a few cm off
                                        // tilts the latter). Off since the block mean (2026-12-23):
                                        // the same 997 / 1345 kitchen and 224 / 230 tabletop
                                        // surfaces matched (supports 939 -> 940), the regression
                                        // run's metrics the same, organized total B / A 0.980-0.986
                                        // side by side (fit 8.7 -> 8.5 ms)
  bool hinted_planes_final = true;      // a plane the segmenter found is refined by least squares and
                                        // ends the segment (no RANSAC over curved models on it)
  double hinted_plane_max_normal_deg = 14;  // a segmenter plane whose points' normals lie further
                                        // than this from its plane (the RMS of the angles' sines) is
                                        // fitted like any other part, curved models too [deg], [0,
                                        // 90], 0 = off. segment.organized's refinement grows a plane
                                        // region by distance alone, over the whole visible arc of a
                                        // wide cylinder: the kitchen's bin (r = 0.16 m) came as planes.
                                        // 2026-12-24, bench perception (noise on), kitchen organized
                                        // matched at 0 / 8 / 10 / 12 / 14 / 16 / 18 / 20 / 25 deg:
                                        // 1055 / 1061 / 1061 / 1061 / 1062 / 1062 / 1058 / 1058 /
                                        // 1055 (at 16: the bin in three views and four planes gain, a
                                        // drawer handle's face loses; supports 1012 -> 1015, the other
                                        // backends and the tabletop the same). Cost: about 1.5 plane
                                        // regions per frame go to the general fit, Extract 216.1M ->
                                        // 225.5M instructions per frame (fit 83.9M -> 93.4M,
                                        // scripts/profile_extract.sh 20). Diverting only regions whose
                                        // normals lie on a great circle (a cylinder's: smallest
                                        // eigenvalue of their scatter below 0.1-0.5 of the middle one)
                                        // kept 1057-1060 of the 1062.
  double plane_accept_support = 0.9;    // a plane hypothesis whose ranking score on the scoring subset
                                        // reaches this is taken without trying curved models, (0, 1].
                                        // The score is `scoring`'s: with msac the mean weight
                                        // 1 - (d / band)^2, which is below the inlier fraction (in
                                        // the kitchen bench, 223 of the 1568 fit rounds that went on
                                        // to the curved models had a plane with an inlier fraction of
                                        // 0.9 or more); with normal_weighted the inlier fraction.
                                        // The gate on the inlier fraction instead (2026-12-24,
                                        // organized, kitchen / tabletop matched): 0.95: 1062 / 223,
                                        // 0.9: 1062 / 222, 0.85: 1061 / 221, against 1062 / 223;
                                        // fit 10.7 -> 10.4 / 10.1 ms at 0.9 / 0.85.
  int min_curved_points = 40;           // curved models are tried only on parts with this many points
                                        // that have normals, >= 3 (a bottle at 2 m has fewer: the
                                        // normal-less edge band holds most of it)
  double min_leftover_ratio = 0.1;      // after a first primitive, the rest must keep this fraction of
                                        // the segment (and min_inliers points) to be fitted again, [0, 1]
  double min_plane_aspect = 0.0;        // planes: in-plane spread (2nd principal axis) >= this times the
                                        // spread across the plane, >= 0. 0 = off, the default: in the
                                        // kitchen run, 2 cut the primitives added after coverage from
                                        // 115 to 80 but lowered OverlappingIndex from 0.623 to 0.589
  bool skip_wider_than_part = true;     // a sphere or cylinder hypothesis whose radius exceeds the
                                        // diagonal of its part's box (with the border points) is
                                        // not finished: the shape test (min_arc_deg's radius-extent
                                        // rule) would reject it unless the refit shrank it that far.
                                        // 2026-12-23, bench perception (noise on), kitchen organized:
                                        // spheres finished per frame 15.6 -> 7.8 (13.1 -> 5.4
                                        // rejected for shape), cylinders 24.9 -> 22.6, the same 1000
                                        // / 1345 matched; LCCP spheres 28.8 -> 12.6, fit 13.6 -> 12.9
                                        // ms; supports 942 -> 941, tabletop LCCP 217 -> 216, the other
                                        // rows the same; organized total B / A 0.980-0.993 side by side
  double min_arc_deg = 90.0;            // cylinder / cone inliers must cover this arc around the axis
                                        // [deg], [0, 360]; and their radius must not exceed the
                                        // inliers' largest extent (thin strips of planes are rejected)
};
std::vector<std::string> Validate(const FitConfig& config);

// A fitted primitive and its inliers as indices into the preprocessed cloud.
struct FitResult {
  Primitive primitive;
  std::vector<int> indices;
};

// How the fit's hypotheses ended, per primitive type (index: the PrimitiveType's value): where the
// fit's time goes and what its gates reject, for tuning. A hypothesis is finished when its inliers
// are selected and refitted (Finish; a segmenter's plane counts as a plane hypothesis); the finish
// rejects it for support (fewer than min_inliers or min_inlier_ratio after the refit) or for its
// shape (an invalid model, a narrow plane, or a curved fit failing the arc, radius-extent or
// normal-agreement tests); a finished fit the ranking keeps becomes a primitive.
struct FitCounts {
  static constexpr int kTypes = static_cast<int>(PrimitiveType::kCone) + 1;  // kNone .. kCone
  std::array<long, kTypes> finished{}, rejected_support{}, rejected_shape{}, kept{};
  FitCounts& operator+=(const FitCounts& o);
};

// Fits primitives to segments of one preprocessed cloud (world frame, with normals). Builds the
// sample-consensus models once per cloud. Deterministic: a segment's sampling depends only on the
// seed and the segment's position, so segments could be fitted in parallel.
class PrimitiveFitter {
 public:
  PrimitiveFitter(const PreprocessedCloud& cloud, const Eigen::Vector3d& sensor_position_world,
                  const FitConfig& config);
  ~PrimitiveFitter();
  PrimitiveFitter(const PrimitiveFitter&) = delete;
  PrimitiveFitter& operator=(const PrimitiveFitter&) = delete;

  // Iterative fitting: accept the best primitive, remove its inliers, repeat on the rest while
  // enough points remain. `segment_id` seeds the sampling (with `seed`) and tags the primitives.
  // `curved` false: planes only, whatever the config enables, unless `curved_border_ratio` > 0
  // and the segment has at least that many border points (FitConfig::border_px) per point of its
  // own. `min_inliers` > 0 replaces the config's min_inliers for this call (fit.residual's parts
  // have a minimum of their own). `counts`, when given, adds this segment's hypotheses
  // (FitCounts); the results do not depend on it. `finalize` false leaves the primitives' box,
  // centroids and RMS to the caller (FinalizeGeometry), who may change their inliers first.
  std::vector<FitResult> Fit(const Segment& segment, int segment_id, uint64_t seed, bool curved = true,
                             int min_inliers = 0, FitCounts* counts = nullptr, double curved_border_ratio = 0,
                             bool finalize = true) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace primscene::perception
