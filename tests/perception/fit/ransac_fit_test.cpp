// Known answers: analytic plane, cylinder, sphere and cone with Gaussian noise (sigma 2 mm, seeded),
// normals estimated by preprocess.normals (kd-tree), fitted by fit.ransac.
#include <gtest/gtest.h>
#include <pcl/common/point_tests.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <set>

#include "primscene/perception/fit/ransac_fit.h"
#include "primscene/perception/segment/segmentation.h"
#include "../segment/synthetic_scene.h"

namespace primscene::perception {
namespace {

constexpr double kSigmaM = 0.002;
constexpr double kNormalTolDeg = 1.0;
constexpr double kRadiusTolRel = 0.03;
constexpr double kConeAngleTolDeg = 2.0;
constexpr double kCentroidTolM = 0.005;

struct Known {
  LabelledCloud cloud;
  Eigen::Vector3d sensor;
};

// Orthonormal (u, v) perpendicular to a.
void Basis(const Eigen::Vector3d& a, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  *u = a.unitOrthogonal();
  *v = a.cross(*u);
}

void Add(LabelledCloud* c, const Eigen::Vector3d& p, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, kSigmaM);
  LabelledPoint q;
  q.x = static_cast<float>(p.x() + n(rng));
  q.y = static_cast<float>(p.y() + n(rng));
  q.z = static_cast<float>(p.z() + n(rng));
  q.label = 1;
  c->push_back(q);
}

// The whole cloud as one part: its preprocessing (kd-tree normals; `adjust`, when given, may
// change them before the fit) and the fit's results.
struct FittedPart {
  PreprocessedCloud pre;
  std::vector<FitResult> results;
};
FittedPart FitPart(const LabelledCloud& cloud, const Eigen::Vector3d& sensor, FitConfig fit = {}, uint64_t seed = 7,
                   FitCounts* counts = nullptr, const std::function<void(PreprocessedCloud*)>& adjust = {}) {
  PreprocessConfig pc;
  pc.normals.method = "kdtree";
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = sensor;
  FittedPart f;
  f.pre = Preprocess(cloud, T, {}, pc);
  if (adjust) adjust(&f.pre);
  Segment seg;
  seg.indices = f.pre.valid;
  PrimitiveFitter fitter(f.pre, sensor, fit);
  f.results = fitter.Fit(seg, 0, seed, true, 0, counts);
  return f;
}
std::vector<FitResult> FitAll(const LabelledCloud& cloud, const Eigen::Vector3d& sensor, FitConfig fit = {},
                              uint64_t seed = 7, FitCounts* counts = nullptr) {
  return FitPart(cloud, sensor, fit, seed, counts).results;
}

// Two 7 x 20 cm faces of a box meeting at a convex corner (the planes y = 0 and x = 0), 1600 points.
LabelledCloud BoxCorner() {
  std::mt19937_64 rng(12);
  LabelledCloud cloud;
  std::uniform_real_distribution<double> across(0, 0.07), along(0, 0.2);
  for (int i = 0; i < 1600; ++i) {
    const double s = across(rng), t = along(rng);
    Add(&cloud, i % 2 ? Eigen::Vector3d(s, 0, t) : Eigen::Vector3d(0, s, t), rng);
  }
  return cloud;
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180.0 / M_PI;
}

TEST(RansacFit, PlaneKnownAnswer) {
  std::mt19937_64 rng(1);
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 0.93).normalized(), c(0.2, 0.1, 0.5);
  Eigen::Vector3d u, v;
  Basis(n, &u, &v);
  LabelledCloud cloud;
  std::uniform_real_distribution<double> s(-0.2, 0.2);
  Eigen::Vector3d mean_ideal = Eigen::Vector3d::Zero();  // the patch's centre: noise-free sample mean
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d q = c + s(rng) * u + s(rng) * v;
    mean_ideal += q / 3000.0;
    Add(&cloud, q, rng);
  }
  const auto r = FitAll(cloud, c + n);
  ASSERT_FALSE(r.empty());
  const Primitive& p = r[0].primitive;
  ASSERT_EQ(p.type, PrimitiveType::kPlane);
  const double err = AngleDeg(p.PlaneNormal(), n);
  const double cerr = (p.geometric_centroid - mean_ideal).norm();
  std::printf("[figure] plane: normal error %.3f deg, centroid error %.2f mm, inliers %ld / %zu\n", err, cerr * 1e3,
              static_cast<long>(p.inliers_world.cols()), cloud.size());
  EXPECT_LT(err, kNormalTolDeg);
  EXPECT_LT(cerr, kCentroidTolM);
  EXPECT_GT(p.PlaneNormal().dot(n), 0) << "normal must face the sensor";
}

