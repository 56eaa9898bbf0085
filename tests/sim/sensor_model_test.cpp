// Tests of the structured-light sensor noise model: known-answer noise statistics, validity,
// projector shadow geometry, depth/label consistency, determinism, config parsing, pose drift.
#include "primscene/sim/sensor_model.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>

namespace primscene::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int kWidth = 640, kHeight = 480;
constexpr uint64_t kSeed = 42;

// The brief's tolerance for a measured std against the model's sigma.
constexpr double kSigmaTolerance = 0.10;
// With ~3e5 samples the std estimate's own error is ~0.15 %: 2 % is a tight but safe check
// against the per-pixel expectation (which includes each pixel's own incidence).
constexpr double kTightSigmaTolerance = 0.02;
// The incidence term is a small part of sigma: its estimate is (measured - sigma(z, 0)).
constexpr double kThetaTermTolerance = 0.10;
// A depth on the disparity grid: fx b / z * steps within this of an integer.
constexpr double kGridTolerance = 1e-3;

perception::Intrinsics Camera() { return perception::Intrinsics::FromFovy(45 * kDeg, kWidth, kHeight); }

Eigen::Vector3d Ray(const perception::Intrinsics& K, int u, int v) {
  return Eigen::Vector3d((u - K.cx_px) / K.fx_px, (v - K.cy_px) / K.fy_px, 1.0).normalized();
}

// Incidence angle of normal n at pixel (u, v), as the model defines it.
double Incidence(const perception::Intrinsics& K, int u, int v, const cv::Vec3f& n) {
  const Eigen::Vector3d nn(n[0], n[1], n[2]);
  return std::acos(std::min(1.0, std::abs(nn.normalized().dot(Ray(K, u, v)))));
}

struct Scene {
  cv::Mat depth;    // CV_32FC1
  cv::Mat normals;  // CV_32FC3
  cv::Mat labels;   // CV_16UC1
};

// A plane of constant depth; normals (0, 0, -1) (fronto-parallel), label 1.
Scene Plane(double z_m) {
  Scene s;
  s.depth = cv::Mat(kHeight, kWidth, CV_32FC1, cv::Scalar(z_m));
  s.normals = cv::Mat(kHeight, kWidth, CV_32FC3, cv::Scalar(0, 0, -1));
  s.labels = cv::Mat(kHeight, kWidth, CV_16UC1, cv::Scalar(1));
  return s;
}

// Normal of pixel (u, v) at exactly `theta_rad` from its viewing ray (facing the camera).
cv::Vec3f NormalAtIncidence(const perception::Intrinsics& K, int u, int v, double theta_rad) {
  const Eigen::Vector3d r = Ray(K, u, v);
  const Eigen::Vector3d t = r.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d n = -(std::cos(theta_rad) * r + std::sin(theta_rad) * t);
  return cv::Vec3f(n.x(), n.y(), n.z());
}

// Constant depth, every normal at `theta_rad` from its own ray (so theta is uniform).
Scene PlaneAtIncidence(double z_m, double theta_rad) {
  Scene s = Plane(z_m);
  const auto K = Camera();
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u) s.normals.at<cv::Vec3f>(v, u) = NormalAtIncidence(K, u, v, theta_rad);
  return s;
}

struct ErrorStats {
  double mean = 0, std = 0;
  int valid = 0;
};
ErrorStats Stats(const cv::Mat& depth, double z_true) {
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const float z = depth.at<float>(v, u);
      if (std::isnan(z)) continue;
      const double e = z - z_true;
      sum += e, sum2 += e * e, ++n;
    }
  ErrorStats s;
  s.valid = n;
  if (n > 1) {
    s.mean = sum / n;
    s.std = std::sqrt((sum2 - n * s.mean * s.mean) / (n - 1));
  }
  return s;
}

int CountNan(const cv::Mat& depth) {
  int n = 0;
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) n += std::isnan(depth.at<float>(v, u)) ? 1 : 0;
  return n;
}

SensorNoiseConfig AxialOnly() {
  SensorNoiseConfig c;
  c.lateral_enabled = false;
  c.quantisation_enabled = false;
  return c;
}

bool SameBytes(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type() || !a.isContinuous() || !b.isContinuous()) return false;
  return std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

// Wall at 2.5 m (label 1) with a box at 1 m (label 2), a hole (NaN, label 0), a too-far patch
// (5 m, label 4), a tilted patch at 70 deg (label 3) and a grazing patch at 85 deg (label 5).
Scene MixedScene() {
  const auto K = Camera();
  Scene s = Plane(2.5);
  cv::Rect box(250, 180, 140, 120);
  s.depth(box).setTo(1.0);
  s.labels(box).setTo(2);
  cv::Rect hole(20, 20, 60, 40);
  s.depth(hole).setTo(std::numeric_limits<float>::quiet_NaN());
  s.labels(hole).setTo(0);
  cv::Rect far(500, 20, 80, 60);
  s.depth(far).setTo(5.0);
  s.labels(far).setTo(4);
  cv::Rect tilted(40, 360, 150, 80), grazing(450, 360, 150, 80);
  s.labels(tilted).setTo(3);
  s.labels(grazing).setTo(5);
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u) {
      if (tilted.contains({u, v})) s.normals.at<cv::Vec3f>(v, u) = NormalAtIncidence(K, u, v, 70 * kDeg);
      if (grazing.contains({u, v})) s.normals.at<cv::Vec3f>(v, u) = NormalAtIncidence(K, u, v, 85 * kDeg);
    }
  return s;
}

