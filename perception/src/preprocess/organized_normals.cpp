#include "primscene/perception/preprocess/organized_normals.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "primscene/perception/core/double_pairs.h"
#include "primscene/perception/core/float_lanes.h"

namespace primscene::perception {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// The summed-area tables of the two central-difference images (along rows, dx, and along columns,
// dy), one plane per component: dx's x, y, z, then dy's. Each plane is (w + 1) x (h + 1) doubles,
// row 0 and each row's first entry 0, so two neighbouring pixels' windows read each corner of a
// plane as one pair. Built in one pass over the pixels, each component's running row sum in a
// local of its own (held in a vector on the stack, the sums made every pixel wait on the last
// one's store): the same additions in the same order as one table per image, so the same sums to
// the bit. A difference is zero on the image's outer rows and columns (as in PCL) and counts as zero
// where either of its points is not finite; a finite one is (coordinates in metres do not
// overflow).
class GradientSums {
 public:
  GradientSums(int w, int h, const Eigen::Vector3f* p, const uint8_t* finite)
      : stride_(static_cast<size_t>(w) + 1),
        plane_(stride_ * (static_cast<size_t>(h) + 1)),
        sum_(new double[6 * plane_]) {
    for (int k = 0; k < 6; ++k) std::fill(&sum_[k * plane_], &sum_[k * plane_] + stride_, 0.0);
    const size_t step_v = static_cast<size_t>(w);
    for (int v = 0; v < h; ++v) {
      // Each plane's row above and this row, from their entry for pixel 0.
      const double* above[6];
      double* out[6];
      for (int k = 0; k < 6; ++k) {
        above[k] = &sum_[k * plane_ + static_cast<size_t>(v) * stride_ + 1];
        out[k] = &sum_[k * plane_ + static_cast<size_t>(v + 1) * stride_ + 1];
        out[k][-1] = 0;
      }
      double r0 = 0, r1 = 0, r2 = 0, r3 = 0, r4 = 0, r5 = 0;
      auto store = [&](int u) {
        out[0][u] = above[0][u] + r0;
        out[1][u] = above[1][u] + r1;
        out[2][u] = above[2][u] + r2;
        out[3][u] = above[3][u] + r3;
        out[4][u] = above[4][u] + r4;
        out[5][u] = above[5][u] + r5;
      };
      if (v == 0 || v + 1 == h) {  // an outer row: every difference zero
        for (int u = 0; u < w; ++u) store(u);
        continue;
      }
      store(0);
      for (int u = 1; u + 1 < w; ++u) {
        const size_t i = static_cast<size_t>(v) * w + u;
        if (finite[i + 1] & finite[i - 1]) {
          const Eigen::Vector3f d = 0.5f * (p[i + 1] - p[i - 1]);
          r0 += static_cast<double>(d[0]);
          r1 += static_cast<double>(d[1]);
          r2 += static_cast<double>(d[2]);
        }
        if (finite[i + step_v] & finite[i - step_v]) {
          const Eigen::Vector3f d = 0.5f * (p[i + step_v] - p[i - step_v]);
          r3 += static_cast<double>(d[0]);
          r4 += static_cast<double>(d[1]);
          r5 += static_cast<double>(d[2]);
        }
        store(u);
      }
      if (w > 1) store(w - 1);
    }
  }
  // Component k's plane; entry (u, v) at Index(u, v).
  const double* Plane(int k) const { return &sum_[static_cast<size_t>(k) * plane_]; }
  size_t Index(int u, int v) const { return static_cast<size_t>(v) * stride_ + static_cast<size_t>(u); }

