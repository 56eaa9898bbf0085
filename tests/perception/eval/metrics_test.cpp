#include "primscene/perception/eval/metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <set>
#include <string>

#include "primscene/perception/eval/ground_truth.h"
#include "primscene/perception/eval/point_grid.h"

namespace primscene::perception {
namespace {

// Points of an nx x ny grid with 10 cm spacing on z = 0 (spacing > eps: only coincident points
// are eps-neighbours, so the expected values can be counted by hand).
Eigen::Matrix3Xf Grid(int x0, int nx, int ny) {
  Eigen::Matrix3Xf p(3, nx * ny);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) p.col(i * ny + j) = Eigen::Vector3f(0.1f * (x0 + i), 0.1f * j, 0.0f);
  return p;
}

Primitive FromPoints(const Eigen::Matrix3Xf& pts) {
  Primitive p;
  p.type = PrimitiveType::kPlane;
  p.coefficients = Eigen::Vector4d(0, 0, 1, 0);
  p.inliers_world = pts;
  FinalizeGeometry(&p);
  return p;
}

GroundTruthCloud Cloud(const std::vector<std::pair<Eigen::Matrix3Xf, uint32_t>>& parts) {
  GroundTruthCloud gt;
  Eigen::Index n = 0;
  for (const auto& [p, l] : parts) n += p.cols();
  gt.points.resize(3, n);
  n = 0;
  for (const auto& [p, l] : parts) {
    gt.points.middleCols(n, p.cols()) = p;
    n += p.cols();
    gt.labels.insert(gt.labels.end(), p.cols(), l);
  }
  return gt;
}

void Print(const char* what, const MetricsResult& r) {
  std::printf("[%s] InlierIndex=%.6f OverlappingIndex=%.6f (m=%d)\n", what, r.inlier_index, r.overlapping_index, r.segments);
  for (const auto& s : r.per_segment)
    std::printf("   label %u |G|=%d inlier=%.4f (psi %d) overlap=%.4f (psi %d, %lld/%lld)\n", s.label, s.points, s.inlier,
                s.inlier_primitive, s.overlap, s.overlap_primitive, static_cast<long long>(s.overlap_intersection),
                static_cast<long long>(s.overlap_union));
}

TEST(Metrics, PerfectPredictionScoresOne) {
  const Eigen::Matrix3Xf a = Grid(0, 10, 4);
  Eigen::Matrix3Xf b = Grid(0, 6, 3);
  b.row(2).setConstant(1.0f);  // a second surface 1 m above
  const Eigen::Matrix3Xf none = Grid(30, 3, 3);
  const GroundTruthCloud gt = Cloud({{a, 1}, {b, 7}, {none, 0}});
  const MetricsResult r = ComputeMetrics(gt, {FromPoints(a), FromPoints(b)}, MetricsConfig{});
  Print("perfect", r);
  EXPECT_EQ(r.segments, 2);
  EXPECT_DOUBLE_EQ(r.inlier_index, 1.0);
  EXPECT_DOUBLE_EQ(r.overlapping_index, 1.0);
  EXPECT_EQ(r.per_segment[1].label, 7u);
  EXPECT_EQ(r.per_segment[1].overlap_primitive, 1);
}

TEST(Metrics, OverSegmentation) {
  // One surface of 40 points split into two primitives of 20:
  // Inlier = 20/40 = 0.5 (the other half lies outside each box + eps);
  // IoU = (|M(G, P)| + |M(P, G)|) / (|G| + |P|) = (20 + 20) / (40 + 20) = 2/3.
  const Eigen::Matrix3Xf g = Grid(0, 10, 4);
  const GroundTruthCloud gt = Cloud({{g, 1}});
  const MetricsResult r = ComputeMetrics(gt, {FromPoints(Grid(0, 5, 4)), FromPoints(Grid(5, 5, 4))}, MetricsConfig{});
  Print("over-segmentation", r);
  EXPECT_DOUBLE_EQ(r.inlier_index, 0.5);
  EXPECT_DOUBLE_EQ(r.overlapping_index, 2.0 / 3.0);
  EXPECT_EQ(r.per_segment[0].inlier_primitive, 0);  // tie: the lower index
  // The shortfall is coverage: the best primitive reaches half the surface, and all of it lies on it.
  EXPECT_DOUBLE_EQ(r.per_segment[0].OverlapCoverage(), 0.5);
  EXPECT_DOUBLE_EQ(r.per_segment[0].OverlapPurity(), 1.0);
}

TEST(Metrics, UnderSegmentation) {
  // Two surfaces of 20 points, one primitive with all 40: Inlier = 1 for both (the index is blind
  // to under-segmentation); IoU = (20 + 20) / (20 + 40) = 2/3 for each.
  const GroundTruthCloud gt = Cloud({{Grid(0, 5, 4), 1}, {Grid(5, 5, 4), 2}});
  const MetricsResult r = ComputeMetrics(gt, {FromPoints(Grid(0, 10, 4))}, MetricsConfig{});
  Print("under-segmentation", r);
  EXPECT_DOUBLE_EQ(r.inlier_index, 1.0);
  EXPECT_DOUBLE_EQ(r.overlapping_index, 2.0 / 3.0);
  // The shortfall is purity: the primitive covers each surface, half of it lies on the other one.
  for (const auto& seg : r.per_segment) {
    EXPECT_DOUBLE_EQ(seg.OverlapCoverage(), 1.0);
    EXPECT_DOUBLE_EQ(seg.OverlapPurity(), 0.5);
  }
}

TEST(Metrics, ShortfallGoesToOneCausePerSegment) {
  // Five surfaces, 1 m apart: A (40 points) split over two primitives (coverage 1/2); B and C (20
  // points each) under one primitive (purity 1/2 for each); D (10 points, small) missed; E (25
  // points) 4/5 covered by a primitive that lies on it (IoU 40/45). The four parts of
  // 1 - OverlappingIndex are each segment's 1 - IoU over m = 5.
  auto at = [](Eigen::Matrix3Xf p, float z) {
    p.row(2).setConstant(z);
    return p;
  };
  const GroundTruthCloud gt = Cloud({{Grid(0, 10, 4), 1},
                                     {at(Grid(0, 5, 4), 1), 2},
                                     {at(Grid(5, 5, 4), 1), 3},
                                     {at(Grid(0, 5, 2), 2), 4},
                                     {at(Grid(0, 5, 5), 3), 5}});
  const std::vector<Primitive> ps = {FromPoints(Grid(0, 5, 4)), FromPoints(Grid(5, 5, 4)),
                                     FromPoints(at(Grid(0, 10, 4), 1)), FromPoints(at(Grid(0, 4, 5), 3))};
  const MetricsResult r = ComputeMetrics(gt, ps, MetricsConfig{});
  Print("shortfall", r);
  ASSERT_EQ(r.segments, 5);
  const OverlapShortfall s = SplitOverlapShortfall(r, 20, 0.6);
  EXPECT_EQ(s.small.segments, 1);  // D: IoU 0
  EXPECT_DOUBLE_EQ(s.small.loss, 1.0 / 5);
  EXPECT_EQ(s.under_covered.segments, 1);  // A: IoU 2/3
  EXPECT_NEAR(s.under_covered.loss, (1 - 2.0 / 3) / 5, 1e-12);
  EXPECT_EQ(s.over_merged.segments, 2);  // B and C: IoU 2/3 each
  EXPECT_NEAR(s.over_merged.loss, 2 * (1 - 2.0 / 3) / 5, 1e-12);
  EXPECT_EQ(s.rest.segments, 1);  // E
  EXPECT_NEAR(s.rest.loss, (1 - 40.0 / 45) / 5, 1e-12);
  EXPECT_NEAR(r.per_segment[4].OverlapCoverage(), 0.8, 1e-12);
  EXPECT_NEAR(s.small.loss + s.under_covered.loss + s.over_merged.loss + s.rest.loss, 1 - r.overlapping_index, 1e-12);
  // With a smaller size limit D counts as missed (coverage 0) instead.
  EXPECT_EQ(SplitOverlapShortfall(r, 5, 0.6).under_covered.segments, 2);
  const std::string line = DescribeOverlapShortfall(r);
  EXPECT_NE(line.find("shortfall 0.422 by segment: under 20 points 0.200 (1)"), std::string::npos) << line;
  EXPECT_NE(line.find("the rest 0.022 (1)"), std::string::npos) << line;
}

TEST(Metrics, EmptyInputs) {
  const GroundTruthCloud gt = Cloud({{Grid(0, 5, 4), 1}});
  const MetricsResult none = ComputeMetrics(gt, {}, MetricsConfig{});
  EXPECT_EQ(none.segments, 1);
  EXPECT_EQ(none.inlier_index, 0.0);
  EXPECT_EQ(none.overlapping_index, 0.0);
  EXPECT_EQ(none.per_segment[0].inlier_primitive, -1);
  const MetricsResult empty = ComputeMetrics(GroundTruthCloud{}, {FromPoints(Grid(0, 5, 4))}, MetricsConfig{});
  EXPECT_EQ(empty.segments, 0);
  EXPECT_EQ(empty.inlier_index, 0.0);
  // Only label 0 and NaN points: no segments.
  GroundTruthCloud odd = Cloud({{Grid(0, 2, 2), 0}});
  odd.points(0, 0) = std::numeric_limits<float>::quiet_NaN();
  odd.labels[0] = 3;
  EXPECT_EQ(ComputeMetrics(odd, {}, MetricsConfig{}).segments, 0);
}

TEST(Metrics, GridMatchesBruteForceOnRandomData) {
  for (unsigned seed : {1u, 2u, 3u}) {
    for (double eps : {0.02, 0.05, 0.1}) {
      std::mt19937 rng(seed);
      std::uniform_real_distribution<double> uni(0, 1);
      std::normal_distribution<double> noise(0, 0.01);
      std::vector<std::pair<Eigen::Matrix3Xf, uint32_t>> parts;
      std::vector<Eigen::Matrix3Xf> surfaces;
      for (uint32_t l = 1; l <= 6; ++l) {
        const int n = 100 + static_cast<int>(200 * uni(rng));
        const Eigen::Vector3d c(2 * uni(rng), 2 * uni(rng), uni(rng)), u = Eigen::Vector3d::Random().normalized();
        const Eigen::Vector3d v = u.cross(Eigen::Vector3d::Random()).normalized();
        Eigen::Matrix3Xf p(3, n);
        for (int i = 0; i < n; ++i) p.col(i) = (c + 0.6 * uni(rng) * u + 0.3 * uni(rng) * v).cast<float>();
        parts.emplace_back(p, l % 5 == 0 ? 0 : l);  // label 5 is "none"
        surfaces.push_back(p);
      }
      const GroundTruthCloud gt = Cloud(parts);
      std::vector<Primitive> ps;
      for (int k = 0; k < 9; ++k) {
        // Random subsets of one or two surfaces, jittered.
        const int a = static_cast<int>(6 * uni(rng)) % 6, b = static_cast<int>(6 * uni(rng)) % 6;
        std::vector<Eigen::Vector3f> pts;
        for (int s : {a, b})
          for (Eigen::Index i = 0; i < surfaces[s].cols(); ++i)
            if (uni(rng) < 0.6)
              pts.push_back(surfaces[s].col(i) + Eigen::Vector3f(noise(rng), noise(rng), noise(rng)));
        Eigen::Matrix3Xf m(3, pts.size());
        for (size_t i = 0; i < pts.size(); ++i) m.col(i) = pts[i];
        ps.push_back(FromPoints(m));
      }
      ps.push_back(ps[0]);
      ps.back().inliers_world.resize(3, 0);  // a box without inliers (as from JSON)
      MetricsConfig cfg;
      cfg.eps_m = eps;
      const MetricsResult fast = ComputeMetrics(gt, ps, cfg);
      const MetricsResult slow = ComputeMetricsBruteForce(gt, ps, cfg);
      std::printf("seed %u eps %.2f: grid (%.12f, %.12f) brute (%.12f, %.12f)\n", seed, eps, fast.inlier_index,
                  fast.overlapping_index, slow.inlier_index, slow.overlapping_index);
      EXPECT_NEAR(fast.inlier_index, slow.inlier_index, 1e-12);
      EXPECT_NEAR(fast.overlapping_index, slow.overlapping_index, 1e-12);
      EXPECT_GT(fast.overlapping_index, 0.0);
      ASSERT_EQ(fast.per_segment.size(), slow.per_segment.size());
      for (size_t i = 0; i < fast.per_segment.size(); ++i) {
        EXPECT_EQ(fast.per_segment[i].inlier_primitive, slow.per_segment[i].inlier_primitive);
        EXPECT_EQ(fast.per_segment[i].overlap_primitive, slow.per_segment[i].overlap_primitive);
        EXPECT_EQ(fast.per_segment[i].overlap_intersection, slow.per_segment[i].overlap_intersection);
        EXPECT_EQ(fast.per_segment[i].overlap_union, slow.per_segment[i].overlap_union);
        EXPECT_EQ(fast.per_segment[i].overlap_covered, slow.per_segment[i].overlap_covered);
      }
      // Both halves of the intersection occur, so the comparison above is not of zeros.
      int64_t covered = 0, claimed = 0;
      for (const auto& seg : slow.per_segment) {
        covered += seg.overlap_covered;
        claimed += seg.overlap_intersection - seg.overlap_covered;
      }
      EXPECT_GT(covered, 0);
      EXPECT_GT(claimed, 0);
    }
  }
}

TEST(Metrics, FromLabelledCloud) {
  LabelledCloud cloud;
  LabelledPoint p;
  p.x = 1;
  p.y = 2;
  p.z = 3;
  p.label = 4;
  cloud.push_back(p);
  p.x = std::numeric_limits<float>::quiet_NaN();
  cloud.push_back(p);
  const GroundTruthCloud gt = ToGroundTruth(cloud);
  ASSERT_EQ(gt.points.cols(), 1);
  EXPECT_EQ(gt.labels, (std::vector<uint32_t>{4}));
}

// A ground truth of 8 random planar patches and a memory that evolves over 8 views: each view adds
// two primitives, changes one stored primitive and sometimes removes one.
struct Sequence {
  GroundTruthCloud gt;
  std::vector<std::vector<Primitive>> views;
};

Sequence MakeSequence() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(0, 1);
  std::normal_distribution<double> noise(0, 0.01);
  std::vector<std::pair<Eigen::Matrix3Xf, uint32_t>> parts;
  std::vector<Eigen::Matrix3Xf> surfaces;
  for (uint32_t l = 1; l <= 8; ++l) {
    const Eigen::Vector3d c(3 * uni(rng), 3 * uni(rng), uni(rng)), u = Eigen::Vector3d::Random().normalized();
    const Eigen::Vector3d v = u.cross(Eigen::Vector3d::Random()).normalized();
    Eigen::Matrix3Xf p(3, 300);
    for (int i = 0; i < 300; ++i) p.col(i) = (c + 0.6 * uni(rng) * u + 0.3 * uni(rng) * v).cast<float>();
    parts.emplace_back(p, l);
    surfaces.push_back(p);
  }
  Sequence seq;
  seq.gt = Cloud(parts);
  auto jittered = [&](int s, double keep) {
    std::vector<Eigen::Vector3f> pts;
    for (Eigen::Index i = 0; i < surfaces[s].cols(); ++i)
      if (uni(rng) < keep) pts.push_back(surfaces[s].col(i) + Eigen::Vector3f(noise(rng), noise(rng), noise(rng)));
    Eigen::Matrix3Xf m(3, pts.size());
    for (size_t i = 0; i < pts.size(); ++i) m.col(i) = pts[i];
    return FromPoints(m);
  };
  std::vector<Primitive> memory;
  int next_id = 0;
  for (int view = 0; view < 8; ++view) {
    for (int k = 0; k < 2; ++k) {
      memory.push_back(jittered(static_cast<int>(8 * uni(rng)) % 8, 0.5));
      memory.back().id = next_id++;
    }
    if (memory.size() > 3) {
      Primitive& changed = memory[static_cast<size_t>(uni(rng) * (memory.size() - 1))];
      const int id = changed.id;
      changed = jittered(static_cast<int>(8 * uni(rng)) % 8, 0.8);
      changed.id = id;
    }
    if (view % 3 == 2) memory.erase(memory.begin());
    seq.views.push_back(memory);
  }
  return seq;
}