// fit.ransac.min_plane_aspect: a strip 8 mm wide under 2 mm noise (spread across 2.3 mm vs 2 mm
// thick) is no plane with the check on; a 40 cm patch passes it either way.
TEST(RansacFit, NarrowStripIsRejectedByThePlaneAspectCheck) {
  std::mt19937_64 rng(3);
  const Eigen::Vector3d c(0, 0, 1);
  auto strip = [&](double width) {
    LabelledCloud cloud;
    std::uniform_real_distribution<double> along(-0.2, 0.2), across(-width / 2, width / 2);
    for (int i = 0; i < 1500; ++i) Add(&cloud, c + Eigen::Vector3d(along(rng), across(rng), 0), rng);
    return cloud;
  };
  FitConfig on;
  on.min_plane_aspect = 3.0;
  on.fit_cylinders = on.fit_spheres = on.fit_cones = false;
  FitConfig off = on;
  off.min_plane_aspect = 0.0;
  const LabelledCloud narrow = strip(0.008), wide = strip(0.4);
  const Eigen::Vector3d sensor = c + Eigen::Vector3d(0, 0.3, 1.0);
  EXPECT_FALSE(FitAll(narrow, sensor, off).empty()) << "without the check the strip is a plane";
  EXPECT_TRUE(FitAll(narrow, sensor, on).empty()) << "with it the strip is rejected";
  const auto r = FitAll(wide, sensor, on);
  ASSERT_FALSE(r.empty());
  EXPECT_EQ(r[0].primitive.type, PrimitiveType::kPlane);
}

// A tilted cylinder (r = 5 cm, 20 cm long), 3000 points on a 240 degree arc facing `facing`
// (the sensor is 1 m that way from the middle of its axis), noise sigma 2 mm.
struct CylinderArc {
  Eigen::Vector3d axis = Eigen::Vector3d(0.2, 0.1, 1.0).normalized(), base{0.1, -0.1, 0.3}, facing;
  double radius = 0.05, height = 0.2;
  LabelledCloud cloud;
  CylinderArc() {
    std::mt19937_64 rng(2);
    Eigen::Vector3d v;
    Basis(axis, &facing, &v);
    std::uniform_real_distribution<double> th(-2.1, 2.1), h(0, height);
    for (int i = 0; i < 3000; ++i) {
      const double t = th(rng);
      Add(&cloud, base + h(rng) * axis + radius * (std::cos(t) * facing + std::sin(t) * v), rng);
    }
  }
  Eigen::Vector3d Middle() const { return base + 0.5 * height * axis; }
  Eigen::Vector3d Sensor() const { return Middle() + 1.0 * facing; }
};

TEST(RansacFit, CylinderKnownAnswer) {
  const CylinderArc arc;
  const Eigen::Vector3d a = arc.axis;
  const double radius = arc.radius;
  const auto r = FitAll(arc.cloud, arc.Sensor());
  ASSERT_FALSE(r.empty());
  const Primitive& p = r[0].primitive;
  ASSERT_EQ(p.type, PrimitiveType::kCylinder) << ToString(p.type);
  const double rerr = std::abs(p.Radius() - radius) / radius;
  const double aerr = AngleDeg(p.Axis(), a);
  const double cerr = (p.geometric_centroid - arc.Middle()).norm();
  std::printf("[figure] cylinder: radius %.4f m (error %.2f %%), axis error %.3f deg, centroid error %.2f mm\n",
              p.Radius(), rerr * 100, aerr, cerr * 1e3);
  EXPECT_LT(rerr, kRadiusTolRel);
  EXPECT_LT(cerr, kCentroidTolM);
}