 private:
  size_t stride_;  // entries per row: w + 1
  size_t plane_;   // entries per plane: (w + 1) (h + 1)
  std::unique_ptr<double[]> sum_;
};

// One row's terms from its neighbouring row `next` (the row above in the first pass, below in the
// second): d = min(d, next[u] + 1, next[u - 1] + 1.4, next[u + 1] + 1.4), where those exist. The
// terms are independent per pixel; the first and last columns, with one diagonal term, are taken
// apart, and with SSE2 the others four at a time. No distance is NaN (and min of two floats that
// are not is either one, so the order of the mins does not matter): every pixel gets the one-pixel
// loop's distance.
void ChamferRowTerms(int w, float* row, const float* next) {
  if (w == 1) {
    row[0] = std::min(row[0], next[0] + 1.f);
    return;
  }
  row[0] = std::min(std::min(row[0], next[0] + 1.f), next[1] + 1.4f);
  int u = 1;
#if defined(__SSE2__)
  const __m128 one = _mm_set1_ps(1.f), diagonal = _mm_set1_ps(1.4f);
  for (; u + 4 < w; u += 4) {
    __m128 d = _mm_min_ps(_mm_add_ps(_mm_loadu_ps(next + u), one), _mm_loadu_ps(row + u));
    d = _mm_min_ps(_mm_add_ps(_mm_loadu_ps(next + u - 1), diagonal), d);
    d = _mm_min_ps(_mm_add_ps(_mm_loadu_ps(next + u + 1), diagonal), d);
    _mm_storeu_ps(row + u, d);
  }
#endif
  for (; u + 1 < w; ++u)
    row[u] = std::min(std::min(std::min(row[u], next[u] + 1.f), next[u - 1] + 1.4f), next[u + 1] + 1.4f);
  row[w - 1] = std::min(std::min(row[w - 1], next[w - 1] + 1.f), next[w - 2] + 1.4f);
}

// Chamfer distance transforms (1 along rows and columns, 1.4 diagonally) of N images `dist` (0 at
// the sources), two passes each. Each row first takes the terms of the row before (ChamferRowTerms),
// then the sweep along the row, a chain of one addition and one min per pixel: the N images'
// sweeps run in one loop, so that their chains overlap. Each image gets the usual pass exactly.
template <size_t N>
void ChamferDistances(int w, int h, const std::array<float*, N>& dist) {
  for (int v = 0; v < h; ++v) {
    if (v > 0)
      for (size_t k = 0; k < N; ++k) {
        float* row = dist[k] + static_cast<size_t>(v) * w;
        ChamferRowTerms(w, row, row - w);
      }
    for (int u = 1; u < w; ++u)
      for (size_t k = 0; k < N; ++k) {
        float* row = dist[k] + static_cast<size_t>(v) * w;
        row[u] = std::min(row[u], row[u - 1] + 1.f);
      }
  }
  for (int v = h - 1; v >= 0; --v) {
    if (v + 1 < h)
      for (size_t k = 0; k < N; ++k) {
        float* row = dist[k] + static_cast<size_t>(v) * w;
        ChamferRowTerms(w, row, row + w);
      }
    for (int u = w - 2; u >= 0; --u)
      for (size_t k = 0; k < N; ++k) {
        float* row = dist[k] + static_cast<size_t>(v) * w;
        row[u] = std::min(row[u], row[u + 1] + 1.f);
      }
  }
}

}  // namespace

