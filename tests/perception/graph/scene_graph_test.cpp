#include "primscene/perception/graph/scene_graph.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "../fusion/fusion_test_util.h"
#include "primscene/perception/graph/frustum.h"

namespace primscene::perception {
namespace {

using testing::MakeObb;
using testing::PlanePatch;

Primitive BoxPrimitive(int id, const Obb& box) {
  Primitive p;
  p.id = id;
  p.type = PrimitiveType::kPlane;
  p.coefficients = Eigen::Vector4d(0, 0, 1, 0);
  p.obb = box;
  return p;
}

Eigen::Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

bool Edge(const Obb& a, const Obb& b, double eps) {
  SceneGraphConfig cfg;
  cfg.eps_m = eps;
  const SceneGraph g = SceneGraph::Build({BoxPrimitive(0, a), BoxPrimitive(1, b)}, cfg);
  return !g.Neighbours(0).empty();
}

TEST(SceneGraph, RotatedBoxesTouchMissByLessThanEpsAndMore) {
  // Two equal boxes rotated by 30 deg about z, placed along their shared local x axis.
  const Eigen::Matrix3d R = Rz(M_PI / 6);
  const Eigen::Vector3d h(0.3, 0.2, 0.1);
  const Obb a = MakeObb({1, 2, 0.5}, R, h);
  auto b_at = [&](double gap) { return MakeObb(a.centre + R.col(0) * (2 * h.x() + gap), R, h); };
  EXPECT_TRUE(Edge(a, b_at(0.0), 0.0));      // touching
  EXPECT_FALSE(Edge(a, b_at(0.01), 0.0));    // 1 cm apart, no eps
  EXPECT_TRUE(Edge(a, b_at(0.04), 0.05));    // misses by less than eps
  EXPECT_TRUE(Edge(a, b_at(0.09), 0.05));    // < 2 eps: each box is extended by eps (eq. 4)
  EXPECT_FALSE(Edge(a, b_at(0.12), 0.05));   // > 2 eps
  // Differently rotated: an axis-aligned box and one turned 45 deg whose corner points at it.
  const Obb c = MakeObb({0, 0, 0}, Eigen::Matrix3d::Identity(), {0.5, 0.5, 0.5});
  auto d_at = [&](double gap) { return MakeObb({0.5 + 0.5 * std::sqrt(2.0) + gap, 0.0, 0.0}, Rz(M_PI / 4), {0.5, 0.5, 0.5}); };
  EXPECT_TRUE(Edge(c, d_at(0.0), 0.0));
  EXPECT_FALSE(Edge(c, d_at(0.02), 0.0));
  EXPECT_TRUE(Edge(c, d_at(0.04), 0.05));
  EXPECT_FALSE(Edge(c, d_at(0.15), 0.05));  // beyond eps + eps*sqrt(2) (the corner's growth)
  // Separated only along an edge-edge cross axis: rods along x and along y, each turned 45 deg
  // about its own length, one 0.15 m above the other; each reaches 0.05 sqrt 2 along z = x cross y,
  // and no face axis separates them (Obb.EdgeEdgeAxisAloneSeparates checks that).
  const Obb e = MakeObb({0, 0, 0}, Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                        {1.0, 0.05, 0.05});
  const Obb f = MakeObb({0, 0, 0.15}, Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitY()).toRotationMatrix() * Rz(M_PI / 2),
                        {1.0, 0.05, 0.05});
  EXPECT_FALSE(Edge(e, f, 0.0));
  EXPECT_TRUE(Edge(e, f, 0.03));
}

// A table (top at z = 0.75) on the floor, a box standing on the table (four side faces and a top),
// a wall standing on the floor, and a tilted ramp lower than the floor that must not be the root.
std::vector<Primitive> TableScene() {
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
  std::vector<Primitive> ps;
  ps.push_back(PlanePatch({0, 0, 0}, X, Y, 3.0, 2.5, 0.1, 0));            // 0 floor
  ps.push_back(PlanePatch({0.5, 0, 0.75}, X, Y, 0.6, 0.4, 0.02, 0));      // 1 table top
  const Eigen::Vector3d bc(0.5, 0.1, 0.87);                               // box 0.2 x 0.16 x 0.24
  ps.push_back(PlanePatch(bc + Eigen::Vector3d(0.1, 0, 0), Y, Z, 0.08, 0.12, 0.01, 0));   // 2 +x face
  ps.push_back(PlanePatch(bc + Eigen::Vector3d(-0.1, 0, 0), Z, Y, 0.12, 0.08, 0.01, 0));  // 3 -x face
  ps.push_back(PlanePatch(bc + Eigen::Vector3d(0, 0.08, 0), Z, X, 0.12, 0.1, 0.01, 0));   // 4 +y face
  ps.push_back(PlanePatch(bc + Eigen::Vector3d(0, -0.08, 0), X, Z, 0.1, 0.12, 0.01, 0));  // 5 -y face
  ps.push_back(PlanePatch(bc + Eigen::Vector3d(0, 0, 0.12), X, Y, 0.1, 0.08, 0.01, 0));   // 6 box top
  ps.push_back(PlanePatch({-2.9, 0, 1.2}, Y, Z, 2.0, 1.2, 0.1, 0));                      // 7 wall
  const Eigen::Vector3d tilt = Eigen::AngleAxisd(0.6, X) * Y;                            // 34 deg
  ps.push_back(PlanePatch({2.0, 5.0, -0.5}, X, tilt, 0.5, 0.3, 0.05, 0));                // 8 ramp
  for (size_t i = 0; i < ps.size(); ++i) ps[i].id = 100 + static_cast<int>(i);
  return ps;
}

TEST(SceneGraph, FloorRootAndSupport) {
  const auto ps = TableScene();
  const SceneGraph g = SceneGraph::Build(ps, SceneGraphConfig{});
  EXPECT_EQ(g.root(), 0);
  for (const auto& s : g.Supports()) std::printf("support: %d on %d\n", g.id(s.supported), g.id(s.support));
  EXPECT_EQ(g.SupportedBy(1), (std::vector<int>{2, 3, 4, 5}));  // the box's side faces rest on the table
  EXPECT_TRUE(g.SupportsOf(6).empty());                          // its top does not
  EXPECT_EQ(g.SupportsOf(7), (std::vector<int>{0}));             // the wall stands on the floor
  EXPECT_TRUE(g.SupportsOf(1).empty());                          // the table top floats (no legs)
  // Edges: box faces touch each other and the table; the floor touches the wall.
  for (int f = 2; f <= 6; ++f) EXPECT_TRUE(std::count(g.Neighbours(f).begin(), g.Neighbours(f).end(), f == 6 ? 2 : 1)) << f;
  EXPECT_TRUE(std::count(g.Neighbours(0).begin(), g.Neighbours(0).end(), 7));
  const auto comps = g.ConnectedComponents();
  std::printf("components: %zu\n", comps.size());
  ASSERT_EQ(comps.size(), 3u);  // {floor, wall}, {table, box}, {ramp}
  EXPECT_EQ(comps[0], (std::vector<int>{0, 7}));
  EXPECT_EQ(comps[1], (std::vector<int>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(comps[2], (std::vector<int>{8}));

  const nlohmann::json j = g.ToJson();
  EXPECT_EQ(j["root"], 100);
  EXPECT_EQ(j["nodes"].size(), ps.size());
  EXPECT_EQ(j["edges"].size(), g.Edges().size());
  EXPECT_EQ(j["supports"].size(), g.Supports().size());
  const std::string dot = g.ToDot();
  EXPECT_NE(dot.find("p100 [label=\"plane 100\", shape=box"), std::string::npos) << dot;
  EXPECT_NE(dot.find("p100 -- p107"), std::string::npos) << dot;
}

TEST(SceneGraph, NoHorizontalPlaneMeansNoRoot) {
  auto ps = TableScene();
  std::vector<Primitive> walls{ps[7], ps[2]};
  EXPECT_EQ(SceneGraph::Build(walls, SceneGraphConfig{}).root(), -1);
  EXPECT_EQ(SceneGraph::Build({}, SceneGraphConfig{}).size(), 0);
  // A small low patch wins eq. (3) as written; floor_min_area_m2 excludes it.
  ps.push_back(PlanePatch({0, 0, -0.2}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), 0.1, 0.05, 0.01, 0));
  EXPECT_EQ(SceneGraph::Build(ps, SceneGraphConfig{}).root(), 9);
  SceneGraphConfig cfg;
  cfg.floor_min_area_m2 = 1.0;
  EXPECT_EQ(SceneGraph::Build(ps, cfg).root(), 0);
}

TEST(SceneGraph, SweepMatchesAllPairs) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pos(0, 5), ext(0.01, 0.4), ang(0, M_PI);
  std::vector<Primitive> ps;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(ang(rng), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(ang(rng), Eigen::Vector3d::UnitX())).toRotationMatrix();
    ps.push_back(BoxPrimitive(i, MakeObb({pos(rng), pos(rng), pos(rng)}, R, {ext(rng), ext(rng), ext(rng)})));
  }
  const SceneGraph g = SceneGraph::Build(ps, SceneGraphConfig{});
  size_t brute = 0;
  for (int a = 0; a < 300; ++a)
    for (int b = a + 1; b < 300; ++b)
      if (ps[a].obb.Intersects(ps[b].obb, 0.05)) {
        ++brute;
        EXPECT_TRUE(std::count(g.Neighbours(a).begin(), g.Neighbours(a).end(), b));
      }
  std::printf("edges: %zu (all-pairs %zu)\n", g.Edges().size(), brute);
  EXPECT_EQ(g.Edges().size(), brute);
}