void ExpectSameScores(const MetricsResult& fast, const MetricsResult& full, const std::string& where) {
  EXPECT_EQ(fast.inlier_index, full.inlier_index) << where;
  EXPECT_EQ(fast.overlapping_index, full.overlapping_index) << where;
  ASSERT_EQ(fast.per_segment.size(), full.per_segment.size()) << where;
  for (size_t i = 0; i < fast.per_segment.size(); ++i) {
    EXPECT_EQ(fast.per_segment[i].inlier_primitive, full.per_segment[i].inlier_primitive) << where;
    EXPECT_EQ(fast.per_segment[i].overlap_primitive, full.per_segment[i].overlap_primitive) << where;
    EXPECT_EQ(fast.per_segment[i].overlap_intersection, full.per_segment[i].overlap_intersection) << where;
    EXPECT_EQ(fast.per_segment[i].overlap_covered, full.per_segment[i].overlap_covered) << where;
  }
}

TEST(MetricsTracker, IncrementalScoresEqualComputeMetricsOverASequence) {
  const Sequence seq = MakeSequence();
  MetricsConfig cfg;
  MetricsTracker tracker(seq.gt, cfg);
  for (size_t view = 0; view < seq.views.size(); ++view) {
    ExpectSameScores(tracker.Score(seq.views[view]), ComputeMetrics(seq.gt, seq.views[view], cfg),
                     "view " + std::to_string(view));
    if (view > 0) {
      EXPECT_LE(tracker.recomputed_last(), 3) << "only new and changed primitives are recomputed";
    }
  }
  EXPECT_GT(tracker.Score(seq.views.back()).overlapping_index, 0.0);
  EXPECT_EQ(tracker.recomputed_last(), 0);
}

