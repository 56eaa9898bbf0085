#include "primscene/sim/sensor_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace primscene::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
// Adjacent pixels of one row whose depths differ by at most this fraction lie on one surface:
// their projector span is filled so the z-buffer has no holes. 5 % per pixel is a surface at
// ~88 deg incidence (dz/z per px ~ tan(theta) / fx), so every valid surface is continuous.
constexpr float kSameSurfaceRelative = 0.05f;
// Incidence used for sigma_L when a pixel's own normal is unusable or beyond 89 deg (keeps the
// lateral shift finite).
constexpr float kMaxLateralThetaRad = static_cast<float>(89.0 * kDegToRad);
// Projector columns more than this far left of the image are not tracked (points closer than
// fx * b / margin, i.e. millimetres, cannot shadow anything inside the image anyway).
constexpr int kMaxProjectorMarginPx = 1 << 16;

// --- the fields, declared once for Read() and Validate() -----------------------------------------
struct DoubleField {
  const char* key;
  double SensorNoiseConfig::*member;
  double min, max;
};
struct IntField {
  const char* key;
  int SensorNoiseConfig::*member;
  int min, max;
};
struct BoolField {
  const char* key;
  bool SensorNoiseConfig::*member;
};

using C = SensorNoiseConfig;
const BoolField kBoolFields[] = {
    {"enabled", &C::enabled},
    {"lateral_enabled", &C::lateral_enabled},
    {"quantisation_enabled", &C::quantisation_enabled},
    {"shadow_enabled", &C::shadow_enabled},
    {"pose_noise_enabled", &C::pose_noise_enabled},
};
const DoubleField kDoubleFields[] = {
    {"axial_a_m", &C::axial_a_m, 0.0, 1.0},
    {"axial_b", &C::axial_b, 0.0, 1.0},
    {"axial_c_m", &C::axial_c_m, 0.0, 10.0},
    {"axial_d", &C::axial_d, 0.0, 1.0},
    {"lateral_a_px", &C::lateral_a_px, 0.0, 10.0},
    {"lateral_b_px", &C::lateral_b_px, 0.0, 10.0},
    {"baseline_m", &C::baseline_m, 0.001, 1.0},
    {"min_range_m", &C::min_range_m, 0.0, 100.0},
    {"max_range_m", &C::max_range_m, 0.001, 100.0},
    {"max_incidence_deg", &C::max_incidence_deg, 0.0, 89.9},
    {"shadow_tolerance", &C::shadow_tolerance, 0.0, 1.0},
    {"pose_sigma_translation_m", &C::pose_sigma_translation_m, 0.0, 1.0},
    {"pose_sigma_rotation_deg", &C::pose_sigma_rotation_deg, 0.0, 45.0},
};
const IntField kIntFields[] = {
    {"subpixel_steps", &C::subpixel_steps, 1, 1024},
};

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string RangeMessage() { return "min_range_m must be less than max_range_m"; }

// --- a deterministic standard normal: Marsaglia-Tsang ziggurat (Doornik's ZIGNOR layout) -------
// ~99 % of samples take only the rectangle test; std::normal_distribution is both slower and
// implementation-defined (libstdc++ and libc++ give different streams).
class Ziggurat {
 public:
  static const Ziggurat& Get() {
    static const Ziggurat z;
    return z;
  }

  // One N(0, 1) sample: 53 bits of the draw for the abscissa, 7 for the block.
  double Sample(std::mt19937_64& rng) const {
    const uint64_t r = rng();
    return FromBits(static_cast<double>(r >> 11) * 0x1.0p-52 - 1.0, static_cast<int>(r & (kBlocks - 1)), rng);
  }
  // One N(0, 1) sample from 32 random bits (25-bit abscissa, ~3e-8 resolution): lets one engine
  // draw feed two samples, which halves the engine's share of the frame time.
  double Sample32(uint32_t bits, std::mt19937_64& rng) const {
    return FromBits(static_cast<double>(bits >> 7) * 0x1.0p-24 - 1.0, static_cast<int>(bits & (kBlocks - 1)), rng);
  }

 private:
  static constexpr int kBlocks = 128;
  static constexpr double kR = 3.442619855899;
  static constexpr double kV = 9.91256303526217e-3;