ConfigReader ReaderFor(const std::string& yaml) { return ConfigReader(YAML::Load(yaml), "test.yaml"); }

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// --- config ----------------------------------------------------------------------------------------
TEST(SensorNoiseConfigTest, DefaultsAreValidAndArePaperValues) {
  const SensorNoiseConfig c;
  EXPECT_TRUE(Validate(c).empty());
  EXPECT_DOUBLE_EQ(c.axial_a_m, 0.0012);
  EXPECT_DOUBLE_EQ(c.axial_b, 0.0019);
  EXPECT_DOUBLE_EQ(c.axial_c_m, 0.4);
  EXPECT_DOUBLE_EQ(c.axial_d, 0.0001);
  EXPECT_DOUBLE_EQ(c.lateral_a_px, 0.8);
  EXPECT_DOUBLE_EQ(c.lateral_b_px, 0.035);
  EXPECT_DOUBLE_EQ(c.baseline_m, 0.075);
  EXPECT_EQ(c.subpixel_steps, 8);
  EXPECT_FALSE(c.pose_noise_enabled);
}

TEST(SensorNoiseConfigTest, ReadsGivenValuesAndKeepsDefaults) {
  auto reader = ReaderFor("{axial_a_m: 0.002, subpixel_steps: 4, shadow_enabled: false, max_range_m: 3.5}");
  SensorNoiseConfig c;
  Read(reader, &c);
  EXPECT_DOUBLE_EQ(c.axial_a_m, 0.002);
  EXPECT_EQ(c.subpixel_steps, 4);
  EXPECT_FALSE(c.shadow_enabled);
  EXPECT_DOUBLE_EQ(c.max_range_m, 3.5);
  EXPECT_DOUBLE_EQ(c.axial_b, 0.0019);
  EXPECT_TRUE(c.enabled);
  // Every default that was read lands in the resolved tree.
  EXPECT_DOUBLE_EQ(reader.Resolved()["min_range_m"].as<double>(), 0.45);
  EXPECT_EQ(reader.Resolved()["subpixel_steps"].as<int>(), 4);
}

TEST(SensorNoiseConfigTest, UnknownKeyThrowsNamingKeyAndFile) {
  auto reader = ReaderFor("{axial_a_m: 0.002, axial_sigma_m: 3}");
  SensorNoiseConfig c;
  const std::string msg = ErrorOf([&] { Read(reader, &c); });
  EXPECT_NE(msg.find("axial_sigma_m"), std::string::npos) << msg;
  EXPECT_NE(msg.find("test.yaml"), std::string::npos) << msg;
}

TEST(SensorNoiseConfigTest, UnknownKeyInSubMappingIsReportedByRootFinish) {
  ConfigReader root = ReaderFor("{sensor: {max_range_m: 4, max_rnage_m: 5}}");
  ConfigReader child = root.Child("sensor");
  SensorNoiseConfig c;
  Read(child, &c);
  EXPECT_DOUBLE_EQ(c.max_range_m, 4);
  const std::string msg = ErrorOf([&] { root.Finish(); });
  EXPECT_NE(msg.find("sensor.max_rnage_m"), std::string::npos) << msg;
}

TEST(SensorNoiseConfigTest, OutOfRangeValueThrowsNamingField) {
  for (const auto& [yaml, field] : std::vector<std::pair<std::string, std::string>>{
           {"{max_range_m: -1}", "max_range_m"},
           {"{subpixel_steps: 0}", "subpixel_steps"},
           {"{max_incidence_deg: 95}", "max_incidence_deg"},
           {"{baseline_m: 0}", "baseline_m"},
           {"{pose_sigma_translation_m: -0.1}", "pose_sigma_translation_m"}}) {
    auto reader = ReaderFor(yaml);
    SensorNoiseConfig c;
    const std::string msg = ErrorOf([&] { Read(reader, &c); });
    EXPECT_NE(msg.find(field), std::string::npos) << yaml << " -> '" << msg << "'";
    EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;
  }
}

TEST(SensorNoiseConfigTest, WrongTypeThrowsNamingField) {
  auto reader = ReaderFor("{subpixel_steps: many}");
  SensorNoiseConfig c;
  const std::string msg = ErrorOf([&] { Read(reader, &c); });
  EXPECT_NE(msg.find("subpixel_steps"), std::string::npos) << msg;
}

TEST(SensorNoiseConfigTest, MinRangeNotBelowMaxRangeIsCaught) {
  SensorNoiseConfig c;
  c.min_range_m = 3;
  c.max_range_m = 3;
  const auto problems = Validate(c);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("min_range_m"), std::string::npos) << problems[0];

  c.subpixel_steps = 0;
  c.max_incidence_deg = std::nan("");
  EXPECT_EQ(Validate(c).size(), 3u);  // one message per problem

  auto reader = ReaderFor("{min_range_m: 3, max_range_m: 2}");
  SensorNoiseConfig d;
  const std::string msg = ErrorOf([&] { Read(reader, &d); });
  EXPECT_NE(msg.find("min_range_m"), std::string::npos) << msg;
  EXPECT_NE(msg.find("test.yaml"), std::string::npos) << msg;
}

