// Two points at a time in SSE2's double pairs, one point per lane: the pieces the fit's exact
// vector loops share (the plane and curved inlier tests, the curved refit's gradients). Each sum
// is the one Eigen takes for a double 3-vector, (x + y) + z, so that every lane gives the scalar
// code's bits.
#pragma once

#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2 (every x86-64)

#include <Eigen/Core>

namespace primscene::perception::pairs {

using V = __m128d;

inline V All(double x) { return _mm_set1_pd(x); }

// (x bx + y by) + z bz: Eigen's dot product of two double 3-vectors, lane by lane.
inline V Dot(V x, V y, V z, V bx, V by, V bz) {
  return _mm_add_pd(_mm_add_pd(_mm_mul_pd(x, bx), _mm_mul_pd(y, by)), _mm_mul_pd(z, bz));
}
inline V Dot(V x, V y, V z, const Eigen::Vector3d& b) { return Dot(x, y, z, All(b[0]), All(b[1]), All(b[2])); }
inline V SquaredNorm(V x, V y, V z) { return Dot(x, y, z, x, y, z); }

// a where `mask` is set, b elsewhere.
inline V Select(V mask, V a, V b) { return _mm_or_pd(_mm_and_pd(mask, a), _mm_andnot_pd(mask, b)); }

// (x0, x1), (y0, y1), (z0, z1) of two float 3-vectors, each given as a register holding its x, y,
// z (and a fourth float, unread).
inline void FromFloats(__m128 v0, __m128 v1, V* x, V* y, V* z) {
  const V xy0 = _mm_cvtps_pd(v0), xy1 = _mm_cvtps_pd(v1);
  *x = _mm_unpacklo_pd(xy0, xy1);
  *y = _mm_unpackhi_pd(xy0, xy1);
  *z = _mm_unpacklo_pd(_mm_cvtps_pd(_mm_movehl_ps(v0, v0)), _mm_cvtps_pd(_mm_movehl_ps(v1, v1)));
}

// The two lanes of (x, y, z) as float 3-vectors: lane 0 in *a, lane 1 in *b (each component
// rounded as Eigen's cast<float>() rounds it).
inline void ToFloats(V x, V y, V z, Eigen::Vector3f* a, Eigen::Vector3f* b) {
  alignas(16) float f[3][4];
  _mm_store_ps(f[0], _mm_cvtpd_ps(x));
  _mm_store_ps(f[1], _mm_cvtpd_ps(y));
  _mm_store_ps(f[2], _mm_cvtpd_ps(z));
  *a = Eigen::Vector3f(f[0][0], f[1][0], f[2][0]);
  *b = Eigen::Vector3f(f[0][1], f[1][1], f[2][1]);
}

// A point's part across the unit axis a from the axis point (or apex): t = v . a along it and
// w = v - t a, with v = (vx, vy, vz); n2 = |w|^2. The curved models' common first step.
struct AcrossAxis {
  V t, wx, wy, wz, n2;
};
inline AcrossAxis Across(V vx, V vy, V vz, V ax, V ay, V az) {
  AcrossAxis c;
  c.t = Dot(vx, vy, vz, ax, ay, az);
  c.wx = _mm_sub_pd(vx, _mm_mul_pd(c.t, ax));
  c.wy = _mm_sub_pd(vy, _mm_mul_pd(c.t, ay));
  c.wz = _mm_sub_pd(vz, _mm_mul_pd(c.t, az));
  c.n2 = SquaredNorm(c.wx, c.wy, c.wz);
  return c;
}

}  // namespace primscene::perception::pairs
#endif