  Ziggurat() {
    double f = std::exp(-0.5 * kR * kR);
    x_[0] = kV / f;
    x_[1] = kR;
    x_[kBlocks] = 0;
    for (int i = 2; i < kBlocks; ++i) {
      x_[i] = std::sqrt(-2 * std::log(kV / x_[i - 1] + f));
      f = std::exp(-0.5 * x_[i] * x_[i]);
    }
    for (int i = 0; i < kBlocks; ++i) ratio_[i] = x_[i + 1] / x_[i];
  }
  // The ziggurat step for abscissa u in [-1, 1) and block i; a rejection restarts with a fresh
  // draw, which is the algorithm's own loop.
  double FromBits(double u, int i, std::mt19937_64& rng) const {
    for (;;) {
      if (std::abs(u) < ratio_[i]) return u * x_[i];
      if (i == 0) return Tail(rng, u < 0);
      const double x = u * x_[i];
      const double f0 = std::exp(-0.5 * (x_[i] * x_[i] - x * x));
      const double f1 = std::exp(-0.5 * (x_[i + 1] * x_[i + 1] - x * x));
      if (f1 + Uniform(rng) * (f0 - f1) < 1.0) return x;
      const uint64_t r = rng();
      u = static_cast<double>(r >> 11) * 0x1.0p-52 - 1.0;
      i = static_cast<int>(r & (kBlocks - 1));
    }
  }
  static double Uniform(std::mt19937_64& rng) {  // (0, 1]
    return (static_cast<double>(rng() >> 11) + 1.0) * 0x1.0p-53;
  }
  static double Tail(std::mt19937_64& rng, bool negative) {
    double x, y;
    do {
      x = std::log(Uniform(rng)) / kR;
      y = std::log(Uniform(rng));
    } while (-2 * y < x * x);
    return negative ? x - kR : kR - x;
  }

  double x_[kBlocks + 1];
  double ratio_[kBlocks];
};

// 1/sqrt(x) for x > 0 by the bit-level first guess and three Newton steps (relative error at
// float rounding level). Plain arithmetic, so the per-pixel passes vectorise: std::sqrt does not
// without -fno-math-errno.
inline float InvSqrt(float x) {
  uint32_t i;
  std::memcpy(&i, &x, sizeof i);
  i = 0x5f375a86u - (i >> 1);
  float y;
  std::memcpy(&y, &i, sizeof y);
  const float h = 0.5f * x;
  y = y * (1.5f - h * y * y);
  y = y * (1.5f - h * y * y);
  y = y * (1.5f - h * y * y);
  return y;
}

// acos on [0, 1], Abramowitz & Stegun 4.4.46 (|error| <= 2e-8 rad, plus float rounding).
inline float AcosUnit(float x) {
  const float p = 1.5707963050f +
                  x * (-0.2145988016f +
                       x * (0.0889789874f +
                            x * (-0.0501743046f +
                                 x * (0.0308918810f + x * (-0.0170881256f + x * (0.0066700901f + x * -0.0012624911f))))));
  // sqrt(1 - x) as y / sqrt(y). abs() instead of a clamp (which blocks vectorisation): x a few
  // ulps above 1 gives ~3e-4 rad instead of 0, an effect far below the model's resolution; the
  // 1e-30 keeps x = 1 finite.
  const float y = std::abs(1.0f - x) + 1e-30f;
  return y * InvSqrt(y) * p;
}

// floor(x + 0.5) for |x| < 2^30 - 2^20, by truncation (one instruction; std::floor is a longer
// sequence on baseline x86-64).
inline int RoundPx(double x) {
  return static_cast<int>(std::clamp(x, -1.0e6, 1.0e6) + (0.5 + (1 << 20))) - (1 << 20);
}

// ok ? x : NaN, as bit operations.
inline float SelectOrNan(bool ok, float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const uint32_t mask = 0u - static_cast<uint32_t>(ok);
  bits = (bits & mask) | (0x7fc00000u & ~mask);
  float out;
  std::memcpy(&out, &bits, sizeof out);
  return out;
}