TEST(SensorModelTest, ConstructorRejectsInvalidConfigAndIntrinsics) {
  SensorNoiseConfig c;
  c.max_range_m = 0.1;
  EXPECT_THROW(SensorModel(c, Camera(), kSeed), std::invalid_argument);
  EXPECT_THROW(SensorModel(SensorNoiseConfig{}, perception::Intrinsics{}, kSeed), std::invalid_argument);
}

TEST(SensorModelTest, SigmaFunctionsHaveKnownValues) {
  const auto K = Camera();
  SensorModel model(SensorNoiseConfig{}, K, kSeed);
  EXPECT_NEAR(K.fx_px, 579.41, 0.01);
  EXPECT_DOUBLE_EQ(model.AxialSigma(0.4, 0), 0.0012);
  EXPECT_NEAR(model.AxialSigma(1.4, 0), 0.0012 + 0.0019, 1e-15);
  // theta = pi/4: theta / (pi/2 - theta) = 1.
  EXPECT_NEAR(model.AxialSigma(1.0, kPi / 4), 0.0012 + 0.0019 * 0.36 + 0.0001, 1e-15);
  EXPECT_DOUBLE_EQ(model.LateralSigmaPx(0), 0.8);
  EXPECT_NEAR(model.LateralSigmaPx(kPi / 4), 0.835, 1e-12);
  EXPECT_NEAR(model.QuantisationStep(2.0), 4.0 / (K.fx_px * 0.075 * 8), 1e-15);
}

// --- noise statistics ------------------------------------------------------------------------------
TEST(SensorModelNoiseTest, FrontoParallelStdMatchesAxialSigma) {
  const auto K = Camera();
  for (double z : {0.8, 1.5, 2.5, 3.5}) {
    SensorModel model(AxialOnly(), K, kSeed);
    Scene s = Plane(z);
    cv::Mat depth;
    model.ApplyDepth(s.depth, s.normals, &depth, &s.labels);
    const ErrorStats st = Stats(depth, z);
    ASSERT_EQ(st.valid, kWidth * kHeight) << "z " << z;
    // Off-axis pixels see the plane at up to 35 deg: the exact expectation pools their sigmas.
    double var = 0;
    for (int v = 0; v < kHeight; ++v)
      for (int u = 0; u < kWidth; ++u) {
        const double sz = model.AxialSigma(z, Incidence(K, u, v, s.normals.at<cv::Vec3f>(v, u)));
        var += sz * sz;
      }
    const double expected = std::sqrt(var / (kWidth * kHeight));
    const double ratio0 = st.std / model.AxialSigma(z, 0), ratio = st.std / expected;
    std::printf("  z %.1f m: std %.5f m, sigma(z,0) %.5f (ratio %.4f), per-pixel sigma %.5f (ratio %.4f), "
                "mean %+.6f\n",
                z, st.std, model.AxialSigma(z, 0), ratio0, expected, ratio, st.mean);
    EXPECT_NEAR(ratio0, 1.0, kSigmaTolerance) << "z " << z;
    EXPECT_NEAR(ratio, 1.0, kTightSigmaTolerance) << "z " << z;
    EXPECT_NEAR(st.mean, 0.0, 5 * st.std / std::sqrt(st.valid)) << "z " << z;
  }
}

TEST(SensorModelNoiseTest, AxialNoiseIsGaussian) {
  // Normalised errors e = (z - z_true) / sigma must follow N(0, 1): the central fractions and the
  // kurtosis catch a wrong normal sampler (e.g. a ziggurat that skips its wedge test).
  const auto K = Camera();
  const double z = 1.5;
  SensorModel model(AxialOnly(), K, kSeed + 4);
  Scene s = PlaneAtIncidence(z, 0.0);  // theta = 0 everywhere: one sigma
  cv::Mat depth;
  model.ApplyDepth(s.depth, s.normals, &depth, &s.labels);
  const double sigma = model.AxialSigma(z, 0);
  int n = 0, within[3] = {0, 0, 0};
  double m4 = 0, m2 = 0;
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u) {
      const double e = (depth.at<float>(v, u) - z) / sigma;
      for (int k = 0; k < 3; ++k) within[k] += std::abs(e) < k + 1 ? 1 : 0;
      m2 += e * e, m4 += e * e * e * e, ++n;
    }
  const double expected[3] = {0.682689, 0.954500, 0.997300};
  for (int k = 0; k < 3; ++k) {
    const double p = static_cast<double>(within[k]) / n;
    const double se = std::sqrt(expected[k] * (1 - expected[k]) / n);
    std::printf("  P(|e| < %d) = %.5f (N(0,1): %.5f, 4 s.e. %.5f)\n", k + 1, p, expected[k], 4 * se);
    EXPECT_NEAR(p, expected[k], 4 * se) << k + 1;
  }
  const double kurtosis = (m4 / n) / std::pow(m2 / n, 2);
  std::printf("  kurtosis %.4f (N(0,1): 3)\n", kurtosis);
  EXPECT_NEAR(kurtosis, 3.0, 0.05);  // s.e. of the sample kurtosis ~ sqrt(24 / n) = 0.009
}

