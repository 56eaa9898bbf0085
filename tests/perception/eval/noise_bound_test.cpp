#include "primscene/perception/eval/noise_bound.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

namespace primscene::perception {
namespace {

TEST(ProbabilityWithinRadius, MatchesTheIsotropicClosedForm) {
  // x ~ N(0, s^2 I): |x|^2 / s^2 is chi-square with 2 degrees of freedom, P = 1 - exp(-r^2 / 2 s^2).
  const double s = 0.02;
  for (double r : {0.005, 0.02, 0.05, 0.1}) {
    const double p = ProbabilityWithinRadius(s * s * Eigen::Matrix2d::Identity(), r);
    EXPECT_NEAR(p, 1 - std::exp(-r * r / (2 * s * s)), 1e-9) << "radius " << r;
  }
}

TEST(ProbabilityWithinRadius, MatchesSamplingOfAnElongatedGaussian) {
  // Standard deviations 2 and 0.1 along axes turned by 30 deg, radius 1.
  const Eigen::Matrix2d R = Eigen::Rotation2Dd(M_PI / 6).toRotationMatrix();
  const Eigen::Matrix2d C = R * Eigen::Vector2d(4.0, 0.01).asDiagonal() * R.transpose();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss;
  const int n = 200000;
  int inside = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d x = R * Eigen::Vector2d(2 * gauss(rng), 0.1 * gauss(rng));
    inside += x.norm() <= 1 ? 1 : 0;
  }
  const double sampled = static_cast<double>(inside) / n;  // its standard error: 0.001
  const double p = ProbabilityWithinRadius(C, 1.0);
  EXPECT_NEAR(p, sampled, 0.004);
  // About the chance that the wide coordinate alone lies within 1: P(|N(0, 2)| <= 1) = 0.383.
  EXPECT_GT(p, 0.35);
  EXPECT_LT(p, 0.383);
}

TEST(ProbabilityWithinRadius, DegenerateCovariances) {
  EXPECT_EQ(ProbabilityWithinRadius(Eigen::Matrix2d::Zero(), 0.01), 1.0);
  EXPECT_EQ(ProbabilityWithinRadius(Eigen::Matrix2d::Constant(INFINITY), 0.01), 0.0);
  EXPECT_EQ(ProbabilityWithinRadius(Eigen::Matrix2d::Constant(NAN), 0.01), 0.0);
  EXPECT_EQ(ProbabilityWithinRadius(Eigen::Matrix2d::Identity(), 0.0), 0.0);
  // One axis without spread: P(|N(0, 1)| <= 1) = erf(1 / sqrt 2).
  EXPECT_NEAR(ProbabilityWithinRadius(Eigen::Vector2d(1.0, 0.0).asDiagonal(), 1.0), std::erf(1 / std::sqrt(2.0)), 1e-6);
}

// The unit rays of a pinhole camera's pixels (fx = fy = 570 px, centre (320, 240)) in columns
// [u0, u1) and rows [v0, v1).
std::vector<Eigen::Vector3d> PixelRays(int u0, int u1, int v0, int v1) {
  std::vector<Eigen::Vector3d> rays;
  for (int v = v0; v < v1; ++v)
    for (int u = u0; u < u1; ++u) rays.push_back(Eigen::Vector3d((u - 320) / 570.0, (v - 240) / 570.0, 1).normalized());
  return rays;
}

TEST(PlaneTiltCovariance, IsWhatAMaximumLikelihoodFitAchieves) {
  // A strip 60 x 8 px of a plane 2 m away, tilted 20 deg about y, ranges with 6 mm noise: the
  // tilt's spread of a maximum-likelihood fit (Gauss-Newton on the ranges, started at the truth)
  // over 2000 noisy copies is the bound's, within the sampling error (about 3 % on a variance).
  const std::vector<Eigen::Vector3d> rays = PixelRays(290, 350, 236, 244);
  const Eigen::Vector3d n = Eigen::Vector3d(std::sin(20 * M_PI / 180), 0, std::cos(20 * M_PI / 180));
  const double h = 2.0, sigma = 0.006;
  const Eigen::Matrix2d bound = PlaneTiltCovariance(rays, std::vector<double>(rays.size(), sigma), n, h);
  ASSERT_TRUE(bound.allFinite());
  // The narrow strip fixes the tilt about its long side (across the 8 rows) far worse.
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);