// Next 32 random bits: each 64-bit engine draw is used as two halves, low half first.
struct Bits32 {
  std::mt19937_64* rng;
  uint64_t spare = 0;
  bool have_spare = false;
  uint32_t operator()() {
    if (have_spare) {
      have_spare = false;
      return static_cast<uint32_t>(spare >> 32);
    }
    spare = (*rng)();
    have_spare = true;
    return static_cast<uint32_t>(spare);
  }
};

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace

std::vector<std::string> Validate(const SensorNoiseConfig& config) {
  std::vector<std::string> problems;
  for (const auto& f : kDoubleFields) {
    const double v = config.*f.member;
    if (!std::isfinite(v))
      problems.push_back(std::string(f.key) + ": must be a finite number, got " + Num(v));
    else if (v < f.min || v > f.max)
      problems.push_back(std::string(f.key) + ": " + Num(v) + " is out of range [" + Num(f.min) + ", " +
                         Num(f.max) + "]");
  }
  for (const auto& f : kIntFields) {
    const int v = config.*f.member;
    if (v < f.min || v > f.max)
      problems.push_back(std::string(f.key) + ": " + std::to_string(v) + " is out of range [" +
                         std::to_string(f.min) + ", " + std::to_string(f.max) + "]");
  }
  if (!(config.min_range_m < config.max_range_m))
    problems.push_back("min_range_m: " + Num(config.min_range_m) + " >= max_range_m " + Num(config.max_range_m) +
                       " (" + RangeMessage() + ")");
  return problems;
}

void Read(ConfigReader& reader, SensorNoiseConfig* config) {
  for (const auto& f : kBoolFields) reader.Read(f.key, &(config->*f.member));
  for (const auto& f : kDoubleFields) reader.Read(f.key, &(config->*f.member), f.min, f.max);
  for (const auto& f : kIntFields) reader.Read(f.key, &(config->*f.member), f.min, f.max);
  if (!(config->min_range_m < config->max_range_m))
    throw ConfigError(reader.Where("min_range_m", Num(config->min_range_m) + " >= max_range_m " +
                                                      Num(config->max_range_m) + " (" + RangeMessage() + ")"));
  if (reader.prefix().empty()) reader.Finish();
}

SensorModel::SensorModel(const SensorNoiseConfig& config, const perception::Intrinsics& intrinsics, uint64_t seed)
    : config_(config), intrinsics_(intrinsics), depth_rng_(seed), pose_rng_(SplitMix64(seed ^ 0x706f7365ULL)) {
  std::vector<std::string> problems = Validate(config);
  if (!intrinsics.Valid()) problems.push_back("intrinsics: invalid (focal lengths and size must be > 0)");
  if (!problems.empty()) {
    std::string msg = "SensorModel:";
    for (const auto& p : problems) msg += " " + p + ";";
    throw std::invalid_argument(msg);
  }
  ray_x_.resize(intrinsics.width_px);
  ray_y_.resize(intrinsics.height_px);
  for (int u = 0; u < intrinsics.width_px; ++u)
    ray_x_[u] = static_cast<float>((u - intrinsics.cx_px) / intrinsics.fx_px);
  for (int v = 0; v < intrinsics.height_px; ++v)
    ray_y_[v] = static_cast<float>((v - intrinsics.cy_px) / intrinsics.fy_px);
  // Depth of each quantised disparity n / steps, down to half the minimum range (beyond the
  // table ApplyDepth divides).
  const double fb_steps = intrinsics.fx_px * config.baseline_m * config.subpixel_steps;
  const double n_max = fb_steps / std::max(0.5 * config.min_range_m, 1e-3) + 2;
  quantised_depth_m_.resize(static_cast<size_t>(std::min(n_max, double{1 << 16})));
  for (size_t n = 1; n < quantised_depth_m_.size(); ++n) quantised_depth_m_[n] = fb_steps / static_cast<double>(n);
}

double SensorModel::AxialSigma(double z_m, double theta_rad) const {
  const double dz = z_m - config_.axial_c_m;
  const double r = theta_rad / (0.5 * kPi - theta_rad);
  return config_.axial_a_m + config_.axial_b * dz * dz + config_.axial_d / std::sqrt(z_m) * r * r;
}

double SensorModel::LateralSigmaPx(double theta_rad) const {
  return config_.lateral_a_px + config_.lateral_b_px * theta_rad / (0.5 * kPi - theta_rad);
}

