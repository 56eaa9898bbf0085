#include "primscene/perception/fit/shift_refit.h"

#include <Eigen/Cholesky>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace primscene::perception {

namespace {

// exp(-e) for e in [0, kMaxExponent], by linear interpolation in a table of kTableSteps entries per
// unit: a relative error below 1e-5, for a fraction of a call to std::exp, which the E step would
// make some 2 million times a frame.
constexpr int kMaxExponent = 40;  // e^-40: nothing beside the outlier's weight
constexpr int kTableSteps = 128;
class NegativeExp {
 public:
  NegativeExp() : table_(kMaxExponent * kTableSteps + 2) {
    for (size_t k = 0; k < table_.size(); ++k) table_[k] = static_cast<float>(std::exp(-static_cast<double>(k) / kTableSteps));
  }
  float operator()(double e) const {  // e in [0, kMaxExponent]
    const double x = e * kTableSteps;
    const auto k = static_cast<size_t>(x);
    const float f = static_cast<float>(x - static_cast<double>(k));
    return table_[k] + f * (table_[k + 1] - table_[k]);
  }

 private:
  std::vector<float> table_;
};

// The source partition where `near` is set: each pixel with a depth gets the plane of its own
// pixel, or, holding none, the plane most of its 3 x 3 neighbours hold; then, where a 3 x 3 window
// holds more than one label (-1 among them), the label of more than half of it. The primitives'
// full-resolution outline follows the subsampled blocks and the sensor's ragged borders; the
// sources' true outline is smoother. Elsewhere the owners as they are.
std::vector<int> SourcePlanes(const ShiftRefitInput& in, const std::vector<uint8_t>& near) {
  const int W = in.K.width_px, H = in.K.height_px;
  std::vector<int> filled(in.owner);
  for (int v = 1; v + 1 < H; ++v)
    for (int u = 1; u + 1 < W; ++u) {
      const size_t i = static_cast<size_t>(v) * W + u;
      if (!near[i] || in.owner[i] >= 0 || !std::isfinite(in.inverse_depth[i])) continue;
      int best = -1, best_count = 0;
      for (int b = -1; b <= 1; ++b)
        for (int a = -1; a <= 1; ++a) {
          const int o = in.owner[i + b * W + a];
          if (o < 0) continue;
          int count = 0;
          for (int bb = -1; bb <= 1; ++bb)
            for (int aa = -1; aa <= 1; ++aa) count += in.owner[i + bb * W + aa] == o;
          if (count > best_count) best_count = count, best = o;
        }
      filled[i] = best;
    }
  std::vector<int> out(filled);
  for (int v = 1; v + 1 < H; ++v)
    for (int u = 1; u + 1 < W; ++u) {
      const size_t i = static_cast<size_t>(v) * W + u;
      if (!near[i] || !std::isfinite(in.inverse_depth[i])) continue;
      // Boyer-Moore's vote finds the only label that can hold more than half; then its count.
      int candidate = -2, lead = 0;
      bool uniform = true;
      for (int b = -1; b <= 1; ++b)
        for (int a = -1; a <= 1; ++a) {
          const int o = filled[i + b * W + a];
          uniform &= o == filled[i];
          if (lead == 0) candidate = o, lead = 1;
          else lead += o == candidate ? 1 : -1;
        }
      if (uniform || candidate < 0) continue;
      int count = 0;
      for (int b = -1; b <= 1; ++b)
        for (int a = -1; a <= 1; ++a) count += filled[i + b * W + a] == candidate;
      if (2 * count > 9) out[i] = candidate;
    }
  return out;
}

// What the code itself needs of a config filled by a caller rather than the registry (whose
// ranges, in shift_refit.h, are narrower): a reach the window's tables hold, a lateral sigma to
// divide by, and no NaN.
constexpr int kMaxReach = 5;
bool Usable(const ShiftRefitConfig& c) {
  const double values[] = {c.lateral_sigma_px, c.axial_a_m,      c.axial_b,      c.axial_c_m,     c.baseline_m,
                           c.disparity_step_px, c.outlier_weight, c.max_width_px, c.max_change_deg};
  for (double x : values)
    if (!std::isfinite(x)) return false;
  return c.reach_px >= 1 && c.reach_px <= kMaxReach && c.lateral_sigma_px > 0 && c.baseline_m > 0;
}

}  // namespace

