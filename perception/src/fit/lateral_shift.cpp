#include "primscene/perception/fit/lateral_shift.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdint>
#include <vector>

#include "primscene/perception/core/inverse_range_plane.h"
#include "primscene/perception/core/scatter.h"

namespace primscene::perception {
namespace {

constexpr int kReach = 3;  // shifts of up to 3 px: beyond, round(N(0, 1.2 px)) has 0.4 % of its mass
constexpr int kTrimRounds = 3;

// P(round(N(0, sigma^2)) = k) for k = 0..kReach (the same for -k), tabulated every kStep px up to
// kMax px (sigma_L at incidences below 89 deg stays under it with the default coefficients).
class RoundedGaussianTable {
 public:
  RoundedGaussianTable() {
    for (size_t j = 0; j < table_.size(); ++j) table_[j] = Exact(static_cast<double>(j) * kStep);
  }
  const std::array<double, kReach + 1>& At(double sigma) const {
    const double x = sigma / kStep;
    const size_t j = x >= 0 ? std::min(table_.size() - 1, static_cast<size_t>(std::lround(x))) : 0;
    return table_[j];
  }

 private:
  static std::array<double, kReach + 1> Exact(double sigma) {
    std::array<double, kReach + 1> p{};
    if (!(sigma > 0)) {
      p[0] = 1;
      return p;
    }
    auto cdf = [&](double x) { return 0.5 * std::erfc(-x / (sigma * std::sqrt(2.0))); };
    for (int k = 0; k <= kReach; ++k) p[static_cast<size_t>(k)] = cdf(k + 0.5) - cdf(k - 0.5);
    return p;
  }
  static constexpr double kStep = 0.005, kMax = 8.0;
  std::array<std::array<double, kReach + 1>, static_cast<size_t>(kMax / kStep) + 1> table_;
};

// One input pixel of a primitive: its image position, its ray's camera-frame coordinates at z = 1
// and its depth along the optical axis.
struct Pixel {
  int u, v;
  double xn, yn, z;
};

// The pinhole's 1 / fx and 1 / fy from the pixels' rays: least-squares slopes of x / z over u and of
// y / z over v. false when the rays are not those of a pinhole grid (residuals beyond 1 % of a
// pixel), or the pixels do not span two columns and two rows.
bool PixelSteps(const std::vector<Pixel>& pixels, double* sx, double* sy) {
  auto slope = [&](auto pos, auto value, double* step) {
    double n = 0, mp = 0, mv = 0;
    for (const Pixel& p : pixels) {
      n += 1;
      mp += pos(p);
      mv += value(p);
    }
    if (n < 3) return false;
    mp /= n;
    mv /= n;
    double spp = 0, spv = 0;
    for (const Pixel& p : pixels) {
      spp += (pos(p) - mp) * (pos(p) - mp);
      spv += (pos(p) - mp) * (value(p) - mv);
    }
    if (!(spp > 0)) return false;
    *step = spv / spp;
    double sq = 0;
    for (const Pixel& p : pixels) {
      const double r = value(p) - mv - *step * (pos(p) - mp);
      sq += r * r;
    }
    return std::abs(*step) > 0 && std::sqrt(sq / n) <= 0.01 * std::abs(*step);
  };
  return slope([](const Pixel& p) { return static_cast<double>(p.u); }, [](const Pixel& p) { return p.xn; }, sx) &&
         slope([](const Pixel& p) { return static_cast<double>(p.v); }, [](const Pixel& p) { return p.yn; }, sy);
}

// Summed-area table of a 0/1 mask of w x h (row-major), for window counts.
class MaskSums {
 public:
  MaskSums(const std::vector<uint8_t>& mask, int w, int h) : w_(w), h_(h), sum_(static_cast<size_t>(w + 1) * (h + 1), 0) {
    for (int v = 0; v < h; ++v) {
      int row = 0;
      for (int u = 0; u < w; ++u) {
        row += mask[static_cast<size_t>(v) * w + u];
        At(u + 1, v + 1) = At(u + 1, v) + row;
      }
    }
  }
  // Set pixels in [u - r, u + r] x [v - r, v + r] clipped to the mask, and that window's clipped area.
  int Count(int u, int v, int r, int* area) const {
    const int u0 = std::max(0, u - r), u1 = std::min(w_ - 1, u + r);
    const int v0 = std::max(0, v - r), v1 = std::min(h_ - 1, v + r);
    *area = (u1 - u0 + 1) * (v1 - v0 + 1);
    return At(u1 + 1, v1 + 1) - At(u0, v1 + 1) - At(u1 + 1, v0) + At(u0, v0);
  }

