// Four floats at a time in SSE's quadruples, one point per lane: the pieces the exact float-lane
// loops share (the hypothesis scores, the plane regions' joins, the normals' depth edges, the
// fitter's set-up, the sensor-frame copy). Each lane gives the scalar code's bits: Eigen sums a
// float 3-vector's products x + (y + z) (not the (x + y) + z of its double 3-vectors, see
// double_pairs.h, nor the (x + z) + (y + w) of a Vector4f, see weighted_inliers.cpp).
#pragma once

#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2 (every x86-64)

#include <cstdint>

namespace primscene::perception::lanes {

// |x|, as std::abs: the sign bit cleared.
inline __m128 Abs(__m128 x) { return _mm_and_ps(x, _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff))); }

// All ones where x is finite (std::isfinite), zero where it is NaN or infinite: x - x is 0 exactly
// for a finite x.
inline __m128 Finite(__m128 x) { return _mm_cmpeq_ps(_mm_sub_ps(x, x), _mm_setzero_ps()); }

// x0 + (x1 + x2): Eigen's sum of a float 3-vector, as in its dot products and squared norms.
inline __m128 Sum3(__m128 x0, __m128 x1, __m128 x2) { return _mm_add_ps(x0, _mm_add_ps(x1, x2)); }
// a . b of two float 3-vectors given lane by lane, Eigen's way: a0 b0 + (a1 b1 + a2 b2).
inline __m128 Dot3(__m128 a0, __m128 a1, __m128 a2, __m128 b0, __m128 b1, __m128 b2) {
  return Sum3(_mm_mul_ps(a0, b0), _mm_mul_ps(a1, b1), _mm_mul_ps(a2, b2));
}

// The number of set bits of a four-lane mask (_mm_movemask_ps), as a T (a float count is read
// without a conversion). __builtin_popcount without -mpopcnt is a call into libgcc (1.5M
// instructions a kitchen frame in the hypothesis scores).
template <typename T = uint8_t>
inline constexpr T kSetLanes[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};

}  // namespace primscene::perception::lanes
#endif
