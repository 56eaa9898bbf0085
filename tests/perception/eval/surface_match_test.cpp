#include "primscene/perception/eval/surface_match.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <utility>

namespace primscene::perception {
namespace {

// A primitive of `type` with `coefficients` (the rest of its fields as default).
Primitive Shape(PrimitiveType type, Eigen::VectorXd coefficients) {
  Primitive p;
  p.type = type;
  p.coefficients = std::move(coefficients);
  return p;
}
Primitive Plane(Eigen::Vector3d n) {
  Eigen::VectorXd k(4);
  k << n.normalized(), 0;
  return Shape(PrimitiveType::kPlane, k);
}
// A cylinder or a cone along z through the origin: its radius or its half-angle last.
Primitive Axial(PrimitiveType type, double last) {
  Eigen::VectorXd k = Eigen::VectorXd::Zero(7);
  k(5) = 1;
  k(6) = last;
  return Shape(type, k);
}
Primitive Cylinder(double r) { return Axial(PrimitiveType::kCylinder, r); }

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
  // IoU over the frame's points: primitive 0 holds 600 + 400 + 300 points (surface 5 is not judged
  // but its points are primitive 0's); surface 4's best is primitive 2 (400 / 1000), not 0 (400 / 1900).
  EXPECT_NEAR(r.surfaces[0].iou, 600.0 / 1700, 1e-12);
  EXPECT_NEAR(r.surfaces[1].iou, 0.7, 1e-12);
  EXPECT_NEAR(r.surfaces[2].iou, 0.4, 1e-12);
  EXPECT_NEAR(r.MeanIou(), (600.0 / 1700 + 0.7 + 0.4) / 3, 1e-12);
  // With a looser radius tolerance the cylinder matches too.
  SurfaceMatchConfig loose;
  loose.max_radius_m = 0.01;
  EXPECT_EQ(MatchSurfaces(labels, owner, prims, truth, loose).matched, 2);
}

Primitive Sphere(double r) {
  Eigen::VectorXd k = Eigen::VectorXd::Zero(4);
  k(3) = r;
  return Shape(PrimitiveType::kSphere, k);
}
Primitive Cone(double half_angle_rad) { return Axial(PrimitiveType::kCone, half_angle_rad); }

// The rule at each of its edges: 500 points judged, 499 not; exactly half held is enough; a plane
// 1.99 deg off matches, 2.01 deg not; a radius 4.9 mm off matches, 5.1 mm not (spheres as
// cylinders); a cone's half-angle within 3 deg; a primitive of another type never; and of two
// primitives holding half each, the surface is matched when either is right.
TEST(MatchSurfaces, EachToleranceAtItsEdge) {
  const double deg = M_PI / 180;
  struct Case {
    const char* what;
    int points, held;
    Primitive primitive;
    SurfaceTruth truth;
    bool judged, matched;
  };
  const SurfaceTruth plane{PrimitiveType::kPlane, {0, 0, 1}, 0, 0};
  const SurfaceTruth sphere{PrimitiveType::kSphere, Eigen::Vector3d::Zero(), 0.05, 0};
  const SurfaceTruth cylinder{PrimitiveType::kCylinder, Eigen::Vector3d::Zero(), 0.05, 0};
  const SurfaceTruth cone{PrimitiveType::kCone, Eigen::Vector3d::Zero(), 0, 20 * deg};
  const std::vector<Case> cases = {
      {"499 points", 499, 499, Plane({0, 0, 1}), plane, false, false},
      {"500 points", 500, 500, Plane({0, 0, 1}), plane, true, true},
      {"exactly half", 1000, 500, Plane({0, 0, 1}), plane, true, true},
      {"just under half", 1000, 499, Plane({0, 0, 1}), plane, true, false},
      {"plane 1.99 deg", 1000, 900, Plane({std::sin(1.99 * deg), 0, std::cos(1.99 * deg)}), plane, true, true},
      {"plane 2.01 deg", 1000, 900, Plane({std::sin(2.01 * deg), 0, std::cos(2.01 * deg)}), plane, true, false},
      {"sphere 4.9 mm", 1000, 900, Sphere(0.0549), sphere, true, true},
      {"sphere 5.1 mm", 1000, 900, Sphere(0.0449), sphere, true, false},
      {"cylinder 4.9 mm", 1000, 900, Cylinder(0.0451), cylinder, true, true},
      {"cone 2.9 deg", 1000, 900, Cone(22.9 * deg), cone, true, true},
      {"cone 3.1 deg", 1000, 900, Cone(16.9 * deg), cone, true, false},
      {"cylinder for a plane", 1000, 900, Cylinder(0.05), plane, true, false},
      {"plane for a sphere", 1000, 900, Plane({0, 0, 1}), sphere, true, false},
  };
  for (const Case& c : cases) {
    std::vector<uint32_t> labels(static_cast<size_t>(c.points), 7);
    std::vector<int> owner(static_cast<size_t>(c.points), -1);
    std::fill(owner.begin(), owner.begin() + c.held, 0);
    const auto r = MatchSurfaces(labels, owner, {c.primitive}, {{7, c.truth}});
    EXPECT_EQ(r.judged, c.judged ? 1 : 0) << c.what;
    EXPECT_EQ(r.matched, c.matched ? 1 : 0) << c.what;
    if (c.judged) {
      EXPECT_EQ(r.surfaces[0].right_type, c.primitive.type == c.truth.type) << c.what;
    }
  }
  // Half each: a cylinder (index 0) and the right plane (index 1), then the reverse.
  for (const bool plane_first : {false, true}) {
    std::vector<uint32_t> labels(1000, 7);
    std::vector<int> owner(1000, plane_first ? 1 : 0);
    std::fill(owner.begin(), owner.begin() + 500, plane_first ? 0 : 1);
    const std::vector<Primitive> prims = plane_first ? std::vector<Primitive>{Plane({0, 0, 1}), Cylinder(0.05)}
                                                     : std::vector<Primitive>{Cylinder(0.05), Plane({0, 0, 1})};
    const auto r = MatchSurfaces(labels, owner, prims, {{7, plane}});
    ASSERT_EQ(r.judged, 1);
    EXPECT_EQ(r.matched, 1) << "plane first " << plane_first;
    EXPECT_EQ(r.surfaces[0].best_primitive, plane_first ? 0 : 1);
    EXPECT_EQ(r.surfaces[0].best_count, 500);
  }
}

TEST(MatchSurfaces, IouSeesMergedSurfaces) {
  // Two coplanar fronts, 1000 points each. One plane over both matches both, at IoU 1/2 each; one
  // plane per front gives IoU 1.
  std::vector<uint32_t> labels(2000);
  std::vector<int> merged(2000, 0), apart(2000);
  for (int i = 0; i < 2000; ++i) {
    labels[i] = i < 1000 ? 2 : 3;
    apart[i] = i < 1000 ? 0 : 1;
  }
  const std::vector<Primitive> prims = {Plane({0, 0, 1}), Plane({0, 0, 1})};
  std::map<uint32_t, SurfaceTruth> truth;
  truth[2] = truth[3] = {PrimitiveType::kPlane, {0, 0, 1}, 0, 0};
  const auto one = MatchSurfaces(labels, merged, prims, truth);
  EXPECT_EQ(one.matched, 2);
  EXPECT_NEAR(one.MeanIou(), 0.5, 1e-12);
  const auto two = MatchSurfaces(labels, apart, prims, truth);
  EXPECT_EQ(two.matched, 2);
  EXPECT_NEAR(two.MeanIou(), 1.0, 1e-12);
}

TEST(MatchSurfaces, EmptyInput) {
  const auto r = MatchSurfaces({}, {}, {}, {});
  EXPECT_EQ(r.judged, 0);
  EXPECT_EQ(r.Rate(), 0.0);
}

TEST(VisibleShapes, StripWidthFromTheMiddleEigenvalueAndNormalFromTheSmallest) {
  // Label 2: a vertical strip 0.5 m long and 0.04 m high, 3 m from the origin, seen as a 101 x 21
  // grid (a uniform strip: sqrt(12 * lambda_2) is its height up to the grid's discreteness).
  // Label 3: a 0.3 x 0.2 m patch tilted 30 degrees. Label 4: two points. NaN points and label 0
  // are skipped.
  LabelledCloud cloud;
  std::vector<uint32_t> labels;
  auto add = [&](uint32_t label, const Eigen::Vector3f& x) {
    LabelledPoint p;
    p.getVector3fMap() = x;
    cloud.push_back(p);
    labels.push_back(label);
  };
  for (int i = 0; i <= 100; ++i)
    for (int j = 0; j <= 20; ++j) add(2, Eigen::Vector3f(3.0f, 0.005f * i, 0.002f * j));
  const Eigen::Vector3f a(std::cos(0.5236f), 0, std::sin(0.5236f)), b(0, 1, 0);
  for (int i = 0; i <= 60; ++i)
    for (int j = 0; j <= 40; ++j) add(3, Eigen::Vector3f(1, 1, 1) + 0.005f * i * a + 0.005f * j * b);
  add(4, Eigen::Vector3f(0, 0, 0));
  add(4, Eigen::Vector3f(1, 0, 0));
  add(2, Eigen::Vector3f(NAN, 0, 0));
  add(0, Eigen::Vector3f(3, 0, 5));
  const auto s = VisibleShapes(labels, cloud);
  ASSERT_EQ(s.size(), 3u);
  // A grid of k + 1 samples over a side of length L has variance L^2 (k + 2) / (12 k).
  EXPECT_NEAR(s.at(2).width_m, 0.04 * std::sqrt(22.0 / 20), 1e-5);
  EXPECT_NEAR(s.at(3).width_m, 0.2 * std::sqrt(42.0 / 40), 1e-5);
  EXPECT_EQ(s.at(4).width_m, 0.0);
  EXPECT_EQ(s.at(2).points, 101 * 21);  // the NaN point is not counted
  EXPECT_EQ(s.at(4).points, 2);
  // The least-squares planes: x = 3 for the strip, a x b for the tilted patch; none for two points.
  EXPECT_NEAR(std::abs(s.at(2).plane_normal.x()), 1.0, 1e-9);
  EXPECT_NEAR(std::abs(s.at(3).plane_normal.dot(a.cross(b).normalized().cast<double>())), 1.0, 1e-6);
  EXPECT_EQ(s.at(4).plane_normal, Eigen::Vector3d::Zero());
}

TEST(VisibleShapes, TrimmedPlaneDropsOutliersThatTiltTheLeastSquaresPlane) {
  // A 0.2 x 0.2 m patch on z = 1 with +-1 mm of alternating offsets, and a row of 40 strays 10 cm
  // above one edge (a depth edge's pixels on the surface's label): they tilt the least-squares
  // plane by degrees; the trimmed refit leaves them out.
  LabelledCloud cloud;
  std::vector<uint32_t> labels;
  auto add = [&](float x, float y, float z) {
    LabelledPoint p;
    p.getVector3fMap() = Eigen::Vector3f(x, y, z);
    cloud.push_back(p);
    labels.push_back(7);
  };
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j) add(0.005f * i, 0.005f * j, 1.0f + ((i + j) % 2 ? 0.001f : -0.001f));
  for (int j = 0; j < 40; ++j) add(0.2f, 0.005f * j, 1.1f);
  const auto untrimmed = VisibleShapes(labels, cloud, 0).at(7);
  const auto trimmed = VisibleShapes(labels, cloud).at(7);
  auto tilt_deg = [](const Eigen::Vector3d& n) { return std::acos(std::min(1.0, std::abs(n.z()))) * 180 / M_PI; };
  EXPECT_GT(tilt_deg(untrimmed.plane_normal), 2.0);
  EXPECT_EQ(untrimmed.trimmed_plane_normal, untrimmed.plane_normal);  // 0 sigmas: no trimming
  EXPECT_EQ(trimmed.plane_normal, untrimmed.plane_normal);
  EXPECT_LT(tilt_deg(trimmed.trimmed_plane_normal), 0.1);
}