void OrganizedGradientNormals(const LabelledCloud& cloud, const Eigen::Isometry3d& T_world_sensor,
                              const OrganizedNormalsParams& params, pcl::PointCloud<pcl::Normal>* normals,
                              std::vector<Eigen::Vector3f>* fine_normals) {
  const int w = static_cast<int>(cloud.width), h = static_cast<int>(cloud.height);
  const size_t n = cloud.size();
  pcl::Normal none;  // one fill, not a zeroing resize and a second pass
  none.normal_x = none.normal_y = none.normal_z = none.curvature = kNaN;
  normals->points.assign(n, none);
  normals->width = cloud.width;
  normals->height = cloud.height;
  normals->is_dense = false;
  const bool fine = fine_normals != nullptr && params.fine_smoothing_size_px > 0;
  if (fine) fine_normals->assign(n, Eigen::Vector3f::Zero());
  if (n == 0 || static_cast<size_t>(w) * h != n) return;

  const Eigen::Vector3f eye = T_world_sensor.translation().cast<float>();
  const Eigen::Vector3f axis = T_world_sensor.rotation().col(2).cast<float>();
  std::vector<Eigen::Vector3f> p(n);
  std::vector<float> depth(n);
  std::vector<uint8_t> finite(n);
  for (size_t i = 0; i < n; ++i) {
    p[i] = cloud[i].getVector3fMap();
    finite[i] = p[i].allFinite();
    depth[i] = finite[i] ? (p[i] - eye).dot(axis) : kNaN;
  }

  // Depth edges: both pixels of a jump, and every invalid pixel, are edge pixels. The nearer pixel
  // of a jump is on the occluder's side (its silhouette, seen at a grazing angle on a curved
  // object); the farther one and invalid pixels (shadows, out of range) bound a surface that is
  // only cut off. `near_dist`: distance to the nearest occluder-side pixel; `far_dist`: to the
  // nearest other edge pixel.
  //
  // A pair of neighbours (a, b), a left of or above b, is a jump where both are valid and
  // |d_a - d_b| > 2 factor (|d_a| + 1) (PCL's rule). Invalid pixels have a NaN depth, so the test
  // is false for a pair with one; a valid pixel next to an invalid one is an edge pixel of the far
  // kind (PCL's rule counts the pair as a jump; nothing occludes it that the sensor saw). Each
  // pixel's marks come from its up to four pairs at once, so both arrays are written in one pass.
  const float factor2 = 2.f * static_cast<float>(params.max_depth_change_factor);
  const float far = static_cast<float>(w + h);
  std::vector<float> near_dist(n), far_dist(n);
  const float* const dep = depth.data();
  float* const near_d = near_dist.data();
  float* const far_d = far_dist.data();
  // With one threshold for both kinds (PCL's rule) the kinds need not be told apart: every edge
  // pixel goes into far_dist, near_dist stays `far`, and one distance transform is saved.
  const bool two_kinds = params.min_edge_distance_px != params.min_far_edge_distance_px;
  auto edge_marks = [=](int u, int v) {
    const size_t i = static_cast<size_t>(v) * w + u;
    const float d = dep[i];
    bool near = false, far_kind = !(d == d);  // an invalid pixel is an edge pixel
    // The pair with neighbour depth dn (if it exists), this pixel being its a or its b.
    auto pair = [&](bool exists, float dn, bool this_is_a) {
      if (!exists) return;
      if (!(dn == dn)) {
        far_kind = true;
        return;
      }
      const float da = this_is_a ? d : dn, db = this_is_a ? dn : d;
      if (!(std::abs(da - db) > factor2 * (std::abs(da) + 1.f))) return;
      // The nearer pixel of a jump is of the near kind (when the kinds differ), the farther one of the far kind.
      (two_kinds && d < dn ? near : far_kind) = true;
    };
    pair(u > 0, u > 0 ? dep[i - 1] : 0.f, false);
    pair(u + 1 < w, u + 1 < w ? dep[i + 1] : 0.f, true);
    pair(v > 0, v > 0 ? dep[i - w] : 0.f, false);
    pair(v + 1 < h, v + 1 < h ? dep[i + w] : 0.f, true);
    near_d[i] = near ? 0.f : far;
    far_d[i] = far_kind ? 0.f : far;
  };
  for (int v = 0; v < h; ++v) {
    int u = 0;
#if defined(__SSE2__)
    // The inner rows' inner pixels four at a time, every pair there existing: the one-pixel rule
    // in float lanes (a NaN compares false, as above).
    if (params.pixel_pairs && v > 0 && v + 1 < h) {
      edge_marks(0, v);
      u = 1;
      const __m128 one = _mm_set1_ps(1.f);
      const __m128 f2 = _mm_set1_ps(factor2), far4 = _mm_set1_ps(far);
      const __m128 two = _mm_castsi128_ps(_mm_set1_epi32(two_kinds ? -1 : 0));
      for (; u + 4 < w; u += 4) {
        const size_t i = static_cast<size_t>(v) * w + u;
        const __m128 d = _mm_loadu_ps(dep + i);
        __m128 near = _mm_setzero_ps();
        __m128 far_kind = _mm_cmpunord_ps(d, d);
        auto pair = [&](__m128 dn, bool this_is_a) {
          far_kind = _mm_or_ps(far_kind, _mm_cmpunord_ps(dn, dn));
          const __m128 da = this_is_a ? d : dn, db = this_is_a ? dn : d;
          const __m128 jump =
              _mm_cmpgt_ps(lanes::Abs(_mm_sub_ps(da, db)), _mm_mul_ps(f2, _mm_add_ps(lanes::Abs(da), one)));
          const __m128 nearer = _mm_and_ps(two, _mm_cmplt_ps(d, dn));
          near = _mm_or_ps(near, _mm_and_ps(jump, nearer));
          far_kind = _mm_or_ps(far_kind, _mm_andnot_ps(nearer, jump));
        };
        pair(_mm_loadu_ps(dep + i - 1), false);
        pair(_mm_loadu_ps(dep + i + 1), true);
        pair(_mm_loadu_ps(dep + i - w), false);
        pair(_mm_loadu_ps(dep + i + w), true);
        _mm_storeu_ps(near_d + i, _mm_andnot_ps(near, far4));
        _mm_storeu_ps(far_d + i, _mm_andnot_ps(far_kind, far4));
      }
    }
#endif
    for (; u < w; ++u) edge_marks(u, v);
  }
  if (two_kinds) ChamferDistances<2>(w, h, {near_d, far_d});
  else ChamferDistances<1>(w, h, {far_d});

  const GradientSums sums(w, h, p.data(), finite.data());

  // Mean gradients over PCL's window: s x s pixels from floor(s / 2) before the pixel, s the
  // window size limited by the distance to the nearest edge; the differences then reach at most
  // floor(s / 2) + 1 <= s pixels from the centre, never across an edge.
  const float size = static_cast<float>(params.smoothing_size_px);
  const float fine_size = static_cast<float>(params.fine_smoothing_size_px);
  const float min_near = static_cast<float>(params.min_edge_distance_px);
  const float min_far = static_cast<float>(params.min_far_edge_distance_px);
  // The window's columns at u for a window of size_px: clamped at the image border.
  auto columns = [w](int u, int size_px, int* u0, int* u1) {
    const int half = size_px / 2;
    *u0 = std::max(0, u - half);
    *u1 = std::min(w - 1, u - half + size_px - 1);
  };
  auto rows = [h](int v, int size_px, int* v0, int* v1) {
    const int half = size_px / 2;
    *v0 = std::max(0, v - half);
    *v1 = std::min(h - 1, v - half + size_px - 1);
  };
  // The (unnormalised) normal of the s px window at (u, v): the mean gradients' cross product,
  // gy x gx (Eigen's order and sums: each component's box sum ((a - b) - c) + d).
  auto window_normal = [&](int u, int v, float s) {
    const int size_px = static_cast<int>(s);
    int u0, u1, v0, v1;
    columns(u, size_px, &u0, &u1);
    rows(v, size_px, &v0, &v1);
    const size_t a = sums.Index(u1 + 1, v1 + 1), b = sums.Index(u0, v1 + 1), c = sums.Index(u1 + 1, v0),
                 d = sums.Index(u0, v0);
    double g[6];
    for (int k = 0; k < 6; ++k) {
      const double* t = sums.Plane(k);
      g[k] = t[a] - t[b] - t[c] + t[d];
    }
    const Eigen::Vector3d gx(g[0], g[1], g[2]), gy(g[3], g[4], g[5]);
    return Eigen::Vector3d(gy.cross(gx));
  };
#if defined(__SSE2__)
  // The same for two neighbouring pixels of one window size, neither window clamped at a column
  // border (so the second's corners are the first's one entry on): lane j is pixel u + j, its
  // lanes' operations those of window_normal in its order.
  using pairs::V;
  // The row's window corners' row offsets for each window size (0 up to the largest), set at each
  // row: entry (u, v) of a plane is at v stride + u.
  const int max_px = std::max(static_cast<int>(size), static_cast<int>(fine_size));
  std::vector<size_t> row_top(static_cast<size_t>(max_px) + 1), row_bottom(static_cast<size_t>(max_px) + 1);
  auto window_normal_pair = [&](int u, int size_px, V* nx, V* ny, V* nz) {
    const int u0 = u - size_px / 2, u1 = u0 + size_px - 1;  // not clamped (unclamped_pair)
    const size_t top = row_top[static_cast<size_t>(size_px)], bottom = row_bottom[static_cast<size_t>(size_px)];
    const size_t a = bottom + static_cast<size_t>(u1 + 1), b = bottom + static_cast<size_t>(u0),
                 c = top + static_cast<size_t>(u1 + 1), d = top + static_cast<size_t>(u0);
    V g[6];
    for (int k = 0; k < 6; ++k) {
      const double* t = sums.Plane(k);
      g[k] = _mm_add_pd(_mm_sub_pd(_mm_sub_pd(_mm_loadu_pd(t + a), _mm_loadu_pd(t + b)), _mm_loadu_pd(t + c)),
                        _mm_loadu_pd(t + d));
    }
    // gy x gx: (gy1 gx2 - gy2 gx1, gy2 gx0 - gy0 gx2, gy0 gx1 - gy1 gx0).
    *nx = _mm_sub_pd(_mm_mul_pd(g[4], g[2]), _mm_mul_pd(g[5], g[1]));
    *ny = _mm_sub_pd(_mm_mul_pd(g[5], g[0]), _mm_mul_pd(g[3], g[2]));
    *nz = _mm_sub_pd(_mm_mul_pd(g[3], g[1]), _mm_mul_pd(g[4], g[0]));
  };
  // Whether the windows of size_px at u and u + 1 both lie inside the image's columns.
  auto unclamped_pair = [w](int u, int size_px) {
    const int half = size_px / 2;
    return u - half >= 0 && u + 1 - half + size_px - 1 <= w - 1;
  };
  const bool in_pairs = params.pixel_pairs;
#else
  const bool in_pairs = false;
#endif
  // Row by row in three passes: each pixel's window size; the window sums and their cross product
  // (two pixels at a time where two neighbours have one window size); then the square roots,
  // divisions and orientation, whose latency held up every pixel when they were one loop with the
  // sums (a third of this function's time), two at a time too. The fine window's normals are
  // stored as they come (unnormalised).
  std::vector<float> row_size(static_cast<size_t>(w));  // the window's size s; 0: no normal
  std::vector<double> row_nx(static_cast<size_t>(w)), row_ny(static_cast<size_t>(w)), row_nz(static_cast<size_t>(w));
  std::vector<double> row_norm2(static_cast<size_t>(w));
  Eigen::Vector3f* const fine_out = fine ? fine_normals->data() : nullptr;
  const int fine_px = static_cast<int>(fine_size);
  auto one_pixel = [&](int u, int v) {
    const size_t i = static_cast<size_t>(v) * w + u;
    const float s = row_size[static_cast<size_t>(u)];
    const Eigen::Vector3d normal = window_normal(u, v, s);
    row_nx[static_cast<size_t>(u)] = normal[0];
    row_ny[static_cast<size_t>(u)] = normal[1];
    row_nz[static_cast<size_t>(u)] = normal[2];
    row_norm2[static_cast<size_t>(u)] = normal.squaredNorm();
    // Where the edge already limits the window to the fine size, the fine normal is this one.
    if (fine_out) fine_out[i] = (s <= fine_size ? normal : window_normal(u, v, fine_size)).cast<float>();
  };
  for (int v = 0; v < h; ++v) {
#if defined(__SSE2__)
    for (int size_px = 0; size_px <= max_px; ++size_px) {
      int v0, v1;
      rows(v, size_px, &v0, &v1);
      row_top[static_cast<size_t>(size_px)] = sums.Index(0, v0);
      row_bottom[static_cast<size_t>(size_px)] = sums.Index(0, v1 + 1);
    }
#endif
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      // The nearest edge pixel decides the pixel's side (and threshold); the window, the distance
      // to the nearest edge pixel of either kind (0, 1, 1.4, 2, ...), never reaches over one.
      const float edge = std::min(near_dist[i], far_dist[i]);
      const bool normal = edge > (near_dist[i] <= far_dist[i] ? min_near : min_far) && edge >= 1.f;
      row_size[static_cast<size_t>(u)] = normal ? std::min(edge, size) : 0.f;
    }
    for (int u = 0; u < w; ++u) {
      const float s = row_size[static_cast<size_t>(u)];
      if (s == 0) {
        row_norm2[static_cast<size_t>(u)] = 0;
        continue;
      }
#if defined(__SSE2__)
      const int size_px = static_cast<int>(s);
      if (in_pairs && u + 1 < w && row_size[static_cast<size_t>(u) + 1] != 0 &&
          static_cast<int>(row_size[static_cast<size_t>(u) + 1]) == size_px && unclamped_pair(u, size_px)) {
        V nx, ny, nz;
        window_normal_pair(u, size_px, &nx, &ny, &nz);
        _mm_storeu_pd(&row_nx[static_cast<size_t>(u)], nx);
        _mm_storeu_pd(&row_ny[static_cast<size_t>(u)], ny);
        _mm_storeu_pd(&row_nz[static_cast<size_t>(u)], nz);
        _mm_storeu_pd(&row_norm2[static_cast<size_t>(u)], pairs::SquaredNorm(nx, ny, nz));
        if (fine_out) {
          const size_t i = static_cast<size_t>(v) * w + u;
          // Both pixels' windows are size_px: a larger one than the fine window (then both
          // pixels' s exceed the fine size) or the same size or smaller (then both pixels' fine
          // windows are their windows). The fine windows lie inside the windows, so they are not
          // clamped either.
          V fx = nx, fy = ny, fz = nz;
          if (size_px > fine_px) window_normal_pair(u, fine_px, &fx, &fy, &fz);
          pairs::ToFloats(fx, fy, fz, &fine_out[i], &fine_out[i + 1]);
        }
        ++u;
        continue;
      }
#endif
      one_pixel(u, v);
    }
    // The normals of the row: unit, facing the sensor.
    auto finish = [&](int u) {
      const double norm = std::sqrt(row_norm2[static_cast<size_t>(u)]);  // Eigen's norm()
      if (!(norm > 0)) return;
      const size_t i = static_cast<size_t>(v) * w + u;
      Eigen::Vector3d normal =
          Eigen::Vector3d(row_nx[static_cast<size_t>(u)], row_ny[static_cast<size_t>(u)], row_nz[static_cast<size_t>(u)]) / norm;
      if (normal.dot((eye - p[i]).cast<double>()) < 0) normal = -normal;
      auto& out = (*normals)[i];
      out.getNormalVector3fMap() = normal.cast<float>();
      out.curvature = 0;
    };
    int u = 0;
#if defined(__SSE2__)
    if (in_pairs) {
      const V zero = _mm_setzero_pd(), sign = _mm_set1_pd(-0.0);
      for (; u + 2 <= w; u += 2) {
        const V norm = _mm_sqrt_pd(_mm_loadu_pd(&row_norm2[static_cast<size_t>(u)]));
        const int has = _mm_movemask_pd(_mm_cmpgt_pd(norm, zero));
        if (has == 0) continue;
        const size_t i = static_cast<size_t>(v) * w + u;
        V nx = _mm_div_pd(_mm_loadu_pd(&row_nx[static_cast<size_t>(u)]), norm);
        V ny = _mm_div_pd(_mm_loadu_pd(&row_ny[static_cast<size_t>(u)]), norm);
        V nz = _mm_div_pd(_mm_loadu_pd(&row_nz[static_cast<size_t>(u)]), norm);
        // (eye - p) in float, as (eye - p[i]).cast<double>().
        const Eigen::Vector3f e0 = eye - p[i], e1 = eye - p[i + 1];
        const V ex = _mm_setr_pd(e0[0], e1[0]), ey = _mm_setr_pd(e0[1], e1[1]), ez = _mm_setr_pd(e0[2], e1[2]);
        const V flip = _mm_and_pd(_mm_cmplt_pd(pairs::Dot(nx, ny, nz, ex, ey, ez), zero), sign);
        nx = _mm_xor_pd(nx, flip);
        ny = _mm_xor_pd(ny, flip);
        nz = _mm_xor_pd(nz, flip);
        Eigen::Vector3f f[2];
        pairs::ToFloats(nx, ny, nz, &f[0], &f[1]);
        for (int j = 0; j < 2; ++j) {
          if (!(has & (1 << j))) continue;
          auto& out = (*normals)[i + j];
          out.getNormalVector3fMap() = f[j];
          out.curvature = 0;
        }
      }
    }
#endif
    for (; u < w; ++u) finish(u);
  }
}

}  // namespace primscene::perception
