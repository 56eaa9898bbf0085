#include "primscene/perception/eval/surface_match.h"

#include <gtest/gtest.h>

namespace primscene::perception {
namespace {

Primitive Plane(Eigen::Vector3d n) {
  Primitive p;
  p.type = PrimitiveType::kPlane;
  p.coefficients = Eigen::VectorXd(4);
  p.coefficients << n.normalized(), 0;
  return p;
}
Primitive Cylinder(double r) {
  Primitive p;
  p.type = PrimitiveType::kCylinder;
  p.coefficients = Eigen::VectorXd::Zero(7);
  p.coefficients(5) = 1;
  p.coefficients(6) = r;
  return p;
}

TEST(MatchSurfaces, CountsTypeParametersAndSupport) {
  // Surface 2: a plane, 1000 points, 600 on primitive 0 (a plane 1 deg off): matched.
  // Surface 3: a cylinder r 0.05, 1000 points, 700 on primitive 1 (r 0.058): radius off by 8 mm.
  // Surface 4: a plane, 1000 points, 400 on primitive 0 and 400 on primitive 2: no half.
  // Surface 5: 300 points: not judged.
  std::vector<uint32_t> labels;
  std::vector<int> owner;
  auto add = [&](uint32_t label, int count, int primitive) {
    for (int i = 0; i < count; ++i) {
      labels.push_back(label);
      owner.push_back(primitive);
    }
  };
  add(2, 600, 0);
  add(2, 400, -1);
  add(3, 700, 1);
  add(3, 300, -1);
  add(4, 400, 0);
  add(4, 400, 2);
  add(4, 200, -1);
  add(5, 300, 0);
  const double one_deg = M_PI / 180;
  std::vector<Primitive> prims = {Plane({std::sin(one_deg), 0, std::cos(one_deg)}), Cylinder(0.058),
                                  Plane({0, 0, 1})};
  std::map<uint32_t, SurfaceTruth> truth;
  truth[2] = {PrimitiveType::kPlane, {0, 0, -1}, 0, 0};  // sign of the normal does not matter
  truth[3] = {PrimitiveType::kCylinder, Eigen::Vector3d::Zero(), 0.05, 0};
  truth[4] = {PrimitiveType::kPlane, {0, 0, 1}, 0, 0};
  truth[5] = {PrimitiveType::kPlane, {0, 0, 1}, 0, 0};
  const auto r = MatchSurfaces(labels, owner, prims, truth);
  ASSERT_EQ(r.judged, 3);
  EXPECT_EQ(r.matched, 1);
  EXPECT_TRUE(r.surfaces[0].matched);
  EXPECT_TRUE(r.surfaces[1].right_type);
  EXPECT_FALSE(r.surfaces[1].parameters_ok);
  EXPECT_FALSE(r.surfaces[2].matched);
  EXPECT_EQ(r.surfaces[2].best_count, 400);
  EXPECT_NEAR(r.Rate(), 1.0 / 3, 1e-12);
  // With a looser radius tolerance the cylinder matches too.
  SurfaceMatchConfig loose;
  loose.max_radius_m = 0.01;
  EXPECT_EQ(MatchSurfaces(labels, owner, prims, truth, loose).matched, 2);
}

TEST(MatchSurfaces, EmptyInput) {
  const auto r = MatchSurfaces({}, {}, {}, {});
  EXPECT_EQ(r.judged, 0);
  EXPECT_EQ(r.Rate(), 0.0);
}

}  // namespace
}  // namespace primscene::perception