 private:
  int& At(int u, int v) { return sum_[static_cast<size_t>(v) * (w_ + 1) + u]; }
  int At(int u, int v) const { return sum_[static_cast<size_t>(v) * (w_ + 1) + u]; }
  int w_, h_;
  std::vector<int> sum_;
};

}  // namespace

int CorrectPlanesForLateralShift(const LabelledCloud& cloud_world, const Eigen::Isometry3d& T_world_sensor,
                                 const std::vector<int>& point_primitive, const LateralShiftConfig& config,
                                 std::vector<Primitive>* primitives) {
  const int W = static_cast<int>(cloud_world.width), H = static_cast<int>(cloud_world.height);
  const size_t n = cloud_world.size();
  if (!config.enabled || H < 2 || static_cast<size_t>(W) * H != n || point_primitive.size() != n) return 0;
  // The planes to correct, and their input pixels.
  std::vector<std::vector<Pixel>> pixels_of(primitives->size());
  std::vector<uint8_t> eligible(primitives->size(), 0);
  bool any = false;
  for (size_t k = 0; k < primitives->size(); ++k) {
    const Primitive& p = (*primitives)[k];
    if (p.type != PrimitiveType::kPlane || p.coefficients.size() != 4 || !p.coefficients.allFinite()) continue;
    if (config.max_width_m > 0 && !(2 * p.obb.half_extents_m[1] < config.max_width_m)) continue;
    eligible[k] = 1;
    any = true;
  }
  if (!any) return 0;
  const Eigen::Matrix3d R = T_world_sensor.rotation();
  const Eigen::Matrix3d Rt = R.transpose();
  const Eigen::Vector3d c = T_world_sensor.translation();
  for (size_t i = 0; i < n; ++i) {
    const int k = point_primitive[i];
    if (k < 0 || static_cast<size_t>(k) >= eligible.size() || !eligible[static_cast<size_t>(k)]) continue;
    const auto& x = cloud_world[i];
    if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z)) continue;
    const Eigen::Vector3d q = Rt * (x.getVector3fMap().cast<double>() - c);
    if (!(q.z() > 0)) continue;
    pixels_of[static_cast<size_t>(k)].push_back(
        {static_cast<int>(i % W), static_cast<int>(i / W), q.x() / q.z(), q.y() / q.z(), q.z()});
  }
  std::vector<Pixel> all;
  for (const auto& pixels : pixels_of) all.insert(all.end(), pixels.begin(), pixels.end());
  double sx = 0, sy = 0;
  if (!PixelSteps(all, &sx, &sy)) return 0;
  all = {};

  static const RoundedGaussianTable kShift;
  const int half = std::max(0, config.mask_window_px / 2);
  const int pad = kReach + half;
  const double max_theta = 89.0 * M_PI / 180.0;
  const double min_cos = std::cos(config.max_change_deg * M_PI / 180.0);
  int refitted = 0;
  std::vector<uint8_t> mask, surface;
  std::vector<Eigen::Vector3d> points, kept;
  std::vector<double> distance;
  for (size_t k = 0; k < primitives->size(); ++k) {
    const std::vector<Pixel>& pixels = pixels_of[k];
    if (static_cast<int>(pixels.size()) < std::max(3, config.min_pixels)) continue;
    Primitive& prim = (*primitives)[k];
    // The primitive's pixels in a window of the image around them, their majority (the surface's
    // own pixels, estimated) and its window sums.
    int u0 = INT_MAX, v0 = INT_MAX, u1 = -1, v1 = -1;
    for (const Pixel& p : pixels) {
      u0 = std::min(u0, p.u);
      v0 = std::min(v0, p.v);
      u1 = std::max(u1, p.u);
      v1 = std::max(v1, p.v);
    }
    u0 = std::max(0, u0 - pad);
    v0 = std::max(0, v0 - pad);
    u1 = std::min(W - 1, u1 + pad);
    v1 = std::min(H - 1, v1 + pad);
    const int bw = u1 - u0 + 1, bh = v1 - v0 + 1;
    mask.assign(static_cast<size_t>(bw) * bh, 0);
    // What shows the plane is not only what the primitive took: its border pixels without normals
    // may be in no primitive, and a coplanar neighbour's pixels read depths on it too. Every pixel
    // around it within the spread of its own pixels' distances (3 robust standard deviations)
    // counts.
    {
      const Eigen::Vector3d a = prim.PlaneNormal().normalized();
      const double d = prim.coefficients[3] / prim.PlaneNormal().norm();
      distance.clear();
      for (const Pixel& p : pixels)
        distance.push_back(std::abs(a.dot(cloud_world[static_cast<size_t>(p.v) * W + p.u].getVector3fMap().cast<double>()) + d));
      const double band = TrimLimit(3.0, distance);
      for (int v = v0; v <= v1; ++v)
        for (int u = u0; u <= u1; ++u) {
          const auto& x = cloud_world[static_cast<size_t>(v) * W + u];
          const int owner = point_primitive[static_cast<size_t>(v) * W + u];
          if ((owner < 0 || owner == static_cast<int>(k)) && std::isfinite(x.x) && std::abs(a.dot(x.getVector3fMap().cast<double>()) + d) <= band)
            mask[static_cast<size_t>(v - v0) * bw + (u - u0)] = 1;
        }
    }
    surface.assign(mask.size(), 0);
    {
      const MaskSums own(mask, bw, bh);
      for (int v = 0; v < bh; ++v)
        for (int u = 0; u < bw; ++u) {
          int area = 0;
          const int count = own.Count(u, v, half, &area);
          surface[static_cast<size_t>(v) * bw + u] = 2 * count > area ? 1 : 0;
        }
    }
    const MaskSums on_surface(surface, bw, bh);
    const Eigen::Vector3d normal_cam = Rt * prim.PlaneNormal().normalized();
    points.clear();
    for (const Pixel& p : pixels) {
      const int lu = p.u - u0, lv = p.v - v0;
      double du = 0, dv = 0;
      int area = 0;
      // Shifts matter only where a source within reach is off the surface (or the image).
      const bool interior = p.u >= kReach && p.v >= kReach && p.u + kReach < W && p.v + kReach < H &&
                            on_surface.Count(lu, lv, kReach, &area) == area;
      if (!interior) {
        const Eigen::Vector3d ray(p.xn, p.yn, 1.0);
        const double theta = std::min(max_theta, std::acos(std::min(1.0, std::abs(normal_cam.dot(ray)) / ray.norm())));
        const auto& prob = kShift.At(config.sigma_a_px + config.sigma_b_px * theta / (0.5 * M_PI - theta));
        // Expected shift over the sources on the surface; a source beyond the image's edge is
        // clamped to it, as the sensor's shift is.
        double sum = 0, su = 0, sv = 0;
        for (int b = -kReach; b <= kReach; ++b) {
          const int sv_px = std::clamp(p.v + b, 0, H - 1);
          const int lsv = sv_px - v0;
          if (lsv < 0 || lsv >= bh) continue;
          for (int a = -kReach; a <= kReach; ++a) {
            const int su_px = std::clamp(p.u + a, 0, W - 1);
            const int lsu = su_px - u0;
            if (lsu < 0 || lsu >= bw || !surface[static_cast<size_t>(lsv) * bw + lsu]) continue;
            const double weight = prob[static_cast<size_t>(std::abs(a))] * prob[static_cast<size_t>(std::abs(b))];
            sum += weight;
            su += weight * (su_px - p.u);
            sv += weight * (sv_px - p.v);
          }
        }
        if (sum > 0) {
          du = su / sum;
          dv = sv / sum;
        }
      }
      points.push_back(c + R * (p.z * Eigen::Vector3d(p.xn + du * sx, p.yn + dv * sy, 1.0)));
    }
    // Trimmed rounds about the primitive's plane, then about each refit.
    Eigen::Vector3d nrm = prim.PlaneNormal().normalized();
    double offset = prim.coefficients[3] / prim.PlaneNormal().norm();
    bool fitted = false;
    for (int round = 0; round < kTrimRounds; ++round) {
      kept.clear();
      if (config.trim_sigmas > 0) {
        distance.resize(points.size());
        for (size_t j = 0; j < points.size(); ++j) distance[j] = std::abs(nrm.dot(points[j]) + offset);
        const double limit = TrimLimit(config.trim_sigmas, distance);
        for (size_t j = 0; j < points.size(); ++j)
          if (distance[j] <= limit) kept.push_back(points[j]);
      } else {
        kept = points;
      }
      const Eigen::Vector4d fit = InverseRangePlane(kept, c);  // n . x = d, n away from the sensor
      if (!(fit.head<3>().squaredNorm() > 0)) break;
      nrm = -fit.head<3>();  // the canonical side: the sensor on the positive side
      offset = fit[3];
      fitted = true;
      if (config.trim_sigmas <= 0) break;
    }
    if (!fitted || !(std::abs(nrm.dot(prim.PlaneNormal().normalized())) >= min_cos)) continue;
    prim.coefficients.head<3>() = nrm;
    prim.coefficients[3] = offset;
    FinalizeGeometry(&prim);
    ++refitted;
  }
  return refitted;
}

}  // namespace primscene::perception