// fit.ransac.scoring msac: a bottle-sized cylinder (r = 3 cm, the visible +-70 degrees) at 1.5 m
// under the Xtion's noise there (sigma 4 mm), with normals smoothed towards the view direction
// (each at three quarters of its true angle, as a wide window across a small object gives). The
// inlier band at that range (12.75 mm) holds nearly all of it for a plane laid through its middle;
// the truncated quadratic of the finished fits must still pick the cylinder, at the right radius.
// (On the kitchen frames the counted score lost such bottles to planes: see the perception
// figures in experiments/MEASUREMENTS.md; this analytic case does not reproduce that loss, both
// rules pass it. Some of the kitchen's bottles were lost for their normal-less edge bands, which
// the scores do not read: PerceptionCli.BenchFitsTheOilBottleWhoseEdgesHoldItsCurvature.)
TEST(RansacFit, MsacFindsASmallCylinderUnderSmoothedNormals) {
  std::mt19937_64 rng(11);
  const Eigen::Vector3d a = Eigen::Vector3d::UnitZ(), toward = Eigen::Vector3d::UnitX();
  const double radius = 0.03, height = 0.25;
  LabelledCloud cloud;
  std::uniform_real_distribution<double> th(-70 * M_PI / 180, 70 * M_PI / 180), h(0, height);
  std::normal_distribution<double> noise(0, 0.004);
  for (int i = 0; i < 1500; ++i) {
    const double t = th(rng);
    const Eigen::Vector3d q = h(rng) * a + radius * (std::cos(t) * toward + std::sin(t) * a.cross(toward));
    LabelledPoint p;
    p.x = static_cast<float>(q.x() + noise(rng));
    p.y = static_cast<float>(q.y() + noise(rng));
    p.z = static_cast<float>(q.z() + noise(rng));
    cloud.push_back(p);
  }
  const Eigen::Vector3d sensor = 0.5 * height * a + 1.5 * toward;
  PreprocessConfig pc;
  pc.normals.method = "kdtree";
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = sensor;
  PreprocessedCloud pre = Preprocess(cloud, T, {}, pc);
  ASSERT_TRUE(pre.normals);
  for (size_t i = 0; i < pre.normals->size(); ++i) {  // half the true angle from the view direction
    const auto& q = (*pre.cloud)[i];
    const double t = 0.75 * std::atan2(q.y, q.x);
    auto& n = (*pre.normals)[i];
    n.normal_x = static_cast<float>(std::cos(t));
    n.normal_y = static_cast<float>(std::sin(t));
    n.normal_z = 0;
    n.curvature = 0;
  }
  Segment seg;
  seg.indices = pre.valid;
  FitConfig msac, counted;
  counted.scoring = "normal_weighted";
  const auto r = PrimitiveFitter(pre, sensor, msac).Fit(seg, 0, 7);
  const auto old = PrimitiveFitter(pre, sensor, counted).Fit(seg, 0, 7);
  ASSERT_FALSE(r.empty());
  ASSERT_FALSE(old.empty());
  std::printf("[figure] small cylinder, smoothed normals: msac -> %s (r %.4f m), normal_weighted -> %s\n",
              ToString(r[0].primitive.type), r[0].primitive.Radius(), ToString(old[0].primitive.type));
  ASSERT_EQ(r[0].primitive.type, PrimitiveType::kCylinder) << ToString(r[0].primitive.type);
  EXPECT_LT(std::abs(r[0].primitive.Radius() - radius), 0.005);
}

// ... and the finished fits' mean weight keeps a curved model off a box's corner: two faces 7 cm
// wide meeting at 90 degrees give each face a plane, not one cylinder or cone round the edge.
TEST(RansacFit, MsacScoringKeepsCurvedModelsOffABoxCorner) {
  const LabelledCloud cloud = BoxCorner();
  const auto r = FitAll(cloud, Eigen::Vector3d(1.0, 1.0, 0.4));
  ASSERT_FALSE(r.empty());
  std::string types;
  for (const auto& f : r) types += std::string(ToString(f.primitive.type)) + " ";
  std::printf("[figure] box corner: %s\n", types.c_str());
  ASSERT_GE(r.size(), 2u);
  EXPECT_EQ(r[0].primitive.type, PrimitiveType::kPlane) << types;
  EXPECT_EQ(r[1].primitive.type, PrimitiveType::kPlane) << types;
}

// FitCounts: on the box corner the curved hypotheses are finished and rejected (the corner's
// cylinders and cones fail the normal-agreement test), the two planes are kept; counting changes
// no result.
TEST(RansacFit, CountsSayHowTheHypothesesEnded) {
  const LabelledCloud cloud = BoxCorner();
  const Eigen::Vector3d sensor(1.0, 1.0, 0.4);
  FitCounts counts;
  const auto r = FitAll(cloud, sensor, {}, 7, &counts);
  const auto uncounted = FitAll(cloud, sensor);
  ASSERT_EQ(r.size(), uncounted.size());
  for (size_t j = 0; j < r.size(); ++j) {
    EXPECT_EQ(r[j].indices, uncounted[j].indices);
    EXPECT_EQ(r[j].primitive.coefficients, uncounted[j].primitive.coefficients);
  }
  long kept = 0, curved_finished = 0, curved_rejected = 0;
  for (int t = 0; t < FitCounts::kTypes; ++t) {
    std::printf("[figure] type %s: finished %ld, rejected for support %ld, for shape %ld, kept %ld\n",
                ToString(static_cast<PrimitiveType>(t)), counts.finished[t], counts.rejected_support[t],
                counts.rejected_shape[t], counts.kept[t]);
    EXPECT_LE(counts.kept[t] + counts.rejected_support[t] + counts.rejected_shape[t], counts.finished[t]);
    kept += counts.kept[t];
    if (t > static_cast<int>(PrimitiveType::kPlane)) {
      curved_finished += counts.finished[t];
      curved_rejected += counts.rejected_support[t] + counts.rejected_shape[t];
    }
  }
  EXPECT_EQ(kept, static_cast<long>(r.size()));
  long planes = 0;
  for (const auto& f : r) planes += f.primitive.type == PrimitiveType::kPlane;
  EXPECT_EQ(counts.kept[static_cast<size_t>(PrimitiveType::kPlane)], planes);
  EXPECT_GE(planes, 2);
  EXPECT_GT(curved_finished, 0);
  EXPECT_GT(curved_rejected, 0);
  FitCounts twice = counts;
  twice += counts;
  for (int t = 0; t < FitCounts::kTypes; ++t) EXPECT_EQ(twice.finished[t], 2 * counts.finished[t]);
}

