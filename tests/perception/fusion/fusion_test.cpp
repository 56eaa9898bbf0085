#include "primscene/perception/fusion/fusion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <random>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "fusion_test_util.h"
#include "primscene/perception/core/config.h"

namespace primscene::perception {
namespace {

using testing::WallPatch;

// A camera at (0, y, 1.2) looking along +x at the wall x = 2.01 (or along -x when `back`).
CameraView ViewAt(double y, bool back = false) {
  CameraView v;
  v.intrinsics = Intrinsics::FromFovy(60.0 * M_PI / 180.0, 640, 480);
  v.near_m = 0.1;
  v.far_m = 5.0;
  Eigen::Matrix3d R;
  const double s = back ? -1 : 1;
  R.col(0) = Eigen::Vector3d(0, -s, 0);  // image x (right)
  R.col(1) = Eigen::Vector3d(0, 0, -1);  // image y (down)
  R.col(2) = Eigen::Vector3d(s, 0, 0);   // optical axis
  v.T_world_camera.linear() = R;
  v.T_world_camera.translation() = Eigen::Vector3d(0, y, 1.2);
  return v;
}

void Print(const char* what, const FusionResult& r) {
  const FusionStats& s = r.stats;
  std::printf("[%s] in_view=%d obb_pairs=%d model=%d added=%d removed=%d modified=%d merged=%d stored=%d->%d\n", what,
              s.in_view, s.obb_pairs, s.model_matches, s.added, s.removed, s.modified, s.merged, s.stored_before,
              s.stored_after);
  for (const auto& e : r.events)
    std::printf("   psi=%d phi=%d r_new=%.3f r_old=%.3f %s\n", e.memory_id, e.new_index, e.r_new, e.r_old, ToString(e.action));
}

TEST(Fusion, PlaneSeenAgainIsModifiedNotAdded) {
  PrimitiveMemory mem;
  const int id = mem.Add(WallPatch(0, 2, 0.4, 2.0, 1, 0.0));
  const FusionResult r = Fuse(&mem, {WallPatch(0, 2, 0.4, 2.0, 2, 1.0)}, ViewAt(1), FusionConfig{});
  Print("seen again", r);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].action, FusionCase::kContained);  // line 9
  EXPECT_EQ(r.stats.added, 0);
  EXPECT_EQ(r.stats.modified, 1);
  EXPECT_EQ(r.stats.merged, 0);
  EXPECT_EQ(mem.size(), 1u);
  EXPECT_EQ(r.memory_id_of_new[0], id);
  EXPECT_EQ(mem.Find(id)->observation_count, 2);
  EXPECT_EQ(mem.Find(id)->first_seen_s, 0.0);
  EXPECT_EQ(mem.Find(id)->last_seen_s, 1.0);
}

TEST(Fusion, NewDistantPlaneIsAdded) {
  PrimitiveMemory mem;
  mem.Add(WallPatch(0, 2));
  const FusionResult r = Fuse(&mem, {WallPatch(3, 4.5)}, ViewAt(2.0), FusionConfig{});
  Print("distant", r);
  EXPECT_EQ(r.stats.obb_pairs, 0);
  EXPECT_EQ(r.stats.added, 1);
  EXPECT_EQ(mem.size(), 2u);
}

TEST(Fusion, DifferentModelIsAddedEvenWhenBoxesOverlap) {
  PrimitiveMemory mem;
  mem.Add(WallPatch(0, 2));
  // Same place, the plane 8 cm behind: boxes (eps-extended) intersect, the offset test fails.
  const FusionResult r = Fuse(&mem, {WallPatch(0, 2, 0.4, 2.0, 3, 1.0, 2.09)}, ViewAt(1), FusionConfig{});
  Print("offset", r);
  EXPECT_EQ(r.stats.obb_pairs, 1);
  EXPECT_EQ(r.stats.model_matches, 0);
  EXPECT_EQ(r.stats.added, 1);
}

TEST(Fusion, SmallPartOfStoredIsDropped_Line11) {
  PrimitiveMemory mem;
  const int id = mem.Add(WallPatch(0, 2));
  // Sticks out 15 cm past the stored patch's end: r_new in (0.7, 1), r_old < 0.3.
  const FusionResult r = Fuse(&mem, {WallPatch(1.4, 2.2, 0.8, 1.35, 2, 1.0)}, ViewAt(1), FusionConfig{});
  Print("line 11", r);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_GT(r.events[0].r_new, 0.7);
  EXPECT_LT(r.events[0].r_new, 1.0);
  EXPECT_LT(r.events[0].r_old, 0.3);
  EXPECT_EQ(r.events[0].action, FusionCase::kNewCovered);
  EXPECT_EQ(r.stats.added, 0);
  EXPECT_EQ(r.stats.modified, 1);
  EXPECT_EQ(mem.size(), 1u);
  EXPECT_EQ(mem.Find(id)->observation_count, 2);
}

TEST(Fusion, StoredCoveredByNewIsRemoved_Line13) {
  PrimitiveMemory mem;
  const int old_id = mem.Add(WallPatch(0.8, 1.4, 0.8, 1.3, 1, 0.0));
  const FusionResult r = Fuse(&mem, {WallPatch(0, 2, 0.4, 2.0, 2, 1.0)}, ViewAt(1), FusionConfig{});
  Print("line 13", r);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].action, FusionCase::kOldCovered);
  EXPECT_GT(r.events[0].r_old, 0.7);
  EXPECT_LT(r.events[0].r_new, 0.3);
  EXPECT_EQ(r.stats.removed, 1);
  EXPECT_EQ(r.stats.added, 1);
  EXPECT_EQ(r.stats.modified, 0);
  ASSERT_EQ(mem.size(), 1u);
  EXPECT_EQ(mem.Find(old_id), nullptr);
  const Primitive& p = mem.primitives().begin()->second;
  EXPECT_EQ(p.id, r.memory_id_of_new[0]);
  EXPECT_EQ(p.observation_count, 2);  // inherits the removed one's history
  EXPECT_EQ(p.first_seen_s, 0.0);
}