TEST(SensorModelNoiseTest, IncidenceTermAt60Deg) {
  const auto K = Camera();
  const double theta = 60 * kDeg;
  for (double z : {0.8, 1.5, 2.5, 3.5}) {
    SensorModel model(AxialOnly(), K, kSeed + 1);
    Scene s = PlaneAtIncidence(z, theta);
    cv::Mat depth;
    model.ApplyDepth(s.depth, s.normals, &depth, &s.labels);
    const ErrorStats st = Stats(depth, z);
    ASSERT_EQ(st.valid, kWidth * kHeight);
    const double expected = model.AxialSigma(z, theta);
    const double term = expected - model.AxialSigma(z, 0);
    const double measured_term = st.std - model.AxialSigma(z, 0);
    std::printf("  z %.1f m, 60 deg: std %.5f, sigma(z,60) %.5f (ratio %.4f), theta term %.6f measured %.6f "
                "(ratio %.3f)\n",
                z, st.std, expected, st.std / expected, term, measured_term, measured_term / term);
    EXPECT_NEAR(st.std / expected, 1.0, kTightSigmaTolerance) << "z " << z;
    // The incidence term is resolvable where it is a sizeable part of sigma.
    if (z < 2) {
      EXPECT_NEAR(measured_term / term, 1.0, kThetaTermTolerance) << "z " << z;
    }
  }
}

TEST(SensorModelNoiseTest, QuantisedDepthIsOnDisparityGridWithSheppardStd) {
  const auto K = Camera();
  SensorNoiseConfig c = AxialOnly();
  c.quantisation_enabled = true;
  for (double z : {0.8, 1.5, 2.5, 3.5}) {
    SensorModel model(c, K, kSeed + 2);
    Scene s = Plane(z);
    cv::Mat depth;
    model.ApplyDepth(s.depth, s.normals, &depth, &s.labels);
    double worst = 0, var = 0;
    for (int v = 0; v < kHeight; ++v)
      for (int u = 0; u < kWidth; ++u) {
        const double q = K.fx_px * c.baseline_m / depth.at<float>(v, u) * c.subpixel_steps;
        worst = std::max(worst, std::abs(q - std::round(q)));
        const double sz = model.AxialSigma(z, Incidence(K, u, v, s.normals.at<cv::Vec3f>(v, u)));
        var += sz * sz;
      }
    EXPECT_LT(worst, kGridTolerance) << "z " << z;
    const double step = model.QuantisationStep(z);
    const ErrorStats st = Stats(depth, z);
    ASSERT_EQ(st.valid, kWidth * kHeight);
    const double expected0 = std::sqrt(std::pow(model.AxialSigma(z, 0), 2) + step * step / 12);
    const double expected = std::sqrt(var / (kWidth * kHeight) + step * step / 12);
    std::printf("  z %.1f m quantised: step %.5f, std %.5f, sqrt(sigma^2+step^2/12) %.5f (ratio %.4f; per-pixel "
                "%.4f), grid error %.1e\n",
                z, step, st.std, expected0, st.std / expected0, st.std / expected, worst);
    EXPECT_NEAR(st.std / expected0, 1.0, kSigmaTolerance) << "z " << z;
    EXPECT_NEAR(st.std / expected, 1.0, 0.03) << "z " << z;
  }
}

// Variance of round(X), X ~ N(0, sigma^2).
double RoundedGaussianStd(double sigma) {
  double var = 0;
  for (int k = -20; k <= 20; ++k) {
    const double p = 0.5 * (std::erfc(-(k + 0.5) / (sigma * std::sqrt(2.0))) -
                            std::erfc(-(k - 0.5) / (sigma * std::sqrt(2.0))));
    var += p * k * k;
  }
  return std::sqrt(var);
}

TEST(SensorModelNoiseTest, LateralShiftHasRoundedGaussianStd) {
  const auto K = Camera();
  SensorNoiseConfig c = AxialOnly();
  c.lateral_enabled = true;
  SensorModel model(c, K, kSeed + 3);
  // Normals along the rays (theta = 0, sigma_L = lateral_a_px); each label encodes its source pixel.
  Scene s = PlaneAtIncidence(1.5, 0.0);
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u) s.labels.at<uint16_t>(v, u) = static_cast<uint16_t>(1 + u % 64 + 64 * (v % 64));
  cv::Mat depth, labels = s.labels.clone();
  model.ApplyDepth(s.depth, s.normals, &depth, &labels);
  constexpr int kMargin = 10;  // away from the clamped border
  double su = 0, su2 = 0, sv = 0, sv2 = 0;
  int n = 0;
  for (int v = kMargin; v < kHeight - kMargin; ++v)
    for (int u = kMargin; u < kWidth - kMargin; ++u) {
      const int code = labels.at<uint16_t>(v, u) - 1;
      ASSERT_GE(code, 0);
      int du = code % 64 - u % 64, dv = code / 64 - v % 64;
      du = (du + 96) % 64 - 32, dv = (dv + 96) % 64 - 32;
      su += du, su2 += du * du, sv += dv, sv2 += dv * dv, ++n;
    }
  const double std_u = std::sqrt(su2 / n - std::pow(su / n, 2)), std_v = std::sqrt(sv2 / n - std::pow(sv / n, 2));
  const double expected = RoundedGaussianStd(model.LateralSigmaPx(0));
  std::printf("  lateral shift std u %.4f v %.4f px, expected round(N(0, %.2f)) std %.4f\n", std_u, std_v,
              model.LateralSigmaPx(0), expected);
  EXPECT_NEAR(std_u / expected, 1.0, kTightSigmaTolerance);
  EXPECT_NEAR(std_v / expected, 1.0, kTightSigmaTolerance);
  EXPECT_NEAR(su / n, 0.0, 0.01);
  EXPECT_NEAR(sv / n, 0.0, 0.01);
}