TEST(VisibleShapes, InverseRangePlaneIsUnbiasedWhereTheNoiseRunsAlongTheRays) {
  // A strip 2 cm wide and 40 cm long, 2 m from the sensor at the origin and turned 60 deg from
  // facing it about its long side (a handle's face, a plinth seen from above), 20000 points with
  // 6 mm Gaussian noise along their rays (a structured-light sensor at 2 m). The orthogonal
  // least-squares plane takes the noise's scatter along the rays for the surface's own and tilts
  // by tens of degrees; the fit in inverse range stays within a fraction of one.
  const double turn = 60 * M_PI / 180;
  const Eigen::Vector3d n(std::sin(turn), 0, -std::cos(turn));  // facing the sensor, 60 deg off
  const Eigen::Vector3d across(std::cos(turn), 0, std::sin(turn)), along(0, 1, 0), centre(0, 0, 2);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  std::normal_distribution<double> noise(0, 0.006);
  LabelledCloud cloud;
  std::vector<uint32_t> labels;
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d x = centre + 0.02 * unit(rng) * across + 0.4 * unit(rng) * along;
    const Eigen::Vector3d noisy = x + noise(rng) * x.normalized();
    LabelledPoint p;
    p.getVector3fMap() = noisy.cast<float>();
    cloud.push_back(p);
    labels.push_back(9);
    points.push_back(noisy);
  }
  const Eigen::Vector3d sensor = Eigen::Vector3d::Zero();
  const VisibleShape shape = VisibleShapes(labels, cloud, 0, &sensor).at(9);
  auto off_deg = [&](const Eigen::Vector3d& m) { return std::acos(std::min(1.0, std::abs(m.dot(n)))) * 180 / M_PI; };
  EXPECT_GT(off_deg(shape.plane_normal), 10.0);
  EXPECT_LT(off_deg(shape.range_plane_normal), 0.5);
  std::printf("strip 2 cm x 40 cm at 2 m, turned 60 deg: orthogonal fit %.2f deg off, inverse range %.3f deg\n",
              off_deg(shape.plane_normal), off_deg(shape.range_plane_normal));
  // The plane itself, n . x = d with n away from the sensor: through the strip's centre.
  const Eigen::Vector4d plane = InverseRangePlane(points, sensor);
  EXPECT_NEAR(plane.head<3>().norm(), 1.0, 1e-12);
  EXPECT_GT(plane.head<3>().dot(centre), 0);
  EXPECT_NEAR(plane.head<3>().dot(centre), plane(3), 0.001);
  // Without a sensor centre there is none; points in one line (rays in one plane) fix no plane.
  EXPECT_EQ(VisibleShapes(labels, cloud, 0).at(9).range_plane_normal, Eigen::Vector3d::Zero());
  EXPECT_EQ(InverseRangePlane({{0, 0, 1}, {0.1, 0, 1}, {0.2, 0, 1}, {0.3, 0, 1}}, sensor), Eigen::Vector4d::Zero());
  EXPECT_EQ(InverseRangePlane({{0, 0, 1}, {0.1, 0, 1}}, sensor), Eigen::Vector4d::Zero());
}