// fit.ransac.skip_wider_than_part: a sphere or cylinder hypothesis wider than its whole part is
// not finished (its refit would have to shrink it below the part's extent to pass the shape
// test). A 20 x 20 cm patch of a sphere of radius 0.35 m (its box's diagonal 0.28 m) is too
// curved for a plane to take at once, and its sphere hypotheses are mostly wider than it: with
// the option fewer are finished, and the primitives are the same.
TEST(RansacFit, HypothesesWiderThanTheirPartAreNotFinished) {
  std::mt19937_64 rng(13);
  const double radius = 0.35;
  LabelledCloud cloud;
  std::uniform_real_distribution<double> s(-0.1, 0.1);
  for (int i = 0; i < 2000; ++i) {
    const double x = s(rng), y = s(rng);
    Add(&cloud, {x, y, std::sqrt(radius * radius - x * x - y * y) - radius}, rng);  // the cap's top at 0
  }
  auto fit_with = [&](bool skip, FitCounts* counts) {
    FitConfig fit;
    fit.skip_wider_than_part = skip;
    return FitAll(cloud, {0, 0, 1}, fit, 7, counts);
  };
  FitCounts with_counts, without_counts;
  const auto with = fit_with(true, &with_counts), without = fit_with(false, &without_counts);
  const auto sphere = static_cast<size_t>(PrimitiveType::kSphere);
  std::printf("[figure] 0.35 m sphere, 20 cm patch: %zu primitives; sphere hypotheses finished %ld with the "
              "option, %ld without\n", with.size(), with_counts.finished[sphere], without_counts.finished[sphere]);
  ASSERT_FALSE(with.empty());
  EXPECT_LT(with_counts.finished[sphere], without_counts.finished[sphere]);
  ASSERT_EQ(with.size(), without.size());
  for (size_t j = 0; j < with.size(); ++j) {
    EXPECT_EQ(with[j].primitive.type, without[j].primitive.type);
    EXPECT_EQ(with[j].indices, without[j].indices);
  }
}

// A sphere's side that a sensor at 1 m sees, a bit more than half of it, 3000 points.
struct SphereCap {
  Eigen::Vector3d centre{-0.1, 0.2, 0.4}, view = Eigen::Vector3d(0.3, -1, 0.5).normalized();
  double radius = 0.08;
  LabelledCloud cloud;
  SphereCap() {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> g(0, 1);
    while (cloud.size() < 3000) {
      const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      if (d.dot(view) < -0.2) continue;
      Add(&cloud, centre + radius * d, rng);
    }
  }
  Eigen::Vector3d Sensor() const { return centre + view; }
};

TEST(RansacFit, SphereKnownAnswer) {
  const SphereCap cap;
  const Eigen::Vector3d c = cap.centre;
  const double radius = cap.radius;
  const auto r = FitAll(cap.cloud, cap.Sensor());
  ASSERT_FALSE(r.empty());
  const Primitive& p = r[0].primitive;
  ASSERT_EQ(p.type, PrimitiveType::kSphere) << ToString(p.type);
  const double rerr = std::abs(p.Radius() - radius) / radius;
  const double cerr = (p.geometric_centroid - c).norm();
  std::printf("[figure] sphere: radius %.4f m (error %.2f %%), centre error %.2f mm, visual-geometric %.1f mm\n",
              p.Radius(), rerr * 100, cerr * 1e3, (p.visual_centroid - p.geometric_centroid).norm() * 1e3);
  EXPECT_LT(rerr, kRadiusTolRel);
  EXPECT_LT(cerr, kCentroidTolM);
}

// A cone's side (half-angle 20 degrees, 5-25 cm from the apex, +-137 degrees round the axis) as a
// sensor 1 m off its axis sees it, 4000 points uniform over the lateral surface.
struct ConeSide {
  Eigen::Vector3d apex{0.0, 0.0, 0.6}, d = Eigen::Vector3d(0.1, -0.2, -1.0).normalized(), u, v;
  double half = 20.0 * M_PI / 180.0, t0 = 0.05, t1 = 0.25;
  LabelledCloud cloud;
  ConeSide() {
    std::mt19937_64 rng(4);
    Basis(d, &u, &v);
    std::uniform_real_distribution<double> th(-2.4, 2.4), uu(0, 1);
    for (int i = 0; i < 4000; ++i) {
      // Uniform over the lateral surface: t^2 uniform.
      const double t = std::sqrt(t0 * t0 + uu(rng) * (t1 * t1 - t0 * t0)), a = th(rng);
      Add(&cloud, apex + t * d + t * std::tan(half) * (std::cos(a) * u + std::sin(a) * v), rng);
    }
  }
  Eigen::Vector3d Sensor() const { return apex + 0.15 * d + 1.0 * u; }
};