TEST(SensorModelNoiseTest, LateralShiftMovesDepthAndLabelTogether) {
  // Near surface on the left (1 m, label 1), far on the right (2 m, label 2): no shadow there.
  Scene s = Plane(2.0);
  s.labels.setTo(2);
  s.depth.colRange(0, 320).setTo(1.0);
  s.labels.colRange(0, 320).setTo(1);
  SensorNoiseConfig c;  // everything on
  SensorModel model(c, Camera(), kSeed);
  cv::Mat depth, labels = s.labels.clone();
  model.ApplyDepth(s.depth, s.normals, &depth, &labels);
  int crossed_left = 0, crossed_right = 0;
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u) {
      const float z = depth.at<float>(v, u);
      const uint16_t l = labels.at<uint16_t>(v, u);
      ASSERT_FALSE(std::isnan(z)) << u << "," << v;
      ASSERT_EQ(l == 1, std::abs(z - 1.0f) < 0.2f) << u << "," << v << " z " << z << " label " << l;
      crossed_left += (u < 320 && l == 2) ? 1 : 0;
      crossed_right += (u >= 320 && l == 1) ? 1 : 0;
    }
  // The edge is jittered both ways (P(|du| >= 1) ~ 0.53 at the edge column).
  EXPECT_GT(crossed_left, kHeight / 8);
  EXPECT_GT(crossed_right, kHeight / 8);
}

// --- validity --------------------------------------------------------------------------------------
TEST(SensorModelValidityTest, OutOfRangeIsInvalidAndUnlabelled) {
  for (double z : {0.3, 5.0}) {
    SensorModel model(SensorNoiseConfig{}, Camera(), kSeed);
    Scene s = Plane(z);
    cv::Mat depth;
    model.ApplyDepth(s.depth, s.normals, &depth, &s.labels);
    EXPECT_EQ(CountNan(depth), kWidth * kHeight) << "z " << z;
    EXPECT_EQ(cv::countNonZero(s.labels), 0) << "z " << z;
  }
  for (double z : {0.5, 4.4}) {
    SensorModel model(SensorNoiseConfig{}, Camera(), kSeed);
    Scene s = Plane(z);
    cv::Mat depth;
    model.ApplyDepth(s.depth, s.normals, &depth, &s.labels);
    EXPECT_EQ(CountNan(depth), 0) << "z " << z;
    EXPECT_EQ(cv::countNonZero(s.labels), kWidth * kHeight) << "z " << z;
  }
}

TEST(SensorModelValidityTest, GrazingIncidenceIsInvalid) {
  SensorModel model(SensorNoiseConfig{}, Camera(), kSeed);
  Scene grazing = PlaneAtIncidence(1.5, 85 * kDeg);
  cv::Mat depth;
  model.ApplyDepth(grazing.depth, grazing.normals, &depth, &grazing.labels);
  EXPECT_EQ(CountNan(depth), kWidth * kHeight);
  EXPECT_EQ(cv::countNonZero(grazing.labels), 0);
  Scene steep = PlaneAtIncidence(1.5, 75 * kDeg);  // below max_incidence_deg = 80
  model.ApplyDepth(steep.depth, steep.normals, &depth, &steep.labels);
  EXPECT_EQ(CountNan(depth), 0);
}

TEST(SensorModelValidityTest, ProjectorShadowBandLeftOfBox) {
  const auto K = Camera();
  constexpr double kNear = 1.0, kFar = 2.5;
  const cv::Rect box(250, 180, 140, 120);
  Scene s = Plane(kFar);
  s.depth(box).setTo(kNear);
  s.labels(box).setTo(2);
  SensorNoiseConfig c;
  c.lateral_enabled = false;  // a crisp edge, so every band can be measured exactly
  SensorModel model(c, K, kSeed);
  cv::Mat depth;
  model.ApplyDepth(s.depth, s.normals, &depth, &s.labels);

  const double expected = K.fx_px * c.baseline_m * (1 / kNear - 1 / kFar);
  int min_width = kWidth, max_width = 0, elsewhere = 0;
  for (int v = 0; v < kHeight; ++v) {
    int width = 0;
    for (int u = 0; u < kWidth; ++u) {
      if (!std::isnan(depth.at<float>(v, u))) continue;
      // A band pixel: a wall pixel in a box row, left of the box and touching the band's run.
      const bool in_band = v >= box.y && v < box.br().y && u < box.x && u >= box.x - std::ceil(expected) - 1;
      if (in_band)
        ++width;
      else
        ++elsewhere;
    }
    if (v >= box.y && v < box.br().y) {
      min_width = std::min(min_width, width);
      max_width = std::max(max_width, width);
      // Contiguous and ending at the box edge.
      for (int u = box.x - width; u < box.x; ++u) ASSERT_TRUE(std::isnan(depth.at<float>(v, u))) << u << "," << v;
    }
  }
  std::printf("  shadow band width %d..%d px, expected fx*b*(1/z_near - 1/z_far) = %.2f px, on the -u side\n",
              min_width, max_width, expected);
  EXPECT_EQ(elsewhere, 0);
  EXPECT_GE(min_width, static_cast<int>(std::floor(expected)) - 1);
  EXPECT_LE(max_width, static_cast<int>(std::ceil(expected)) + 1);
  EXPECT_NEAR(0.5 * (min_width + max_width), expected, 1.0);
  // Nothing on the +u side: the wall right of the box is lit.
  for (int v = box.y; v < box.br().y; ++v)
    for (int u = box.br().x; u < kWidth; ++u) ASSERT_FALSE(std::isnan(depth.at<float>(v, u)));

  // Shadows off: no invalid pixel at all.
  c.shadow_enabled = false;
  SensorModel no_shadow(c, K, kSeed);
  Scene s2 = Plane(kFar);
  s2.depth(box).setTo(kNear);
  no_shadow.ApplyDepth(s2.depth, s2.normals, &depth, &s2.labels);
  EXPECT_EQ(CountNan(depth), 0);
}