TEST(SceneGraph, BoxesThatAreNotFiniteMeetNothing) {
  // Every fourth box has a NaN in its centre, extent or rotation (a primitive with a NaN inlier):
  // it gets no edge, the others get exactly the all-pairs edges, and nothing reads out of order.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> pos(0, 2), ext(0.05, 0.4), ang(0, M_PI);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<Primitive> ps;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(ang(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Obb box = MakeObb({pos(rng), pos(rng), pos(rng)}, R, {ext(rng), ext(rng), ext(rng)});
    if (i % 4 == 0) {
      if (i % 12 == 0) box.centre.y() = nan;
      else if (i % 12 == 4) box.half_extents_m.z() = nan;
      else box.rotation(1, 0) = nan;
    }
    ps.push_back(BoxPrimitive(i, box));
  }
  EXPECT_FALSE(ps[0].obb.Intersects(ps[0].obb, 0.05)) << "not even itself";
  const SceneGraph g = SceneGraph::Build(ps, SceneGraphConfig{});
  size_t brute = 0;
  for (int a = 0; a < 200; ++a) {
    if (a % 4 == 0) {
      EXPECT_TRUE(g.Neighbours(a).empty()) << "box " << a;
    }
    for (int b = a + 1; b < 200; ++b)
      if (a % 4 != 0 && b % 4 != 0 && ps[a].obb.Intersects(ps[b].obb, 0.05)) ++brute;
  }
  EXPECT_GT(brute, 100u);
  EXPECT_EQ(g.Edges().size(), brute);
}

