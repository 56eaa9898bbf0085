// Fusion accuracy against a labelled ground-truth cloud: the first paper's section IV-A.
//
// Ground truth G = {G_1 .. G_m}: the points of a labelled cloud grouped by label, label 0 (no
// surface) ignored, so the segments are disjoint (eq. 6) and m = number of distinct labels > 0.
// Prediction Psi = {psi_1 .. psi_n}: primitives with their OBBs and inlier clouds P_psi.
//
// Inlier(X, psi) (eq. 5, first argument a point set): the fraction of X's points inside psi's OBB
// extended by eps. For each ground-truth segment, eq. (7) picks the primitive whose box holds most
// of it, psi(G_i) = argmax_j Inlier(G_i, psi_j), and eq. (8) averages that best coverage:
//     InlierIndex(G, Psi) = 1/m * sum_i Inlier(G_i, psi(G_i)).
// A segment split over several primitives lowers it; one primitive swallowing several segments
// does not (the paper: "this metric only captures over-segmentation").
//
// OverlappingIndex (eq. 9) is the mean over segments of the best intersection-over-union with a
// primitive's inlier cloud,   1/m * sum_i max_j |G_i ∩ P_j| / |G_i ∪ P_j|,
// where the intersection of two clouds is the eps-intersection of eqs. (10)-(11): the points of
// either cloud that have a point of the other within eps,
//     X ∩ Y = M(X, Y) ∪ M(Y, X),   M(X, Y) = {x in X | exists y in Y: ||x - y|| <= eps}.
// The two clouds are different samplings, so their points are kept apart (tagged by origin):
// |X ∩ Y| = |M(X, Y)| + |M(Y, X)| and |X ∪ Y| = |X| + |Y|. Then the ratio lies in [0, 1] and is
// 1 exactly when every point of both clouds has a partner within eps (for identical clouds too).
// Both indices are 0 for a segment no primitive touches; ties pick the lowest primitive index.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "primscene/perception/core/primitive.h"

namespace primscene::perception {

// A labelled cloud, Eigen only (see ground_truth.h for PCL's LabelledCloud).
struct GroundTruthCloud {
  Eigen::Matrix3Xf points;      // 3 x N [m], world frame; non-finite points are ignored
  std::vector<uint32_t> labels; // N surface labels, 0 = none
};

// eval: metric parameters.
struct MetricsConfig {
  double eps_m = 0.05;   // OBB extension (eq. 5) and neighbour radius (eq. 11) [m], >= 0 (paper: 5 cm)
  double grid_cell_m = 0;  // hash-grid cell [m], >= 0; 0 = max(eps_m, 0.01)
};
std::vector<std::string> Validate(const MetricsConfig& config);

struct SegmentScore {
  uint32_t label = 0;
  int points = 0;                 // |G_i|
  int inlier_primitive = -1;      // eq. (7): index into the primitives, -1 when none covers any point
  double inlier = 0;              // Inlier(G_i, psi(G_i))
  int overlap_primitive = -1;     // argmax of eq. (9), -1 when every IoU is 0
  double overlap = 0;             // that IoU
  int64_t overlap_intersection = 0;  // |G_i ∩ P_j| for that j
  int64_t overlap_union = 0;         // |G_i| + |P_j|
  int64_t overlap_covered = 0;       // |M(G_i, P_j)|; the intersection's rest is |M(P_j, G_i)|