TEST(RansacFit, ConeKnownAnswer) {
  const ConeSide side;
  const Eigen::Vector3d apex = side.apex, d = side.d;
  const double half = side.half, t0 = side.t0, t1 = side.t1;
  const LabelledCloud& cloud = side.cloud;
  const auto r = FitAll(cloud, side.Sensor());
  ASSERT_FALSE(r.empty());
  const Primitive& p = r[0].primitive;
  ASSERT_EQ(p.type, PrimitiveType::kCone) << ToString(p.type);
  const double herr = std::abs(p.coefficients[6] - half) * 180.0 / M_PI;
  const double cerr = (p.geometric_centroid - (apex + 0.5 * (t0 + t1) * d)).norm();
  std::printf("[figure] cone: half-angle %.2f deg (error %.3f deg), apex error %.2f mm, centroid error %.2f mm\n",
              p.coefficients[6] * 180 / M_PI, herr, (p.coefficients.head<3>() - apex).norm() * 1e3, cerr * 1e3);
  double lo = 1e9, hi = -1e9;
  for (Eigen::Index i = 0; i < p.inliers_world.cols(); ++i) {
    const double t = (p.inliers_world.col(i).cast<double>() - apex).dot(d);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  std::printf("[figure] cone: inliers %ld / %zu cover t in [%.3f, %.3f] m of [%.2f, %.2f]\n",
              static_cast<long>(p.inliers_world.cols()), cloud.size(), lo, hi, t0, t1);
  EXPECT_LT(herr, kConeAngleTolDeg);
  EXPECT_LT(cerr, kCentroidTolM);
  EXPECT_GT(p.Axis().dot(d), 0.99);
}

TEST(RansacFit, IterativeFindsTwoPlanes) {
  // Two perpendicular faces: the first plane is accepted, its inliers removed, the second found.
  std::mt19937_64 rng(5);
  LabelledCloud cloud;
  std::uniform_real_distribution<double> s(0, 0.3);
  for (int i = 0; i < 2000; ++i) Add(&cloud, {s(rng), s(rng), 0.0}, rng);
  for (int i = 0; i < 1200; ++i) Add(&cloud, {s(rng), 0.0, s(rng) + 0.01}, rng);
  const auto r = FitAll(cloud, {0.5, -0.8, 0.8});
  ASSERT_GE(r.size(), 2u);
  EXPECT_EQ(r[0].primitive.type, PrimitiveType::kPlane);
  EXPECT_EQ(r[1].primitive.type, PrimitiveType::kPlane);
  std::printf("[figure] two planes: %ld + %ld inliers of %zu\n", static_cast<long>(r[0].primitive.inliers_world.cols()),
              static_cast<long>(r[1].primitive.inliers_world.cols()), cloud.size());
  EXPECT_LT(AngleDeg(r[0].primitive.PlaneNormal(), Eigen::Vector3d::UnitZ()), kNormalTolDeg);
  EXPECT_LT(AngleDeg(r[1].primitive.PlaneNormal(), Eigen::Vector3d::UnitY()), kNormalTolDeg);
}

// fit.ransac.hinted_plane_ransac (off by default since the block mean): a segmenter's plane region
// that also holds a parallel surface 3 cm off (a counter top's 4 cm front edge over the drawer
// fronts below it, 30 % of the points, along one side) tilts the region's least-squares plane; with
// the option, a plane RANSAC over the region starts the fit from the dominant surface instead.
TEST(RansacFit, HintedPlaneRansacFindsTheDominantSurfaceOfARegion) {
  std::mt19937_64 rng(9);
  LabelledCloud cloud;
  std::uniform_real_distribution<double> s(-0.2, 0.2), edge(0.12, 0.2);
  for (int i = 0; i < 3000; ++i) {
    if (i % 10 < 3) Add(&cloud, {edge(rng), s(rng), 1.03}, rng);  // the parallel surface
    else Add(&cloud, {s(rng), s(rng), 1.0}, rng);
  }
  PreprocessConfig pc;
  pc.normals.method = "kdtree";
  const Eigen::Vector3d sensor(0, 0, 0);
  const PreprocessedCloud pre = Preprocess(cloud, Eigen::Isometry3d::Identity(), {}, pc);
  Segment seg;
  seg.indices = pre.valid;
  seg.hint = PrimitiveType::kPlane;
  seg.plane = Eigen::Vector4d(0, 0, -1, 1);
  auto normal_error = [&](bool ransac) {
    FitConfig fit;
    fit.hinted_plane_ransac = ransac;
    const auto r = PrimitiveFitter(pre, sensor, fit).Fit(seg, 0, 5);
    EXPECT_FALSE(r.empty());
    if (r.empty()) return 90.0;
    EXPECT_EQ(r[0].primitive.type, PrimitiveType::kPlane);
    return AngleDeg(r[0].primitive.PlaneNormal(), Eigen::Vector3d::UnitZ());
  };
  const double with = normal_error(true), without = normal_error(false);
  std::printf("[figure] hinted plane with a parallel surface 3 cm off: normal error %.2f deg with the region's "
              "plane RANSAC, %.2f deg without\n", with, without);
  EXPECT_LT(with, kNormalTolDeg);
  EXPECT_GT(without, with);
}

// A hinted plane's final inliers are its geometric inlier rule, point by point: a segment point
// (finite, with a normal) is an inlier exactly when it lies within the band (distance_threshold_m
// + distance_threshold_per_m2 x its squared range) and passes the normal test (its smoothed
// normal within max_normal_angle_deg of the plane's, or with a fine normal that one's test and
// veto); the points added from outside the segment are border points, which have no normal and
// lie within the band. The rule is written out here as the fitter states it; the fitter takes the
// plane's candidates two at a time (PlaneInliersInPairs), so a wrong lane or mask there shows as a
// point on the wrong side. The organized analytic tabletop gives the segmenter's planes, border
// points and fine normals.
TEST(RansacFit, HintedPlaneInliersAreTheirRulePointByPoint) {
  const PreprocessedCloud pre = test::PreprocessedTabletop(0.002, 7);
  const Eigen::Isometry3d T = test::DefaultCamera();
  ASSERT_EQ(pre.fine_normals.size(), pre.cloud->size());
  OrganizedConfig organized;
  organized.min_plane_points = 200;  // the boxes' faces too (about 1,000 points each at 320 x 240)
  const Segmentation seg = SegmentOrganized(pre, organized);
  ASSERT_TRUE(seg.ok) << seg.reason;
  const FitConfig fit;
  ASSERT_TRUE(fit.hinted_planes_final);
  const Eigen::Vector3d sensor = T.translation();
  PrimitiveFitter fitter(pre, sensor, fit);
  const double deg = M_PI / 180.0;  // as the fitter's kDegToRad
  const double min_cos = std::cos(fit.max_normal_angle_deg * deg);
  const double veto_cos2 = fit.fine_normal_veto_deg > 0 ? std::pow(std::cos(fit.fine_normal_veto_deg * deg), 2) : -1.0;
  auto normal_ok = [&](int i, const Eigen::Vector3d& a) {
    const bool smoothed_ok = std::abs((*pre.normals)[i].getNormalVector3fMap().cast<double>().dot(a)) >= min_cos;
    const Eigen::Vector3d f = pre.fine_normals[static_cast<size_t>(i)].cast<double>();
    const double f2 = f.squaredNorm(), c = f.dot(a);
    if (!(f2 > 0)) return smoothed_ok;
    return !(c * c < veto_cos2 * f2) && (smoothed_ok || c * c >= min_cos * min_cos * f2);
  };
  int planes = 0, checked = 0, kept = 0, border = 0, facing_fails = 0;
  for (size_t k = 0; k < seg.segments.size(); ++k) {
    const Segment& s = seg.segments[k];
    if (s.hint != PrimitiveType::kPlane) continue;
    const auto results = fitter.Fit(s, static_cast<int>(k), 3);
    if (results.size() != 1 || results[0].primitive.type != PrimitiveType::kPlane) continue;
    ++planes;
    const Eigen::VectorXd& coefficients = results[0].primitive.coefficients;
    const Eigen::Vector3d a = coefficients.head<3>();
    const double offset = coefficients[3];
    const std::set<int> inliers(results[0].indices.begin(), results[0].indices.end());
    auto near = [&](int i) {
      const Eigen::Vector3d p = (*pre.cloud)[i].getVector3fMap().cast<double>();
      const double d = std::abs(a.dot(p) + offset);
      return !(d > fit.distance_threshold_m + fit.distance_threshold_per_m2 * (p - sensor).squaredNorm());
    };
    const std::set<int> own(s.indices.begin(), s.indices.end());
    for (int i : s.indices) {
      const auto& n = (*pre.normals)[i];
      if (!pcl::isFinite((*pre.cloud)[i]) || !std::isfinite(n.normal_x)) continue;
      const bool facing = normal_ok(i, a), expected = near(i) && facing;
      facing_fails += near(i) && !facing;
      EXPECT_EQ(inliers.count(i) == 1, expected) << "segment " << k << " point " << i;
      ++checked;
      kept += expected;
    }
    for (int i : results[0].indices) {
      if (own.count(i)) continue;
      ++border;
      EXPECT_FALSE((*pre.normals)[i].getNormalVector3fMap().allFinite()) << "a border point has no normal: " << i;
      EXPECT_TRUE(near(i)) << "border point " << i;
    }
  }
  std::printf("[figure] %d hinted planes: %d segment points checked, %d inliers, %d near but failing the normal test, "
              "%d border inliers\n", planes, checked, kept, facing_fails, border);
  EXPECT_GE(planes, 2);  // the floor and a box face
  EXPECT_GT(kept, 10000);
  EXPECT_GT(checked, kept) << "some segment points must fall outside the rule";
  EXPECT_GT(facing_fails, 0) << "the normal test must reject some points near the plane";
  EXPECT_GT(border, 0);
}

// A curved fit's final inliers are the points of its part within the band at their range of the
// model's surface (ModelDistance) whose normal lies within max_normal_angle_deg of the model's
// surface normal there, written out below from the model's geometry: the cylinder's direction
// across its axis, the sphere's from its centre, the cone's tilted from that by its half-angle.
// The fitter computes the distance and the normal together (their common radial vector and its
// length once); this holds it to the two rules as stated, point by point. Only points within 1e-9
// of a limit may differ: the stored model is re-centred on its inliers after their selection. So
// that the normal test decides for some points, every tenth point's normal is turned by 35 or 55
// degrees (alternately) about a direction across it before the fit.
TEST(RansacFit, CurvedInliersAreTheirRulePointByPoint) {
  auto turn_some_normals = [](PreprocessedCloud* pre) {
    for (size_t j = 0; j < pre->valid.size(); j += 10) {
      Eigen::Vector3f n = (*pre->normals)[pre->valid[j]].getNormalVector3fMap();
      const float angle = static_cast<float>((j / 10) % 2 ? 55.0 : 35.0) * static_cast<float>(M_PI / 180.0);
      n = Eigen::AngleAxisf(angle, n.unitOrthogonal()) * n;
      (*pre->normals)[pre->valid[j]].getNormalVector3fMap() = n;
    }
  };
  const CylinderArc arc;
  const SphereCap cap;
  const ConeSide side;
  const struct {
    PrimitiveType type;
    const LabelledCloud* cloud;
    Eigen::Vector3d sensor;
  } cases[] = {{PrimitiveType::kCylinder, &arc.cloud, arc.Sensor()},
               {PrimitiveType::kSphere, &cap.cloud, cap.Sensor()},
               {PrimitiveType::kCone, &side.cloud, side.Sensor()}};
  const FitConfig fit;
  const double min_cos = std::cos(fit.max_normal_angle_deg * M_PI / 180.0);
  constexpr double kLimitTol = 1e-9;
  for (const auto& c : cases) {
    SCOPED_TRACE(ToString(c.type));
    const FittedPart f = FitPart(*c.cloud, c.sensor, fit, 7, nullptr, turn_some_normals);
    ASSERT_FALSE(f.results.empty());
    const FitResult& r = f.results[0];
    ASSERT_EQ(r.primitive.type, c.type) << ToString(r.primitive.type);
    const Eigen::VectorXd& k = r.primitive.coefficients;
    const ModelDistance distance(c.type, k);
    auto surface_normal = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
      if (c.type == PrimitiveType::kSphere) return (p - k.head<3>()).normalized();
      const Eigen::Vector3d a = k.segment<3>(3), q = p - k.head<3>();
      const Eigen::Vector3d radial = (q - q.dot(a) * a).normalized();
      if (c.type == PrimitiveType::kCylinder) return radial;
      return (std::cos(k[6]) * radial - std::sin(k[6]) * a).normalized();
    };
    const std::set<int> inliers(r.indices.begin(), r.indices.end());
    int checked = 0, kept = 0, far = 0, turned = 0, at_a_limit = 0;
    for (int i : f.pre.valid) {
      const Eigen::Vector3d p = (*f.pre.cloud)[i].getVector3fMap().cast<double>();
      const Eigen::Vector3d n = (*f.pre.normals)[i].getNormalVector3fMap().cast<double>();
      const double band = fit.distance_threshold_m + fit.distance_threshold_per_m2 * (p - c.sensor).squaredNorm();
      const double d = distance(p), cosine = std::abs(n.dot(surface_normal(p)));
      const bool near = d <= band, facing = cosine >= min_cos;
      if (std::abs(d - band) < kLimitTol || std::abs(cosine - min_cos) < kLimitTol) {
        ++at_a_limit;
        continue;
      }
      ++checked;
      kept += near && facing;
      far += !near;
      turned += near && !facing;
      EXPECT_EQ(inliers.count(i) == 1, near && facing) << "point " << i << ": d " << d << " band " << band << ", |cos| "
                                                       << cosine;
    }
    std::printf("[figure] %s: %d points checked, %d inliers, %d beyond the band, %d near but turned, %d at a limit\n",
                ToString(c.type), checked, kept, far, turned, at_a_limit);
    EXPECT_EQ(kept, static_cast<int>(r.indices.size()));
    EXPECT_GT(turned, 0) << "the normal test must reject some points near the surface";
    EXPECT_GT(kept, static_cast<int>(c.cloud->size()) / 2);
  }
}

