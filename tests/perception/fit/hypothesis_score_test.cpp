// ScoreHypothesis: the msac score four points at a time against the plain loop, bit for bit, on
// noisy points about each model type with turned normals; and what the score is on exact points.
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <random>

#include "primscene/perception/fit/hypothesis_score.h"

namespace primscene::perception {
namespace {

// A model in PCL's layout and `n` points about it: within ~5 mm of its surface (Gaussian), their
// normals the surface's turned by up to 60 degrees, their bands 4-20 mm. The cone's points lie on
// both nappes.
struct Scene {
  Eigen::VectorXf k;
  ScoringSet s;
};

Scene MakeScene(PrimitiveType type, size_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<float> unit(-1.f, 1.f), angle(0.f, 2.f * static_cast<float>(M_PI)),
      band(0.004f, 0.02f), turn(0.f, 60.f * static_cast<float>(M_PI) / 180.f);
  std::normal_distribution<float> noise(0.f, 0.005f);
  const Eigen::Vector3f o(unit(rng), unit(rng), 1.5f + unit(rng));
  const Eigen::Vector3f a = Eigen::Vector3f(unit(rng), unit(rng), unit(rng)).normalized();
  const Eigen::Vector3f u = a.unitOrthogonal(), v = a.cross(u);
  const float radius = 0.02f + 0.1f * (unit(rng) + 1.f), half = 0.2f + 0.4f * (unit(rng) + 1.f);
  Scene scene;
  auto set = [&](std::initializer_list<float> values) {
    scene.k = Eigen::Map<const Eigen::VectorXf>(values.begin(), static_cast<Eigen::Index>(values.size()));
  };
  switch (type) {
    case PrimitiveType::kPlane: set({a.x(), a.y(), a.z(), -a.dot(o)}); break;
    case PrimitiveType::kSphere: set({o.x(), o.y(), o.z(), radius}); break;
    case PrimitiveType::kCylinder: set({o.x(), o.y(), o.z(), a.x(), a.y(), a.z(), radius}); break;
    default: set({o.x(), o.y(), o.z(), a.x(), a.y(), a.z(), half});
  }
  scene.s.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const float th = angle(rng), e = noise(rng);
    const Eigen::Vector3f across = std::cos(th) * u + std::sin(th) * v;
    Eigen::Vector3f p, normal;
    if (type == PrimitiveType::kPlane) {
      normal = a;
      p = o + 0.3f * unit(rng) * u + 0.3f * unit(rng) * v + e * a;
    } else if (type == PrimitiveType::kSphere) {
      const Eigen::Vector3f d = Eigen::Vector3f(unit(rng), unit(rng), unit(rng)).normalized();
      normal = d;
      p = o + (radius + e) * d;
    } else if (type == PrimitiveType::kCylinder) {
      normal = across;
      p = o + 0.2f * unit(rng) * a + (radius + e) * across;
    } else {
      const float t = 0.25f * unit(rng);  // either nappe
      normal = (std::cos(half) * across - (t >= 0 ? 1.f : -1.f) * std::sin(half) * a).normalized();
      p = o + t * a + std::abs(t) * std::tan(half) * across + e * normal;
    }
    const Eigen::Vector3f n_turned = Eigen::AngleAxisf(turn(rng), normal.unitOrthogonal()).toRotationMatrix() * normal;
    scene.s.px[j] = p.x(), scene.s.py[j] = p.y(), scene.s.pz[j] = p.z();
    scene.s.nx[j] = n_turned.x(), scene.s.ny[j] = n_turned.y(), scene.s.nz[j] = n_turned.z();
    scene.s.curvature[j] = 0.f;
    scene.s.band[j] = band(rng);
  }
  return scene;
}

uint64_t Bits(double x) {
  uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

TEST(ScoreHypothesis, FourAtATimeIsThePlainLoopToTheBit) {
  std::mt19937_64 rng(11);
  const ScoreRule rule;  // msac
  const double none = -std::numeric_limits<double>::infinity();
  for (PrimitiveType type :
       {PrimitiveType::kPlane, PrimitiveType::kSphere, PrimitiveType::kCylinder, PrimitiveType::kCone}) {
    SCOPED_TRACE(ToString(type));
    int sets = 0, early = 0;
    size_t points = 0, inliers = 0;
    // Sizes with every remainder of four, and the fitter's max_sample_points (300) and one more.
    for (size_t n : {0, 1, 2, 3, 4, 5, 7, 8, 13, 64, 299, 300, 301}) {
      for (int trial = 0; trial < 20; ++trial) {
        const Scene scene = MakeScene(type, n, rng);
        const HypothesisScore fours = ScoreHypothesis(type, scene.k, scene.s, rule, none, true);
        const HypothesisScore plain = ScoreHypothesis(type, scene.k, scene.s, rule, none, false);
        ASSERT_EQ(Bits(fours.value), Bits(plain.value)) << "n " << n << ": " << fours.value << " vs " << plain.value;
        ASSERT_EQ(fours.count, plain.count) << "n " << n;
        ++sets;
        points += n;
        inliers += plain.count;
        // A bar to beat: both keep the hypothesis exactly when its whole value exceeds it, and
        // then with that value; otherwise both return a value at most the bar.
        const double beat = plain.value * std::uniform_real_distribution<double>(0.5, 1.5)(rng);
        const HypothesisScore f = ScoreHypothesis(type, scene.k, scene.s, rule, beat, true);
        const HypothesisScore p = ScoreHypothesis(type, scene.k, scene.s, rule, beat, false);
        EXPECT_EQ(f.value > beat, plain.value > beat);
        EXPECT_EQ(p.value > beat, plain.value > beat);
        if (plain.value > beat) {
          EXPECT_EQ(Bits(f.value), Bits(plain.value));
          EXPECT_EQ(f.count, plain.count);
        } else {
          EXPECT_LE(f.value, beat);
          early += f.value < plain.value;
        }
      }
    }
    std::printf("[figure] %s: %d sets, %zu points, %zu inliers (%.0f %%), %d stopped early\n", ToString(type), sets,
                points, inliers, 100.0 * static_cast<double>(inliers) / static_cast<double>(points), early);
    EXPECT_GT(inliers, points / 5) << "the sets must hold inliers";
    EXPECT_LT(inliers, points * 9 / 10) << "and points that fail the band or the normal test";
    EXPECT_GT(early, 0) << "some bars must stop the score early";
  }
}

// On exact points with the surface's own normals every point is an inlier and adds 1 (d = 0).
TEST(ScoreHypothesis, ExactPointsScoreOneEach) {
  ScoringSet s;
  s.resize(10);
  for (size_t j = 0; j < 10; ++j) {
    s.px[j] = 0.1f * static_cast<float>(j), s.py[j] = -0.05f * static_cast<float>(j), s.pz[j] = 2.f;
    s.nx[j] = 0.f, s.ny[j] = 0.f, s.nz[j] = 1.f;
    s.band[j] = 0.01f;
  }
  Eigen::VectorXf plane(4);
  plane << 0.f, 0.f, 1.f, -2.f;
  for (bool vector : {true, false}) {
    const HypothesisScore score = ScoreHypothesis(PrimitiveType::kPlane, plane, s, ScoreRule{}, 0, vector);
    EXPECT_EQ(score.value, 10.0);
    EXPECT_EQ(score.count, 10u);
    // A bar of 10 cannot be beaten (a point adds at most 1): the score stops before its last
    // point, below the full value.
    const HypothesisScore stopped = ScoreHypothesis(PrimitiveType::kPlane, plane, s, ScoreRule{}, 10, vector);
    EXPECT_LT(stopped.value, 10.0) << "vector " << vector;
    EXPECT_LT(stopped.count, 10u) << "vector " << vector;
    EXPECT_EQ(ScoreHypothesis(PrimitiveType::kPlane, plane, s, ScoreRule{}, 9.5, vector).value, 10.0)
        << "a bar it can beat: scored whole";
  }
  plane[3] = -2.02f;  // every point 2 cm off: beyond the band
  EXPECT_EQ(ScoreHypothesis(PrimitiveType::kPlane, plane, s, ScoreRule{}, 0).count, 0u);
}

}  // namespace
}  // namespace primscene::perception