  // Where that IoU falls short of 1: the share of G_i that P_j reaches within eps (coverage) and
  // the share of P_j that lies within eps of G_i (purity); both 0 without a primitive.
  double OverlapCoverage() const { return points > 0 ? static_cast<double>(overlap_covered) / points : 0; }
  double OverlapPurity() const {
    const int64_t primitive_points = overlap_union - points;
    return primitive_points > 0 ? static_cast<double>(overlap_intersection - overlap_covered) / primitive_points : 0;
  }
};

struct MetricsResult {
  double inlier_index = 0;       // eq. (8), 0 when m = 0
  double overlapping_index = 0;  // eq. (9), 0 when m = 0
  int segments = 0;              // m
  std::vector<SegmentScore> per_segment;  // ascending label
};

// Where the OverlappingIndex falls short of 1: each segment's loss (1 - its IoU) / m goes to one
// cause, so the four parts sum to 1 - OverlappingIndex. In this order: the segment is small (fewer
// than small_points ground-truth points: slivers a sensor barely sees); its best primitive covers
// less than min_share of it (split over several primitives, or missed); that primitive lies less
// than min_share on it (it spans neighbouring surfaces); the rest (both shares above min_share,
// the eps-band's slack).
struct OverlapShortfall {
  struct Part {
    int segments = 0;
    double loss = 0;  // share of the index
  };
  Part small, under_covered, over_merged, rest;
};
constexpr int kSmallSegmentPoints = 20;
constexpr double kMinOverlapShare = 0.6;
OverlapShortfall SplitOverlapShortfall(const MetricsResult& result, int small_points = kSmallSegmentPoints,
                                       double min_share = kMinOverlapShare);
// One line for a run's summary: "OverlappingIndex shortfall 0.193 by segment: ...", with the
// default thresholds.
std::string DescribeOverlapShortfall(const MetricsResult& result);

// Hash-grid implementation: cost ~ points x neighbours, not |G| x |P|.
MetricsResult ComputeMetrics(const GroundTruthCloud& gt, const std::vector<Primitive>& primitives,
                             const MetricsConfig& config);
// Quadratic reference implementation of the same definitions, for tests on small inputs.
MetricsResult ComputeMetricsBruteForce(const GroundTruthCloud& gt, const std::vector<Primitive>& primitives,
                                       const MetricsConfig& config);

// Memory states of a sequence of views, kept to be scored later (the ground truth of a trajectory
// is whole only after its last view). A primitive that is unchanged between views (same id, same
// content) is stored once, so the cost follows what changed, not views x memory size.
class ModelHistory {
 public:
  void Add(std::vector<Primitive> state);  // one view's memory, in memory order
  size_t size() const { return views_.size(); }
  size_t versions() const { return versions_.size(); }  // distinct primitive versions held
  const Primitive& version(size_t k) const { return versions_[k].primitive; }
  uint64_t version_hash(size_t k) const { return versions_[k].hash; }
  const std::vector<size_t>& view(size_t t) const { return views_.at(t); }  // indices of versions
  void Clear();

 private:
  struct Version {
    Primitive primitive;
    uint64_t hash = 0;
  };
  std::vector<Version> versions_;
  std::vector<std::vector<size_t>> views_;
  std::map<int, size_t> latest_;  // primitive id -> its latest version
};

// The same metrics over a sequence of memory states (one call per view), incremental: the ground
// truth is grouped and indexed once, and each primitive's contribution (its per-segment counts
// for eqs. 7 and 11) is cached by id and a content hash, so a view only pays for the primitives
// that were added or changed since the last call. Score() equals ComputeMetrics() exactly.
class MetricsTracker {
 public:
  // threads: how many threads ScoreAll() computes contributions on (the results do not depend on it).
  MetricsTracker(const GroundTruthCloud& gt, const MetricsConfig& config, int threads = 1);
  ~MetricsTracker();
  MetricsResult Score(const std::vector<Primitive>& primitives);
  int recomputed_last() const { return recomputed_last_; }  // primitives recomputed by the last Score()

  // Every view of `history` in order, identical to calling Score() on each from a fresh tracker,
  // but the contributions of all its versions are computed first, on the tracker's threads,
  // largest first. A Score() afterwards continues from the last view. view_ms (optional), per view: the compute time of the
  // versions it shows first plus its own assembly, i.e. what a Score() call would have spent.
  std::vector<MetricsResult> ScoreAll(const ModelHistory& history, std::vector<double>* view_ms = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int recomputed_last_ = 0;
  int threads_ = 1;
};

}  // namespace primscene::perception