TEST(Fusion, CulledPrimitivesAreUntouched) {
  for (bool look_back : {false, true}) {
    PrimitiveMemory mem;
    const int front = mem.Add(WallPatch(0, 2));
    const int behind = mem.Add(WallPatch(0, 2, 0.4, 2.0, 1, 0.0, -2.01));
    // A re-observation of the primitive behind the camera (while the camera looks at the front).
    const FusionResult r = Fuse(&mem, {WallPatch(0, 2, 0.4, 2.0, 5, 1.0, -2.01)}, ViewAt(1, look_back), FusionConfig{});
    Print(look_back ? "looking back" : "looking front", r);
    EXPECT_EQ(r.stats.in_view, 1);
    if (!look_back) {
      EXPECT_EQ(r.stats.added, 1);  // the stored twin was culled, so it could not absorb it
      EXPECT_EQ(mem.Find(behind)->observation_count, 1);
      EXPECT_EQ(mem.Find(front)->observation_count, 1);
      EXPECT_EQ(mem.size(), 3u);
    } else {
      EXPECT_EQ(r.stats.added, 0);
      EXPECT_EQ(mem.Find(behind)->observation_count, 2);
      EXPECT_EQ(mem.size(), 2u);
    }
  }
}

TEST(Fusion, MutuallyCoveringAreMergedOrKeptLiterally) {
  for (bool merge : {true, false}) {
    PrimitiveMemory mem;
    const int id = mem.Add(WallPatch(0, 2, 0.4, 2.0, 1, 0.0));
    FusionConfig cfg;
    cfg.merge_covering = merge;
    const FusionResult r = Fuse(&mem, {WallPatch(0.4, 2.4, 0.4, 2.0, 2, 1.0)}, ViewAt(1.2), cfg);
    Print(merge ? "merge on" : "merge off", r);
    ASSERT_EQ(r.events.size(), 1u);
    EXPECT_GT(r.events[0].r_new, 0.7);
    EXPECT_GT(r.events[0].r_old, 0.7);
    if (merge) {
      EXPECT_EQ(r.events[0].action, FusionCase::kMerged);
      EXPECT_EQ(r.stats.modified, 1);
      EXPECT_EQ(r.stats.merged, 1);
      EXPECT_EQ(r.stats.added, 0);
      ASSERT_EQ(mem.size(), 1u);
      const Primitive& p = *mem.Find(id);
      std::printf("   merged: inliers=%ld half_extents=(%.3f %.3f %.3f) n=(%.4f %.4f %.4f) d=%.4f rms=%.4f\n",
                  static_cast<long>(p.inliers_world.cols()), p.obb.half_extents_m.x(), p.obb.half_extents_m.y(),
                  p.obb.half_extents_m.z(), p.coefficients[0], p.coefficients[1], p.coefficients[2], p.coefficients[3],
                  p.rms_error_m);
      EXPECT_NEAR(p.obb.half_extents_m.maxCoeff(), 1.2, 0.03);  // y spans [0, 2.4]
      EXPECT_NEAR(p.coefficients[0], -1.0, 1e-3);
      EXPECT_NEAR(p.coefficients[3], 2.01, 2e-3);
      EXPECT_EQ(p.observation_count, 2);
    } else {
      EXPECT_EQ(r.events[0].action, FusionCase::kKeptBoth);
      EXPECT_EQ(r.stats.added, 1);
      EXPECT_EQ(r.stats.modified, 0);
      EXPECT_EQ(mem.size(), 2u);
    }
  }
}

std::vector<std::vector<Primitive>> WallSequence() {
  // Four overlapping partial views of one wall, y in [0, 3.5], plus a small horizontal patch (a
  // box top) that is seen in every frame.
  std::vector<std::vector<Primitive>> frames;
  for (int f = 0; f < 4; ++f) {
    std::vector<Primitive> ps{WallPatch(0.5 * f, 0.5 * f + 2.0, 0.4, 2.0, 10 + f, f)};
    ps.push_back(testing::PlanePatch({1.5, 1.75, 0.8}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                     0.15, 0.1, 0.02, 0.001, 20 + f, f));
    frames.push_back(std::move(ps));
  }
  return frames;
}

TEST(Fusion, WithinFramePrimitivesMeetEachOther) {
  // One frame sees the wall as a large patch and a small fragment of it (split by an occluder).
  // Fused one at a time (the default) the fragment lands in the large patch (line 11); in the
  // paper's batch form both are new to the memory and both are added.
  for (bool within : {true, false}) {
    FusionConfig cfg;
    cfg.within_frame = within;
    PrimitiveMemory mem(cfg.grid_cell_m);
    const FusionResult r = Fuse(&mem, {WallPatch(0, 2), WallPatch(1.2, 1.5)}, ViewAt(1), cfg);
    Print(within ? "within frame" : "batch", r);
    EXPECT_EQ(mem.size(), within ? 1u : 2u);
    EXPECT_EQ(r.stats.added, within ? 1 : 2);
    EXPECT_EQ(r.stats.removed, 0);
    EXPECT_EQ(r.memory_id_of_new.size(), 2u);
    if (within) {
      EXPECT_EQ(r.memory_id_of_new[0], r.memory_id_of_new[1]) << "the fragment lives in the large patch";
      EXPECT_EQ(r.stats.modified, 0) << "a primitive new this frame counts as added only";
    }
  }
}