TEST(SensorModelValidityTest, ThinPoleCastsDetachedShadow) {
  // A pole narrower than the shadow offset: its shadow on the wall is a band as wide as the pole,
  // fx b (1/z_near - 1/z_far) px left of it, with lit wall in between. (Filling the z-buffer
  // across the pole's depth edge would shadow that gap too.)
  const auto K = Camera();
  constexpr double kNear = 1.0, kFar = 2.5;
  constexpr int kPoleU = 320, kPoleWidth = 8;
  Scene s = Plane(kFar);
  s.depth.colRange(kPoleU, kPoleU + kPoleWidth).setTo(kNear);
  s.labels.colRange(kPoleU, kPoleU + kPoleWidth).setTo(2);
  SensorNoiseConfig c;
  c.lateral_enabled = false;
  SensorModel model(c, K, kSeed);
  cv::Mat depth;
  model.ApplyDepth(s.depth, s.normals, &depth, &s.labels);
  const double fb = K.fx_px * c.baseline_m;
  // Wall pixel u is shadowed when round(u - fb / z_far) is a projector bin of the pole:
  // round(u' - fb / z_near) for u' in the pole.
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      if (u >= kPoleU && u < kPoleU + kPoleWidth) continue;
      const long bin = std::lround(u - fb / kFar);
      const bool expected = bin >= std::lround(kPoleU - fb / kNear) &&
                            bin <= std::lround(kPoleU + kPoleWidth - 1 - fb / kNear);
      ASSERT_EQ(std::isnan(depth.at<float>(v, u)), expected) << u << "," << v;
    }
  }
  int band = 0;
  for (int u = 0; u < kWidth; ++u) band += std::isnan(depth.at<float>(kHeight / 2, u)) ? 1 : 0;
  std::printf("  thin pole (%d px): shadow band %d px, starting %.1f px left of the pole\n", kPoleWidth, band,
              fb * (1 / kNear - 1 / kFar));
  EXPECT_EQ(band, kPoleWidth);
}

TEST(SensorModelValidityTest, StretchedOccluderShadowHasNoHoles) {
  // An occluder receding to the right (0.6 m + 3 mm per column) lands in the projector with gaps
  // of ~1.4 columns between its pixels; the span fill must close them, or wall pixels behind
  // leak through its shadow.
  const auto K = Camera();
  constexpr double kFar = 2.5, kNear0 = 0.6, kSlope = 0.003;
  constexpr int kU0 = 300, kU1 = 400;
  Scene s = Plane(kFar);
  for (int v = 0; v < kHeight; ++v)
    for (int u = kU0; u < kU1; ++u) s.depth.at<float>(v, u) = static_cast<float>(kNear0 + kSlope * (u - kU0));
  SensorNoiseConfig c;
  c.lateral_enabled = false;
  SensorModel model(c, K, kSeed);
  cv::Mat depth;
  model.ApplyDepth(s.depth, s.normals, &depth, &s.labels);
  const double fb = K.fx_px * c.baseline_m;
  // The occluder's leftmost projector column kU0 - fb / kNear0 hides the wall from there on.
  const double band_start = kU0 - fb / kNear0 + fb / kFar;
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      const bool nan = std::isnan(depth.at<float>(v, u));
      if (u >= kU0) {
        ASSERT_FALSE(nan) << "occluder or wall right of it, " << u << "," << v;
      } else if (u > band_start + 1) {
        ASSERT_TRUE(nan) << "hole in the shadow band at " << u << "," << v;
      } else if (u < band_start - 1) {
        ASSERT_FALSE(nan) << "shadow beyond the band at " << u << "," << v;
      }
    }
  }
}

TEST(SensorModelValidityTest, RecedingTiltedSurfaceDoesNotShadowItself) {
  // A plane receding to the right at 70 deg: adjacent projector columns are more than 1 px
  // apart, so without span filling the z-buffer would have holes (and with too coarse a
  // criterion the plane would shadow itself).
  const auto K = Camera();
  const double theta = 70 * kDeg;
  Scene s = Plane(1.0);
  // Plane through (0, 0, 1.0) with normal (-sin, 0, -cos) (its depth grows with x).
  const Eigen::Vector3d n(-std::sin(theta), 0, -std::cos(theta));
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u) {
      const Eigen::Vector3d r((u - K.cx_px) / K.fx_px, (v - K.cy_px) / K.fy_px, 1.0);
      const double z = n.dot(Eigen::Vector3d(0, 0, 1.0)) / n.dot(r);
      s.depth.at<float>(v, u) = z > 0 && z < 4 ? static_cast<float>(z) : std::numeric_limits<float>::quiet_NaN();
      s.labels.at<uint16_t>(v, u) = std::isnan(s.depth.at<float>(v, u)) ? 0 : 1;
      s.normals.at<cv::Vec3f>(v, u) = cv::Vec3f(n.x(), n.y(), n.z());
    }
  SensorNoiseConfig c;
  c.lateral_enabled = false;
  c.max_incidence_deg = 89.9;  // keep incidence out of the picture
  c.max_range_m = 100;
  SensorNoiseConfig c_off = c;
  c_off.shadow_enabled = false;
  SensorModel with(c, K, kSeed), without(c_off, K, kSeed);
  cv::Mat d_with, d_without;
  with.ApplyDepth(s.depth, s.normals, &d_with, nullptr);
  without.ApplyDepth(s.depth, s.normals, &d_without, nullptr);
  EXPECT_EQ(CountNan(d_with), CountNan(d_without));
}

