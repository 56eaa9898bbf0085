#include "primscene/perception/segment/plane_joins.h"

#include <cmath>
#include <cstddef>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2 (every x86-64)
#endif

#include "primscene/perception/core/float_lanes.h"

namespace primscene::perception {

void RowPlaneJoins(const pcl::PointXYZ* pt, const pcl::Normal* nr, const float* plane_d, const uint8_t* edge, int w,
                   int v, const PlaneJoinRule& rule, uint8_t* left, uint8_t* up) {
  const size_t row = static_cast<size_t>(v) * static_cast<size_t>(w);
  const size_t above = row - static_cast<size_t>(w);  // read only on rows past the first
  int u = 0;
  if (w > 0) {
    left[0] = 0;
    up[0] = v > 0 && PlaneJoins(pt, nr, plane_d, edge, rule, row, above);
    u = 1;
  }
#if defined(__SSE2__)
  // Pixels u..u+3 against u-1..u+2 and the four above: the points' depths and the normals
  // transposed into lanes (four loads each), the dot product summed x + (y + z) as Eigen sums a
  // float 3-vector's.
  const __m128 threshold_per_z2 = _mm_set1_ps(rule.distance_threshold), min_cos = _mm_set1_ps(rule.cos_threshold);
  auto normals = [&](size_t i, __m128* x, __m128* y, __m128* z) {
    __m128 a = _mm_loadu_ps(nr[i].normal), b = _mm_loadu_ps(nr[i + 1].normal), c = _mm_loadu_ps(nr[i + 2].normal),
           d = _mm_loadu_ps(nr[i + 3].normal);
    _MM_TRANSPOSE4_PS(a, b, c, d);
    *x = a;
    *y = b;
    *z = c;
  };
  auto edges = [&](size_t i) {  // four edge marks as 0 / all-ones lanes
    if (!edge) return _mm_setzero_ps();
    uint32_t four;
    std::memcpy(&four, edge + i, 4);
    const __m128i bytes = _mm_cvtsi32_si128(static_cast<int>(four));
    const __m128i words = _mm_unpacklo_epi8(bytes, _mm_setzero_si128());
    const __m128i lanes = _mm_unpacklo_epi16(words, _mm_setzero_si128());
    return _mm_castsi128_ps(_mm_cmpgt_epi32(lanes, _mm_setzero_si128()));
  };
  auto store = [](__m128 flags, uint8_t* out) {
    const int bits = _mm_movemask_ps(flags);
    for (int k = 0; k < 4; ++k) out[k] = static_cast<uint8_t>((bits >> k) & 1);
  };
  for (; u + 4 <= w; u += 4) {
    const size_t i = row + static_cast<size_t>(u);
    const __m128 z = _mm_setr_ps(pt[i].z, pt[i + 1].z, pt[i + 2].z, pt[i + 3].z);
    const __m128 threshold = _mm_mul_ps(threshold_per_z2, _mm_mul_ps(z, z));
    const __m128 d = _mm_loadu_ps(plane_d + i);
    __m128 nx, ny, nz;
    normals(i, &nx, &ny, &nz);
    const __m128 edge_a = edges(i);
    auto joins = [&](size_t j) {  // the four pixels against j..j+3
      __m128 mx, my, mz;
      normals(j, &mx, &my, &mz);
      const __m128 near = _mm_cmplt_ps(lanes::Abs(_mm_sub_ps(d, _mm_loadu_ps(plane_d + j))), threshold);
      const __m128 dot = lanes::Dot3(nx, ny, nz, mx, my, mz);
      const __m128 parallel = _mm_cmpgt_ps(dot, min_cos);
      return _mm_andnot_ps(_mm_or_ps(edge_a, edges(j)), _mm_and_ps(near, parallel));
    };
    store(joins(i - 1), left + u);
    if (v > 0) store(joins(i - static_cast<size_t>(w)), up + u);
    else store(_mm_setzero_ps(), up + u);
  }
#endif
  for (; u < w; ++u) {
    const size_t i = row + static_cast<size_t>(u);
    left[u] = PlaneJoins(pt, nr, plane_d, edge, rule, i, i - 1);
    up[u] = v > 0 && PlaneJoins(pt, nr, plane_d, edge, rule, i, i - static_cast<size_t>(w));
  }
}

}  // namespace primscene::perception