  std::mt19937_64 rng(11);
  std::normal_distribution<double> gauss(0, sigma);
  Eigen::Matrix2d spread = Eigen::Matrix2d::Zero();
  const int trials = 2000;
  for (int k = 0; k < trials; ++k) {
    std::vector<double> range(rays.size());
    for (size_t i = 0; i < rays.size(); ++i) range[i] = h / n.dot(rays[i]) + gauss(rng);
    Eigen::Vector3d m = n;
    double d = h;
    for (int it = 0; it < 6; ++it) {
      const Eigen::Vector3d f1 = m.unitOrthogonal(), f2 = m.cross(f1);
      Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      for (size_t i = 0; i < rays.size(); ++i) {
        const double c = m.dot(rays[i]), r = d / c;
        const Eigen::Vector3d g(-r * f1.dot(rays[i]) / c, -r * f2.dot(rays[i]) / c, 1 / c);
        A += g * g.transpose();
        b += g * (range[i] - r);
      }
      const Eigen::Vector3d step = A.ldlt().solve(b);
      m = (m + step(0) * f1 + step(1) * f2).normalized();
      d += step(2);
    }
    const Eigen::Vector2d tilt(e1.dot(m), e2.dot(m));
    spread += tilt * tilt.transpose() / trials;
  }
  std::printf("tilt variance, fit / bound: %.3f, %.3f; bound's worse axis %.2f deg\n", spread(0, 0) / bound(0, 0),
              spread(1, 1) / bound(1, 1), std::sqrt(bound.eigenvalues().real().maxCoeff()) * 180 / M_PI);
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(spread(i, i) / bound(i, i), 1.0, 0.1) << "tilt axis " << i;
  EXPECT_NEAR(spread(0, 1), bound(0, 1), 0.1 * std::sqrt(bound(0, 0) * bound(1, 1)));
  // An 8-row strip at 2 m (2.8 cm): the worse axis's standard deviation is degrees, not tenths.
  const double worst_deg = std::sqrt(bound.eigenvalues().real().maxCoeff()) * 180 / M_PI;
  EXPECT_GT(worst_deg, 1.0);
  EXPECT_LT(worst_deg, 5.0);
}

TEST(PlaneTiltCovariance, MoreRowsFixTheTiltBetter) {
  const Eigen::Vector3d n(0, 0, 1);
  auto worst = [&](int rows) {
    const auto rays = PixelRays(290, 350, 240 - rows / 2, 240 + rows / 2);
    return PlaneTiltCovariance(rays, std::vector<double>(rays.size(), 0.006), n, 2.0).eigenvalues().real().maxCoeff();
  };
  // Across a strip the tilt's variance falls as rows^-3 (rows^2 of lever, rows of points).
  EXPECT_NEAR(worst(8) / worst(16), 8.0, 1.0);
}

TEST(PlaneTiltCovariance, RaysInALineCannotFixTheTilt) {
  const auto rays = PixelRays(290, 350, 240, 241);  // one row through the principal point
  const std::vector<double> sigma(rays.size(), 0.006);
  const Eigen::Matrix2d C = PlaneTiltCovariance(rays, sigma, Eigen::Vector3d(0, 0, 1), 2.0);
  EXPECT_FALSE(C.allFinite());
  EXPECT_EQ(ProbabilityWithinRadius(C, 2 * M_PI / 180), 0.0);
  // Rays the plane does not face, or without a usable sigma, are left out: too few remain.
  const auto grid = PixelRays(300, 302, 240, 242);
  EXPECT_FALSE(PlaneTiltCovariance(grid, {0.006, 0.006, 0.0, NAN}, Eigen::Vector3d(0, 0, 1), 2.0).allFinite());
  EXPECT_FALSE(PlaneTiltCovariance(grid, std::vector<double>(4, 0.006), Eigen::Vector3d(1, 0, 0), 2.0).allFinite());
  // A plane behind the sensor (z = -2), and the plane z = 2 written with both signs turned.
  EXPECT_FALSE(PlaneTiltCovariance(grid, std::vector<double>(4, 0.006), Eigen::Vector3d(0, 0, 1), -2.0).allFinite());
  EXPECT_EQ(PlaneTiltCovariance(grid, std::vector<double>(4, 0.006), Eigen::Vector3d(0, 0, -1), -2.0),
            PlaneTiltCovariance(grid, std::vector<double>(4, 0.006), Eigen::Vector3d(0, 0, 1), 2.0));
  EXPECT_TRUE(PlaneTiltCovariance(grid, std::vector<double>(4, 0.006), Eigen::Vector3d(0, 0, 1), 2.0).allFinite());
  EXPECT_THROW(PlaneTiltCovariance(grid, {0.006}, Eigen::Vector3d(0, 0, 1), 2.0), std::invalid_argument);
}

}  // namespace
}  // namespace primscene::perception
