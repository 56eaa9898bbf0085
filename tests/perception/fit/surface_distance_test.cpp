// The closed-form derivative of the point-to-surface distance (what the curved models' refit uses
// as its Jacobian) against central differences of the distance along LocalStep.
#include "primscene/perception/fit/surface_distance.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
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

}  // namespace
}  // namespace primscene::perception