// The run keeps the first pass's memory states and scores them once the ground truth is whole.
TEST(MetricsTracker, ScoringAKeptHistoryEqualsScoringEachViewOnAnyNumberOfThreads) {
  const Sequence seq = MakeSequence();
  MetricsConfig cfg;
  ModelHistory history;
  size_t stored = 0;
  for (const auto& view : seq.views) {
    history.Add(view);
    stored += view.size();
  }
  ASSERT_EQ(history.size(), seq.views.size());
  // Two new primitives and at most one changed per view: the unchanged ones are held once.
  EXPECT_LE(history.versions(), 2 * seq.views.size() + seq.views.size());
  EXPECT_LT(history.versions(), stored);
  for (int threads : {1, 3}) {
    MetricsTracker tracker(seq.gt, cfg, threads);
    std::vector<double> ms;
    const auto results = tracker.ScoreAll(history, &ms);
    ASSERT_EQ(results.size(), seq.views.size());
    ASSERT_EQ(ms.size(), seq.views.size());
    for (size_t view = 0; view < seq.views.size(); ++view) {
      ExpectSameScores(results[view], ComputeMetrics(seq.gt, seq.views[view], cfg),
                       std::to_string(threads) + " threads, view " + std::to_string(view));
      EXPECT_GE(ms[view], 0.0);
    }
    // It continues from the last view: nothing there is computed again.
    ExpectSameScores(tracker.Score(seq.views.back()), results.back(), "after ScoreAll");
    EXPECT_EQ(tracker.recomputed_last(), 0);
  }
  history.Clear();
  EXPECT_EQ(history.size(), 0u);
  EXPECT_EQ(history.versions(), 0u);
}

}  // namespace
}  // namespace primscene::perception