// --- consistency, determinism, pass-through -------------------------------------------------------
TEST(SensorModelConsistencyTest, NanDepthIffLabelZero) {
  Scene s = MixedScene();
  SensorModel model(SensorNoiseConfig{}, Camera(), kSeed);
  cv::Mat depth, labels = s.labels.clone();
  model.ApplyDepth(s.depth, s.normals, &depth, &labels);
  int nan = 0, disagree = 0;
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u) {
      const bool is_nan = std::isnan(depth.at<float>(v, u));
      nan += is_nan ? 1 : 0;
      // Every finite input depth carries a label, so the equivalence must hold everywhere.
      disagree += is_nan != (labels.at<uint16_t>(v, u) == 0) ? 1 : 0;
    }
  EXPECT_EQ(disagree, 0);
  // The scene does produce both kinds: hole, too far, grazing and shadow pixels are invalid.
  EXPECT_GT(nan, 60 * 40 + 80 * 60 + 150 * 80);
  EXPECT_LT(nan, kWidth * kHeight / 2);
  // The 70 deg patch survives, the 85 deg one does not.
  EXPECT_GT(cv::countNonZero(labels == 3), 140 * 70);
  EXPECT_LT(cv::countNonZero(labels == 5), 150 * 10);
}

TEST(SensorModelDeterminismTest, SameSeedSameBytesDifferentSeedDifferentBytes) {
  const Scene s = MixedScene();
  auto run = [&](uint64_t seed, cv::Mat* depth, cv::Mat* labels) {
    SensorModel model(SensorNoiseConfig{}, Camera(), seed);
    *labels = s.labels.clone();
    model.ApplyDepth(s.depth, s.normals, depth, labels);
    cv::Mat second_depth, second_labels = s.labels.clone();  // the engine moves on between frames
    model.ApplyDepth(s.depth, s.normals, &second_depth, &second_labels);
    EXPECT_FALSE(SameBytes(*depth, second_depth));
  };
  cv::Mat d1, l1, d2, l2, d3, l3;
  run(kSeed, &d1, &l1);
  run(kSeed, &d2, &l2);
  run(kSeed + 1, &d3, &l3);
  EXPECT_TRUE(SameBytes(d1, d2));
  EXPECT_TRUE(SameBytes(l1, l2));
  EXPECT_FALSE(SameBytes(d1, d3));
  EXPECT_FALSE(SameBytes(l1, l3));
}

TEST(SensorModelPassThroughTest, DisabledReturnsIdealDepthAndLabelsExactly) {
  const Scene s = MixedScene();
  SensorNoiseConfig c;
  c.enabled = false;
  c.pose_noise_enabled = true;
  SensorModel model(c, Camera(), kSeed);
  cv::Mat depth, labels = s.labels.clone();
  model.ApplyDepth(s.depth, s.normals, &depth, &labels);
  EXPECT_TRUE(SameBytes(depth, s.depth));
  EXPECT_TRUE(SameBytes(labels, s.labels));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << 1, 2, 3;
  EXPECT_TRUE(model.ApplyPose(T).isApprox(T, 0));
}

TEST(SensorModelEdgeCaseTest, AllNanAliasingAndBadInputs) {
  SensorModel model(SensorNoiseConfig{}, Camera(), kSeed);
  Scene s = Plane(1.0);
  s.depth.setTo(std::numeric_limits<float>::quiet_NaN());
  s.normals.setTo(cv::Scalar(0, 0, 0));  // unusable normals too
  cv::Mat depth;
  model.ApplyDepth(s.depth, s.normals, &depth, &s.labels);
  EXPECT_EQ(CountNan(depth), kWidth * kHeight);
  EXPECT_EQ(cv::countNonZero(s.labels), 0);

  // Output into the input: same result as a separate output with the same seed.
  Scene a = MixedScene();
  SensorModel m1(SensorNoiseConfig{}, Camera(), kSeed), m2(SensorNoiseConfig{}, Camera(), kSeed);
  cv::Mat separate, labels1 = a.labels.clone(), labels2 = a.labels.clone();
  m1.ApplyDepth(a.depth, a.normals, &separate, &labels1);
  cv::Mat in_place = a.depth.clone();
  m2.ApplyDepth(in_place, a.normals, &in_place, &labels2);
  EXPECT_TRUE(SameBytes(separate, in_place));
  EXPECT_TRUE(SameBytes(labels1, labels2));

  // Empty labels read as zeros; wrong sizes and types are programming errors.
  cv::Mat empty_labels;
  model.ApplyDepth(a.depth, a.normals, &depth, &empty_labels);
  EXPECT_EQ(empty_labels.type(), CV_16UC1);
  EXPECT_EQ(cv::countNonZero(empty_labels), 0);
  cv::Mat small(10, 10, CV_32FC1, cv::Scalar(1.0));
  EXPECT_THROW(model.ApplyDepth(small, a.normals, &depth, nullptr), std::invalid_argument);
  cv::Mat bad_normals(kHeight, kWidth, CV_32FC1, cv::Scalar(0));
  EXPECT_THROW(model.ApplyDepth(a.depth, bad_normals, &depth, nullptr), std::invalid_argument);
}