double SensorModel::QuantisationStep(double z_m) const {
  return z_m * z_m / (intrinsics_.fx_px * config_.baseline_m * config_.subpixel_steps);
}

void SensorModel::ComputeMaps(const cv::Mat& ideal, const cv::Mat& normals) {
  const int W = ideal.cols, H = ideal.rows;
  sigma_axial_m_.create(H, W, CV_32FC1);
  const bool lateral = config_.lateral_enabled;
  if (lateral) sigma_lateral_px_.create(H, W, CV_32FC1);
  const float half_pi = static_cast<float>(0.5 * kPi);
  const float lat_a = static_cast<float>(config_.lateral_a_px), lat_b = static_cast<float>(config_.lateral_b_px);
  const float lat_r_max = kMaxLateralThetaRad / (half_pi - kMaxLateralThetaRad);
  const float ax_a = static_cast<float>(config_.axial_a_m), ax_b = static_cast<float>(config_.axial_b);
  const float ax_c = static_cast<float>(config_.axial_c_m), ax_d = static_cast<float>(config_.axial_d);
  const float min_z = static_cast<float>(config_.min_range_m), max_z = static_cast<float>(config_.max_range_m);
  const float max_theta = static_cast<float>(config_.max_incidence_deg * kDegToRad);
  row_r_.resize(W);
  float* row_r = row_r_.data();

  // Pass 1, per pixel of the ideal image (branch-free, vectorisable): incidence, sigma_L, and
  // sigma_z, which is NaN where the pixel is invalid by range or incidence.
  for (int v = 0; v < H; ++v) {
    const float* n = normals.ptr<float>(v);  // interleaved x, y, z
    const float* z = ideal.ptr<float>(v);
    float* sigma_z = sigma_axial_m_.ptr<float>(v);
    const float ry = ray_y_[v];
    const float* rx = ray_x_.data();
    for (int u = 0; u < W; ++u) {
      const float nx = n[3 * u], ny = n[3 * u + 1], nz = n[3 * u + 2];
      const float dot = nx * rx[u] + ny * ry + nz;
      const float nn = nx * nx + ny * ny + nz * nz;
      // |cos theta|; a zero normal gives 0 (theta = 90 deg, invalid), a NaN normal NaN.
      const float c = std::abs(dot) * InvSqrt(nn * (rx[u] * rx[u] + ry * ry + 1.0f));
      const float theta = AcosUnit(c);
      const float r = theta / (half_pi - theta);  // theta / (pi/2 - theta)
      row_r[u] = r;
      const float dz = z[u] - ax_c;
      const float sz = ax_a + ax_b * dz * dz + ax_d * InvSqrt(z[u]) * r * r;
      // Comparisons are false for NaN. '&' and the bit select (not '&&', not '?:') keep the loop
      // branch-free for the vectoriser.
      const bool ok = (z[u] >= min_z) & (z[u] <= max_z) & (theta <= max_theta);
      sigma_z[u] = SelectOrNan(ok, sz);
    }
    if (lateral) {
      float* sigma_l = sigma_lateral_px_.ptr<float>(v);
      for (int u = 0; u < W; ++u) {
        const float rl = std::min(row_r[u], lat_r_max);  // NaN stays NaN
        sigma_l[u] = lat_a + lat_b * (rl == rl ? rl : 0.0f);
      }
    }
  }
  if (config_.shadow_enabled) MarkShadow(ideal);
}