namespace primscene::perception {
namespace {

// The grid's three radius queries agree with each other: AnyWithin is "ForEachWithin finds one",
// ForEachGroupWithin hits exactly the groups of the points ForEachWithin finds, each once.
TEST(PointGrid, RadiusQueriesAgree) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.f, 0.5f);
  Eigen::Matrix3Xf pts(3, 4000);
  std::vector<int> group(4000);
  for (int i = 0; i < 4000; ++i) {
    pts.col(i) = Eigen::Vector3f(u(rng), u(rng), u(rng) * 0.2f);
    group[i] = static_cast<int>(rng() % 7);
  }
  const PointGrid grid(pts, 0.05, &group);
  for (int t = 0; t < 300; ++t) {
    const Eigen::Vector3d q(u(rng), u(rng), u(rng) * 0.2);
    const double r = 0.01 + 0.05 * (t % 5);
    std::set<int> expected;
    int n = 0;
    grid.ForEachWithin(q, r, [&](int i) {
      ++n;
      expected.insert(group[i]);
    });
    EXPECT_EQ(grid.AnyWithin(q, r), n > 0);
    std::set<int> hits;
    int calls = 0;
    grid.ForEachGroupWithin(
        q, r, [&](int g) { return hits.count(g) > 0; },
        [&](int g) {
          ++calls;
          hits.insert(g);
        });
    EXPECT_EQ(hits, expected);
    EXPECT_EQ(calls, static_cast<int>(expected.size())) << "each group once";
  }
}