// fit.ransac.hinted_plane_max_normal_deg: the organized segmenter's plane refinement grows a plane
// region by distance alone, so the visible arc of a wide cylinder (the kitchen's bin, r = 0.16 m,
// 20 cm of it seen at 2 m: its sagitta stays inside the band) arrives as one plane hint. A hinted
// plane ends its segment; with the option the arc's normals, spread +-45 deg round the hint's
// plane (RMS about 25 deg), send it to the general fit, which finds the cylinder.
TEST(RansacFit, HintedPlaneWithSpreadNormalsIsFittedAsAnyPart) {
  std::mt19937_64 rng(4);
  const double radius = 0.16;
  LabelledCloud cloud;
  std::uniform_real_distribution<double> th(-M_PI / 4, M_PI / 4), h(0, 0.4);
  for (int i = 0; i < 3000; ++i) {  // the axis along z through the origin, facing the sensor on -y
    const double t = th(rng);
    Add(&cloud, {radius * std::sin(t), -radius * std::cos(t), h(rng)}, rng);
  }
  PreprocessConfig pc;
  pc.normals.method = "kdtree";
  const Eigen::Vector3d sensor(0, -2.0, 0.2);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = sensor;
  const PreprocessedCloud pre = Preprocess(cloud, T, {}, pc);
  Segment seg;
  seg.indices = pre.valid;
  seg.hint = PrimitiveType::kPlane;
  seg.plane = Eigen::Vector4d(0, 1, 0, radius);  // the chord's plane y = -r: what the segmenter saw
  auto fitted = [&](double max_normal_deg) {
    FitConfig fit;
    fit.hinted_plane_max_normal_deg = max_normal_deg;
    const auto r = PrimitiveFitter(pre, sensor, fit).Fit(seg, 0, 5);
    return r.empty() ? Primitive{} : r[0].primitive;
  };
  const Primitive as_any = fitted(14), as_hint = fitted(0), loose = fitted(40);
  std::printf("[figure] a 90 deg arc of a 0.16 m cylinder as a plane hint: %s (r %.4f m) with the 14 deg rule, %s "
              "without, %s at 40 deg\n",
              ToString(as_any.type), as_any.type == PrimitiveType::kCylinder ? as_any.Radius() : 0.0,
              ToString(as_hint.type), ToString(loose.type));
  ASSERT_EQ(as_any.type, PrimitiveType::kCylinder);
  EXPECT_NEAR(as_any.Radius(), radius, kRadiusTolRel * radius);
  EXPECT_EQ(as_hint.type, PrimitiveType::kPlane);
  EXPECT_EQ(loose.type, PrimitiveType::kPlane);  // an RMS of about 25 deg is within 40: the hint stays
}