void SensorModel::MarkShadow(const cv::Mat& ideal) {
  // Per row, rectified: pixel u at depth z is lit by projector column u_p = u - fx b / z. Every
  // finite depth occludes, valid or not.
  const int W = ideal.cols, H = ideal.rows;
  const float fb = static_cast<float>(intrinsics_.fx_px * config_.baseline_m);
  const float tol = static_cast<float>(config_.shadow_tolerance);
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  row_up_.resize(W);
  float* up = row_up_.data();
  for (int v = 0; v < H; ++v) {
    const float* z = ideal.ptr<float>(v);
    float* sigma_z = sigma_axial_m_.ptr<float>(v);
    float up_min = inf;
    for (int u = 0; u < W; ++u) {
      const bool hit = (z[u] > 0) & (z[u] < inf);  // false for NaN
      up[u] = hit ? static_cast<float>(u) - fb / z[u] : nan;
      up_min = std::min(up_min, hit ? up[u] : inf);
    }
    if (up_min == inf) continue;
    // Bins k in [k0, W - 1] (u_p <= u): index k - k0 >= 0, so truncation is floor below.
    const int k0 = std::max(static_cast<int>(std::floor(up_min)) - 1, -kMaxProjectorMarginPx);
    const int bins = W - k0;
    if (static_cast<int>(zbuffer_.size()) < bins) zbuffer_.resize(bins);
    float* zb = zbuffer_.data();
    std::fill(zb, zb + bins, inf);
    const float off = static_cast<float>(-k0);
    auto bin_of = [&](float p) { return static_cast<int>(p + off + 0.5f); };  // round(p) - k0

    for (int u = 0; u < W; ++u) {
      if (!(up[u] >= static_cast<float>(k0))) continue;  // no hit, or beyond the tracked margin
      const int k = bin_of(up[u]);
      zb[k] = std::min(zb[k], z[u]);
      // Fill the span to the right neighbour when both lie on one surface.
      if (u + 1 < W && up[u + 1] >= static_cast<float>(k0) &&
          std::abs(z[u + 1] - z[u]) <= kSameSurfaceRelative * std::min(z[u], z[u + 1])) {
        const float a = up[u], b = up[u + 1];
        if (!(b != a)) continue;
        const float lo = std::min(a, b) + off, hi = std::max(a, b) + off;  // bin coordinates, >= 0
        const int k_lo = static_cast<int>(lo) + (static_cast<float>(static_cast<int>(lo)) < lo ? 1 : 0);  // ceil
        const int k_hi = static_cast<int>(hi);                                                          // floor
        const float slope = (z[u + 1] - z[u]) / (b - a);
        for (int kk = k_lo; kk <= k_hi; ++kk) {
          const float zi = z[u] + (static_cast<float>(kk) - off - a) * slope;
          zb[kk] = std::min(zb[kk], zi);
        }
      }
    }
    for (int u = 0; u < W; ++u) {
      if (!(up[u] >= static_cast<float>(k0))) continue;
      if (z[u] - zb[bin_of(up[u])] > tol * z[u]) sigma_z[u] = nan;  // shadowed: invalid
    }
  }
}

