#include "primscene/perception/fit/weighted_inliers.h"

#include <pcl/common/distances.h>

#include <algorithm>
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2 (every x86-64)
#include <xmmintrin.h>
#endif

namespace primscene::perception {
namespace {

// PCL's rule, distance = |weight * d_normal + weighted_euclid_dist| < threshold with d_normal =
// min(acos(rad), pi - acos(rad)), decided from bounds on acos(|rad|) where they can; the margin
// covers the rounding of the bounds and of PCL's own terms (about 1e-16 of values near 0.01).
bool WithinWeighted(double rad, double weighted_euclid_dist, double threshold, double weight) {
  constexpr double kMargin = 1e-9;
  const double s = 1.0 - std::abs(rad);
  if (weight * (M_PI / 2) * std::sqrt(s) + weighted_euclid_dist < threshold - kMargin) return true;
  if (weight * std::sqrt(2.0 * s) + weighted_euclid_dist >= threshold + kMargin) return false;
  double d_normal = std::abs(std::acos(rad));  // PCL's getAngle3D and what follows it
  d_normal = std::min(d_normal, M_PI - d_normal);
  return std::abs(weight * d_normal + weighted_euclid_dist) < threshold;
}

// getAngle3D's cosine, clamped as there.
double ClampedCosine(const Eigen::Vector4f& a, const Eigen::Vector4f& b) {
  double rad = a.normalized().dot(b.normalized());
  if (rad < -1.0) rad = -1.0;
  else if (rad > 1.0) rad = 1.0;
  return rad;
}

#if defined(__SSE2__)
// Four points at a time in SSE2's float lanes (one point per lane, each coordinate in its own
// register), doing the scalar loops' float operations in their order: Eigen evaluates a
// Vector4f's squared norm and dot products by one packet reduction, (x + z) + (y + w), here with
// w = 0 for every vector of the loops, and its cross3 and normalize lane by lane; the double parts
// two lanes at a time; WithinWeighted's acos, where its bounds do not decide, per point.
struct Lanes3 {
  __m128 x, y, z;
};
inline __m128 SquaredNorm(const Lanes3& a) {  // (x^2 + z^2) + (y^2 + 0); a square plus 0 is itself
  return _mm_add_ps(_mm_add_ps(_mm_mul_ps(a.x, a.x), _mm_mul_ps(a.z, a.z)), _mm_mul_ps(a.y, a.y));
}
inline __m128 Dot(const Lanes3& a, const Lanes3& b) {  // (x x' + z z') + (y y' + 0)
  return _mm_add_ps(_mm_add_ps(_mm_mul_ps(a.x, b.x), _mm_mul_ps(a.z, b.z)),
                    _mm_add_ps(_mm_mul_ps(a.y, b.y), _mm_setzero_ps()));
}
// Eigen's normalized(): a / sqrt(|a|^2) where |a|^2 > 0, else a as it is.
inline Lanes3 Normalized(const Lanes3& a) {
  const __m128 z = SquaredNorm(a), root = _mm_sqrt_ps(z), positive = _mm_cmpgt_ps(z, _mm_setzero_ps());
  auto pick = [&](__m128 c) { return _mm_or_ps(_mm_and_ps(positive, _mm_div_ps(c, root)), _mm_andnot_ps(positive, c)); };
  return {pick(a.x), pick(a.y), pick(a.z)};
}
inline Lanes3 Load(const float* p0, const float* p1, const float* p2, const float* p3) {  // x, y, z of each
  __m128 a = _mm_loadu_ps(p0), b = _mm_loadu_ps(p1), c = _mm_loadu_ps(p2), d = _mm_loadu_ps(p3);
  _MM_TRANSPOSE4_PS(a, b, c, d);
  return {a, b, c};
}
inline Lanes3 Broadcast(const Eigen::Vector4f& v) { return {_mm_set1_ps(v[0]), _mm_set1_ps(v[1]), _mm_set1_ps(v[2])}; }
inline Lanes3 Sub(const Lanes3& a, const Lanes3& b) {
  return {_mm_sub_ps(a.x, b.x), _mm_sub_ps(a.y, b.y), _mm_sub_ps(a.z, b.z)};
}
inline Lanes3 AddScaled(const Lanes3& a, __m128 t, const Lanes3& b) {  // a + t b
  return {_mm_add_ps(a.x, _mm_mul_ps(t, b.x)), _mm_add_ps(a.y, _mm_mul_ps(t, b.y)), _mm_add_ps(a.z, _mm_mul_ps(t, b.z))};
}
// pcl::sqrPointToLineDistance: |dir x (line_pt - pt)|^2 / |dir|^2 (cross3 lane by lane).
inline __m128 SqrPointToLine(const Lanes3& pt, const Lanes3& line_pt, const Lanes3& dir, __m128 dir_sqr) {
  const Lanes3 b = Sub(line_pt, pt);
  const Lanes3 c{_mm_sub_ps(_mm_mul_ps(dir.y, b.z), _mm_mul_ps(dir.z, b.y)),
                 _mm_sub_ps(_mm_mul_ps(dir.z, b.x), _mm_mul_ps(dir.x, b.z)),
                 _mm_sub_ps(_mm_mul_ps(dir.x, b.y), _mm_mul_ps(dir.y, b.x))};
  return _mm_div_ps(SquaredNorm(c), dir_sqr);
}
// The four lanes' WithinWeighted(rad, d, ...) as bits 0-3; `rad` the clamped cosines, `d` the
// weighted distances, each as two double pairs (lanes 0-1, 2-3).
inline int WithinWeightedBits(const __m128d rad[2], const __m128d d[2], double threshold, double weight) {
  constexpr double kMargin = 1e-9;
  const __m128d one = _mm_set1_pd(1.0), sign = _mm_set1_pd(-0.0);
  const __m128d w_half_pi = _mm_set1_pd(weight * (M_PI / 2)), w = _mm_set1_pd(weight), two = _mm_set1_pd(2.0);
  const __m128d below = _mm_set1_pd(threshold - kMargin), above = _mm_set1_pd(threshold + kMargin);
  int in = 0, decided = 0;
  for (int h = 0; h < 2; ++h) {
    const __m128d s = _mm_sub_pd(one, _mm_andnot_pd(sign, rad[h]));
    const __m128d low = _mm_add_pd(_mm_mul_pd(w_half_pi, _mm_sqrt_pd(s)), d[h]);
    const __m128d high = _mm_add_pd(_mm_mul_pd(w, _mm_sqrt_pd(_mm_mul_pd(two, s))), d[h]);
    const int yes = _mm_movemask_pd(_mm_cmplt_pd(low, below)), no = _mm_movemask_pd(_mm_cmpge_pd(high, above));
    in |= yes << (2 * h);
    decided |= (yes | no) << (2 * h);
  }
  if (decided != 0xf) {  // the lanes the bounds leave open: PCL's own terms
    alignas(16) double r[4], e[4];
    _mm_store_pd(r, rad[0]);
    _mm_store_pd(r + 2, rad[1]);
    _mm_store_pd(e, d[0]);
    _mm_store_pd(e + 2, d[1]);
    for (int l = 0; l < 4; ++l)
      if (!(decided >> l & 1) && WithinWeighted(r[l], e[l], threshold, weight)) in |= 1 << l;
  }
  return in;
}
// A float lane pair as doubles: lanes 0-1 (half 0) or 2-3 (half 1).
inline __m128d Half(__m128 v, int h) { return _mm_cvtps_pd(h == 0 ? v : _mm_movehl_ps(v, v)); }
// getAngle3D's clamped cosine of normals n and unit-or-zero directions b, as double pairs.
inline void ClampedCosines(const Lanes3& n, const Lanes3& b, __m128d rad[2]) {
  const __m128 c = Dot(Normalized(n), Normalized(b));
  for (int h = 0; h < 2; ++h)
    // max / min return their second operand when either is NaN: the cosine, as the scalar clamp
    // leaves a NaN as it is.
    rad[h] = _mm_min_pd(_mm_set1_pd(1.0), _mm_max_pd(_mm_set1_pd(-1.0), Half(c, h)));
}
#endif

}  // namespace

std::vector<int> NormalWeightedInliers(PrimitiveType type, const pcl::PointCloud<pcl::PointXYZ>& points,
                                       const pcl::PointCloud<pcl::Normal>& normals, const Eigen::VectorXf& k,
                                       const std::vector<int>& indices, double threshold, double weight,
                                       const AxialModelLimits& limits, bool four_at_a_time) {
  std::vector<int> inliers;
  if (k.size() != 7 || (type != PrimitiveType::kCylinder && type != PrimitiveType::kCone)) return inliers;
  // PCL's isModelValid: k[6] (float) against the limits (double).
  const double lo = type == PrimitiveType::kCone ? limits.min_half_angle_rad : limits.min_radius_m;
  const double hi = type == PrimitiveType::kCone ? limits.max_half_angle_rad : limits.max_radius_m;
  if (k[6] < lo || k[6] > hi) return inliers;
  inliers.reserve(indices.size());
  const Eigen::Vector4f line_pt(k[0], k[1], k[2], 0.0f);  // the cone's apex
  const Eigen::Vector4f line_dir(k[3], k[4], k[5], 0.0f);
  const float ptdotdir = line_pt.dot(line_dir);
  const float dirdotdir = 1.0f / line_dir.dot(line_dir);
  const double keep = 1.0 - weight;
  const bool cone = type == PrimitiveType::kCone;
  const float sin_opening_angle = cone ? std::sin(k[6]) : 0.f, cos_opening_angle = cone ? std::cos(k[6]) : 0.f,
              tan_opening_angle = cone ? std::tan(k[6]) : 0.f;
  size_t j = 0;  // the indices from here on take the scalar loops
#if defined(__SSE2__)
  if (four_at_a_time) {
    const Lanes3 lp = Broadcast(line_pt), ld = Broadcast(line_dir);
    const __m128 dir_sqr = _mm_set1_ps(line_dir.squaredNorm());  // sqrPointToLineDistance's denominator
    const __m128 pd = _mm_set1_ps(ptdotdir), dd = _mm_set1_ps(dirdotdir);
    const __m128 sin_h = _mm_set1_ps(sin_opening_angle), cos_h = _mm_set1_ps(cos_opening_angle),
                 tan_h = _mm_set1_ps(tan_opening_angle);
    const __m128d keep2 = _mm_set1_pd(keep), limit = _mm_set1_pd(threshold), sign = _mm_set1_pd(-0.0),
                  radius2 = _mm_set1_pd(static_cast<double>(k[6]));
    for (; j + 4 <= indices.size(); j += 4) {
      const int i[4] = {indices[j], indices[j + 1], indices[j + 2], indices[j + 3]};
      const Lanes3 pt = Load(&points[i[0]].x, &points[i[1]].x, &points[i[2]].x, &points[i[3]].x);
      const __m128 t = _mm_mul_ps(_mm_sub_ps(Dot(pt, ld), pd), dd);
      const Lanes3 proj = AddScaled(lp, t, ld);
      __m128d d[2];  // the weighted distances
      Lanes3 surface;  // the surface normals (cone) or directions from the axis (cylinder)
      // sqrPointToLineDistance's float quotient is returned as a double, whose square root the
      // loops take in double.
      const __m128 to_axis2 = SqrPointToLine(pt, lp, ld, dir_sqr);
      if (!cone) {
        for (int h = 0; h < 2; ++h)
          d[h] = _mm_mul_pd(keep2, _mm_andnot_pd(sign, _mm_sub_pd(_mm_sqrt_pd(Half(to_axis2, h)), radius2)));
        surface = Normalized(Sub(pt, proj));
      } else {
        const Lanes3 height = Sub(lp, proj);
        const __m128 cone_radius = _mm_mul_ps(tan_h, _mm_sqrt_ps(SquaredNorm(height)));
        for (int h = 0; h < 2; ++h)
          d[h] = _mm_mul_pd(keep2, _mm_andnot_pd(sign, _mm_sub_pd(_mm_sqrt_pd(Half(to_axis2, h)), Half(cone_radius, h))));
        const Lanes3 across = Normalized(Sub(pt, proj)), along = Normalized(height);
        surface = {_mm_add_ps(_mm_mul_ps(sin_h, along.x), _mm_mul_ps(cos_h, across.x)),
                   _mm_add_ps(_mm_mul_ps(sin_h, along.y), _mm_mul_ps(cos_h, across.y)),
                   _mm_add_ps(_mm_mul_ps(sin_h, along.z), _mm_mul_ps(cos_h, across.z))};
      }
      // The scalar loops' `continue`: !(distance > threshold), NaN included.
      const int near = _mm_movemask_pd(_mm_cmpngt_pd(d[0], limit)) | _mm_movemask_pd(_mm_cmpngt_pd(d[1], limit)) << 2;
      if (near == 0) continue;
      const Lanes3 n = Load(normals[i[0]].normal, normals[i[1]].normal, normals[i[2]].normal, normals[i[3]].normal);
      __m128d rad[2];
      ClampedCosines(n, surface, rad);
      const int in = near & WithinWeightedBits(rad, d, threshold, weight);
      for (int l = 0; l < 4; ++l)
        if (in >> l & 1) inliers.push_back(i[l]);
    }
  }
#endif
  if (!cone) {
    for (; j < indices.size(); ++j) {
      const int i = indices[j];
      const Eigen::Vector4f pt(points[i].x, points[i].y, points[i].z, 0.0f);
      const double weighted_euclid_dist =
          keep * std::abs(std::sqrt(pcl::sqrPointToLineDistance(pt, line_pt, line_dir)) - k[6]);
      if (weighted_euclid_dist > threshold) continue;
      const float t = (pt.dot(line_dir) - ptdotdir) * dirdotdir;
      const Eigen::Vector4f pt_proj = line_pt + t * line_dir;
      Eigen::Vector4f dir = pt - pt_proj;
      dir.normalize();
      const Eigen::Vector4f n(normals[i].normal[0], normals[i].normal[1], normals[i].normal[2], 0.0f);
      if (WithinWeighted(ClampedCosine(n, dir), weighted_euclid_dist, threshold, weight)) inliers.push_back(i);
    }
    return inliers;
  }
  for (; j < indices.size(); ++j) {
    const int i = indices[j];
    const Eigen::Vector4f pt(points[i].x, points[i].y, points[i].z, 0.0f);
    const float t = (pt.dot(line_dir) - ptdotdir) * dirdotdir;
    const Eigen::Vector4f pt_proj = line_pt + t * line_dir;
    Eigen::Vector4f height = line_pt - pt_proj;
    const double actual_cone_radius = tan_opening_angle * height.norm();
    const double weighted_euclid_dist =
        keep * std::abs(std::sqrt(pcl::sqrPointToLineDistance(pt, line_pt, line_dir)) - actual_cone_radius);
    if (weighted_euclid_dist > threshold) continue;
    Eigen::Vector4f pp_pt_dir = pt - pt_proj;
    pp_pt_dir.normalize();
    height.normalize();
    const Eigen::Vector4f cone_normal = sin_opening_angle * height + cos_opening_angle * pp_pt_dir;
    const Eigen::Vector4f n(normals[i].normal[0], normals[i].normal[1], normals[i].normal[2], 0.0f);
    if (WithinWeighted(ClampedCosine(n, cone_normal), weighted_euclid_dist, threshold, weight)) inliers.push_back(i);
  }
  return inliers;
}

}  // namespace primscene::perception