TEST(Fusion, WithinFrameMergeIntoANewPrimitiveCountsAsAddedOnly) {
  // Two mutually covering patches of one wall in one frame, fused one at a time: the first is
  // added, the second merges into it. The merged count is "of the modified": a primitive new this
  // frame is neither, so both stay 0, as in the batch form (where the two meet no stored one).
  for (bool within : {true, false}) {
    FusionConfig cfg;
    cfg.within_frame = within;
    PrimitiveMemory mem(cfg.grid_cell_m);
    const FusionResult r = Fuse(&mem, {WallPatch(0, 2), WallPatch(0.4, 2.4, 0.4, 2.0, 2)}, ViewAt(1.2), cfg);
    Print(within ? "within frame" : "batch", r);
    EXPECT_EQ(r.stats.added, within ? 1 : 2);
    EXPECT_EQ(r.stats.modified, 0);
    EXPECT_EQ(r.stats.merged, 0);
  }
}

TEST(Fusion, NewPrimitiveAbsorbedByAReplacedOneLivesInItsSuccessor) {
  // A stored patch psi; the frame's first primitive lies inside it (line 9: absorbed into psi), its
  // second covers psi (line 13: psi removed, the new one takes over psi's history, the first
  // primitive's observation included). Both new primitives then live in the second's stored id,
  // whether the frame is fused one primitive at a time or as one batch.
  for (bool within : {true, false}) {
    FusionConfig cfg;
    cfg.within_frame = within;
    PrimitiveMemory mem(cfg.grid_cell_m);
    const int psi = mem.Add(WallPatch(0.8, 1.4, 0.8, 1.3, 1, 0.0));
    const FusionResult r =
        Fuse(&mem, {WallPatch(0.9, 1.3, 0.9, 1.2, 2, 1.0), WallPatch(0, 2, 0.4, 2.0, 3, 1.0)}, ViewAt(1), cfg);
    Print(within ? "within frame" : "batch", r);
    ASSERT_EQ(mem.size(), 1u);
    EXPECT_EQ(mem.Find(psi), nullptr);
    const int holder = mem.primitives().begin()->first;
    ASSERT_EQ(r.memory_id_of_new.size(), 2u);
    EXPECT_EQ(r.memory_id_of_new[0], holder) << "absorbed into psi, which the second primitive replaced";
    EXPECT_EQ(r.memory_id_of_new[1], holder);
  }
}

TEST(Fusion, WallFromFourPosesBecomesOnePlane) {
  for (bool merge : {true, false}) {
    FusionConfig cfg;
    cfg.merge_covering = merge;
    PrimitiveMemory mem(cfg.grid_cell_m);
    const auto frames = WallSequence();
    for (size_t f = 0; f < frames.size(); ++f) {
      const FusionResult r = Fuse(&mem, frames[f], ViewAt(0.5 * f + 1.0), cfg);
      Print(merge ? "wall merge" : "wall literal", r);
    }
    int walls = 0;
    for (const auto& [id, p] : mem.primitives())
      if (std::abs(p.coefficients[0]) > 0.9) {
        ++walls;
        std::printf("   wall %d: inliers=%ld extent_y=%.3f d=%.4f obs=%d\n", id, static_cast<long>(p.inliers_world.cols()),
                    2 * p.obb.half_extents_m.maxCoeff(), p.coefficients[3], p.observation_count);
        if (merge) {
          EXPECT_NEAR(2 * p.obb.half_extents_m.maxCoeff(), 3.5, 0.06);
          EXPECT_NEAR(p.coefficients[3], 2.01, 2e-3);
          EXPECT_EQ(p.observation_count, 4);
          // Voxel-downsampled union: no more points than distinct grid positions (71 x 33).
          EXPECT_LE(p.inliers_world.cols(), 71 * 33);
        }
      }
    std::printf("   %s: %d wall primitive(s), %zu stored\n", merge ? "merge" : "literal", walls, mem.size());
    if (merge) {
      EXPECT_EQ(walls, 1);
      EXPECT_EQ(mem.size(), 2u);  // the wall and the box face
    } else {
      EXPECT_GT(walls, 1);
    }
  }
}

// Wall patches on a 2 cm grid (the stored inliers' voxel edge), y in [y0, y1], z in [0.4, 2.0].
Primitive FineWall(double y0, double y1, unsigned seed, double stamp, double wall_x = 2.01) {
  return testing::PlanePatch({wall_x, 0.5 * (y0 + y1), 1.2}, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), 0.8,
                             0.5 * (y1 - y0), 0.02, 0.002, seed, stamp);
}

TEST(Fusion, SurfaceOverlapCountsSharedArea) {
  const Primitive a = FineWall(0, 1, 1, 0), b = FineWall(0.5, 1.5, 2, 0);
  const double ab = SurfaceOverlap(a, b, 0.02), ba = SurfaceOverlap(b, a, 0.02);
  std::printf("   overlap a->b %.3f b->a %.3f\n", ab, ba);
  EXPECT_NEAR(ab, 0.5, 0.03);  // y in [0.5, 1]: half of each
  EXPECT_NEAR(ba, 0.5, 0.03);
  EXPECT_NEAR(SurfaceOverlap(a, a, 0.02), 1.0, 1e-12);
  // Two fronts 3 mm apart: only the border row is within 2 cm.
  const Primitive c = FineWall(1.003, 1.5, 3, 0);
  EXPECT_LT(SurfaceOverlap(a, c, 0.02), 0.05);
  EXPECT_EQ(SurfaceOverlap(Primitive{}, a, 0.02), 0.0);
}