// A cylinder hypothesis none of whose points passes PCL's normal-weighted inlier test (which the
// cylinder's axis extent is first taken from) is still finished on the geometric inliers: here the
// cylinder starts from the part's normals (no sample point lies on it), the PCL band
// (distance_threshold_m) is far below the noise and the geometric band 5 mm at 1 m. The axis
// extent of no points once made the cylinder's axis point NaN, and the fit a plane.
TEST(RansacFit, CylinderWithoutPclInliersIsStillFinished) {
  const CylinderArc arc;
  FitConfig fit;
  fit.cylinder_start = "normals";  // a sampled cylinder passes through its sample, its own inlier
  fit.distance_threshold_m = 1e-9;
  fit.distance_threshold_per_m2 = 0.005;
  const auto r = FitAll(arc.cloud, arc.Sensor(), fit);
  ASSERT_FALSE(r.empty());
  const Primitive& p = r[0].primitive;
  ASSERT_EQ(p.type, PrimitiveType::kCylinder) << ToString(p.type);
  ASSERT_TRUE(p.coefficients.allFinite());
  std::printf("[figure] cylinder without PCL inliers: radius %.4f m, %zu inliers\n", p.Radius(), r[0].indices.size());
  EXPECT_LT(std::abs(p.Radius() - arc.radius) / arc.radius, kRadiusTolRel);
}

