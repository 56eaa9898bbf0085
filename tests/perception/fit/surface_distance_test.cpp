// The closed-form derivative of the point-to-surface distance (what the curved models' refit uses
// as its Jacobian) against central differences of the distance along LocalStep.
#include "primscene/perception/fit/surface_distance.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <random>

namespace primscene::perception {
namespace {

Eigen::VectorXd RandomModel(PrimitiveType type, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Vector3d c(u(rng), u(rng), 1 + u(rng));
  const Eigen::Vector3d a = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
  Eigen::VectorXd k;
  switch (type) {
    case PrimitiveType::kSphere:
      k.resize(4);
      k << c, 0.05 + 0.1 * std::abs(u(rng));
      break;
    case PrimitiveType::kCylinder:
      k.resize(7);
      k << c, a, 0.02 + 0.1 * std::abs(u(rng));
      break;
    default:  // cone
      k.resize(7);
      k << c, a, 0.2 + 0.6 * std::abs(u(rng));
      break;
  }
  return k;
}

TEST(SurfaceDistance, GradientMatchesCentralDifferences) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  constexpr double kH = 1e-6;
  for (PrimitiveType type : {PrimitiveType::kSphere, PrimitiveType::kCylinder, PrimitiveType::kCone}) {
    const int dof = LocalDof(type);
    double worst = 0;
    for (int trial = 0; trial < 200; ++trial) {
      const Eigen::VectorXd k = RandomModel(type, rng);
      const double cos_h = type == PrimitiveType::kCone ? std::cos(k[6]) : 1;
      const double sin_h = type == PrimitiveType::kCone ? std::sin(k[6]) : 0;
      const Eigen::Vector3d p = k.head<3>() + Eigen::Vector3d(u(rng), u(rng), u(rng));
      std::vector<double> g(static_cast<size_t>(dof));
      const double f = SurfaceGradient(type, k, cos_h, sin_h)(p, g.data());
      EXPECT_NEAR(f, SignedSurfaceDistance(type, k, p, cos_h, sin_h), 1e-12);
      for (int j = 0; j < dof; ++j) {
        Eigen::VectorXd d = Eigen::VectorXd::Zero(dof);
        d[j] = kH;
        const Eigen::VectorXd kp = LocalStep(type, k, d), km = LocalStep(type, k, -d);
        // The cone's trig terms follow its half-angle (the last local coordinate).
        auto dist = [&](const Eigen::VectorXd& m) {
          const double c = type == PrimitiveType::kCone ? std::cos(m[6]) : 1;
          const double s = type == PrimitiveType::kCone ? std::sin(m[6]) : 0;
          return SignedSurfaceDistance(type, m, p, c, s);
        };
        const double numeric = (dist(kp) - dist(km)) / (2 * kH);
        worst = std::max(worst, std::abs(numeric - g[static_cast<size_t>(j)]));
        EXPECT_NEAR(g[static_cast<size_t>(j)], numeric, 1e-6) << ToString(type) << " coordinate " << j;
      }
    }
    std::printf("[figure] %s: largest |analytic - central difference| %.2e over 200 models\n", ToString(type), worst);
  }
}

TEST(SurfaceDistance, OnTheAxisTheDirectionTermsAreZero) {
  Eigen::VectorXd cyl(7);
  cyl << 0, 0, 0, 0, 0, 1, 0.05;
  double g[6] = {};  // room for any model's gradient (the cone has 6 entries; a cylinder fills 5)
  EXPECT_NEAR(SurfaceGradient(PrimitiveType::kCylinder, cyl, 1, 0)(Eigen::Vector3d(0, 0, 0.3), g), -0.05, 1e-12);
  for (int j = 0; j < 5; ++j) EXPECT_TRUE(std::isfinite(g[j])) << j;
  EXPECT_EQ(g[0], 0);
  EXPECT_EQ(g[4], -1);
}

#if defined(__SSE2__)
// GradientPair<T>: each lane is Gradient<T> of its point, bit for bit, for points about the
// surface, on the axis (or at the centre), and with the pair's two points swapped.
template <PrimitiveType T>
void ExpectPairIsGradient(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  const int dof = LocalDof(T);
  auto same_bits = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  int compared = 0;
  for (int model = 0; model < 20; ++model) {
    const Eigen::VectorXd k = RandomModel(T, rng);
    const double c = T == PrimitiveType::kCone ? std::cos(k[6]) : 1, s = T == PrimitiveType::kCone ? std::sin(k[6]) : 0;
    const SurfaceGradient surface(T, k, c, s);
    const Eigen::Vector3d origin = k.head<3>();
    const Eigen::Vector3d axis = T == PrimitiveType::kSphere ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d(k.segment<3>(3));
    for (int j = 0; j < 50; ++j) {
      Eigen::Vector3d p0 = origin + 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
      Eigen::Vector3d p1 = origin + 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
      if (j == 0) p0 = origin;                   // the centre, the apex, a point on the axis
      if (j == 1) p1 = origin + 0.25 * axis;     // on the axis
      for (int swap = 0; swap < 2; ++swap) {
        const Eigen::Vector3d& a = swap ? p1 : p0;
        const Eigen::Vector3d& b = swap ? p0 : p1;
        double ga[6] = {}, gb[6] = {}, pa[6] = {}, pb[6] = {}, ra = 0, rb = 0;
        surface.GradientPair<T>(a, b, pa, pb, &ra, &rb);
        EXPECT_TRUE(same_bits(ra, surface.Gradient<T>(a, ga))) << "model " << model << " point " << j;
        EXPECT_TRUE(same_bits(rb, surface.Gradient<T>(b, gb))) << "model " << model << " point " << j;
        for (int e = 0; e < dof; ++e) {
          EXPECT_TRUE(same_bits(pa[e], ga[e])) << "model " << model << " point " << j << " entry " << e;
          EXPECT_TRUE(same_bits(pb[e], gb[e])) << "model " << model << " point " << j << " entry " << e;
        }
        compared += 2;
      }
    }
  }
  EXPECT_EQ(compared, 4000);
}

TEST(SurfaceDistance, GradientPairIsEachPointsGradientToTheBit) {
  std::mt19937_64 rng(7);
  ExpectPairIsGradient<PrimitiveType::kSphere>(rng);
  ExpectPairIsGradient<PrimitiveType::kCylinder>(rng);
  ExpectPairIsGradient<PrimitiveType::kCone>(rng);
}
#endif

}  // namespace
}  // namespace primscene::perception