TEST(Fusion, ConsolidateJoinsStoredPiecesABridgeConnects) {
  // Two stored pieces of one wall, y in [0, 1] and [1.3, 1.8], too far apart to meet; a view of
  // y in [0.3, 1.8] merges into the first (it covers it: r_old > 0.7). Algorithm 1 stops there:
  // the second piece is never compared with the grown first one. Consolidation compares them.
  for (bool consolidate : {false, true}) {
    FusionConfig cfg;
    cfg.consolidate = consolidate;
    PrimitiveMemory mem(cfg.grid_cell_m);
    const int a = mem.Add(FineWall(0, 1, 1, 0));
    const int b = mem.Add(FineWall(1.3, 1.8, 2, 0));
    const FusionResult r = Fuse(&mem, {FineWall(0.3, 1.8, 3, 1)}, ViewAt(0.9), cfg);
    Print(consolidate ? "consolidate" : "no consolidate", r);
    ASSERT_FALSE(r.events.empty());
    EXPECT_EQ(r.events[0].memory_id, a);
    EXPECT_EQ(r.events[0].action, FusionCase::kMerged);
    EXPECT_EQ(r.stats.added, 0);
    ASSERT_EQ(r.memory_id_of_new.size(), 1u);
    EXPECT_EQ(r.memory_id_of_new[0], a);
    if (consolidate) {
      ASSERT_EQ(mem.size(), 1u);
      ASSERT_NE(mem.Find(a), nullptr);
      EXPECT_EQ(mem.Find(b), nullptr);
      const FusionEvent& e = r.events.back();
      EXPECT_EQ(e.action, FusionCase::kConsolidated);
      EXPECT_EQ(e.memory_id, a);
      EXPECT_EQ(e.absorbed_id, b);
      EXPECT_GT(e.r_new, 0.9);  // all of b lies on the grown a
      EXPECT_EQ(r.stats.consolidated, 1);
      EXPECT_EQ(r.stats.removed, 1);
      EXPECT_EQ(r.removed_ids, std::vector<int>{b});
      EXPECT_EQ(r.stats.modified, 1);
      const Primitive& p = *mem.Find(a);
      EXPECT_NEAR(2 * p.obb.half_extents_m.maxCoeff(), 1.8, 0.05);
      EXPECT_NEAR(p.coefficients[3] / p.coefficients.head<3>().norm() * (p.coefficients[0] < 0 ? 1 : -1), 2.01, 2e-3);
      EXPECT_EQ(p.observation_count, 3);
    } else {
      EXPECT_EQ(mem.size(), 2u);
      EXPECT_EQ(r.stats.consolidated, 0);
      EXPECT_EQ(r.stats.removed, 0);
    }
  }
}

TEST(Fusion, ConsolidateKeepsCoplanarNeighboursApart) {
  // Two coplanar fronts 3 mm apart (their eps-extended boxes cover each other's border); the first
  // was seen in part, y in [0, 0.4], and a new view of all of it merges into it. The two share only
  // their border row, so they stay two; with a radius that spans a front they would be one.
  for (double radius : {0.02, 0.6}) {
    FusionConfig cfg;
    cfg.consolidate = true;
    cfg.consolidate_radius_m = radius;
    PrimitiveMemory mem(cfg.grid_cell_m);
    const int a = mem.Add(FineWall(0, 0.4, 1, 0));
    const int b = mem.Add(FineWall(0.503, 1.0, 2, 0));
    const FusionResult r = Fuse(&mem, {FineWall(0.0, 0.5, 3, 1)}, ViewAt(0.5), cfg);
    Print(radius < 0.1 ? "neighbours" : "neighbours, radius 0.6 m", r);
    ASSERT_FALSE(r.events.empty());
    EXPECT_EQ(r.events[0].action, FusionCase::kMerged);
    EXPECT_NE(mem.Find(a), nullptr);
    if (radius < 0.1) {
      EXPECT_EQ(mem.size(), 2u);
      EXPECT_NE(mem.Find(b), nullptr);
      EXPECT_EQ(r.stats.consolidated, 0);
    } else {
      EXPECT_EQ(mem.size(), 1u);
      EXPECT_EQ(r.stats.consolidated, 1);
    }
  }
}

TEST(Fusion, ConsolidateFindsEveryPairItsBoxTestAccepts) {
  // A stored piece y in [0, 0.4] grows to [0, 0.48] by a merge; the other stored piece starts at
  // y = 0.55: a 7 cm gap, within the eps-extended boxes' reach (both grow by eps, 10 cm together),
  // so with a radius that spans the gap the two are one surface. The neighbour query must reach
  // as far as that box test does, not only eps beyond the grown piece's bounds.
  FusionConfig cfg;
  cfg.consolidate = true;
  cfg.consolidate_radius_m = 0.6;
  PrimitiveMemory mem(cfg.grid_cell_m);
  const int a = mem.Add(FineWall(0, 0.4, 1, 0));
  const int b = mem.Add(FineWall(0.55, 1.0, 2, 0));
  const Primitive view = FineWall(0.0, 0.48, 3, 1);
  ASSERT_TRUE(view.obb.Intersects(mem.Find(b)->obb, cfg.eps_m)) << "the box test accepts the pair";
  const FusionResult r = Fuse(&mem, {view}, ViewAt(0.5), cfg);
  Print("gap of 7 cm", r);
  ASSERT_FALSE(r.events.empty());
  EXPECT_EQ(r.events[0].memory_id, a);
  EXPECT_EQ(r.events[0].action, FusionCase::kMerged);
  EXPECT_EQ(r.stats.consolidated, 1);
  EXPECT_EQ(mem.size(), 1u);
  EXPECT_EQ(mem.Find(b), nullptr);
}