// Eq. 11's eps-neighbourhood is closed: a point at exactly r counts, on a cell boundary too. The
// coordinates are binary fractions, so every distance below is exact in float and in double.
TEST(PointGrid, DistanceOfExactlyRIsWithin) {
  const double r = 0.0625;  // 2^-4, also the cell size: the neighbour lies on the next cell's face
  Eigen::Matrix3Xf pts(3, 3);
  pts.col(0) = Eigen::Vector3f(0.5f, 0.25f, 0.125f);
  pts.col(1) = Eigen::Vector3f(0.5625f, 0.25f, 0.125f);  // r along x
  pts.col(2) = Eigen::Vector3f(0.5f, 0.3125f, 0.1875f);  // r sqrt 2: beyond
  const std::vector<int> groups{0, 1, 2};
  for (const double cell : {r, 0.05}) {
    const PointGrid grid(pts, cell, &groups);
    std::vector<int> near;
    grid.ForEachWithin(pts.col(0).cast<double>(), r, [&](int i) { near.push_back(i); });
    std::sort(near.begin(), near.end());
    EXPECT_EQ(near, (std::vector<int>{0, 1})) << "cell " << cell;
    near.clear();
    grid.ForEachWithin(pts.col(0).cast<double>(), r - 1e-12, [&](int i) { near.push_back(i); });
    EXPECT_EQ(near, std::vector<int>{0}) << "cell " << cell << ", a hair inside r";
  }
}

