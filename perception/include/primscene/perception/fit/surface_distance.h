// Point-to-surface distances of the curved models and their local parametrisation, as the
// geometric least-squares refit (PrimitiveFitter, Levenberg-Marquardt) uses them. Coefficients in
// the canonical layout of primitive.h: sphere (centre, radius), cylinder (axis point, unit axis,
// radius), cone (apex, unit axis from the apex into the opening, half-angle).
#pragma once

#include <Eigen/Core>

#include "primscene/perception/core/double_pairs.h"  // SurfaceGradient::GradientPair

#include "primscene/perception/core/primitive_type.h"

namespace primscene::perception {

// Degrees of freedom of the local update: sphere 4 (centre, radius), cylinder 5 (axis point across
// the axis (2), axis (2), radius), cone 6 (apex (3), axis (2), half-angle); 0 for other types.
int LocalDof(PrimitiveType type);

// Coefficients `k` moved by a local step `d` (LocalDof entries): the axis by a tangent-space step
// (u, v = a.unitOrthogonal(), a x u), renormalised so it stays a unit vector; the cylinder's point
// across the axis only (its one gauge freedom).
Eigen::VectorXd LocalStep(PrimitiveType type, const Eigen::VectorXd& k, const Eigen::VectorXd& d);

// Signed distance of p to the surface, smooth near it (cone: as if infinite both ways). cos_h and
// sin_h: of the cone's half-angle k[6] (ignored for the other types). For one point; many points of
// one model: SurfaceGradient::Distance, which this calls.
double SignedSurfaceDistance(PrimitiveType type, const Eigen::VectorXd& k, const Eigen::Vector3d& p, double cos_h,
                             double sin_h);

// The same distance and, in `gradient` (LocalDof entries), its derivative with respect to the local
// step d of LocalStep at d = 0, in closed form, for many points of one model (the axis's tangent
// basis is taken once). On the axis of a cylinder or cone (or at a sphere's centre), where the
// distance has no derivative, the direction terms are 0.
class SurfaceGradient {
 public:
  // cos_h, sin_h: of the cone's half-angle k[6] (ignored for the other types).
  SurfaceGradient(PrimitiveType type, const Eigen::VectorXd& k, double cos_h, double sin_h);
  double operator()(const Eigen::Vector3d& p, double* gradient) const;
  // The same for a type known at compile time (it must be the model's): a loop over many points
  // then carries no per-point dispatch. operator() calls it.
  template <PrimitiveType T>
  double Gradient(const Eigen::Vector3d& p, double* gradient) const;
  // The distance alone (SignedSurfaceDistance), with the model's terms taken once.
  double Distance(const Eigen::Vector3d& p) const;
#if defined(__SSE2__)
  // Gradient<T> of two points at once, one in each lane of SSE2's double pairs: in each lane the
  // same operations in the same order (Eigen sums a 3-vector's dot product and squared norm as
  // (x + y) + z), so the same distances and gradients to the bit. *r0, *r1: the distances.
  template <PrimitiveType T>
  void GradientPair(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double* g0, double* g1, double* r0,
                    double* r1) const;
#endif