// The sensor model's lateral noise, imitated on one strip: every pixel p of a band around it takes
// the depth of the source s = p + delta (delta = round(N(0, 0.9)) px in u and in v) along its own
// ray, and shows the strip when s lies on it. The strip: 12 px by 200 px of a plane 2 m ahead,
// turned 70 deg from facing the camera about the image's x axis (a drawer's top seen from the
// front); 1 mm of axial noise. Least squares in inverse depth over the pixels that show the strip
// flattens its depth slope (attenuated by var(s) / (var(s) + var(delta))); ShiftCorrectedPlane,
// given delta's variance, does not. Over pixels cut at fixed places instead (the strip's interior,
// every source within 3 px on it) there is no attenuation to remove and the plain fit is the right one.
TEST(ShiftCorrectedPlane, RemovesTheLateralShiftsAttenuationOfAStripsSlope) {
  Intrinsics K;
  K.fx_px = K.fy_px = 570;
  K.cx_px = 319.5;
  K.cy_px = 239.5;
  K.width_px = 640;
  K.height_px = 480;
  const double turn = 70 * M_PI / 180;
  const Eigen::Vector3d n(0, std::sin(turn), -std::cos(turn));
  const double d = n.dot(Eigen::Vector3d(0, 0, 2));
  auto depth = [&](int u, int v) { return d / n.dot(K.Backproject(u, v, 1.0)); };
  const int u0 = 220, u1 = 420, v0 = 234, v1 = 246;  // the strip: [u0, u1) x [v0, v1)
  auto on_strip = [&](int u, int v) { return u >= u0 && u < u1 && v >= v0 && v < v1; };
  const double sigma = 0.9;
  double variance = 0;  // E[round(N(0, sigma))^2]
  for (int k = 1; k <= 10; ++k)
    variance += 2.0 * k * k * 0.5 * (std::erfc((k - 0.5) / (sigma * std::sqrt(2.0))) - std::erfc((k + 0.5) / (sigma * std::sqrt(2.0))));
  std::mt19937_64 rng(11);
  std::normal_distribution<double> shift(0, sigma), axial(0, 0.001);
  std::vector<ShiftedPixel> shown, interior;
  for (int v = v0 - 6; v < v1 + 6; ++v)
    for (int u = u0 - 6; u < u1 + 6; ++u) {
      const int su = u + static_cast<int>(std::lround(shift(rng))), sv = v + static_cast<int>(std::lround(shift(rng)));
      if (!on_strip(su, sv)) continue;
      const ShiftedPixel p{static_cast<double>(u), static_cast<double>(v), depth(su, sv) + axial(rng), variance};
      shown.push_back(p);
      if (u >= u0 + 3 && u < u1 - 3 && v >= v0 + 3 && v < v1 - 3) interior.push_back(p);
    }
  auto off_deg = [&](const Eigen::Vector4d& plane) {
    return std::acos(std::min(1.0, std::abs(plane.head<3>().dot(n)))) * 180 / M_PI;
  };
  auto without_shifts = [](std::vector<ShiftedPixel> pixels) {
    for (auto& p : pixels) p.shift_variance_px2 = 0;
    return pixels;
  };
  const Eigen::Vector4d plain = ShiftCorrectedPlane(without_shifts(shown), K), corrected = ShiftCorrectedPlane(shown, K);
  const Eigen::Vector4d interior_plain = ShiftCorrectedPlane(without_shifts(interior), K);
  const Eigen::Vector4d interior_corrected = ShiftCorrectedPlane(interior, K);
  std::printf("strip 12 x 200 px at 2 m, turned 70 deg, %zu pixels: inverse depth %.2f deg off, shift-corrected %.2f; "
              "its interior (%zu): %.2f and %.2f\n",
              shown.size(), off_deg(plain), off_deg(corrected), interior.size(), off_deg(interior_plain),
              off_deg(interior_corrected));
  EXPECT_GT(off_deg(plain), 1.0);
  EXPECT_LT(off_deg(corrected), 0.3);
  EXPECT_LT(off_deg(interior_plain), 0.5);
  EXPECT_GT(off_deg(interior_corrected), 1.0);
  // n . x = d with n away from the camera, through the strip.
  EXPECT_NEAR(corrected.head<3>().norm(), 1.0, 1e-12);
  const Eigen::Vector3d middle = K.Backproject(320, 240, depth(320, 240));
  EXPECT_GT(corrected.head<3>().dot(middle), 0);
  EXPECT_NEAR(corrected.head<3>().dot(middle), corrected(3), 0.005);
  // The plain fit in inverse depth is InverseRangePlane's plane (another weighting of the same
  // linear model): on noise-free pixels both are exact.
  std::vector<ShiftedPixel> exact;
  for (int v = v0; v < v1; ++v)
    for (int u = u0; u < u1; ++u) exact.push_back({static_cast<double>(u), static_cast<double>(v), depth(u, v), 0});
  EXPECT_LT(off_deg(ShiftCorrectedPlane(exact, K)), 1e-6);
  // No plane: fewer than 3 pixels, one row of them, a bad depth, a strip no wider than its shifts.
  EXPECT_EQ(ShiftCorrectedPlane({exact[0], exact[1]}, K), Eigen::Vector4d::Zero());
  EXPECT_EQ(ShiftCorrectedPlane(std::vector<ShiftedPixel>(exact.begin(), exact.begin() + (u1 - u0)), K), Eigen::Vector4d::Zero());
  std::vector<ShiftedPixel> bad = exact;
  bad[5].depth_m = std::nan("");
  EXPECT_EQ(ShiftCorrectedPlane(bad, K), Eigen::Vector4d::Zero());
  bad = exact;
  for (auto& p : bad) p.shift_variance_px2 = 100;  // var(v) of the 12 rows is 143 / 12
  EXPECT_EQ(ShiftCorrectedPlane(bad, K), Eigen::Vector4d::Zero());
}