// --- pose noise ------------------------------------------------------------------------------------
Eigen::Isometry3d SomePose(int i) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  T.translation() << 1.0 + 0.05 * i, -0.5, 1.2;
  return T;
}

TEST(SensorModelPoseTest, OffMeansIdentityDrift) {
  SensorModel model(SensorNoiseConfig{}, Camera(), kSeed);
  for (int i = 0; i < 10; ++i) {
    const Eigen::Isometry3d T = SomePose(i);
    EXPECT_TRUE(model.ApplyPose(T).matrix() == T.matrix());
  }
  EXPECT_TRUE(model.pose_drift().matrix() == Eigen::Matrix4d::Identity());
}

TEST(SensorModelPoseTest, DriftGrowsLikeRandomWalk) {
  SensorNoiseConfig c;
  c.pose_noise_enabled = true;
  constexpr int kSeeds = 400;
  const double st = c.pose_sigma_translation_m, sr = c.pose_sigma_rotation_deg * kDeg;
  for (int steps : {4, 16, 64}) {
    double t2 = 0, r2 = 0;
    for (int seed = 0; seed < kSeeds; ++seed) {
      SensorModel model(c, Camera(), seed);
      for (int i = 0; i < steps; ++i) {
        const Eigen::Isometry3d T = SomePose(i);
        const Eigen::Isometry3d reported = model.ApplyPose(T);
        ASSERT_TRUE((reported * T.inverse()).isApprox(model.pose_drift(), 1e-9));
      }
      t2 += model.pose_drift().translation().squaredNorm();
      r2 += std::pow(Eigen::AngleAxisd(model.pose_drift().rotation()).angle(), 2);
    }
    // E|t|^2 = 3 sigma^2 N for a 3-D random walk; the rotation angle likewise (small angles).
    const double t_ratio = std::sqrt(t2 / kSeeds / (3 * st * st * steps));
    const double r_ratio = std::sqrt(r2 / kSeeds / (3 * sr * sr * steps));
    std::printf("  %2d steps: rms translation / (sigma sqrt(3N)) %.3f, rms angle / (sigma sqrt(3N)) %.3f\n", steps,
                t_ratio, r_ratio);
    EXPECT_NEAR(t_ratio, 1.0, 0.08) << steps;
    EXPECT_NEAR(r_ratio, 1.0, 0.08) << steps;
  }
}

TEST(SensorModelPoseTest, DeterministicPerSeed) {
  SensorNoiseConfig c;
  c.pose_noise_enabled = true;
  SensorModel a(c, Camera(), kSeed), b(c, Camera(), kSeed), other(c, Camera(), kSeed + 1);
  bool differs = false;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Isometry3d T = SomePose(i);
    const Eigen::Isometry3d ra = a.ApplyPose(T), rb = b.ApplyPose(T), ro = other.ApplyPose(T);
    EXPECT_TRUE(ra.matrix() == rb.matrix()) << i;
    differs = differs || ra.matrix() != ro.matrix();
  }
  EXPECT_TRUE(differs);

  // Pose noise draws from its own engine: turning it on leaves the depth noise unchanged.
  Scene s = MixedScene();
  SensorModel with_pose(c, Camera(), kSeed), without_pose(SensorNoiseConfig{}, Camera(), kSeed);
  with_pose.ApplyPose(SomePose(0));
  cv::Mat d1, d2, l1 = s.labels.clone(), l2 = s.labels.clone();
  with_pose.ApplyDepth(s.depth, s.normals, &d1, &l1);
  without_pose.ApplyDepth(s.depth, s.normals, &d2, &l2);
  EXPECT_TRUE(SameBytes(d1, d2));
}

// --- timing (prints, never fails) ------------------------------------------------------------------
TEST(SensorModelTiming, PrintsApplyDepthTime640x480) {
  const Scene s = MixedScene();
  SensorModel model(SensorNoiseConfig{}, Camera(), kSeed);
  cv::Mat depth, labels;
  constexpr int kFrames = 30;
  double best_ms = 1e9, total_ms = 0;
  for (int i = 0; i < kFrames + 1; ++i) {
    s.labels.copyTo(labels);
    const auto t0 = std::chrono::steady_clock::now();
    model.ApplyDepth(s.depth, s.normals, &depth, &labels);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (i == 0) continue;  // first frame allocates the buffers
    best_ms = std::min(best_ms, ms);
    total_ms += ms;
  }
  std::printf("  ApplyDepth 640x480, all effects on: mean %.2f ms, best %.2f ms over %d frames\n",
              total_ms / kFrames, best_ms, kFrames);
  SUCCEED();
}

}  // namespace
}  // namespace primscene::sim