// Cells 2^21 apart share a packed key (cell_key.h keeps 21 bits an axis): a cloud that far across
// (105 km at 5 cm cells: a map frame's coordinates) still answers every query by exact cell,
// each point once.
TEST(PointGrid, CellsWhosePackedKeysCollideStayApart) {
  const double cell = 0.05;
  const float far = static_cast<float>(cell * (1 << 21));  // x of the cell 2^21 cells along
  Eigen::Matrix3Xf pts(3, 4);
  pts.col(0) = Eigen::Vector3f(0.01f, 0.01f, 0.01f);
  pts.col(1) = Eigen::Vector3f(far + 0.01f, 0.01f, 0.01f);  // same packed key as point 0's cell
  pts.col(2) = Eigen::Vector3f(far + 0.02f, 0.02f, 0.01f);
  pts.col(3) = Eigen::Vector3f(0.02f, 0.03f, 0.01f);
  const std::vector<int> groups{0, 1, 1, 0};
  const PointGrid grid(pts, cell, &groups);
  for (int q = 0; q < 4; ++q) {
    std::vector<int> near;
    grid.ForEachWithin(pts.col(q).cast<double>(), 0.03, [&](int i) { near.push_back(i); });
    std::sort(near.begin(), near.end());
    const std::vector<int> expected = q == 1 || q == 2 ? std::vector<int>{1, 2} : std::vector<int>{0, 3};
    EXPECT_EQ(near, expected) << "radius query at point " << q;
    std::set<int> hit;
    grid.ForEachGroupWithin(
        pts.col(q).cast<double>(), 0.03, [&](int g) { return hit.count(g) > 0; }, [&](int g) { hit.insert(g); });
    EXPECT_EQ(hit, std::set<int>{groups[static_cast<size_t>(q)]}) << "group query at point " << q;
    // A box around the point: the points of the cells it overlaps (the caller refines), which are
    // those of the point's own cell, never the other end's; and one over the whole cloud (the scan
    // of the occupied cells).
    const Eigen::Vector3d c = pts.col(q).cast<double>();
    std::vector<int> in_box;
    grid.ForEachInBox(Eigen::AlignedBox3d(c.array() - 0.005, c.array() + 0.005), [&](int i) { in_box.push_back(i); });
    std::sort(in_box.begin(), in_box.end());
    EXPECT_EQ(in_box, expected) << "box at point " << q;
  }
  std::vector<int> all;
  grid.ForEachInBox(Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(far + 1.0, 1, 1)),
                    [&](int i) { all.push_back(i); });
  std::sort(all.begin(), all.end());
  EXPECT_EQ(all, (std::vector<int>{0, 1, 2, 3})) << "each point once";
}