// The frame's primitives with their ids, each kept apart from the others whose index is listed
// (what fit.coplanar records when an edge, a third plane or a recess separates them).
std::vector<Primitive> Frame(std::vector<Primitive> ps, const std::vector<std::pair<int, int>>& apart) {
  for (size_t i = 0; i < ps.size(); ++i) ps[i].id = static_cast<int>(i);
  for (const auto& [a, b] : apart) {
    ps[static_cast<size_t>(a)].kept_apart_from.push_back(b);
    ps[static_cast<size_t>(b)].kept_apart_from.push_back(a);
  }
  for (auto& p : ps) std::sort(p.kept_apart_from.begin(), p.kept_apart_from.end());
  return ps;
}

// A plane over two coplanar fronts (a distant view that did not resolve the 6 mm gap between them)
// is stored; a nearer view sees the two fronts apart. Algorithm 1 alone drops both into the stored
// plane (line 9: each lies wholly in its box), so the fronts never get planes of their own. With
// respect_frame_splits and the frame's evidence that the two are different faces, the stored plane
// spans a split of this frame, so both fronts are added and the stored plane is kept. Without the
// evidence (two pieces of one face) the rule does nothing.
TEST(Fusion, FrameSplitKeepsFrontsAStoredPlaneSpans) {
  struct Case {
    bool respect, evidence;
  };
  for (const Case c : {Case{false, true}, Case{true, false}, Case{true, true}}) {
    FusionConfig cfg;
    cfg.respect_frame_splits = c.respect;
    PrimitiveMemory mem(cfg.grid_cell_m);
    const int wide = mem.Add(FineWall(0, 1.0, 1, 0));
    const std::vector<Primitive> frame =
        Frame({FineWall(0, 0.497, 2, 1), FineWall(0.503, 1.0, 3, 1)}, c.evidence ? std::vector<std::pair<int, int>>{{0, 1}}
                                                                                 : std::vector<std::pair<int, int>>{});
    const FusionResult r = Fuse(&mem, frame, ViewAt(0.5), cfg);
    Print(c.respect ? (c.evidence ? "frame split respected" : "no evidence of a split") : "frame split ignored", r);
    ASSERT_FALSE(r.events.empty());
    EXPECT_EQ(r.events[0].memory_id, wide);
    ASSERT_NE(mem.Find(wide), nullptr);
    EXPECT_TRUE(mem.Find(wide)->kept_apart_from.empty());
    if (c.respect && c.evidence) {
      EXPECT_EQ(r.events[0].action, FusionCase::kFrameSplit);
      EXPECT_EQ(r.stats.added, 2);
      EXPECT_EQ(mem.size(), 3u);
      EXPECT_EQ(mem.Find(wide)->observation_count, 1);
      for (const auto& [id, p] : mem.primitives()) EXPECT_TRUE(p.kept_apart_from.empty()) << id;
    } else {
      EXPECT_EQ(r.events[0].action, FusionCase::kContained);
      EXPECT_EQ(r.stats.added, 0);
      EXPECT_EQ(mem.size(), 1u);
      EXPECT_EQ(mem.Find(wide)->observation_count, 3);
    }
  }
}

// What is not a split, though the frame kept all three apart: a fragment lying on its front (a
// piece cut off around a handle) is no sibling of it, and the coplanar neighbour does not lie in the
// stored front. The front is re-observed as usual, the fragment too, and only the neighbour, which
// nothing stored covers, is added.
TEST(Fusion, FragmentOnAFrontIsNoFrameSplit) {
  FusionConfig cfg;
  ASSERT_TRUE(cfg.respect_frame_splits);
  PrimitiveMemory mem(cfg.grid_cell_m);
  const int front = mem.Add(FineWall(0, 0.5, 1, 0));
  const FusionResult r = Fuse(
      &mem, Frame({FineWall(0, 0.5, 2, 1), FineWall(0.1, 0.2, 3, 1), FineWall(0.6, 1.0, 4, 1)}, {{0, 1}, {0, 2}, {1, 2}}),
      ViewAt(0.5), cfg);
  Print("fragment and neighbour", r);
  for (const FusionEvent& e : r.events) EXPECT_NE(e.action, FusionCase::kFrameSplit);
  EXPECT_EQ(r.memory_id_of_new[0], front);
  EXPECT_EQ(r.memory_id_of_new[1], front);
  EXPECT_EQ(r.stats.added, 1);
  EXPECT_EQ(mem.size(), 2u);
  EXPECT_EQ(mem.Find(front)->observation_count, 3);
}

