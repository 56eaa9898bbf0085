// primscene bench perception: every segmentation backend on the kitchen frames (sensor noise as the
// config says: on in kitchen58.yaml), side by side: ms per frame for preprocess, segment, fit and
// total, the matched-surface rate against the simulator's labels, the judged surfaces' mean best
// IoU with one primitive (merged parts lower it; the matched rate does not see them), and each
// backend's speed relative to segment.lccp. The segment.labels row (ground-truth parts) bounds what
// any segmentation can give the fit. The last lines read the frames' own data for the parameter
// tests: the judged plane surfaces whose own points (the labels' pixels, exactly) have a plane
// within the tolerance of the truth, fitted by orthogonal least squares, plain or trimmed, and by
// least squares in inverse range (VisibleShapes), and in inverse range with the sensor's lateral
// shifts modelled (ShiftAwarePlaneNormals) or taken for errors in variables
// (ShiftCorrectedPlaneNormals); the share of them that an efficient unbiased
// estimator would fit within the tolerance, from the Cramér-Rao bound under the sensor model's
// noise (PlaneNormalChances); and the cylinders and spheres whose own points' radius, fitted
// across the true axis, is within its tolerance (OwnRadii).
// primscene bench fusion: Algorithm 1's cost per frame with 10^3, 10^4 and 10^5 stored primitives.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>
#include <map>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_config.h"
#include "commands.h"
#include "perception_loop.h"
#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/core/staging_dir.h"
#include "primscene/perception/eval/noise_bound.h"
#include "primscene/perception/eval/surface_match.h"
#include "primscene/perception/fusion/bench_fusion.h"
#include "primscene/perception/segment/registry.h"
#include "primscene/sim/sensor_model.h"
#include "primscene/sim/simulator.h"

namespace primscene::cli {
namespace {

// Two extractions of one frame agree: the same status, per-point segments and primitives, and the
// primitives' types, coefficients and inliers to the bit.
bool SameExtraction(const perception::ExtractionResult& a, const perception::ExtractionResult& b) {
  if (a.status != b.status || a.point_segment != b.point_segment || a.point_primitive != b.point_primitive ||
      a.primitives.size() != b.primitives.size())
    return false;
  for (size_t k = 0; k < a.primitives.size(); ++k) {
    const auto& p = a.primitives[k];
    const auto& q = b.primitives[k];
    if (p.type != q.type || p.coefficients.size() != q.coefficients.size() ||
        p.inliers_world.cols() != q.inliers_world.cols() || p.coefficients != q.coefficients ||
        p.inliers_world != q.inliers_world)
      return false;
  }
  return true;
}

// The (at most) three largest of `counts` (key -> count), largest first, ties by key.
template <typename Key>
std::vector<std::pair<Key, int>> LargestThree(const std::map<Key, int>& counts) {
  std::vector<std::pair<Key, int>> all(counts.begin(), counts.end());
  std::stable_sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  if (all.size() > 3) all.resize(3);
  return all;
}

// P(round(x) = k), x ~ N(0, sigma^2), sigma > 0: the chance that a lateral shift of
// round(N(0, sigma_L)) px is k px.
double ShiftMass(double sigma, int k) {
  auto cdf = [&](double x) { return 0.5 * std::erfc(-x / (sigma * std::sqrt(2.0))); };
  return cdf(k + 0.5) - cdf(k - 0.5);
}

// E[k^2] for k = round(x), x ~ N(0, sigma^2): the variance of a lateral shift of round(N(0, sigma_L)) px.
// Summed over k up to 8 sigma + 1 (the mass beyond is below 1e-15).
double RoundedGaussianVariance(double sigma) {
  if (!(sigma > 0)) return 0;
  double sum = 0;
  for (int k = 1; k - 0.5 <= 8 * sigma + 1; ++k) sum += 2.0 * k * k * ShiftMass(sigma, k);
  return sum;
}

// f(sigma) tabulated every 0.001 px on [0, 4] px (sigma_L is 0.8-1.1 px at the sensor model's
// default incidences), f itself elsewhere: the bench's per-pixel erfc sums took a third of its rows'
// time. Nearest: the closest entry; Interpolated (T = double): linear between the two either side.
template <typename T>
class SigmaTable {
 public:
  explicit SigmaTable(T (*f)(double)) : f_(f), table_(4001) {
    for (size_t j = 0; j < table_.size(); ++j) table_[j] = f(static_cast<double>(j) * kStep);
  }
  T Nearest(double sigma) const {
    const double x = sigma / kStep;
    return Inside(x) ? table_[static_cast<size_t>(std::lround(x))] : f_(sigma);
  }
  T Interpolated(double sigma) const {
    const double x = sigma / kStep;
    if (!Inside(x)) return f_(sigma);
    const size_t j = static_cast<size_t>(x);
    const double w = x - static_cast<double>(j);
    return (1 - w) * table_[j] + w * table_[j + 1];
  }