// The batched queries (cells around the queries looked up once per cell) give exactly the
// per-point answers, for radii below, at and above the cell size, on a compact cloud (dense
// buckets) and on one spread over 500 m (hashed buckets). Half the points sit near multiples of
// the cell size (in float, so a hair off them: PointGrid.DistanceOfExactlyRIsWithin has the exact
// boundary), many of them near cell boundaries.
TEST(PointGrid, BatchedQueriesEqualOneQueryPerPoint) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> u(0.f, 0.4f);
  std::uniform_int_distribution<int> step(0, 8);
  for (const float spread : {0.f, 500.f}) {
    auto cloud = [&](int n, std::vector<int>* groups) {
      Eigen::Matrix3Xf p(3, n);
      for (int i = 0; i < n; ++i) {
        const float shift = (i % 4 == 3) ? spread : 0.f;
        if (i % 2)
          p.col(i) = Eigen::Vector3f(u(rng) + shift, u(rng), 0.3f * u(rng));
        else
          p.col(i) = Eigen::Vector3f(0.05f * step(rng) + shift, 0.05f * step(rng), 0.05f * (step(rng) % 3));
        if (groups) groups->push_back(static_cast<int>(rng() % 5));
      }
      return p;
    };
    std::vector<int> groups;
    const Eigen::Matrix3Xf a = cloud(2500, &groups), b = cloud(1200, nullptr);
    for (const double r : {0.02, 0.05, 0.08}) {
      const PointGrid ga(a, 0.05, &groups), gb(b, 0.05);
      const Eigen::AlignedBox3d box(Eigen::Vector3d(0.05, 0.0, 0.0), Eigen::Vector3d(0.3, 0.25, 0.1));
      std::vector<int> expected, got;
      ga.ForEachInBox(box, [&](int i) {
        if (gb.AnyWithin(a.col(i).cast<double>(), r)) expected.push_back(i);
      });
      ga.ForEachInBoxNear(box, gb, r, [&](int i) { got.push_back(i); });
      std::sort(expected.begin(), expected.end());
      std::sort(got.begin(), got.end());
      EXPECT_FALSE(expected.empty());
      EXPECT_EQ(got, expected) << "spread " << spread << " r " << r;
      // Groups of a within r of each point of b.
      std::set<std::pair<int, int>> expected_hits, got_hits;
      for (int q = 0; q < b.cols(); ++q)
        ga.ForEachGroupWithin(
            b.col(q).cast<double>(), r, [&](int g) { return expected_hits.count({q, g}) > 0; },
            [&](int g) { expected_hits.insert({q, g}); });
      int calls = 0;
      ga.ForEachGroupWithinOf(
          gb, r, [&](int q, int g) { return got_hits.count({q, g}) > 0; },
          [&](int q, int g) {
            ++calls;
            got_hits.insert({q, g});
          });
      EXPECT_FALSE(expected_hits.empty());
      EXPECT_EQ(got_hits, expected_hits) << "spread " << spread << " r " << r;
      EXPECT_EQ(calls, static_cast<int>(expected_hits.size())) << "each (query, group) once";
    }
  }
}

// Radius and box queries against brute force, on a compact cloud (dense buckets) and on one
// spread over 500 m (hashed buckets).
TEST(PointGrid, DenseAndHashedBucketsAgreeWithBruteForce) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (const float spread : {0.f, 500.f}) {
    Eigen::Matrix3Xf pts(3, 3000);
    for (int i = 0; i < 3000; ++i) {
      const float shift = (i % 2) ? spread : 0.f;
      pts.col(i) = Eigen::Vector3f(u(rng) + shift, u(rng), 0.3f * u(rng));
    }
    const PointGrid grid(pts, 0.05);
    for (int t = 0; t < 200; ++t) {
      const float shift = (t % 2) ? spread : 0.f;
      const Eigen::Vector3d q(u(rng) + shift, u(rng), 0.3 * u(rng));
      const double r = 0.02 + 0.03 * (t % 4);
      std::set<int> got, expected;
      grid.ForEachWithin(q, r, [&](int i) { got.insert(i); });
      for (int i = 0; i < 3000; ++i)
        if ((pts.col(i).cast<double>() - q).squaredNorm() <= r * r) expected.insert(i);
      EXPECT_EQ(got, expected) << "spread " << spread << " query " << t;
      const Eigen::AlignedBox3d box(q - Eigen::Vector3d::Constant(r), q + Eigen::Vector3d::Constant(r));
      std::set<int> in_box, expected_box;
      grid.ForEachInBox(box, [&](int i) {
        if (box.contains(pts.col(i).cast<double>())) in_box.insert(i);
      });
      for (int i = 0; i < 3000; ++i)
        if (box.contains(pts.col(i).cast<double>())) expected_box.insert(i);
      EXPECT_EQ(in_box, expected_box) << "spread " << spread << " query " << t;
    }
  }
}

}  // namespace
}  // namespace primscene::perception