TEST(Fusion, DeterministicMemory) {
  auto run = [] {
    PrimitiveMemory mem;
    FusionConfig cfg;
    const auto frames = WallSequence();
    std::vector<FusionStats> stats;
    for (int rep = 0; rep < 2; ++rep)
      for (size_t f = 0; f < frames.size(); ++f) stats.push_back(Fuse(&mem, frames[f], ViewAt(0.5 * f + 1.0), cfg).stats);
    return std::make_pair(mem.Snapshot(), stats);
  };
  const auto [a, sa] = run();
  const auto [b, sb] = run();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id);
    EXPECT_TRUE((a[i].coefficients.array() == b[i].coefficients.array()).all());
    ASSERT_EQ(a[i].inliers_world.cols(), b[i].inliers_world.cols());
    EXPECT_TRUE((a[i].inliers_world.array() == b[i].inliers_world.array()).all());
    EXPECT_TRUE((a[i].obb.centre.array() == b[i].obb.centre.array()).all());
    EXPECT_EQ(a[i].observation_count, b[i].observation_count);
    EXPECT_EQ(a[i].last_seen_s, b[i].last_seen_s);
  }
  for (size_t i = 0; i < sa.size(); ++i) {
    EXPECT_EQ(sa[i].added, sb[i].added);
    EXPECT_EQ(sa[i].modified, sb[i].modified);
    EXPECT_EQ(sa[i].removed, sb[i].removed);
  }
}

TEST(Fusion, CompareModelParameters) {
  const ModelTolerances t;
  const Primitive a = WallPatch(0, 2);
  EXPECT_TRUE(CompareModelParameters(a, WallPatch(0.5, 2.5, 0.4, 2.0, 3), t));
  EXPECT_FALSE(CompareModelParameters(a, WallPatch(0, 2, 0.4, 2.0, 3, 0, 2.09), t));  // 8 cm offset
  Primitive tilted = a;
  const double ang = 0.2;  // 11.5 deg > 10 deg
  tilted.coefficients.head<3>() = Eigen::Vector3d(-std::cos(ang), std::sin(ang), 0);
  EXPECT_FALSE(CompareModelParameters(a, tilted, t));
  Primitive flipped = a;  // seen from the back: same plane
  flipped.coefficients = -a.coefficients;
  EXPECT_TRUE(CompareModelParameters(a, flipped, t));

  Primitive c1, c2;
  c1.type = c2.type = PrimitiveType::kCylinder;
  c1.coefficients.resize(7);
  c1.coefficients << 0, 0, 0.5, 0, 0, 1, 0.05;
  c2.coefficients = c1.coefficients;
  EXPECT_TRUE(CompareModelParameters(c1, c2, t));
  c2.coefficients[6] = 0.09;  // radius differs by 4 cm
  EXPECT_FALSE(CompareModelParameters(c1, c2, t));
  c2.coefficients = c1.coefficients;
  c2.coefficients[0] = 0.08;  // parallel axis 8 cm away
  EXPECT_FALSE(CompareModelParameters(c1, c2, t));
  c2.coefficients = c1.coefficients;
  c2.coefficients[2] = 3.0;  // same axis line, elsewhere along it: a model match (the OBB test separates)
  EXPECT_TRUE(CompareModelParameters(c1, c2, t));

  Primitive s1, s2;
  s1.type = s2.type = PrimitiveType::kSphere;
  s1.coefficients = Eigen::Vector4d(1, 1, 1, 0.1);
  s2.coefficients = Eigen::Vector4d(1.03, 1, 1, 0.11);
  EXPECT_TRUE(CompareModelParameters(s1, s2, t));
  s2.coefficients[0] = 1.1;
  EXPECT_FALSE(CompareModelParameters(s1, s2, t));
  EXPECT_FALSE(CompareModelParameters(s1, c1, t));  // types differ
}

// A patch of the face x = 2.01 around (y 0.3, z), half sizes hz along z and hy along y, grid
// `step`, depth noise `sigma`; its model normal tilted by `tilt` [rad] about z, through the points'
// centroid (as a noisy fit gives it).
Primitive FacePatch(double z, double hz, double hy, double step, double sigma, unsigned seed, double tilt = 0) {
  Primitive p = testing::PlanePatch({2.01, 0.3, z}, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), hz, hy, step,
                                    sigma, seed);
  const Eigen::Vector3d n(-std::cos(tilt), std::sin(tilt), 0);
  p.coefficients << n, -n.dot(p.visual_centroid);
  return p;
}

// A strip 3 cm wide and 40 cm long, 1 cm grid, depth noise 8 mm: a handle's or chair leg's face
// at 2-3 m.
Primitive NoisyStrip(double z, double tilt, unsigned seed) { return FacePatch(z, 0.2, 0.015, 0.01, 0.008, seed, tilt); }

TEST(Fusion, PlaneNormalSigmaFollowsTheSpread) {
  // The formula against the spread of least-squares normals over many noisy strips 4 cm x 20 cm,
  // 1 cm grid, 5 mm depth noise.
  double sum_sigma = 0, sum_sq_angle = 0;
  const int runs = 400;
  for (int k = 0; k < runs; ++k) {
    const Primitive s = FacePatch(1.0, 0.1, 0.02, 0.01, 0.005, 100 + k);
    sum_sigma += PlaneNormalSigma(s);
    const Eigen::Matrix3Xd c = s.inliers_world.cast<double>().colwise() - s.visual_centroid;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(c * c.transpose());
    const double angle = std::acos(std::min(1.0, std::abs(es.eigenvectors().col(0).dot(Eigen::Vector3d::UnitX()))));
    sum_sq_angle += angle * angle;
  }
  const double sigma = sum_sigma / runs, measured = std::sqrt(sum_sq_angle / runs);
  std::printf("strip: PlaneNormalSigma %.4f rad, least-squares normals' RMS angle %.4f rad\n", sigma, measured);
  EXPECT_GT(sigma, 0.03);  // a few degrees
  EXPECT_NEAR(sigma / measured, 1.0, 0.25);
  // 3 cm wide with 8 mm noise: the width hardly exceeds the noise, the normal is barely known.
  EXPECT_GT(PlaneNormalSigma(NoisyStrip(1.0, 0, 1)), 0.2);
  // A 1 m square with the same noise: a well known normal.
  const Primitive wide = FacePatch(1.0, 0.5, 0.5, 0.05, 0.008, 7);
  EXPECT_LT(PlaneNormalSigma(wide), 0.005);
  Primitive unknown = wide;
  unknown.obb.variance_m2.setZero();  // a box read from JSON
  EXPECT_EQ(PlaneNormalSigma(unknown), 0.0);
  Primitive sphere;
  sphere.type = PrimitiveType::kSphere;
  EXPECT_EQ(PlaneNormalSigma(sphere), 0.0);
}