 private:
  static constexpr double kStep = 1e-3;
  bool Inside(double x) const { return x >= 0 && x < static_cast<double>(table_.size() - 1); }
  T (*f_)(double);
  std::vector<T> table_;
};

// ShiftMass for k = 0..3 (the same for -k): a lateral shift's mass, to 3 px (beyond, at most 0.4 %
// of it for sigma_L up to 1.2 px); all of it at 0 for sigma <= 0.
std::array<double, 4> RoundedGaussianMass(double sigma) {
  std::array<double, 4> p{};
  if (!(sigma > 0)) {
    p[0] = 1;
    return p;
  }
  for (int k = 0; k < 4; ++k) p[static_cast<size_t>(k)] = ShiftMass(sigma, k);
  return p;
}

// The pixels of a label image whose (2 r + 1)^2 window (the image's edge replicated) holds their
// own label only: where the window's smallest and largest labels agree.
cv::Mat UniformWindows(const cv::Mat& labels, int r) {
  const cv::Mat kernel = cv::Mat::ones(2 * r + 1, 2 * r + 1, CV_8U);
  cv::Mat lo, hi;
  cv::erode(labels, lo, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::dilate(labels, hi, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::Mat uniform = lo == hi;
  return uniform;
}

// Each label's majority of a label image: a pixel keeps a label when more than half of its
// (2 r + 1)^2 window (clipped to the image) holds it, else 0. The lateral shifts make a surface's
// labelled border ragged (a pixel outside takes the label from a source inside, one inside loses
// it to a source outside); the majority is nearer its true outline.
cv::Mat MajorityLabels(const cv::Mat& labels, int r) {
  cv::Mat out = labels.clone();  // a window of one label keeps it
  const cv::Mat uniform = UniformWindows(labels, r);
  const int W = labels.cols, H = labels.rows;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      if (uniform.at<uint8_t>(v, u)) continue;
      const int v0 = std::max(0, v - r), v1 = std::min(H - 1, v + r), u0 = std::max(0, u - r), u1 = std::min(W - 1, u + r);
      // Boyer-Moore's vote finds the only label that can hold more than half; then its count.
      uint16_t candidate = 0;
      int lead = 0;
      for (int b = v0; b <= v1; ++b) {
        const uint16_t* row = labels.ptr<uint16_t>(b);
        for (int a = u0; a <= u1; ++a) {
          if (lead == 0) candidate = row[a], lead = 1;
          else lead += row[a] == candidate ? 1 : -1;
        }
      }
      int count = 0;
      for (int b = v0; b <= v1; ++b) {
        const uint16_t* row = labels.ptr<uint16_t>(b);
        for (int a = u0; a <= u1; ++a) count += row[a] == candidate;
      }
      out.at<uint16_t>(v, u) = 2 * count > (v1 - v0 + 1) * (u1 - u0 + 1) ? candidate : 0;
    }
  return out;
}

// For each plane surface with at least `min_points` valid labelled pixels in frame f: the normal of
// its pixels fitted in inverse range (perception::InverseRangePlane) after each pixel's ray is moved
// to its expected source, p + E[delta | the source shows the surface], delta = round(N(0, sigma_L))
// in u and in v (the sensor model's lateral shift, sigma_L at the pixel's true incidence; a source
// beyond the image is clamped to its edge, as the sensor's is). A pixel shows its source's depth
// along its own ray; at the surface's image border only the sources on the surface keep the label,
// so the border reads depths from further in and the strip's slope comes out flat: with the shift
// modelled it does not. The surface's pixels, for the expectation: [0] the 5 px majority of the
// frame's labels (MajorityLabels: what the data tell), [1] the noise-free labels (the model's own
// limit). Empty when the sensor's lateral shifts are off.
std::map<uint32_t, std::array<Eigen::Vector3d, 2>> ShiftAwarePlaneNormals(const sim::SimFrame& f,
                                                                         const std::map<uint32_t, sim::Surface>& surfaces,
                                                                         const sim::SensorModel& sensor, int min_points) {
  std::map<uint32_t, std::array<Eigen::Vector3d, 2>> normals;
  if (!sensor.config().lateral_enabled) return normals;
  constexpr int kReach = 3;
  const perception::Intrinsics& K = f.frame.K;
  const Eigen::Matrix3d R = f.T_world_camera_true.rotation();
  const Eigen::Isometry3d& T = f.frame.T_world_camera;  // the reported pose, as the cloud's
  const int W = f.labels.cols, H = f.labels.rows;
  const cv::Mat majority = MajorityLabels(f.labels, 2);
  const std::array<const cv::Mat*, 2> masks = {&majority, &f.ideal.labels};
  // A pixel whose sources within reach all show its label has no expected shift.
  const std::array<cv::Mat, 2> uniform = {UniformWindows(majority, kReach), UniformWindows(f.ideal.labels, kReach)};
  static const SigmaTable<std::array<double, 4>> kShiftMass(RoundedGaussianMass);
  std::map<uint32_t, std::array<std::vector<Eigen::Vector3d>, 2>> points;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const uint16_t label = f.labels.at<uint16_t>(v, u);
      const auto it = surfaces.find(label);
      const float z = f.frame.depth_m.at<float>(v, u);
      if (it == surfaces.end() || it->second.type != perception::PrimitiveType::kPlane || !std::isfinite(z)) continue;
      auto& own = points[label];
      // The shift's masses at the pixel's true incidence, once per pixel and only where a mask's
      // window is not its label throughout (most pixels are inside their surface).
      std::optional<std::array<double, 4>> mass_at;
      auto mass_here = [&]() -> const std::array<double, 4>& {
        if (!mass_at) {
          const Eigen::Vector3d ray = K.Backproject(u, v, 1.0);
          const double incidence =
              std::acos(std::min(1.0, std::abs((R.transpose() * it->second.normal).dot(ray)) / ray.norm()));
          mass_at = kShiftMass.Nearest(sensor.LateralSigmaPx(incidence));
        }
        return *mass_at;
      };
      for (size_t m = 0; m < masks.size(); ++m) {
        if (uniform[m].at<uint8_t>(v, u) && masks[m]->at<uint16_t>(v, u) == label) {
          own[m].push_back(T * K.Backproject(u, v, z));
          continue;
        }
        const std::array<double, 4>& mass = mass_here();
        double sum = 0, su = 0, sv = 0;
        for (int b = -kReach; b <= kReach; ++b) {
          const int vv = std::clamp(v + b, 0, H - 1);
          for (int a = -kReach; a <= kReach; ++a) {
            const int uu = std::clamp(u + a, 0, W - 1);
            if (masks[m]->at<uint16_t>(vv, uu) != label) continue;
            const double weight = mass[static_cast<size_t>(std::abs(a))] * mass[static_cast<size_t>(std::abs(b))];
            sum += weight;
            su += weight * (uu - u);
            sv += weight * (vv - v);
          }
        }
        const double du = sum > 0 ? su / sum : 0, dv = sum > 0 ? sv / sum : 0;
        own[m].push_back(T * K.Backproject(u + du, v + dv, z));
      }
    }
  for (const auto& [label, p] : points) {
    if (static_cast<int>(p[0].size()) < min_points) continue;
    for (size_t m = 0; m < masks.size(); ++m)
      normals[label][m] = perception::InverseRangePlane(p[m], T.translation()).head<3>();
  }
  return normals;
}

// For each plane surface with at least `min_points` valid labelled pixels in frame f: the normal of
// exactly those pixels (the frame's labels: the pixels whose source showed the surface) fitted in
// inverse depth with the lateral shifts taken out as errors in variables
// (perception::ShiftCorrectedPlane), each pixel's shift variance E[round(N(0, sigma_L))^2] at its
// incidence on the plane that the same pixels give without the correction: no mask, no truth but
// the labels. Empty when the sensor's lateral shifts are off.
std::map<uint32_t, Eigen::Vector3d> ShiftCorrectedPlaneNormals(const sim::SimFrame& f,
                                                               const std::map<uint32_t, sim::Surface>& surfaces,
                                                               const sim::SensorModel& sensor, int min_points) {
  std::map<uint32_t, Eigen::Vector3d> normals;
  if (!sensor.config().lateral_enabled) return normals;
  static const SigmaTable<double> kShiftVariance(RoundedGaussianVariance);
  const perception::Intrinsics& K = f.frame.K;
  std::map<uint32_t, std::vector<perception::ShiftedPixel>> pixels;
  for (int v = 0; v < f.labels.rows; ++v)
    for (int u = 0; u < f.labels.cols; ++u) {
      const uint16_t label = f.labels.at<uint16_t>(v, u);
      const auto it = surfaces.find(label);
      const float z = f.frame.depth_m.at<float>(v, u);
      if (it == surfaces.end() || it->second.type != perception::PrimitiveType::kPlane || !std::isfinite(z)) continue;
      pixels[label].push_back({static_cast<double>(u), static_cast<double>(v), static_cast<double>(z), 0.0});
    }
  for (auto& [label, own] : pixels) {
    if (static_cast<int>(own.size()) < min_points) continue;
    const Eigen::Vector4d plain = perception::ShiftCorrectedPlane(own, K);  // every variance still 0
    if (plain.head<3>().isZero()) continue;
    for (auto& p : own) {
      const Eigen::Vector3d ray = K.Backproject(p.u_px, p.v_px, 1.0).normalized();
      const double incidence = std::acos(std::min(1.0, std::abs(ray.dot(plain.head<3>()))));
      p.shift_variance_px2 = kShiftVariance.Interpolated(sensor.LateralSigmaPx(incidence));
    }
    const Eigen::Vector4d corrected = perception::ShiftCorrectedPlane(own, K);
    if (!corrected.head<3>().isZero()) normals[label] = f.frame.T_world_camera.rotation() * corrected.head<3>();
  }
  return normals;
}

// For each plane surface of `surfaces` with at least `min_points` valid pixels in frame f: the
// chance that an efficient unbiased estimator of its plane from exactly those pixels (at full
// resolution) gets the normal within tol_rad of the truth, from the Cramér-Rao bound on the
// ranges along the pixels' rays (PlaneTiltCovariance, at the true camera pose). [0]: the sensor's
// axial noise alone, sigma_z(z, incidence): a bound, since the quantisation and the lateral shifts
// that follow only take information away (to first order: a shifted pixel reads a neighbour's
// range). [1]: with their variances added as Gaussian noise, an estimate: the quantisation's
// step^2 / 12 and the lateral shift's E[round(N(0, sigma_L))^2] times the plane's depth slope
// [m/px] squared, in u and in v. Both take the shifts for zero-mean, which they are not at the
// surface's image boundary: only a shift from inside brings its label outside, with a depth of
// the inside, which pulls a narrow strip's fit towards facing the sensor (with the shifts off, the
// inverse-range row above comes within a few points of this one).
std::map<uint32_t, std::array<double, 2>> PlaneNormalChances(const sim::SimFrame& f,
                                                             const std::map<uint32_t, sim::Surface>& surfaces,
                                                             const sim::SensorModel& sensor, int min_points,
                                                             double tol_rad) {
  struct Pixels {
    std::vector<Eigen::Vector3d> rays;
    std::vector<double> sigma[2];
  };
  std::map<uint32_t, Pixels> pixels;
  const perception::Intrinsics& K = f.frame.K;
  const Eigen::Matrix3d R = f.T_world_camera_true.rotation();
  const Eigen::Vector3d c = f.T_world_camera_true.translation();
  const bool lateral = sensor.config().lateral_enabled, quantised = sensor.config().quantisation_enabled;
  static const SigmaTable<double> kShiftVariance(RoundedGaussianVariance);
  for (int v = 0; v < f.labels.rows; ++v)
    for (int u = 0; u < f.labels.cols; ++u) {
      const uint32_t label = f.labels.at<uint16_t>(v, u);
      const auto it = surfaces.find(label);
      if (it == surfaces.end() || it->second.type != perception::PrimitiveType::kPlane ||
          !std::isfinite(f.frame.depth_m.at<float>(v, u)))
        continue;
      const sim::Surface& s = it->second;
      // The pixel's ray (z = 1 in the camera) and the true plane in the camera: n_c . x = h.
      const Eigen::Vector3d ray = K.Backproject(u, v, 1.0);
      const Eigen::Vector3d n_c = R.transpose() * s.normal;
      const double h = s.offset_m - s.normal.dot(c), facing = n_c.dot(ray);
      const double z = h / facing;  // the true depth along the optical axis
      if (!(z > 0) || !std::isfinite(z)) continue;
      const double incidence = std::acos(std::min(1.0, std::abs(facing) / ray.norm()));
      const double axial = sensor.AxialSigma(z, incidence);
      double variance = axial * axial;
      if (quantised) variance += std::pow(sensor.QuantisationStep(z), 2) / 12;
      if (lateral) {
        const double dz_du = -z * n_c.x() / (K.fx_px * facing), dz_dv = -z * n_c.y() / (K.fy_px * facing);
        const double shift_variance = kShiftVariance.Interpolated(sensor.LateralSigmaPx(incidence));
        variance += shift_variance * (dz_du * dz_du + dz_dv * dz_dv);
      }
      Pixels& p = pixels[label];
      p.rays.push_back(R * ray.normalized());
      // Range = z |ray|: its sigma is the depth's times |ray|.
      p.sigma[0].push_back(axial * ray.norm());
      p.sigma[1].push_back(std::sqrt(variance) * ray.norm());
    }
  std::map<uint32_t, std::array<double, 2>> chances;
  for (const auto& [label, p] : pixels) {
    if (static_cast<int>(p.rays.size()) < min_points) continue;
    const sim::Surface& s = surfaces.at(label);
    const double h = s.offset_m - s.normal.dot(c);
    for (int j = 0; j < 2; ++j)
      chances[label][j] =
          perception::ProbabilityWithinRadius(perception::PlaneTiltCovariance(p.rays, p.sigma[j], s.normal, h), tol_rad);
  }
  return chances;
}

}  // namespace

int RunBenchPerception(const BenchPerceptionOptions& options) {
  // The targets are per core: OpenCV (the colour edges' Canny and dilation) would otherwise spread
  // its loops over every core. Sequential it is no slower here (2026-12-17: 29.1 / 30.2 ms against
  // 29.5 / 30.6 ms per organized frame with OpenCV's default threads).
  cv::setNumThreads(1);
  sim::SimConfig sim_config;
  PerceptionSettings base;
  YAML::Node resolved;
  if (!ReadBenchConfig("primscene bench perception", options.config, options.overrides, &sim_config, &base, &resolved))
    return kExitSetup;
  // The segmentation stages of the registry, in its order; --backend picks among them.
  std::vector<std::string> known;
  for (const auto& stage : perception::AllStages())
    if (stage.key.rfind("segment.", 0) == 0) known.push_back(stage.key);
  std::vector<std::string> backends = options.backends.empty() ? known : options.backends;
  for (const auto& b : backends)
    if (std::find(known.begin(), known.end(), b) == known.end()) {
      std::string all;
      for (const auto& k : known) all += (all.empty() ? "" : ", ") + k;
      std::fprintf(stderr, "primscene bench perception: --backend: unknown segmentation stage '%s' (one of %s)\n",
                   b.c_str(), all.c_str());
      return kExitSetup;
    }
  // --out: the folder is staged now, so that one that cannot be made is a setup error before the
  // bench runs, and a bench that fails leaves nothing behind.
  std::unique_ptr<StagingDir> out_dir;
  if (!options.out_dir.empty()) {
    if (!OutputFolderUsable("primscene bench perception", options.out_dir)) return kExitSetup;
    try {
      out_dir = std::make_unique<StagingDir>(options.out_dir);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "primscene bench perception: --out: %s\n", e.what());
      return kExitSetup;
    }
  }
  // Why a judged surface is not matched, in the order the rule checks it: no single primitive holds
  // half its points (split: its points spread over primitives or left out), the best primitive has
  // the wrong type, or its parameters are off.
  struct Row {
    double pre = 0, seg = 0, fit = 0;
    int judged = 0, matched = 0, frames = 0;
    double iou_sum = 0;
    int split = 0, wrong_type = 0, off_parameters = 0;
    int failed_frames = 0;  // extraction status not ok
    int width_judged[4] = {0, 0, 0, 0}, width_matched[4] = {0, 0, 0, 0};  // by kWidthBins
    // The judged plane surfaces, and those whose own points' least-squares plane (VisibleShapes)
    // is within the normal tolerance: what the frames' noise allows a least-squares fit of the raw
    // pixels (not a bound: averaging the pixels first, preprocess.subsample.block_mean, also
    // shrinks the noise's bias on the normal, and perfect parts matched more than this allows).
    int planes[4] = {0, 0, 0, 0}, planes_own_ok[4] = {0, 0, 0, 0}, planes_trimmed_ok[4] = {0, 0, 0, 0};
    int planes_range_ok[4] = {0, 0, 0, 0};  // by least squares in inverse range
    // ... in inverse range with the lateral shifts modelled (ShiftAwarePlaneNormals): [0] the labels'
    // majority, [1] the noise-free labels as the surface's pixels.
    int planes_shift_ok[2][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}};
    int planes_eiv_ok[4] = {0, 0, 0, 0};  // ... with the shifts as errors in variables (ShiftCorrectedPlaneNormals)
    // The judged cylinders and spheres, and those whose own points' radius, fitted across the true
    // axis (OwnRadii), is within the radius tolerance.
    int round[4] = {0, 0, 0, 0}, round_own_ok[4] = {0, 0, 0, 0};
    // The judged planes' expected count that an efficient unbiased estimator would fit within the
    // normal tolerance (PlaneNormalChances): [0] axial noise alone (a bound), [1] all the noise.
    double planes_chance[2][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}};
    // The judged surfaces the noise allows (the planes and round surfaces that pass as above, every
    // cone), and how many of those the backend matched.
    int attainable = 0, attainable_matched = 0;
    perception::FitCounts fit_counts;  // the fit's hypotheses, summed over the frames (one run each)
  };
  // Judged surfaces by their visible width (VisibleShapes): most misses are strips a few cm wide.
  constexpr double kWidthBins[4] = {0, 0.03, 0.06, 0.12};  // lower edges [m]
  constexpr const char* kWidthNames[4] = {"< 3 cm", "3-6 cm", "6-12 cm", ">= 12 cm"};
  constexpr int kBins = static_cast<int>(std::size(kWidthBins));
  auto width_bin = [&](double w) {
    int b = 0;
    while (b + 1 < kBins && w >= kWidthBins[b + 1]) ++b;
    return b;
  };
  const perception::SurfaceMatchConfig kMatch;  // the rule: 500 points, half of them, 2 deg, 5 mm
  std::map<std::string, Row> rows;
  try {
    // The scene's surfaces, the same in every simulator made from sim_config: the truth the matches
    // are judged against, and each plane face's narrow side (the smaller side of its first
    // rectangle; 0 for other surfaces): thin strips such as a board's edge or a handle's face are
    // where most misses sit.
    std::map<uint32_t, perception::SurfaceTruth> truth;
    std::map<uint32_t, sim::Surface> surfaces;
    std::map<uint32_t, double> narrow_side;
    // The frames' own shapes (widths, own planes and radii) depend on the frames alone, which are the
    // same for every backend: taken in a pass of their own before any backend is timed (between a
    // backend's timed extractions their work slowed its preprocessing by 0.2-0.4 ms a frame).
    std::vector<std::map<uint32_t, perception::VisibleShape>> shapes_of_frame;
    std::vector<std::map<uint32_t, double>> radii_of_frame;
    std::vector<std::map<uint32_t, std::array<double, 2>>> chances_of_frame;
    std::vector<std::map<uint32_t, std::array<Eigen::Vector3d, 2>>> shift_aware_of_frame;
    std::vector<std::map<uint32_t, Eigen::Vector3d>> shift_corrected_of_frame;
    auto labels_of = [](const sim::SimFrame& f) {
      std::vector<uint32_t> labels(f.labels.total());
      for (int v = 0; v < f.labels.rows; ++v)
        for (int u = 0; u < f.labels.cols; ++u) labels[static_cast<size_t>(v) * f.labels.cols + u] = f.labels.at<uint16_t>(v, u);
      return labels;
    };
    {
      sim::Simulator sim(sim_config);  // same seed: the same noisy frames as every backend's
      for (const auto& s : sim.scene().surfaces()) {
        perception::SurfaceTruth& t = truth[s.label];
        t.type = s.type;
        t.normal = s.normal;
        t.radius_m = s.radius_m;
        t.half_angle_rad = s.half_angle_rad;
        t.axis = s.axis;
        t.center = s.type == perception::PrimitiveType::kCylinder ? s.axis_start : s.center;
        surfaces[s.label] = s;
        narrow_side[s.label] =
            s.outline.size() >= 4 ? std::min((s.outline[1] - s.outline[0]).norm(), (s.outline[2] - s.outline[1]).norm()) : 0;
      }
      sim::SimFrame f;
      const size_t n = std::min<size_t>(options.frames, sim.num_views());
      // The sensor's noise model, for its sigmas only (its random numbers are not drawn).
      std::unique_ptr<sim::SensorModel> sensor;
      for (size_t i = 0; i < n; ++i) {
        sim.Render(i, &f);
        const auto cloud = perception::MakeOrganizedCloud(f.frame, nullptr);
        const std::vector<uint32_t> labels = labels_of(f);
        const Eigen::Vector3d centre = f.frame.T_world_camera.translation();
        shapes_of_frame.push_back(perception::VisibleShapes(labels, *cloud, 2.5, &centre));
        radii_of_frame.push_back(perception::OwnRadii(labels, *cloud, truth, kMatch.min_points));
        if (!sim_config.noise.enabled) continue;
        if (!sensor) sensor = std::make_unique<sim::SensorModel>(sim_config.noise, f.frame.K, sim_config.seed);
        chances_of_frame.push_back(
            PlaneNormalChances(f, surfaces, *sensor, kMatch.min_points, kMatch.max_normal_deg * M_PI / 180));
        shift_aware_of_frame.push_back(ShiftAwarePlaneNormals(f, surfaces, *sensor, kMatch.min_points));
        shift_corrected_of_frame.push_back(ShiftCorrectedPlaneNormals(f, surfaces, *sensor, kMatch.min_points));
      }
    }
    for (const std::string& backend : backends) {
      sim::Simulator sim(sim_config);  // same seed: the same noisy frames for every backend
      perception::ExtractionConfig cfg = base.extraction;
      cfg.segmenter = backend;
      Row& row = rows[backend];
      sim::SimFrame f;
      const size_t n = std::min<size_t>(options.frames, sim.num_views());
      for (size_t i = 0; i < n; ++i) {
        sim.Render(i, &f);
        // Only segment.labels reads the labels; every other backend gets a cloud without them.
        const auto cloud = perception::MakeOrganizedCloud(f.frame, perception::ReadsPointLabels(backend) ? &f.labels : nullptr);
        // The first frame once untimed first: the process's first extraction pays its start-up
        // (the heap grown page by page, about 30 ms on this machine), which would otherwise land
        // in whichever backend runs first (its 58-frame mean +0.5 ms). The same rendered frame, so
        // the simulator's noise draws stay those of every other run.
        if (i == 0) perception::Extract(*cloud, f.frame.T_world_camera, f.ArmBoxes(), cfg, f.frame.stamp_s);
        auto r = perception::Extract(*cloud, f.frame.T_world_camera, f.ArmBoxes(), cfg, f.frame.stamp_s);
        // --repeat: the stage times are this frame's minimum over the runs (a noisy machine's slow
        // spells last seconds, longer than a frame); every run must give the same primitives.
        for (int run = 1; run < options.repeat; ++run) {
          const auto again = perception::Extract(*cloud, f.frame.T_world_camera, f.ArmBoxes(), cfg, f.frame.stamp_s);
          if (!SameExtraction(r, again))
            throw std::runtime_error(backend + " view " + std::to_string(i) + ": run " + std::to_string(run + 1) +
                                     " gave other primitives than the first (not deterministic)");
          r.preprocess_ms = std::min(r.preprocess_ms, again.preprocess_ms);
          r.segment_ms = std::min(r.segment_ms, again.segment_ms);
          r.fit_ms = std::min(r.fit_ms, again.fit_ms);
        }
        // A frame without primitives is a result (its surfaces count as unmatched), not an error.
        if (r.status != perception::ExtractionStatus::kOk) {
          ++row.failed_frames;
          if (r.status != perception::ExtractionStatus::kNoPrimitives) {
            std::fflush(stdout);  // whole lines on a shared 2>&1 pipe (see "done" below)
            std::fprintf(stderr, "  %s view %zu: %s\n", backend.c_str(), i, r.reason.c_str());
          }
        }
        const std::vector<uint32_t> labels = labels_of(f);
        const auto m = perception::MatchSurfaces(labels, r.point_primitive, r.primitives, truth, kMatch);
        // --details: pixels per (surface label, primitive), counted once per frame; each miss reads
        // what its best primitive holds and where its own pixels went from it.
        std::map<std::pair<uint32_t, int>, int> label_primitive;
        // ... and, of each surface's pixels that no primitive holds, those in a segment (a fit left
        // them out) rather than in none (unmapped, or without a normal).
        std::map<uint32_t, int> label_unfitted;
        if (options.details)
          for (size_t j = 0; j < labels.size(); ++j) {
            ++label_primitive[{labels[j], r.point_primitive[j]}];
            if (r.point_primitive[j] < 0 && r.point_segment[j] >= 0) ++label_unfitted[labels[j]];
          }
        const auto& shapes = shapes_of_frame[i];
        const auto& own_radii = radii_of_frame[i];
        row.pre += r.preprocess_ms;
        row.seg += r.segment_ms;
        row.fit += r.fit_ms;
        row.fit_counts += r.fit_counts;
        row.judged += m.judged;
        row.matched += m.matched;
        row.iou_sum += m.iou_sum;
        ++row.frames;
        for (const auto& s : m.surfaces) {
          // The visible width is capped by the face's narrow side: a sink's 1 cm rim, seen all
          // round, spreads its points over 0.5 m.
          const double narrow_m = narrow_side.at(s.label);
          const perception::VisibleShape& shape = shapes.at(s.label);
          const double width_m = narrow_m > 0 ? std::min(narrow_m, shape.width_m) : shape.width_m;
          const int bin = width_bin(width_m);
          ++row.width_judged[bin];
          row.width_matched[bin] += s.matched ? 1 : 0;
          const perception::SurfaceTruth& t = truth.at(s.label);
          const bool plane = t.type == perception::PrimitiveType::kPlane;
          auto within = [&](const Eigen::Vector3d& nrm) {
            const double c = std::abs(nrm.dot(t.normal.normalized()));
            return std::acos(std::min(1.0, c)) <= kMatch.max_normal_deg * M_PI / 180 ? 1 : 0;
          };
          const bool round = t.type == perception::PrimitiveType::kCylinder || t.type == perception::PrimitiveType::kSphere;
          int own_ok = 1;  // cones: not checked
          if (plane) {
            own_ok = within(shape.plane_normal);
            ++row.planes[bin];
            row.planes_own_ok[bin] += own_ok;
            row.planes_trimmed_ok[bin] += within(shape.trimmed_plane_normal);
            row.planes_range_ok[bin] += within(shape.range_plane_normal);
            if (i < shift_aware_of_frame.size()) {
              const auto aware = shift_aware_of_frame[i].find(s.label);
              for (int j = 0; j < 2 && aware != shift_aware_of_frame[i].end(); ++j)
                row.planes_shift_ok[j][bin] += within(aware->second[static_cast<size_t>(j)]);
            }
            if (i < shift_corrected_of_frame.size()) {
              const auto corrected = shift_corrected_of_frame[i].find(s.label);
              if (corrected != shift_corrected_of_frame[i].end()) row.planes_eiv_ok[bin] += within(corrected->second);
            }
            if (i < chances_of_frame.size()) {
              const auto chance = chances_of_frame[i].find(s.label);
              for (int j = 0; j < 2 && chance != chances_of_frame[i].end(); ++j)
                row.planes_chance[j][bin] += chance->second[j];
            }
          } else if (round) {
            const auto radius = own_radii.find(s.label);
            own_ok = radius != own_radii.end() && std::abs(radius->second - t.radius_m) <= kMatch.max_radius_m ? 1 : 0;
            ++row.round[bin];
            row.round_own_ok[bin] += own_ok;
          }
          if (own_ok) {
            ++row.attainable;
            row.attainable_matched += s.matched ? 1 : 0;
          }
          if (s.matched) continue;
          const char* why = "parameters";
          if (s.best_count < 0.5 * s.points) {
            ++row.split;
            why = "split";
          } else if (!s.right_type) {
            ++row.wrong_type;
            why = "type";
          } else {
            ++row.off_parameters;
          }
          if (!options.details) continue;
          const sim::Surface& gt = surfaces.at(s.label);
          std::string got = "none";
          if (s.best_primitive >= 0) {
            const auto& p = r.primitives[s.best_primitive];
            got = perception::ToString(p.type);
            char extra[64] = "";
            if (p.type == perception::PrimitiveType::kCylinder || p.type == perception::PrimitiveType::kSphere)
              std::snprintf(extra, sizeof extra, " r=%.4f", p.Radius());
            else if (p.type == perception::PrimitiveType::kPlane)
              std::snprintf(extra, sizeof extra, " %.2f deg",
                            std::acos(std::min(1.0, std::abs(p.PlaneNormal().normalized().dot(gt.normal)))) * 180 / M_PI);
            else if (p.type == perception::PrimitiveType::kCone && p.coefficients.size() == 7)
              std::snprintf(extra, sizeof extra, " half=%.2f deg", p.coefficients(6) * 180 / M_PI);
            got += extra;
            // What the best primitive holds: its pixels' three most frequent surfaces (a plane tilted
            // by a parallel face it took in, a cylinder laid over two faces of a box).
            std::map<uint32_t, int> holds;
            for (const auto& [key, count] : label_primitive)
              if (key.second == s.best_primitive) holds[key.first] = count;
            const char* separator = ", holding ";
            for (const auto& [label, count] : LargestThree(holds)) {
              const auto it = surfaces.find(label);
              got += separator + std::to_string(count) + " px of " +
                     (it == surfaces.end() ? std::string("no surface") : it->second.object + "/" + it->second.part);
              separator = ", ";
            }
          }
          // Where the surface's own pixels went: the primitives holding most of them, and how many
          // no primitive holds (depth-edge bands without normals, fits that left them out).
          std::map<int, int> spread;
          int in_none = 0;
          for (const auto& [key, count] : label_primitive)
            if (key.first == s.label) (key.second >= 0 ? spread[key.second] : in_none) = count;
          got += "; its pixels:";
          for (const auto& [prim, count] : LargestThree(spread))
            got += " " + std::to_string(count) + " in " + perception::ToString(r.primitives[static_cast<size_t>(prim)].type) +
                   " " + std::to_string(prim) + ",";
          got += " " + std::to_string(in_none) + " in none (" + std::to_string(label_unfitted[s.label]) + " of them in a segment)";
          std::printf(
              "  %s view %zu: %-10s label %u %s %s/%s (r=%.4f, narrow side %.3f m, visible width %.3f m) %d pts, best "
              "%.2f -> %s%s\n",
              backend.c_str(), i, why, s.label, perception::ToString(gt.type), gt.object.c_str(), gt.part.c_str(),
              gt.radius_m, narrow_m, width_m, s.points, s.points ? static_cast<double>(s.best_count) / s.points : 0.0,
              got.c_str(), plane ? (own_ok ? " (own plane within tolerance)" : " (own plane off)")
                              : round ? (own_ok ? " (own radius within tolerance)" : " (own radius off)") : "");
        }
      }
      // The --details lines go to a buffered stdout: flushed first, so that with 2>&1 this progress
      // line cannot land inside one of them (a block boundary in mid-line split one in a CLI test).
      std::fflush(stdout);
      std::fprintf(stderr, "  %s done\n", backend.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "primscene bench perception: %s\n", e.what());
    return kExitFailure;
  }
  const bool have_lccp = rows.count("segment.lccp") > 0;
  const Row lccp = have_lccp ? rows.at("segment.lccp") : Row{};
  const double lccp_total = (lccp.pre + lccp.seg + lccp.fit) / std::max(1, lccp.frames);
  // The seed draws the frames' noise and every RANSAC sample: another seed gives other counts
  // (scripts/bench_seeds.sh compares settings over several).
  std::printf("primscene bench perception: %d frames of %s (noise %s, seed %llu), ms per frame (mean%s; each backend "
              "after one untimed extraction)\n",
              rows[backends.front()].frames, options.config.c_str(), sim_config.noise.enabled ? "on" : "off",
              static_cast<unsigned long long>(sim_config.seed),
              options.repeat > 1 ? (" of each frame's minimum over " + std::to_string(options.repeat) + " runs").c_str() : "");
  std::printf("%-24s %11s %9s %8s %9s %17s %9s %14s   %s   %s\n", "backend", "preprocess", "segment", "fit", "total",
              "matched/judged", "mean IoU", "speed vs lccp", "unmatched: split / type / parameters", "frames not ok");
  // "x% (ok/n)", the form of every rate below.
  auto rate = [](int ok, int n) {
    char cell[48];
    std::snprintf(cell, sizeof cell, "%.1f%% (%d/%d)", n ? 100.0 * ok / n : 0.0, ok, n);
    return std::string(cell);
  };
  // One cell per width bin (ok[b] of n[b]); the sums of both.
  auto print_bins = [&](const int* ok, const int* n) {
    std::pair<int, int> sum{0, 0};
    for (int b = 0; b < kBins; ++b) {
      std::printf(" %20s", rate(ok[b], n[b]).c_str());
      sum.first += ok[b];
      sum.second += n[b];
    }
    return sum;
  };
  for (const std::string& backend : backends) {
    const Row& r = rows[backend];
    const double k = 1.0 / std::max(1, r.frames);
    const double total = (r.pre + r.seg + r.fit) * k;
    char ratio[16] = "-";
    if (have_lccp && total > 0) std::snprintf(ratio, sizeof ratio, "%.2fx", lccp_total / total);
    std::printf("%-24s %11.1f %9.1f %8.1f %9.1f %17s %9.3f %14s   %5d / %d / %d %17d\n", backend.c_str(), r.pre * k,
                r.seg * k, r.fit * k, total, rate(r.matched, r.judged).c_str(), r.judged ? r.iou_sum / r.judged : 0.0,
                ratio, r.split, r.wrong_type, r.off_parameters, r.failed_frames);
  }
  std::printf("matched rate by the judged surface's visible width in its frame (sqrt(12 x middle eigenvalue of its "
              "points' covariance), at most a plane face's narrow side)\n");
  std::printf("%-24s", "backend");
  for (const char* name : kWidthNames) std::printf(" %20s", name);
  std::printf("\n");
  for (const std::string& backend : backends) {
    const Row& r = rows[backend];
    std::printf("%-24s", backend.c_str());
    print_bins(r.width_matched, r.width_judged);
    std::printf("\n");
  }
  // The frames' own limit (the same noisy frames for every backend: the first row's counts).
  {
    const Row& r = rows[backends.front()];
    const bool shifts = sim_config.noise.enabled && sim_config.noise.lateral_enabled;
    std::printf("judged plane surfaces whose own points' plane is within %.0f deg of the truth (what a fit of the raw "
                "pixels gets: orthogonal least squares, plain or trimmed, or least squares in inverse range from the "
                "sensor%s)\n",
                kMatch.max_normal_deg,
                shifts ? "; shift-aware: in inverse range, each pixel's ray moved by its expected lateral shift given "
                         "that its source shows the surface, the surface's pixels the 5 px majority of its labels or "
                         "its noise-free labels; errors in variables: in inverse depth, the frame's labelled pixels' "
                         "second moments less the lateral shifts' variance"
                       : "");
    int planes_off = 0;  // by least squares
    std::vector<std::pair<const char*, const int*>> fits = {{"least squares", r.planes_own_ok},
                                                            {"trimmed least squares", r.planes_trimmed_ok},
                                                            {"in inverse range", r.planes_range_ok}};
    if (shifts) {
      fits.emplace_back("shift-aware (majority)", r.planes_shift_ok[0]);
      fits.emplace_back("shift-aware (noise-free)", r.planes_shift_ok[1]);
      fits.emplace_back("errors in variables", r.planes_eiv_ok);
    }
    for (const auto& [name, ok] : fits) {
      std::printf("%-24s", name);
      const auto [good, planes] = print_bins(ok, r.planes);
      if (ok == r.planes_own_ok) planes_off = planes - good;
      std::printf("   all %s; matched rate if every other surface matched: %s\n", rate(good, planes).c_str(),
                  rate(r.judged - (planes - good), r.judged).c_str());
    }
    if (sim_config.noise.enabled) {
      std::printf("judged plane surfaces an efficient unbiased estimator would fit within %.0f deg, expected (the "
                  "Cramer-Rao bound of a plane from each surface's valid pixels at full resolution: any segmentation, "
                  "any fit without a prior on the normal)\n",
                  kMatch.max_normal_deg);
      for (int j = 0; j < 2; ++j) {
        std::printf("%-24s", j == 0 ? "axial noise (bound)" : "all the sensor's noise");
        double expected = 0;
        int planes = 0;
        for (int b = 0; b < kBins; ++b) {
          char cell[48];
          const double share = r.planes[b] ? 100.0 * r.planes_chance[j][b] / r.planes[b] : 0.0;
          std::snprintf(cell, sizeof cell, "%.1f%% (%.0f/%d)", share, r.planes_chance[j][b], r.planes[b]);
          std::printf(" %20s", cell);
          expected += r.planes_chance[j][b];
          planes += r.planes[b];
        }
        std::printf("   all %.1f%% (%.0f/%d); matched rate if every other surface matched: %.1f%% (%.0f/%d)\n",
                    planes ? 100.0 * expected / planes : 0.0, expected, planes,
                    r.judged ? 100.0 * (r.judged - planes + expected) / r.judged : 0.0, r.judged - planes + expected,
                    r.judged);
      }
    }
    std::printf("judged cylinders and spheres whose own points' radius (fitted across the true axis) is within %.0f mm "
                "of the truth\n%-24s",
                kMatch.max_radius_m * 1000, "");
    const auto [round_ok, round] = print_bins(r.round_own_ok, r.round);
    std::printf("   all %s\nmatched rate if every other surface matched (planes by least squares, cylinders and "
                "spheres by radius): %s\n",
                rate(round_ok, round).c_str(), rate(r.judged - planes_off - (round - round_ok), r.judged).c_str());
    std::printf("matched among the judged surfaces the noise allows (the planes and the cylinders and spheres that pass "
                "above, every cone):\n");
    for (const std::string& backend : backends)
      std::printf("%-24s %s\n", backend.c_str(), rate(rows[backend].attainable_matched, rows[backend].attainable).c_str());
  }
  // Where the fit's time goes: the hypotheses it finished (inliers selected and refitted), those the
  // finish rejected, and those kept, per frame.
  std::printf("fit hypotheses per frame, by type: finished (rejected for support / for shape) kept\n");
  std::printf("%-24s", "backend");
  const perception::PrimitiveType kFitted[] = {perception::PrimitiveType::kPlane, perception::PrimitiveType::kCylinder,
                                               perception::PrimitiveType::kSphere, perception::PrimitiveType::kCone};
  for (const auto t : kFitted) std::printf(" %28s", perception::ToString(t));
  std::printf("\n");
  for (const std::string& backend : backends) {
    const Row& r = rows[backend];
    const double k = r.frames > 0 ? 1.0 / r.frames : 0;
    std::printf("%-24s", backend.c_str());
    for (const auto t : kFitted) {
      const auto i = static_cast<size_t>(t);
      char cell[64];
      std::snprintf(cell, sizeof cell, "%.1f (%.1f / %.1f) %.1f", r.fit_counts.finished[i] * k,
                    r.fit_counts.rejected_support[i] * k, r.fit_counts.rejected_shape[i] * k, r.fit_counts.kept[i] * k);
      std::printf(" %28s", cell);
    }
    std::printf("\n");
  }
  std::printf("targets: segment.organized <= 15 ms total, segment.lccp <= 200 ms, fast path's matched rate within 5 "
              "points of lccp's\n");
  if (std::any_of(backends.begin(), backends.end(), perception::ReadsPointLabels))
    std::printf("segment.labels: the simulator's surface labels as the segments, so the fit works on perfect parts: "
                "a ceiling, not a method\n");
  if (!out_dir) return kExitOk;

  // --out: the same figures as above, for scripts.
  auto count = [](int ok, int n) { return nlohmann::json{{"matched", ok}, {"judged", n}}; };
  auto bins = [&](const int* ok, const int* n) {
    nlohmann::json b = nlohmann::json::array();
    for (int i = 0; i < kBins; ++i) b.push_back({{"width", kWidthNames[i]}, {"ok", ok[i]}, {"of", n[i]}});
    return b;
  };
  nlohmann::json j;
  j["config"] = options.config;
  j["frames"] = rows[backends.front()].frames;
  j["noise"] = sim_config.noise.enabled;
  j["repeat"] = options.repeat;
  j["seed"] = sim_config.seed;
  j["ms_per_frame"] = options.repeat > 1 ? "mean of each frame's minimum over the runs" : "mean";
  j["backends"] = nlohmann::json::array();
  for (const std::string& backend : backends) {
    const Row& r = rows[backend];
    const double k = 1.0 / std::max(1, r.frames);
    const double total = (r.pre + r.seg + r.fit) * k;
    nlohmann::json b;
    b["backend"] = backend;
    b["ms"] = {{"preprocess", r.pre * k}, {"segment", r.seg * k}, {"fit", r.fit * k}, {"total", total}};
    b["speed_vs_lccp"] = have_lccp && total > 0 ? nlohmann::json(lccp_total / total) : nlohmann::json(nullptr);
    b["surfaces"] = count(r.matched, r.judged);
    b["mean_iou"] = r.judged ? r.iou_sum / r.judged : 0.0;
    b["unmatched"] = {{"split", r.split}, {"type", r.wrong_type}, {"parameters", r.off_parameters}};
    b["frames_not_ok"] = r.failed_frames;
    b["by_width"] = bins(r.width_matched, r.width_judged);
    b["noise_allows"] = count(r.attainable_matched, r.attainable);
    nlohmann::json fits;
    for (const auto t : kFitted) {
      const auto i = static_cast<size_t>(t);
      fits[perception::ToString(t)] = {{"finished", r.fit_counts.finished[i] * k},
                                       {"rejected_support", r.fit_counts.rejected_support[i] * k},
                                       {"rejected_shape", r.fit_counts.rejected_shape[i] * k},
                                       {"kept", r.fit_counts.kept[i] * k}};
    }
    b["fit_hypotheses_per_frame"] = fits;
    j["backends"].push_back(b);
  }
  // The frames' own limits (the same for every backend): judged planes whose raw pixels' plane is
  // within the tolerance, by fit, and judged cylinders and spheres whose own radius is.
  {
    const Row& r = rows[backends.front()];
    nlohmann::json planes;
    planes["least_squares"] = bins(r.planes_own_ok, r.planes);
    planes["trimmed_least_squares"] = bins(r.planes_trimmed_ok, r.planes);
    planes["inverse_range"] = bins(r.planes_range_ok, r.planes);
    if (sim_config.noise.enabled && sim_config.noise.lateral_enabled) {
      planes["shift_aware_majority"] = bins(r.planes_shift_ok[0], r.planes);
      planes["shift_aware_noise_free"] = bins(r.planes_shift_ok[1], r.planes);
      planes["errors_in_variables"] = bins(r.planes_eiv_ok, r.planes);
    }
    j["own_pixels"] = {{"planes_within_tolerance", planes}, {"round_within_tolerance", bins(r.round_own_ok, r.round)}};
  }
  try {
    WriteTextFile(out_dir->File("bench_perception.json"), j.dump(1) + "\n");
    WriteYamlFile(resolved, out_dir->File("config.yaml"));
    out_dir->Commit();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "primscene bench perception: --out: %s\n", e.what());
    return kExitFailure;
  }
  std::printf("wrote %s\n", options.out_dir.c_str());
  return kExitOk;
}

int RunBenchFusion(int frames) {
  std::printf("primscene bench fusion: Fuse() per frame, 20 new primitives per frame, %d frames\n", frames);
  std::printf("%10s %12s %14s %10s\n", "stored", "ms/frame", "in view/frame", "vs 10^3");
  double base = 0;
  for (int stored : {1000, 10000, 100000}) {
    const auto r = perception::BenchFusionDetailed(stored, 20, frames);
    if (stored == 1000) base = r.ms_per_frame;
    std::printf("%10d %12.3f %14.1f %9.2fx\n", stored, r.ms_per_frame, r.in_view, base > 0 ? r.ms_per_frame / base : 0);
  }
  std::printf("aim: at most 2x growth from 10^3 to 10^5 stored primitives\n");
  return kExitOk;
}

}  // namespace primscene::cli
