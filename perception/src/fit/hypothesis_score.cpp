#include "primscene/perception/fit/hypothesis_score.h"

#include <algorithm>
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2 (every x86-64): MsacInFours
#endif

#include "primscene/perception/core/float_lanes.h"

namespace primscene::perception {
namespace {

#if defined(__SSE2__)
// ScoreAs' msac loop for four points at a time, one in each lane of SSE's float quadruples:
// in each lane the scalar loop's operations in its order (Eigen's dot products and squared norms
// of float 3-vectors sum x + (y + z); on a tie std::min / std::max and SSE's min / max pick
// different operands of equal value, every operand here being finite), and each block's four
// weights added to the double sum one after another, as the loop adds them. From *j (0) while
// four points remain; *j is then the first point left to the scalar loop. False (stop: the
// hypothesis cannot beat `beat`) when a block starts with value + points left <= beat.
template <PrimitiveType kType>
bool MsacInFours(const ScoringSet& s, const Eigen::Vector3f& a, const Eigen::Vector3f& c, float r, float cos_h,
                 float sin_h, float min_cos, double beat, size_t* j, double* value, size_t* count) {
  const size_t n = s.size();
  const __m128 sign_bit = _mm_set1_ps(-0.0f), one = _mm_set1_ps(1.f), cos_limit = _mm_set1_ps(min_cos);
  const __m128 a0 = _mm_set1_ps(a[0]), a1 = _mm_set1_ps(a[1]), a2 = _mm_set1_ps(a[2]);
  const __m128 c0 = _mm_set1_ps(c[0]), c1 = _mm_set1_ps(c[1]), c2 = _mm_set1_ps(c[2]);
  const __m128 rr = _mm_set1_ps(r), ch = _mm_set1_ps(cos_h), sh = _mm_set1_ps(sin_h), tiny = _mm_set1_ps(1e-12f);
  using lanes::Abs;
  using lanes::Sum3;
  alignas(16) float weight[4];
  for (; *j + 4 <= n; *j += 4) {
    if (*value + static_cast<double>(n - *j) <= beat) return false;
    const size_t k = *j;
    const __m128 px = _mm_loadu_ps(&s.px[k]), py = _mm_loadu_ps(&s.py[k]), pz = _mm_loadu_ps(&s.pz[k]);
    __m128 d, sx, sy, sz;  // the distance and the model's normal there
    if constexpr (kType == PrimitiveType::kPlane) {
      d = Abs(_mm_add_ps(Sum3(_mm_mul_ps(a0, px), _mm_mul_ps(a1, py), _mm_mul_ps(a2, pz)), rr));
      sx = a0, sy = a1, sz = a2;
    } else {
      const __m128 qx = _mm_sub_ps(px, c0), qy = _mm_sub_ps(py, c1), qz = _mm_sub_ps(pz, c2);
      if constexpr (kType == PrimitiveType::kSphere) {
        const __m128 len = _mm_sqrt_ps(Sum3(_mm_mul_ps(qx, qx), _mm_mul_ps(qy, qy), _mm_mul_ps(qz, qz)));
        d = Abs(_mm_sub_ps(len, rr));
        const __m128 m = _mm_max_ps(len, tiny);
        sx = _mm_div_ps(qx, m), sy = _mm_div_ps(qy, m), sz = _mm_div_ps(qz, m);
      } else {
        const __m128 t = Sum3(_mm_mul_ps(qx, a0), _mm_mul_ps(qy, a1), _mm_mul_ps(qz, a2));
        const __m128 rx = _mm_sub_ps(qx, _mm_mul_ps(t, a0)), ry = _mm_sub_ps(qy, _mm_mul_ps(t, a1)),
                     rz = _mm_sub_ps(qz, _mm_mul_ps(t, a2));
        const __m128 len = _mm_sqrt_ps(Sum3(_mm_mul_ps(rx, rx), _mm_mul_ps(ry, ry), _mm_mul_ps(rz, rz)));
        const __m128 m = _mm_max_ps(len, tiny);
        if constexpr (kType == PrimitiveType::kCylinder) {
          d = Abs(_mm_sub_ps(len, rr));
          sx = _mm_div_ps(rx, m), sy = _mm_div_ps(ry, m), sz = _mm_div_ps(rz, m);
        } else {  // cone: (cos_h radial_i) / m - (sign sin_h) a_i, sign = t >= 0 ? 1 : -1
          d = Abs(_mm_sub_ps(_mm_mul_ps(len, ch), _mm_mul_ps(Abs(t), sh)));
          const __m128 negative = _mm_cmplt_ps(t, _mm_setzero_ps());  // !(t >= 0): t is finite
          const __m128 ss = _mm_xor_ps(sh, _mm_and_ps(negative, sign_bit));  // sign * sin_h, exactly
          sx = _mm_sub_ps(_mm_div_ps(_mm_mul_ps(ch, rx), m), _mm_mul_ps(ss, a0));
          sy = _mm_sub_ps(_mm_div_ps(_mm_mul_ps(ch, ry), m), _mm_mul_ps(ss, a1));
          sz = _mm_sub_ps(_mm_div_ps(_mm_mul_ps(ch, rz), m), _mm_mul_ps(ss, a2));
        }
      }
    }
    const __m128 band = _mm_loadu_ps(&s.band[k]);
    const __m128 nx = _mm_loadu_ps(&s.nx[k]), ny = _mm_loadu_ps(&s.ny[k]), nz = _mm_loadu_ps(&s.nz[k]);
    const __m128 near = _mm_cmpngt_ps(d, band);  // !(d > band)
    const __m128 cosine = Abs(Sum3(_mm_mul_ps(nx, sx), _mm_mul_ps(ny, sy), _mm_mul_ps(nz, sz)));
    const __m128 facing = _mm_cmpnlt_ps(cosine, cos_limit);  // !(|n.s| < min_cos)
    const __m128 in = _mm_and_ps(near, facing);
    const __m128 x = _mm_div_ps(_mm_min_ps(d, band), band);
    _mm_store_ps(weight, _mm_mul_ps(_mm_sub_ps(one, _mm_mul_ps(x, x)), _mm_and_ps(in, one)));
    for (float w : weight) *value += w;
    *count += lanes::kSetLanes<>[_mm_movemask_ps(in)];
  }
  return true;
}
#endif

// The loop is instantiated per type and rule: a switch per point cost a third of the scoring's
// time in mispredicted branches.
template <PrimitiveType kType, bool kMsac>
HypothesisScore ScoreAs(const Eigen::VectorXf& k, const ScoringSet& s, const ScoreRule& rule, double beat,
                        bool vector) {
  const float thr = rule.distance_threshold_m;
  const float w = rule.normal_distance_weight;
  const float min_cos = rule.min_cos;
  Eigen::Vector3f c = Eigen::Vector3f::Zero(), a = Eigen::Vector3f::UnitZ();
  float r = 0, cos_h = 1, sin_h = 0;
  if constexpr (kType == PrimitiveType::kPlane) {
    const float norm = k.head<3>().norm();
    a = k.head<3>() / norm;
    r = k[3] / norm;
  } else if constexpr (kType == PrimitiveType::kSphere) {
    c = k.head<3>();
    r = k[3];
  } else {
    c = k.head<3>();
    a = k.segment<3>(3).normalized();
    r = k[6];
    cos_h = std::abs(std::cos(k[6]));  // the half-angle of either nappe, in [0, pi/2]
    sin_h = std::sin(k[6]);
  }
  HypothesisScore e;
  double value = 0;
  const size_t n = s.size();
  size_t j = 0;
#if defined(__SSE2__)
  if constexpr (kMsac) {
    // Four points at a time (MsacInFours); the same value and count to the bit, or an early
    // return at most three points later than the loop below would make it (a value <= beat
    // either way: each point adds at most 1).
    if (vector && !MsacInFours<kType>(s, a, c, r, cos_h, sin_h, min_cos, beat, &j, &value, &e.count)) {
      e.value = value;
      return e;
    }
  }
#else
  (void)vector;
#endif
  for (; j < n; ++j) {
    if (value + static_cast<double>(n - j) <= beat) {
      e.value = value;
      return e;
    }
    const Eigen::Vector3f p = s.p(j);
    float d = 0;
    Eigen::Vector3f sn;
    float wj = w;
    if constexpr (kType == PrimitiveType::kPlane) {
      d = std::abs(a.dot(p) + r);
      sn = a;
      wj = w * (1.f - s.curvature[j]);
    } else if constexpr (kType == PrimitiveType::kSphere) {
      const Eigen::Vector3f q = p - c;
      const float len = q.norm();
      d = std::abs(len - r);
      sn = q / std::max(len, 1e-12f);
    } else if constexpr (kType == PrimitiveType::kCylinder) {
      const Eigen::Vector3f q = p - c, radial = q - q.dot(a) * a;
      const float len = radial.norm();
      d = std::abs(len - r);
      sn = radial / std::max(len, 1e-12f);
    } else {  // cone: apex c, axis a, half-angle h (either nappe)
      const Eigen::Vector3f q = p - c;
      const float t = q.dot(a);
      const Eigen::Vector3f radial = q - t * a;
      const float len = radial.norm();
      d = std::abs(len * cos_h - std::abs(t) * sin_h);
      const float sign = t >= 0 ? 1.f : -1.f;
      sn = cos_h * radial / std::max(len, 1e-12f) - sign * sin_h * a;
    }
    if constexpr (kMsac) {
      // Without a branch: whether a point is in the band is noise, so a branch mispredicted on
      // about every other point near the surface. An outlier's weight is multiplied by 0 (finite:
      // d is clamped to the band, which is > 0), and adding 0 leaves the sum as it was, bit for
      // bit; a branch on `in` would be kept by the compiler, which does not move a division
      // out of one.
      const float band = s.band[j];
      const bool near = !(d > band);
      const bool facing = !(std::abs(s.n(j).dot(sn)) < min_cos);
      const bool in = near & facing;
      const float x = std::min(d, band) / band;
      value += (1.f - x * x) * static_cast<float>(in);
      e.count += in;
    } else {
      const float euclid = (1.f - wj) * d;
      if (euclid > thr) continue;
      const float cosang = std::min(1.f, std::abs(s.n(j).dot(sn)));
      const float one_minus = 1.f - cosang;
      const float angle = std::sqrt(2.f * one_minus) * (1.f + one_minus / 12.f);
      if (wj * angle + euclid <= thr) {
        value += 1;
        ++e.count;
      }
    }
  }
  e.value = value;
  return e;
}

}  // namespace

HypothesisScore ScoreHypothesis(PrimitiveType type, const Eigen::VectorXf& k, const ScoringSet& s,
                                const ScoreRule& rule, double beat, bool vector) {
  const bool msac = rule.msac;
  switch (type) {
    case PrimitiveType::kPlane:
      return msac ? ScoreAs<PrimitiveType::kPlane, true>(k, s, rule, beat, vector)
                  : ScoreAs<PrimitiveType::kPlane, false>(k, s, rule, beat, vector);
    case PrimitiveType::kSphere:
      return msac ? ScoreAs<PrimitiveType::kSphere, true>(k, s, rule, beat, vector)
                  : ScoreAs<PrimitiveType::kSphere, false>(k, s, rule, beat, vector);
    case PrimitiveType::kCylinder:
      return msac ? ScoreAs<PrimitiveType::kCylinder, true>(k, s, rule, beat, vector)
                  : ScoreAs<PrimitiveType::kCylinder, false>(k, s, rule, beat, vector);
    default:
      return msac ? ScoreAs<PrimitiveType::kCone, true>(k, s, rule, beat, vector)
                  : ScoreAs<PrimitiveType::kCone, false>(k, s, rule, beat, vector);
  }
}

}  // namespace primscene::perception