std::vector<Eigen::Vector3d> RefitPlanesForShifts(const ShiftRefitInput& in, const ShiftRefitConfig& config,
                                                  int* refitted) {
  std::vector<Eigen::Vector3d> planes = in.planes;
  if (refitted) *refitted = 0;
  const int W = in.K.width_px, H = in.K.height_px;
  const size_t n_pixels = static_cast<size_t>(W) * static_cast<size_t>(std::max(H, 0));
  if (!config.enabled || !Usable(config) || !in.K.Valid() || in.inverse_depth.size() != n_pixels ||
      in.owner.size() != n_pixels || planes.empty())
    return planes;
  const size_t n = planes.size();
  auto plane_of = [&](int o) { return o >= 0 && static_cast<size_t>(o) < n ? o : -1; };

  // Each plane's pixels' image spread: the narrow ones are refitted.
  struct Spread {
    double count = 0, su = 0, sv = 0, suu = 0, suv = 0, svv = 0;
  };
  std::vector<Spread> spread(n);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const int o = plane_of(in.owner[static_cast<size_t>(v) * W + u]);
      if (o < 0) continue;
      Spread& e = spread[static_cast<size_t>(o)];
      e.count += 1, e.su += u, e.sv += v, e.suu += double(u) * u, e.suv += double(u) * v, e.svv += double(v) * v;
    }
  std::vector<char> narrow(n, 0);
  bool any = false;
  for (size_t k = 0; k < n; ++k) {
    const Spread& e = spread[k];
    if (e.count < 20 || !planes[k].allFinite()) continue;
    const double mu = e.su / e.count, mv = e.sv / e.count;
    const double cuu = e.suu / e.count - mu * mu, cuv = e.suv / e.count - mu * mv, cvv = e.svv / e.count - mv * mv;
    const double half_trace = 0.5 * (cuu + cvv), det = cuu * cvv - cuv * cuv;
    const double smaller = half_trace - std::sqrt(std::max(0.0, half_trace * half_trace - det));
    narrow[k] = std::sqrt(12 * std::max(0.0, smaller)) <= config.max_width_px;
    any |= narrow[k] != 0;
  }
  if (!any) return planes;

  const int R = config.reach_px;
  // The pixels within `reach` of a pixel that `labels` gives a narrow plane.
  auto near_narrow = [&](const std::vector<int>& labels, int reach) {
    cv::Mat narrow_pixels(H, W, CV_8U, cv::Scalar(0));
    for (int v = 0; v < H; ++v) {
      uint8_t* row = narrow_pixels.ptr<uint8_t>(v);
      for (int u = 0; u < W; ++u) {
        const int o = plane_of(labels[static_cast<size_t>(v) * W + u]);
        row[u] = o >= 0 && narrow[static_cast<size_t>(o)] ? 1 : 0;
      }
    }
    cv::Mat dilated;
    cv::dilate(narrow_pixels, dilated, cv::Mat::ones(2 * reach + 1, 2 * reach + 1, CV_8U));
    return dilated;
  };
  // The pixels within reach (and one more, for the outline's smoothing) of a narrow plane's.
  const cv::Mat near_mask = near_narrow(in.owner, R + 1);
  const std::vector<uint8_t> near(near_mask.datastart, near_mask.dataend);
  const std::vector<int> source = SourcePlanes(in, near);
  // Pixels whose window of sources within reach holds more than one label: the dilated set of
  // pixels that differ from a neighbour to their right or below (both of the pair marked).
  cv::Mat border(H, W, CV_8U, cv::Scalar(0));
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const size_t i = static_cast<size_t>(v) * W + u;
      if (!near[i]) continue;
      if (u + 1 < W && source[i] != source[i + 1]) border.at<uint8_t>(v, u) = border.at<uint8_t>(v, u + 1) = 1;
      if (v + 1 < H && source[i] != source[i + W]) border.at<uint8_t>(v, u) = border.at<uint8_t>(v + 1, u) = 1;
    }
  cv::Mat mixed;
  cv::dilate(border, mixed, cv::Mat::ones(2 * R + 1, 2 * R + 1, CV_8U), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
             cv::Scalar(1));  // beyond the image: a window that leaves it is not uniform

  // The shift's prior, P(round(N(0, sigma_L)) = k) for |k| <= R.
  std::array<double, kMaxReach + 1> mass{};
  for (int k = 0; k <= R; ++k) {
    auto cdf = [&](double x) { return 0.5 * std::erfc(-x / (config.lateral_sigma_px * std::sqrt(2.0))); };
    mass[static_cast<size_t>(k)] = cdf(k + 0.5) - cdf(k - 0.5);
  }
  const double outlier = config.outlier_weight * mass[0] * mass[0];
  const double quantum = config.disparity_step_px / (in.K.fx_px * config.baseline_m);  // in 1 / z
  std::vector<double> ray_x(static_cast<size_t>(W)), ray_y(static_cast<size_t>(H));
  for (int u = 0; u < W; ++u) ray_x[static_cast<size_t>(u)] = (u - in.K.cx_px) / in.K.fx_px;
  for (int v = 0; v < H; ++v) ray_y[static_cast<size_t>(v)] = (v - in.K.cy_px) / in.K.fy_px;
  // The inverse depth each source pixel's plane (as it came in) predicts there, once per pixel
  // rather than once per pixel that may read it (NaN: no plane, or one without a model).
  std::vector<double> predicted(n_pixels, std::numeric_limits<double>::quiet_NaN());
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const size_t i = static_cast<size_t>(v) * W + u;
      const int s = plane_of(source[i]);
      if (s < 0) continue;
      const Eigen::Vector3d& m = in.planes[static_cast<size_t>(s)];
      predicted[i] = m.x() * ray_x[static_cast<size_t>(u)] + m.y() * ray_y[static_cast<size_t>(v)] + m.z();
    }

  std::vector<Eigen::Matrix3d> A(n, Eigen::Matrix3d::Zero());
  std::vector<Eigen::Vector3d> b(n, Eigen::Vector3d::Zero());
  std::vector<double> support(n, 0.0);
  auto add = [&](int k, double x, double y, double w) {  // a pixel at its own ray, upper triangle
    Eigen::Matrix3d& M = A[static_cast<size_t>(k)];
    M(0, 0) += x * x, M(0, 1) += x * y, M(0, 2) += x, M(1, 1) += y * y, M(1, 2) += y, M(2, 2) += 1;
    b[static_cast<size_t>(k)] += w * Eigen::Vector3d(x, y, 1.0);
    support[static_cast<size_t>(k)] += 1;
  };
  // The pixels whose window of sources within reach holds a narrow plane's source: the others
  // give no narrow plane a share.
  const cv::Mat reads_narrow = near_narrow(source, R);
  // The shift's prior of each source in the window, by its offset (dx, dy) + R.
  std::array<std::array<double, 2 * kMaxReach + 1>, 2 * kMaxReach + 1> prior{};
  for (int dy = 0; dy <= 2 * R; ++dy)
    for (int dx = 0; dx <= 2 * R; ++dx)
      prior[static_cast<size_t>(dy)][static_cast<size_t>(dx)] =
          mass[static_cast<size_t>(std::abs(dy - R))] * mass[static_cast<size_t>(std::abs(dx - R))];
  // One E step's sums for one narrow plane among a pixel's sources, before normalisation. At most
  // one per source in the window, kept on the stack: no allocation (and no call) in the loop.
  struct Share {
    int plane;
    double s0, sx, sy, sxx, sxy, syy;
  };
  const NegativeExp negative_exp;
  std::array<Share, (2 * kMaxReach + 1) * (2 * kMaxReach + 1)> shares;
  size_t n_shares = 0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const size_t i = static_cast<size_t>(v) * W + u;
      const double w = in.inverse_depth[i];
      if (!near[i] || !std::isfinite(w) || !(w > 0)) continue;
      const int own = plane_of(source[i]);
      if (!mixed.at<uint8_t>(v, u)) {  // every source within reach on one plane: the pixel's own ray
        if (own >= 0 && narrow[static_cast<size_t>(own)]) add(own, ray_x[static_cast<size_t>(u)], ray_y[static_cast<size_t>(v)], w);
        continue;
      }
      if (!reads_narrow.at<uint8_t>(v, u)) continue;
      const int va = std::max(0, v - R), vb = std::min(H - 1, v + R), ua = std::max(0, u - R), ub = std::min(W - 1, u + R);
      // E step: the pixel's source among those within reach, by the shift's prior and by the
      // inverse depth that the source's plane (as it came in) predicts there, under the axial and
      // quantisation noise; the M step's share of each narrow plane, its sources' posterior.
      const double z = 1 / w;
      const double axial = (config.axial_a_m + config.axial_b * (z - config.axial_c_m) * (z - config.axial_c_m)) * w * w;
      const double half_inverse_variance = 0.5 / (axial * axial + quantum * quantum / 12);
      n_shares = 0;
      double total = outlier;
      for (int y = va; y <= vb; ++y) {
        const double ry = ray_y[static_cast<size_t>(y)];
        const std::array<double, 2 * kMaxReach + 1>& prior_row = prior[static_cast<size_t>(y - v + R)];
        const int* source_row = source.data() + static_cast<size_t>(y) * W;
        const double* predicted_row = predicted.data() + static_cast<size_t>(y) * W;
        // A run of one narrow plane's sources along the row, summed in registers: the weights, and
        // their first and second moments in the ray's x (its y is the row's).
        int run = -1;
        double w0 = 0, w1 = 0, w2 = 0;
        auto end_run = [&]() {
          if (run < 0) return;
          size_t k = 0;
          while (k < n_shares && shares[k].plane != run) ++k;
          if (k == n_shares) shares[n_shares++] = {run, 0, 0, 0, 0, 0, 0};
          Share& e = shares[k];
          e.s0 += w0, e.sx += w1, e.sy += ry * w0, e.sxx += w2, e.sxy += ry * w1, e.syy += ry * ry * w0;
        };
        for (int x = ua; x <= ub; ++x) {
          const double r = predicted_row[x] - w;
          const double exponent = r * r * half_inverse_variance;
          if (!(exponent <= kMaxExponent)) continue;  // NaN: no plane
          const double weight = prior_row[static_cast<size_t>(x - u + R)] * negative_exp(exponent);
          total += weight;
          const int s = source_row[x];  // a plane: predicted is NaN elsewhere
          if (!narrow[static_cast<size_t>(s)]) continue;
          if (s != run) {
            end_run();
            run = s, w0 = w1 = w2 = 0;
          }
          const double rx = ray_x[static_cast<size_t>(x)], wx = weight * rx;
          w0 += weight, w1 += wx, w2 += wx * rx;
        }
        end_run();
      }
      // This pixel's share of each narrow plane's normal equations: its sources' posterior.
      const double inverse_total = 1 / total;
      for (size_t k = 0; k < n_shares; ++k) {
        const Share& e = shares[k];
        const double s0 = e.s0 * inverse_total;
        if (!(s0 > 1e-4)) continue;
        const double sx = e.sx * inverse_total, sy = e.sy * inverse_total;
        Eigen::Matrix3d& M = A[static_cast<size_t>(e.plane)];
        M(0, 0) += e.sxx * inverse_total, M(0, 1) += e.sxy * inverse_total, M(0, 2) += sx;
        M(1, 1) += e.syy * inverse_total, M(1, 2) += sy, M(2, 2) += s0;
        b[static_cast<size_t>(e.plane)] += w * Eigen::Vector3d(sx, sy, s0);
        support[static_cast<size_t>(e.plane)] += s0;
      }
    }
  // The E steps filled the upper triangles only.
  for (size_t k = 0; k < n; ++k) A[k] = A[k].selfadjointView<Eigen::Upper>();
  for (size_t k = 0; k < n; ++k) {
    if (!narrow[k] || support[k] < 20) continue;
    const Eigen::Vector3d m = A[k].ldlt().solve(b[k]);
    if (!m.allFinite() || !(m.norm() > 0)) continue;
    const double turn = std::acos(std::min(1.0, std::abs(m.normalized().dot(planes[k].normalized()))));
    if (turn > config.max_change_deg * M_PI / 180) continue;
    planes[k] = m;
    if (refitted) ++*refitted;
  }
  return planes;
}

}  // namespace primscene::perception