TEST(OwnRadii, FitsTheRadiusOfACylinderArcAcrossItsAxisAndOfASphereCap) {
  // Label 5: a 90-degree arc of a cylinder of radius 0.05 m about the axis (1, 1, 0) through
  // (0.5, 0, 1), with +-2 mm alternating radial offsets (mean zero: the fit's radius is the mean);
  // the truth's axis point is 0.3 m along the axis from the arc and its radius 0.06 m, so the fit
  // has to move. Label 6: a sphere cap, radius 0.04 m about (0, 2, 1), the truth's centre 5 mm
  // off. Label 7: a cylinder with two points (too few); label 8: a plane (not fitted).
  LabelledCloud cloud;
  std::vector<uint32_t> labels;
  auto add = [&](uint32_t label, const Eigen::Vector3d& x) {
    LabelledPoint p;
    p.getVector3fMap() = x.cast<float>();
    cloud.push_back(p);
    labels.push_back(label);
  };
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 1, 0).normalized(), origin(0.5, 0, 1);
  const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
  int k = 0;
  for (int i = 0; i <= 30; ++i)
    for (int j = 0; j <= 20; ++j, ++k) {
      const double a = M_PI / 2 * i / 30, r = 0.05 + (k % 2 ? 0.002 : -0.002);
      add(5, origin + 0.01 * j * axis + r * (std::cos(a) * u + std::sin(a) * v));
    }
  const Eigen::Vector3d centre(0, 2, 1);
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j < 36; ++j) {
      const double polar = 0.6 * i / 20, azimuth = 2 * M_PI * j / 36;
      add(6, centre + 0.04 * Eigen::Vector3d(std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth),
                                             -std::cos(polar)));
    }
  add(7, Eigen::Vector3d(0, 0, 0));
  add(7, Eigen::Vector3d(0, 0, 1));
  for (int i = 0; i < 10; ++i) add(8, Eigen::Vector3d(i, 0, 0));
  std::map<uint32_t, SurfaceTruth> truth;
  truth[5].type = PrimitiveType::kCylinder;
  truth[5].axis = axis;
  truth[5].center = origin + 0.3 * axis;
  truth[5].radius_m = 0.06;
  truth[6].type = PrimitiveType::kSphere;
  truth[6].center = centre + Eigen::Vector3d(0.005, 0, 0);
  truth[6].radius_m = 0.04;
  truth[7] = truth[5];
  truth[8].type = PrimitiveType::kPlane;
  const auto r = OwnRadii(labels, cloud, truth);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_NEAR(r.at(5), 0.05, 2e-4);
  EXPECT_NEAR(r.at(6), 0.04, 1e-5);
  EXPECT_TRUE(OwnRadii(labels, cloud, truth, 1000).empty());  // both below min_points
}

}  // namespace
}  // namespace primscene::perception