CameraView LookAlongX() {
  CameraView v;
  v.intrinsics = Intrinsics::FromFovy(60.0 * M_PI / 180.0, 640, 480);
  v.near_m = 0.2;
  v.far_m = 4.0;
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(1) = Eigen::Vector3d(0, 0, -1);
  R.col(2) = Eigen::Vector3d(1, 0, 0);
  v.T_world_camera.linear() = R;
  return v;
}

TEST(Frustum, CullsBoxesOutsideKeepsPartlyInside) {
  const CameraView v = LookAlongX();
  const Frustum fr(v);
  const Eigen::Vector3d h(0.1, 0.1, 0.1);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  EXPECT_TRUE(fr.MayIntersect(MakeObb({2, 0, 0}, I, h)));     // in front
  EXPECT_FALSE(fr.MayIntersect(MakeObb({-2, 0, 0}, I, h)));   // behind
  EXPECT_FALSE(fr.MayIntersect(MakeObb({5, 0, 0}, I, h)));    // beyond far
  EXPECT_FALSE(fr.MayIntersect(MakeObb({0.05, 0, 0}, I, {0.02, 0.02, 0.02})));  // before near
  // Horizontal half-fov: tan = 320 / fx; at x = 2 the border is at |y| = 2 * 320 / fx.
  const double border = 2 * 320.0 / v.intrinsics.fx_px;
  EXPECT_TRUE(fr.MayIntersect(MakeObb({2, border + 0.05, 0}, I, h)));   // straddles the side plane
  EXPECT_FALSE(fr.MayIntersect(MakeObb({2, border + 0.3, 0}, I, h)));
  EXPECT_TRUE(fr.MayIntersect(MakeObb({2, border + 0.3, 0}, I, h), 0.25));  // margin
  // A huge box around the camera reaches into the frustum.
  EXPECT_TRUE(fr.MayIntersect(MakeObb({0, 0, 0}, I, {10, 10, 10})));
  EXPECT_TRUE(fr.Contains({2, 0, 0}));
  EXPECT_FALSE(fr.Contains({2, border + 0.01, 0}));
  std::vector<Primitive> ps{BoxPrimitive(0, MakeObb({2, 0, 0}, I, h)), BoxPrimitive(1, MakeObb({-2, 0, 0}, I, h))};
  EXPECT_EQ(CullToFrustum(ps, v), (std::vector<int>{0}));
}

}  // namespace
}  // namespace primscene::perception