 private:
  PrimitiveType type_;
  Eigen::Vector3d origin_, axis_, u_, v_;
  double radius_ = 0, cos_h_ = 1, sin_h_ = 0;
};

// Inline: the refit calls both once per point and iteration.
inline double SurfaceGradient::Distance(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = p - origin_;
  switch (type_) {
    case PrimitiveType::kSphere: return q.norm() - radius_;
    case PrimitiveType::kCylinder: return (q - q.dot(axis_) * axis_).norm() - radius_;
    case PrimitiveType::kCone: {
      const double t = q.dot(axis_), r = (q - t * axis_).norm();
      return r * cos_h_ - t * sin_h_;
    }
    default: return 0;
  }
}

// With q = p - (centre / axis point / apex), a the unit axis and w = q - (q . a) a its part across
// the axis (w_hat = w / |w|, perpendicular to a): moving the point by s changes |w| by -w_hat . s;
// turning the axis by the tangent step e (e perpendicular to a) changes w by -(q . e) a - (q . a) e,
// so |w| by -(q . a)(w_hat . e), and the cone's t = q . a by q . e.
template <PrimitiveType T>
inline double SurfaceGradient::Gradient(const Eigen::Vector3d& p, double* g) const {
  static_assert(T == PrimitiveType::kSphere || T == PrimitiveType::kCylinder || T == PrimitiveType::kCone);
  const Eigen::Vector3d q = p - origin_;
  if constexpr (T == PrimitiveType::kSphere) {
    const double n = q.norm();
    const Eigen::Vector3d dir = n > 0 ? Eigen::Vector3d(q / n) : Eigen::Vector3d::Zero();
    for (int j = 0; j < 3; ++j) g[j] = -dir[j];
    g[3] = -1;
    return n - radius_;
  } else {
    const double t = q.dot(axis_);
    const Eigen::Vector3d w = q - t * axis_;
    const double n = w.norm();
    const Eigen::Vector3d wh = n > 0 ? Eigen::Vector3d(w / n) : Eigen::Vector3d::Zero();
    const double wu = wh.dot(u_), wv = wh.dot(v_);
    if constexpr (T == PrimitiveType::kCylinder) {
      g[0] = -wu;
      g[1] = -wv;
      g[2] = -t * wu;
      g[3] = -t * wv;
      g[4] = -1;
      return n - radius_;
    } else {
      for (int j = 0; j < 3; ++j) g[j] = -cos_h_ * wh[j] + sin_h_ * axis_[j];
      g[3] = -cos_h_ * t * wu - sin_h_ * q.dot(u_);
      g[4] = -cos_h_ * t * wv - sin_h_ * q.dot(v_);
      g[5] = -n * sin_h_ - t * cos_h_;
      return n * cos_h_ - t * sin_h_;
    }
  }
}

#if defined(__SSE2__)
template <PrimitiveType T>
inline void SurfaceGradient::GradientPair(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double* g0,
                                          double* g1, double* r0, double* r1) const {
  static_assert(T == PrimitiveType::kSphere || T == PrimitiveType::kCylinder || T == PrimitiveType::kCone);
  using pairs::All;
  using pairs::V;
  auto add = [](V a, V b) { return _mm_add_pd(a, b); };
  auto sub = [](V a, V b) { return _mm_sub_pd(a, b); };
  auto mul = [](V a, V b) { return _mm_mul_pd(a, b); };
  auto put = [&](int j, V x) {
    _mm_storel_pd(&g0[j], x);
    _mm_storeh_pd(&g1[j], x);
  };
  const V xy0 = _mm_loadu_pd(p0.data()), xy1 = _mm_loadu_pd(p1.data());
  const V qx = sub(_mm_unpacklo_pd(xy0, xy1), All(origin_[0]));
  const V qy = sub(_mm_unpackhi_pd(xy0, xy1), All(origin_[1]));
  const V qz = sub(_mm_loadh_pd(_mm_load_sd(p0.data() + 2), p1.data() + 2), All(origin_[2]));
  const V zero = _mm_setzero_pd(), minus = All(-0.0);
  V r;
  if constexpr (T == PrimitiveType::kSphere) {
    const V n = _mm_sqrt_pd(pairs::SquaredNorm(qx, qy, qz));
    const V positive = _mm_cmpgt_pd(n, zero);  // the direction q / n, or 0 at the centre
    put(0, _mm_xor_pd(minus, _mm_and_pd(positive, _mm_div_pd(qx, n))));
    put(1, _mm_xor_pd(minus, _mm_and_pd(positive, _mm_div_pd(qy, n))));
    put(2, _mm_xor_pd(minus, _mm_and_pd(positive, _mm_div_pd(qz, n))));
    put(3, All(-1.0));
    r = sub(n, All(radius_));
  } else {
    const pairs::AcrossAxis c = pairs::Across(qx, qy, qz, All(axis_[0]), All(axis_[1]), All(axis_[2]));
    const V t = c.t, n = _mm_sqrt_pd(c.n2);
    const V positive = _mm_cmpgt_pd(n, zero);  // w / n, or 0 on the axis
    const V hx = _mm_and_pd(positive, _mm_div_pd(c.wx, n)), hy = _mm_and_pd(positive, _mm_div_pd(c.wy, n)),
            hz = _mm_and_pd(positive, _mm_div_pd(c.wz, n));
    const V wu = pairs::Dot(hx, hy, hz, u_), wv = pairs::Dot(hx, hy, hz, v_);
    const V minus_t = _mm_xor_pd(minus, t);
    if constexpr (T == PrimitiveType::kCylinder) {
      put(0, _mm_xor_pd(minus, wu));
      put(1, _mm_xor_pd(minus, wv));
      put(2, mul(minus_t, wu));
      put(3, mul(minus_t, wv));
      put(4, All(-1.0));
      r = sub(n, All(radius_));
    } else {
      const V c = All(cos_h_), s = All(sin_h_), minus_c = All(-cos_h_);
      put(0, add(mul(minus_c, hx), mul(s, All(axis_[0]))));
      put(1, add(mul(minus_c, hy), mul(s, All(axis_[1]))));
      put(2, add(mul(minus_c, hz), mul(s, All(axis_[2]))));
      put(3, sub(mul(mul(minus_c, t), wu), mul(s, pairs::Dot(qx, qy, qz, u_))));
      put(4, sub(mul(mul(minus_c, t), wv), mul(s, pairs::Dot(qx, qy, qz, v_))));
      put(5, sub(mul(_mm_xor_pd(minus, n), s), mul(t, c)));
      r = sub(mul(n, c), mul(t, s));
    }
  }
  _mm_storel_pd(r0, r);
  _mm_storeh_pd(r1, r);
}
#endif

inline double SurfaceGradient::operator()(const Eigen::Vector3d& p, double* g) const {
  switch (type_) {
    case PrimitiveType::kSphere: return Gradient<PrimitiveType::kSphere>(p, g);
    case PrimitiveType::kCylinder: return Gradient<PrimitiveType::kCylinder>(p, g);
    case PrimitiveType::kCone: return Gradient<PrimitiveType::kCone>(p, g);
    default: return 0;
  }
}

}  // namespace primscene::perception
