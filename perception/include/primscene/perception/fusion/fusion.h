// Spatio-temporal fusion of geometric primitives: the first paper's Algorithm 1 (section III-C).
//
// Inlier ratio, eq. (5): Inlier(a, b) = |P_a ∩ OBB_eps(b)| / |P_a| — the fraction of a's inlier
// points that lie in b's oriented bounding box extended by eps ("the degree of coverage": a is
// covered by b). 0 when a has no inliers.
//
// Algorithm 1, as implemented by Fuse() (psi = stored, phi = new; r_new = Inlier(phi, psi),
// r_old = Inlier(psi, phi)):
//   1  Psi <- ReadPrimitivesFromMemory()
//   2  Psi <- FrustumCulling(Psi)                 PrimitiveMemory::InView, margin eps_m
//   3  foreach psi in Psi (ascending id), foreach phi in Psi^{t+1} still present (input order):
//   5    OBB(phi) ∩ OBB(psi) = ∅ (both extended by eps_m)            -> continue
//   7    not compareModelParameters(phi, psi)                          -> continue
//        (extension, tolerances.plane_angle_sigmas; 0 = off) two planes' normals may also differ
//        within their fits' uncertainty (PlaneNormalSigma), see ModelTolerances
//   9    "phi ⊂ Psi": phi is already in memory, read as r_new >= contained_ratio (default 1: every
//        inlier of phi inside OBB_eps(psi))   -> phi is removed from Psi^{t+1}; psi is re-observed
//  11    r_new > lambda_o and r_old < lambda_p: phi is a small part of psi -> "remove phi" (same)
//  13    r_old > lambda_o and r_new < lambda_p: psi is a small part of phi -> "remove psi" from
//        memory; phi stays in Psi^{t+1} and inherits psi's history (earliest first_seen_s, summed
//        observation_count); the inner loop ends (psi is gone)
//      (extension, merge_covering) otherwise, if max(r_new, r_old) > merge_min_coverage: the two
//        cover each other — the paper leaves this open (neither line 11 nor 13 applies because
//        the covering one is itself >= lambda_p covered). They are merged into psi: the union of
//        their inliers, voxel-downsampled to merge_voxel_m (centroid per voxel, so memory stays
//        bounded by surface area), refitted (RefitModel), FinalizeGeometry; phi is removed from
//        Psi^{t+1}. With merge_covering = false (the literal algorithm) both are kept.
//      otherwise (partial overlap, both ratios moderate): both kept, nothing happens.
//      (extension, respect_frame_splits) before lines 9-13 and the merge: when phi would be absorbed
//        into psi (line 9, line 11 or the merge) while psi also covers a sibling of phi — another
//        primitive of phi's frame that fit.coplanar kept apart from it (Primitive::kept_apart_from:
//        a colour edge, a third coplanar plane or a recess between them in the image), with the
//        same model, their eps-boxes touching, neither mostly inside the other's (both Inlier
//        ratios <= lambda_o), lying in psi (Inlier(sibling, psi) > lambda_o) — psi spans what this
//        frame segmented apart on its evidence: a plane over several coplanar fronts from a
//        distant view, where a nearer view separates the fronts along their gaps. Then phi is not
//        absorbed into psi (FusionCase::kFrameSplit) and goes on to the next stored primitive (its
//        own front, once stored) or into memory. psi itself is kept. Without it, such a plane
//        swallows every later observation of the fronts it spans (line 11), so the fronts never
//        get planes of their own again. Without the evidence (fit.coplanar off, no colour edges,
//        an unorganized cloud) nothing changes.
//  16  foreach phi left in Psi^{t+1}: addToMemory(phi) under a fresh id.
//      (extension, consolidate; off by default; needs merge_covering) Algorithm 1 only compares new primitives with
//        stored ones, so two stored pieces of one wall stay apart for good once a view that bridges
//        them has merged into one of them (or was added beside both, its overlaps moderate). So the
//        primitives that grew by a merge or were just added meet the stored primitives near them:
//        eps-extended OBBs intersect, compareModelParameters, and the two share surface: more than
//        consolidate_min_overlap of either one's inliers lie within consolidate_radius_m of the
//        other's (SurfaceOverlap). Points, not boxes: coplanar neighbours (two drawer fronts 3 mm
//        apart, whose eps-boxes cover each other) share only their border row. The younger (higher
//        id) is merged into the older (MergeInto), which keeps its id, and removed; the grown one is
//        tested again until nothing merges. With consolidate = false, none of this.
//        Kitchen run (default backend): the walls and the floor end far less fragmented (IoU: east
//        wall 0.73 -> 0.99, south 0.70 -> 0.90, north 0.74 -> 0.84, floor 0.55 -> 0.63), but the
//        drawer and door fronts' own planes are folded into the planes that span several fronts
//        (drawer_n1_3 1.0 -> 0.38), so the OverlappingIndex falls from 0.807 to 0.796 (consolidate_min
//        _overlap 0.25; 0.800 at 0.4) with 715 instead of 767 fused primitives. Hence off.
// Per-frame counts (the paper's Fig. 7): added (line 16), removed (line 13, or merged into an older
// one by consolidation), modified (stored primitives that absorbed a new one: re-observed by lines
// 9/11, or merged, or grown by consolidation; each counted once per frame; a primitive removed
// later in the same frame counts as removed only; one added and removed in the same frame counts
// as neither).
#pragma once