TEST(Fusion, NoisyStripsMatchWithinTheirNormalsUncertainty) {
  // Two pieces of one strip, their fitted normals 16 degrees apart (each 8 off): beyond the fixed
  // 10 degrees, within 3 combined standard deviations (capped at plane_angle_max_rad, 28.6).
  const double tilt = 8 * M_PI / 180;
  const Primitive a = NoisyStrip(0.8, tilt, 1), b = NoisyStrip(1.1, -tilt, 2);
  ModelTolerances t;
  EXPECT_GT(t.plane_angle_sigmas * std::hypot(PlaneNormalSigma(a), PlaneNormalSigma(b)), 2 * tilt);
  EXPECT_TRUE(CompareModelParameters(a, b, t));
  ModelTolerances fixed;
  fixed.plane_angle_sigmas = 0;  // the fixed tolerance alone
  EXPECT_FALSE(CompareModelParameters(a, b, fixed));
  // The cap: 40 degrees apart never match, however uncertain.
  EXPECT_FALSE(CompareModelParameters(NoisyStrip(0.8, 20 * M_PI / 180, 1), NoisyStrip(1.1, -20 * M_PI / 180, 2), t));
  // The offset test is unchanged: the same strips 2 cm apart (a handle face over its front).
  Primitive proud = b;
  proud.inliers_world.row(0).array() -= 0.02f;
  FinalizeGeometry(&proud);
  proud.coefficients[3] = -proud.coefficients.head<3>().dot(proud.visual_centroid);
  EXPECT_FALSE(CompareModelParameters(a, proud, t));
  // Wide faces with the same 16 degrees between their normals: well known normals, no match.
  EXPECT_FALSE(CompareModelParameters(FacePatch(1.0, 0.5, 0.5, 0.05, 0.008, 3, tilt),
                                      FacePatch(1.2, 0.5, 0.5, 0.05, 0.008, 4, -tilt), t));
}

// plane_offset_sigmas: two noisy strips of one face, 50 cm apart, their planes 4 degrees off each
// way: each centroid lies 3 cm off the other's plane, which only the strips' uncertainty explains.
// With the extension they match; off (the default) they do not. A well known wall and a strip on
// it gain nothing (the wall's normal bounds the widening), so the strip's tilted plane still fails.
TEST(Fusion, PlaneOffsetWithinTheNormalsUncertainty) {
  auto moved = [](Primitive p, double dx, double dy) {
    p.inliers_world.row(0).array() += static_cast<float>(dx);
    p.inliers_world.row(1).array() += static_cast<float>(dy);
    FinalizeGeometry(&p);
    p.coefficients[3] = -p.coefficients.head<3>().dot(p.visual_centroid);
    return p;
  };
  const Primitive a = NoisyStrip(1.0, 4 * M_PI / 180, 5);
  const Primitive b = moved(NoisyStrip(1.3, -4 * M_PI / 180, 6), 0, 0.4);
  ModelTolerances t;
  EXPECT_EQ(t.plane_offset_sigmas, 0.0);
  EXPECT_FALSE(CompareModelParameters(a, b, t));
  t.plane_offset_sigmas = 3;
  EXPECT_TRUE(CompareModelParameters(a, b, t));
  EXPECT_TRUE(CompareModelParameters(b, a, t));
  const Primitive wall = FacePatch(1.0, 0.5, 0.5, 0.05, 0.008, 7);
  EXPECT_FALSE(CompareModelParameters(wall, b, t));
}

TEST(Fusion, RefitRecoversSphereAndCylinder) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.001);
  std::uniform_real_distribution<double> uni(-1, 1);
  Primitive s;
  s.type = PrimitiveType::kSphere;
  s.coefficients = Eigen::Vector4d(0.52, -0.29, 1.03, 0.13);  // off by a few cm
  s.inliers_world.resize(3, 400);
  const Eigen::Vector3d c(0.5, -0.3, 1.0);
  for (int i = 0; i < 400; ++i) {
    Eigen::Vector3d d(uni(rng), uni(rng), std::abs(uni(rng)));
    s.inliers_world.col(i) = (c + (0.1 + noise(rng)) * d.normalized()).cast<float>();
  }
  EXPECT_TRUE(RefitModel(&s));
  std::printf("sphere refit: c=(%.4f %.4f %.4f) r=%.4f\n", s.coefficients[0], s.coefficients[1], s.coefficients[2], s.coefficients[3]);
  EXPECT_NEAR((s.coefficients.head<3>() - c).norm(), 0, 2e-3);
  EXPECT_NEAR(s.coefficients[3], 0.1, 2e-3);

  Primitive y;
  y.type = PrimitiveType::kCylinder;
  y.coefficients.resize(7);
  y.coefficients << 0.02, 0.01, 0.3, 0, 0, 1, 0.06;  // true: axis through origin, r = 0.04
  y.inliers_world.resize(3, 300);
  for (int i = 0; i < 300; ++i) {
    const double a = 0.5 * M_PI * uni(rng), z = 0.5 + 0.2 * uni(rng);
    y.inliers_world.col(i) = Eigen::Vector3f(float((0.04 + noise(rng)) * std::cos(a)), float((0.04 + noise(rng)) * std::sin(a)), float(z));
  }
  EXPECT_TRUE(RefitModel(&y));
  std::printf("cylinder refit: p=(%.4f %.4f %.4f) r=%.4f\n", y.coefficients[0], y.coefficients[1], y.coefficients[2], y.coefficients[6]);
  EXPECT_NEAR(y.coefficients[6], 0.04, 2e-3);
  EXPECT_NEAR(y.coefficients.head<2>().norm(), 0, 3e-3);
  EXPECT_NEAR(y.coefficients[2], 0.5, 0.02);
}