TEST(RansacFit, TooFewPointsGiveNothing) {
  std::mt19937_64 rng(6);
  LabelledCloud cloud;
  const int n = FitConfig{}.min_inliers - 1;  // below min_inliers, and collinear
  for (int i = 0; i < n; ++i) Add(&cloud, {0.01 * i, 0.0, 0.0}, rng);
  EXPECT_TRUE(FitAll(cloud, {0, 0, 1}).empty());
}

TEST(RansacFit, DeterministicForOneSeed) {
  std::mt19937_64 rng(8);
  const Eigen::Vector3d a = Eigen::Vector3d::UnitZ(), base(0, 0, 0);
  LabelledCloud cloud;
  std::uniform_real_distribution<double> th(-2, 2), h(0, 0.2);
  for (int i = 0; i < 3000; ++i) {
    const double t = th(rng);
    Add(&cloud, base + h(rng) * a + 0.04 * Eigen::Vector3d(std::cos(t), std::sin(t), 0), rng);
  }
  const auto r1 = FitAll(cloud, {1, 0, 0.1}, {}, 11);
  const auto r2 = FitAll(cloud, {1, 0, 0.1}, {}, 11);
  ASSERT_EQ(r1.size(), r2.size());
  for (size_t i = 0; i < r1.size(); ++i) {
    EXPECT_EQ(r1[i].primitive.type, r2[i].primitive.type);
    ASSERT_EQ(r1[i].primitive.coefficients.size(), r2[i].primitive.coefficients.size());
    for (Eigen::Index k = 0; k < r1[i].primitive.coefficients.size(); ++k)
      EXPECT_EQ(r1[i].primitive.coefficients[k], r2[i].primitive.coefficients[k]);  // bit-equal
    EXPECT_EQ(r1[i].indices, r2[i].indices);
  }
}

}  // namespace
}  // namespace primscene::perception
