// fit.ransac's score of one hypothesis on the scoring subset of a part: what its RANSAC ranks the
// minimal-sample models by (PrimitiveFitter's Evaluate). The fit's most frequent loop: a part's
// RANSAC scores up to max_iterations hypotheses of each model type on up to max_sample_points
// points.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <vector>

#include "primscene/perception/core/primitive_type.h"

namespace primscene::perception {

// The scoring subset laid out one array per coordinate (so that the score can take four points
// at once): points, unit normals, curvatures, and the final inlier band at each point's range.
// Every array has size() entries.
struct ScoringSet {
  std::vector<float> px, py, pz, nx, ny, nz, curvature, band;
  size_t size() const { return px.size(); }
  void resize(size_t n) {
    for (auto* v : {&px, &py, &pz, &nx, &ny, &nz, &curvature, &band}) v->resize(n);
  }
  Eigen::Vector3f p(size_t j) const { return {px[j], py[j], pz[j]}; }
  Eigen::Vector3f n(size_t j) const { return {nx[j], ny[j], nz[j]}; }
};

// The rule (FitConfig's scoring, distance_threshold_m, normal_distance_weight and
// max_normal_angle_deg, in float as the scores are computed).
struct ScoreRule {
  bool msac = true;
  float distance_threshold_m = 0.006f;
  float normal_distance_weight = 0.1f;
  float min_cos = 0.70710678f;  // cos(max_normal_angle_deg)
};

struct HypothesisScore {
  double value = 0;  // the sum of the points' weights
  size_t count = 0;  // the points counted as inliers
};

// A hypothesis's value on the scoring set, and how many points it counts as inliers. Coefficients
// `k` in PCL's layout (plane a, b, c, d; sphere centre, radius; cylinder axis point, axis, radius;
// cone apex, axis, half-angle), a model the fitter's Valid accepts. Two rules:
//  - msac (Torr & Zisserman 2000): a point is an inlier by the final inlier rule, distance d within
//    the band T at its range and normal within max_normal_angle_deg, and adds 1 - (d / T)^2. A
//    plane laid through a small cylinder takes nearly all its points within the band but far from
//    its middle; the cylinder takes them close to its surface and scores higher.
//  - normal_weighted: PCL's distance w * angle + (1 - w) * d <= distance_threshold_m (angle between
//    the point's normal and the surface normal, folded to [0, pi/2]; planes weight by 1 - curvature
//    as PCL does); a point adds 1. Only angles <= threshold / w can pass, and for those
//    acos(c) ~ sqrt(2 (1 - c)) (1 + (1 - c) / 12) (error < 1e-5 rad at 0.2 rad).
// Stops early, returning a value <= beat, once the hypothesis can no longer exceed `beat` (the
// best so far; every point adds at most 1): a caller that keeps only a hypothesis whose value
// exceeds `beat` gets the same results.
//
// msac takes four points at a time where SSE2 is (every x86-64); `vector` false takes the plain
// loop instead (for tests). Both give the same value and count to the bit: each lane does the
// plain loop's float operations in its order, and the four weights are added to the double sum
// one after another. An early return may come up to three points later than the plain loop's.
HypothesisScore ScoreHypothesis(PrimitiveType type, const Eigen::VectorXf& k, const ScoringSet& s,
                                const ScoreRule& rule, double beat, bool vector = true);

}  // namespace primscene::perception