TEST(Fusion, VoxelDownsampleIsBoundedAndOrdered) {
  const Primitive a = WallPatch(0, 2);
  Eigen::Matrix3Xf twice(3, 2 * a.inliers_world.cols());
  twice << a.inliers_world, a.inliers_world;
  const Eigen::Matrix3Xf d = VoxelDownsample(twice, 0.02);
  EXPECT_EQ(d.cols(), a.inliers_world.cols());  // grid spacing 5 cm > voxel: one point per voxel
  EXPECT_TRUE((VoxelDownsample(twice, 0.02).array() == d.array()).all());
  EXPECT_LT(VoxelDownsample(twice, 0.2).cols(), a.inliers_world.cols() / 10);
}

// Against a plain map of voxels: the same centroids (summed in double in point order), in key
// order, non-finite points skipped; thousands of voxels, so the hash table grows several times.
TEST(Fusion, VoxelDownsampleMatchesAMapOfVoxels) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);
  Eigen::Matrix3Xf pts(3, 20000);
  for (Eigen::Index i = 0; i < pts.cols(); ++i) pts.col(i) << u(rng), u(rng), 0.2f * u(rng);
  pts(1, 5) = std::numeric_limits<float>::quiet_NaN();
  pts(2, 17) = std::numeric_limits<float>::infinity();
  const double voxel = 0.05;
  std::map<std::array<int64_t, 3>, std::pair<Eigen::Vector3d, int>> reference;
  for (Eigen::Index i = 0; i < pts.cols(); ++i) {
    if (!pts.col(i).allFinite()) continue;
    std::array<int64_t, 3> cell;
    for (int a = 0; a < 3; ++a) cell[a] = static_cast<int64_t>(std::floor(pts(a, i) / voxel));
    auto& [sum, n] = reference.try_emplace(cell, Eigen::Vector3d::Zero(), 0).first->second;
    sum += pts.col(i).cast<double>();
    ++n;
  }
  const Eigen::Matrix3Xf d = VoxelDownsample(pts, voxel);
  ASSERT_EQ(d.cols(), static_cast<Eigen::Index>(reference.size()));
  ASSERT_GT(d.cols(), 4000);
  Eigen::Index k = 0;
  for (const auto& [cell, acc] : reference) {
    const Eigen::Vector3f expected = (acc.first / static_cast<double>(acc.second)).cast<float>();
    EXPECT_TRUE((d.col(k).array() == expected.array()).all()) << "voxel " << k;
    ++k;
  }
}

TEST(FusionConfig, ReadValidateAndUnknownKeys) {
  ConfigReader r(YAML::Load("{fusion: {lambda_o: 0.8, merge_covering: false, respect_frame_splits: false, "
                            "tolerances: {plane_angle_rad: 0.1}}}"),
                 "f.yaml");
  FusionConfig c;
  ConfigReader f = r.Child("fusion");
  Read(f, &c);
  r.Finish();
  EXPECT_EQ(c.lambda_o, 0.8);
  EXPECT_EQ(c.lambda_p, 0.3);
  EXPECT_FALSE(c.merge_covering);
  EXPECT_FALSE(c.respect_frame_splits);
  EXPECT_TRUE(FusionConfig{}.respect_frame_splits);
  EXPECT_EQ(c.tolerances.plane_angle_rad, 0.1);
  EXPECT_EQ(r.Resolved()["fusion"]["eps_m"].as<double>(), 0.05);
  EXPECT_TRUE(Validate(FusionConfig{}).empty());

  ConfigReader bad(YAML::Load("{fusion: {lambda_p: 0.9}}"), "bad.yaml");
  ConfigReader fb = bad.Child("fusion");
  FusionConfig cb;
  EXPECT_THROW(Read(fb, &cb), ConfigError);  // lambda_p >= lambda_o
  ConfigReader typo(YAML::Load("{fusion: {lamda_o: 0.5}}"), "typo.yaml");
  ConfigReader ft = typo.Child("fusion");
  FusionConfig ct;
  Read(ft, &ct);
  EXPECT_THROW(typo.Finish(), ConfigError);
  FusionConfig neg;
  neg.eps_m = -1;
  neg.merge_voxel_m = 0;
  neg.consolidate_radius_m = 0;
  neg.consolidate_min_overlap = 1;
  neg.tolerances.plane_angle_sigmas = -1;
  neg.tolerances.plane_angle_max_rad = 2;
  EXPECT_EQ(Validate(neg).size(), 6u);
  EXPECT_FALSE(FusionConfig{}.consolidate);
}

}  // namespace
}  // namespace primscene::perception