void SensorModel::ApplyDepth(const cv::Mat& ideal_depth_m, const cv::Mat& normals_cam, cv::Mat* depth_m,
                             cv::Mat* labels) {
  const int W = intrinsics_.width_px, H = intrinsics_.height_px;
  if (depth_m == nullptr) throw std::invalid_argument("SensorModel::ApplyDepth: depth_m is null");
  if (ideal_depth_m.type() != CV_32FC1 || ideal_depth_m.cols != W || ideal_depth_m.rows != H)
    throw std::invalid_argument("SensorModel::ApplyDepth: ideal_depth_m must be CV_32FC1 of " + std::to_string(W) +
                                "x" + std::to_string(H));
  if (normals_cam.type() != CV_32FC3 || normals_cam.size() != ideal_depth_m.size())
    throw std::invalid_argument("SensorModel::ApplyDepth: normals_cam must be CV_32FC3 of the depth's size");
  const bool have_labels = labels != nullptr;
  if (have_labels && !labels->empty() && (labels->type() != CV_16UC1 || labels->size() != ideal_depth_m.size()))
    throw std::invalid_argument("SensorModel::ApplyDepth: labels must be CV_16UC1 of the depth's size");

  if (!config_.enabled) {
    if (depth_m->data != ideal_depth_m.data) ideal_depth_m.copyTo(*depth_m);
    return;
  }

  // The output overwrites the inputs it gathers from: keep copies where they alias.
  const cv::Mat* ideal = &ideal_depth_m;
  if (depth_m->data == ideal_depth_m.data || (depth_m->u != nullptr && depth_m->u == ideal_depth_m.u)) {
    ideal_depth_m.copyTo(depth_in_);
    ideal = &depth_in_;
  }
  if (have_labels && !labels->empty()) {
    labels->copyTo(labels_in_);
  } else {
    labels_in_.create(H, W, CV_16UC1);
    labels_in_.setTo(0);
  }

  ComputeMaps(*ideal, normals_cam);

  depth_m->create(H, W, CV_32FC1);
  if (have_labels) labels->create(H, W, CV_16UC1);

  const Ziggurat& gauss = Ziggurat::Get();
  Bits32 bits{&depth_rng_};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double fb_steps = intrinsics_.fx_px * config_.baseline_m * config_.subpixel_steps;
  const bool lateral = config_.lateral_enabled, quantise = config_.quantisation_enabled;
  const float fb_steps_f = static_cast<float>(fb_steps);
  const double* quantised_depth = quantised_depth_m_.data();
  const int64_t n_table = static_cast<int64_t>(quantised_depth_m_.size());
  // Gathers read arbitrary (clamped) rows: raw row strides instead of Mat::ptr per pixel.
  const auto* z_base = reinterpret_cast<const float*>(ideal->data);
  const auto* sigma_base = reinterpret_cast<const float*>(sigma_axial_m_.data);
  const auto* label_base = reinterpret_cast<const uint16_t*>(labels_in_.data);
  const size_t z_step = ideal->step1(), sigma_step = sigma_axial_m_.step1(), label_step = labels_in_.step1();

  for (int v = 0; v < H; ++v) {
    float* out = depth_m->ptr<float>(v);
    uint16_t* out_label = have_labels ? labels->ptr<uint16_t>(v) : nullptr;
    const float* sigma_lateral = lateral ? sigma_lateral_px_.ptr<float>(v) : nullptr;
    for (int u = 0; u < W; ++u) {
      // (1) Lateral: the source pixel, round(N(0, sigma_L)) away in u and v, clamped.
      size_t su = u, sv = v;
      if (lateral) {
        const double sigma = sigma_lateral[u];
        const double du = sigma * gauss.Sample32(bits(), depth_rng_);
        const double dv = sigma * gauss.Sample32(bits(), depth_rng_);
        su = static_cast<size_t>(std::clamp(RoundPx(u + du), 0, W - 1));
        sv = static_cast<size_t>(std::clamp(RoundPx(v + dv), 0, H - 1));
      }
      // (2) Validity (range, incidence, shadow) is folded into the source's sigma_z: NaN = invalid.
      const float sigma = sigma_base[sv * sigma_step + su];
      double z = -1.0;
      if (sigma == sigma) {
        // (3) Axial noise, (4) quantisation: d_q = round(d * steps) / steps, d = fb / z, z = fb / d_q.
        z = z_base[sv * z_step + su] + sigma * gauss.Sample32(bits(), depth_rng_);
        if (quantise) {
          // round() of a positive value by truncation; float division is ample for a value of at
          // most a few thousand steps, and the table holds fb_steps / n.
          const float q = static_cast<float>(fb_steps_f / static_cast<float>(z) + 0.5f);
          const int64_t n = z > 0 && q < 9.0e18f ? static_cast<int64_t>(q) : 0;
          z = n <= 0 ? -1.0 : n < n_table ? quantised_depth[n] : fb_steps / static_cast<double>(n);
        }
      }
      const bool valid = z > 0;
      out[u] = valid ? static_cast<float>(z) : nan;
      if (out_label) out_label[u] = valid ? label_base[sv * label_step + su] : uint16_t{0};
    }
  }
}

Eigen::Isometry3d SensorModel::ApplyPose(const Eigen::Isometry3d& T_world_camera_true) {
  if (!config_.enabled || !config_.pose_noise_enabled) return T_world_camera_true;
  const Ziggurat& gauss = Ziggurat::Get();
  const double st = config_.pose_sigma_translation_m, sr = config_.pose_sigma_rotation_deg * kDegToRad;
  Eigen::Vector3d t, w;
  for (int i = 0; i < 3; ++i) t[i] = st * gauss.Sample(pose_rng_);
  for (int i = 0; i < 3; ++i) w[i] = sr * gauss.Sample(pose_rng_);
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  const double angle = w.norm();
  if (angle > 0) step.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  step.translation() = t;
  drift_ = step * drift_;
  return drift_ * T_world_camera_true;
}

}  // namespace primscene::sim