#include <string>
#include <vector>

#include "primscene/perception/core/primitive.h"
#include "primscene/perception/fusion/primitive_memory.h"
#include "primscene/perception/graph/frustum.h"

namespace primscene {
class ConfigReader;
}

namespace primscene::perception {

// compareModelParameters: "we further check the model parameters (e.g. plane normals, position)
// to test if both primitives belong to the same real world segment". Different types never match.
// Axis and normal angles are unsigned (a plane seen from its back has the opposite normal), except
// the cone axis (apex -> opening), which is signed.
struct ModelTolerances {
  double plane_angle_rad = 0.1745;   // angle between normals [rad], [0, pi/2] (10 deg). Kitchen run,
                                     // minimum part size 20: 0.1745 -> 0.808 OverlappingIndex / 767
                                     // fused primitives, 0.26 -> 0.792 / 686, 0.35 -> 0.792 / 622
  // The plane offset and the normals' uncertainty (2026-12-16). plane_offset_m: a cutting board's
  // top stands 20 mm above the counter, a plate's 15 mm above the table, the cooktop's glass 6 mm
  // above the counter; at 0.02 each was fused into its support's plane (and at 0.05 a handle's
  // face, 25 mm proud, into its front's). 0.005 keeps them apart, while drawer fronts 3 mm apart
  // still meet, and stays above the offset error of a fused plane (its centroid is known to a
  // millimetre, its tilt to a tenth of a degree). A strict offset alone keeps more duplicates of
  // narrow faces, whose normals are poorly known, so plane_angle_sigmas (an extension, not in the
  // paper) lets two planes' normals also differ by that many combined standard deviations
  // (PlaneNormalSigma: sqrt(sa^2 + sb^2)), at most plane_angle_max_rad: a strip of a chair leg's
  // or a handle's face, 3 cm wide at 2-3 m (depth noise 6-10 mm), is fitted several degrees off
  // in each view and failed a fixed 10 degrees. The offset test stays strict (scaled by the planes'
  // uncertainty it fused objects into their supports: 0.795 at 0.01). 0 = plane_angle_rad alone.
  // Kitchen run, InlierIndex / OverlappingIndex / fused primitives, offset 0.02 with a fixed
  // angle (before) -> 0.01 fixed -> 0.005 with sigmas 3 (now):
  //   organized       0.983 / 0.807 / 767  -> 0.980 / 0.821 / 841  -> 0.980 / 0.828 / 816
  //   labels          0.985 / 0.851 / 735  -> 0.984 / 0.862 / 794  -> 0.984 / 0.875 / 757
  //   lccp            0.976 / 0.751 / 1716 -> 0.975 / 0.764 / 1912 -> 0.976 / 0.768 / 1907
  //   region growing  0.980 / 0.793 / 1258 -> 0.980 / 0.805 / 1393 -> 0.980 / 0.810 / 1378
  //   euclidean       0.984 / 0.703 / 949  -> 0.983 / 0.720 / 1007 -> 0.983 / 0.725 / 941
  //   supports        0.968 / 0.629 / 511  -> 0.968 / 0.652 / 551  -> 0.966 / 0.660 / 538
  // Organized at 0.005: fixed angle 0.830 / 941, sigmas 2 0.829 / 843; at 0.01, sigmas 2 / 3 / 4:
  // 0.819 / 734, 0.817 / 702, 0.815 / 688. Walls and floor unchanged (east wall 0.73, floor 0.55).
  // The strict offset assumes poses good to millimetres (the simulator's, a motion-capture ground
  // truth). With the simulator's pose drift on (sensor.noise.pose_noise_enabled: a random walk of
  // 5 mm and 0.2 degrees per view) the run falls to 0.343 / 1103 at 0.02 with the fixed angle and
  // 0.367 / 1559 with these defaults (west wall 0.42 -> 0.38): on data whose registration errs by
  // centimetres, raise plane_offset_m to about that error.
  // Older sweeps of the offset: colour edges on, PCL's plane refinement: 0.05 -> 0.643, 0.03 ->
  // 0.666, 0.02 -> 0.678, 0.01 -> 0.691 with 399 / 418 / 442 / 474 fused primitives.
  double plane_offset_m = 0.005;     // max distance of each one's inlier centroid to the other's plane [m], >= 0
  double plane_angle_sigmas = 3.0;   // >= 0
  double plane_angle_max_rad = 0.5;  // [rad], [0, pi/2] (28.6 deg); never below plane_angle_rad
  // plane_offset_sigmas (an extension; 0 = plane_offset_m alone): two planes whose normals are
  // both uncertain may also lie off each other's plane by that many standard deviations of the
  // better known normal (PlaneNormalSigma, at most plane_angle_max_rad) times the distance between
  // their centroids: two patches of a handle's face, each known to a few degrees, 30 cm apart,
  // err by centimetres at each other's centroid; a patch beside a well known wall gains nothing.
  // Kitchen run, 2026-12-17 (fit.residual.min_points 8), 0 / 1 / 3: OverlappingIndex 0.865 / 0.857
  // / 0.851, fused primitives 1234 / 1112 / 1014 (the small segments lose single-view primitives
  // that matched them best); widened by each plane's own uncertainty instead of the smaller one
  // (a patch may then fuse into the wall beside it): 0.848 / 994 at 1, 0.837 / 867 at 3. Hence 0.
  double plane_offset_sigmas = 0.0;  // >= 0
  double axis_angle_rad = 0.1745;    // cylinder / cone axis angle [rad], [0, pi/2] (10 deg)
  double axis_distance_m = 0.05;     // max distance of each one's centroid to the other's axis line [m], >= 0
  double radius_m = 0.03;            // cylinder / sphere radius difference [m], >= 0
  double sphere_centre_m = 0.05;     // sphere centre distance [m], >= 0
  double cone_half_angle_rad = 0.0873;  // cone half-angle difference [rad], >= 0 (5 deg)
  double cone_apex_m = 0.05;         // cone apex distance [m], >= 0
};

// fusion: Algorithm 1 and its configuration (keys under `fusion.`; tolerances under `fusion.tolerances.`).
struct FusionConfig {
  double lambda_o = 0.7;            // coverage above which the covered primitive goes, (0, 1] (paper: 0.7)
  double lambda_p = 0.3;            // the covering one's own coverage must stay below this, [0, lambda_o) (paper: 0.3)
  double eps_m = 0.05;              // OBB extension for the intersection test, eq. (5) and culling [m], >= 0 (paper: 5 cm)
  double contained_ratio = 1.0;     // line 9 ("phi ⊂ Psi"): r_new >= this, (0, 1]
  bool merge_covering = true;       // merge mutually covering primitives (false = the paper's literal algorithm)
  double merge_min_coverage = 0.7;  // merge when max(r_new, r_old) > this, [lambda_p, 1)
  double merge_voxel_m = 0.02;      // voxel edge for the merged inliers [m], > 0
  bool consolidate = false;         // primitives grown by a merge or just added meet the stored ones
                                    // near them (see above; false = new ones only meet stored ones)
  double consolidate_radius_m = 0.02;  // SurfaceOverlap's neighbour radius [m], > 0 (the stored
                                       // inliers' voxel edge: one cell of a shared surface)
  double consolidate_min_overlap = 0.25;  // share of either one's inliers near the other, [0, 1); coplanar
                                          // neighbours share their border row (0.01-0.07 of a front in
                                          // the kitchen), pieces of one wall or floor 0.14-0.6
  bool within_frame = true;         // fuse a frame's primitives one at a time, so they also meet each
                                    // other (false = the paper's batch: new ones only meet the memory)
  bool respect_frame_splits = true;  // see above (false = Algorithm 1's cases alone). Kitchen run,
                                     // 2026-12-17, OverlappingIndex / fused primitives, off -> on:
                                     // organized 0.831 / 822 -> 0.832 / 848, labels 0.877 / 754
                                     // -> 0.881 / 771, lccp 0.766 / 2018 -> 0.766 / 2022; without
                                     // the evidence test (geometry alone) organized 0.834 / 874 but
                                     // lccp 0.762 / 2054
  double stored_voxel_m = 0.02;     // inliers of new primitives are thinned to this voxel edge before
                                    // they enter the memory [m], >= 0 (0 keeps every inlier)
  double grid_cell_m = 1.0;         // PrimitiveMemory grid cell edge [m], > 0 (used when the memory is made)
  ModelTolerances tolerances;
};
// Reads the keys above from `reader` (the fusion section: reader = root.Child("fusion"));
// range errors throw ConfigError naming the key and the file.
void Read(ConfigReader& reader, FusionConfig* config);
std::vector<std::string> Validate(const FusionConfig& config);  // one message per problem

// Eq. (5) on eps-extended boxes: fraction of a's inliers inside b's OBB grown by eps_m.
double InlierRatio(const Primitive& a, const Primitive& b, double eps_m);
// The share of a's inliers with one of b's within radius_m (0 when either has none).
double SurfaceOverlap(const Primitive& a, const Primitive& b, double radius_m);
// The standard deviation [rad] of a plane primitive's normal, from the spread of its inliers (its
// OBB's variance_m2): the normal of a least-squares plane through N points with variance s0 across
// the plane and s1 along its narrower in-plane axis tilts towards that axis by about
// sqrt(s0 s1 / N) / (s1 - s0) (first order; sqrt(s0 / (N s1)) for a wide face); infinite when s1
// <= s0 (a strip no wider than the noise: any normal about its long axis fits). N is the number
// of inliers the primitive holds (the memory's are thinned to fusion.stored_voxel_m, so a stored
// one's figure is the larger). 0 when unknown: not a plane, fewer than 3 inliers, or no spread
// recorded (a box read from JSON).
double PlaneNormalSigma(const Primitive& p);
// The rule behind fusion.tolerances.plane_angle_sigmas and fit.coplanar.angle_sigmas: two planes
// whose normals lie angle_rad apart still agree when that is within `sigmas` combined standard
// deviations of their fits (sqrt(sa^2 + sb^2), PlaneNormalSigma) and at most max_rad. False when
// sigmas <= 0. Each caller tests its fixed tolerance first and asks this only beyond it.
bool WithinNormalUncertainty(const Primitive& a, const Primitive& b, double angle_rad, double sigmas, double max_rad);
// compareModelParameters(a, b) with the tolerances above.
bool CompareModelParameters(const Primitive& a, const Primitive& b, const ModelTolerances& tolerances);

// Least-squares refit of `p`'s coefficients to its inliers, starting from its current model:
// plane: PCA normal (sign kept), offset through the mean; sphere: algebraic fit then 3
// Gauss-Newton steps on the geometric distance; cylinder: axis kept, circle fitted in the plane
// normal to it (algebraic, then Gauss-Newton), axis point moved to the middle of the inliers'
// extent; cone: apex and axis kept, half-angle = mean angle of the inliers. A refit that is
// degenerate (too few points, not finite) or has a larger RMS than the old model keeps the old one.
// Then FinalizeGeometry. Returns true when the coefficients changed.
bool RefitModel(Primitive* p);
// Voxel-grid centroids (edge voxel_m, world-aligned), ordered by voxel index: deterministic.
Eigen::Matrix3Xf VoxelDownsample(const Eigen::Matrix3Xf& points, double voxel_m);
// The merge rule: `into` receives the union of both inlier sets (voxel-downsampled), the model of
// the one with more inliers as a start, RefitModel, and the combined history.
void MergeInto(Primitive* into, const Primitive& other, double voxel_m);

enum class FusionCase {
  kContained,    // line 9
  kNewCovered,   // line 11: remove phi
  kOldCovered,   // line 13: remove psi
  kMerged,       // extension
  kKeptBoth,     // passed the OBB and model tests but no rule applied
  kConsolidated, // extension: stored absorbed_id was merged into stored memory_id
  kFrameSplit,   // extension: phi would be absorbed, but psi spans a split of phi's frame
};
const char* ToString(FusionCase c);

// One pair that passed the OBB and model tests.
struct FusionEvent {
  int memory_id = -1;   // psi
  int new_index = -1;   // phi: index into the new primitives (kConsolidated: the one whose merge started it)
  int absorbed_id = -1; // kConsolidated: the stored primitive merged into memory_id and removed
  double r_new = 0;     // Inlier(phi, psi); kConsolidated: SurfaceOverlap(absorbed, kept)
  double r_old = 0;     // Inlier(psi, phi); kConsolidated: SurfaceOverlap(kept, absorbed)
  FusionCase action = FusionCase::kKeptBoth;
};

struct FusionStats {
  int stored_before = 0;
  int in_view = 0;        // after frustum culling
  int obb_pairs = 0;      // pairs whose eps-extended OBBs intersect
  int model_matches = 0;  // of those, passing compareModelParameters
  int added = 0;
  int removed = 0;
  int modified = 0;
  int merged = 0;         // of the modified, how many changed geometry by merging
  int consolidated = 0;   // stored primitives merged into an older stored one (counted in removed)
  int stored_after = 0;
};

struct FusionResult {
  FusionStats stats;
  std::vector<FusionEvent> events;      // in processing order
  std::vector<int> memory_id_of_new;    // per new primitive: the stored id that now holds it
  std::vector<int> added_ids;           // ascending
  std::vector<int> removed_ids;         // in removal order
  std::vector<int> modified_ids;        // ascending
};

// One frame of Algorithm 1. new_primitives must have their OBBs filled (FinalizeGeometry);
// their first_seen_s / last_seen_s / observation_count are taken as given (extraction sets
// first = last = stamp, count = 1). Deterministic: same memory + same input = same result.
FusionResult Fuse(PrimitiveMemory* memory, const std::vector<Primitive>& new_primitives, const CameraView& view,
                  const FusionConfig& config);

}  // namespace primscene::perception
