#include "primscene/perception/preprocess/organized_normals.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

namespace primscene::perception {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Summed-area table of a 3-vector image given by pixel(u, v, &x), which returns false for an entry
// that counts as zero (not finite).
// Flat doubles, each row's running sums held in locals: kept in an Eigen vector on the stack they
// made every pixel wait on the last one's store (a quarter of the normals' time). The same
// additions in the same order as the plain form, so the same sums to the bit.
class IntegralImage3 {
 public:
  template <typename Pixel>
  IntegralImage3(int w, int h, Pixel&& pixel)
      : stride_(3 * (static_cast<size_t>(w) + 1)), sum_(new double[stride_ * (static_cast<size_t>(h) + 1)]) {
    std::fill(sum_.get(), sum_.get() + stride_, 0.0);
    for (int v = 0; v < h; ++v) {
      const double* above = &sum_[static_cast<size_t>(v) * stride_];
      double* out = &sum_[static_cast<size_t>(v + 1) * stride_];
      out[0] = out[1] = out[2] = 0;
      double rx = 0, ry = 0, rz = 0;
      for (int u = 0; u < w; ++u) {
        Eigen::Vector3f x;
        if (pixel(u, v, &x)) {
          rx += static_cast<double>(x[0]);
          ry += static_cast<double>(x[1]);
          rz += static_cast<double>(x[2]);
        }
        const size_t k = 3 * (static_cast<size_t>(u) + 1);
        out[k] = above[k] + rx;
        out[k + 1] = above[k + 1] + ry;
        out[k + 2] = above[k + 2] + rz;
      }
    }
  }
  // Sum over the pixels [u0, u1] x [v0, v1] (inclusive).
  Eigen::Vector3d Sum(int u0, int v0, int u1, int v1) const {
    return At(u1 + 1, v1 + 1) - At(u0, v1 + 1) - At(u1 + 1, v0) + At(u0, v0);
  }

 private:
  Eigen::Map<const Eigen::Vector3d> At(int u, int v) const {
    return Eigen::Map<const Eigen::Vector3d>(&sum_[static_cast<size_t>(v) * stride_ + 3 * static_cast<size_t>(u)]);
  }
  size_t stride_;  // doubles per row: 3 (w + 1)
  std::unique_ptr<double[]> sum_;  // (h + 1) rows; row 0 and each row's first entry are 0
};

// Chamfer distance transform (1 along rows and columns, 1.4 diagonally) of `dist` (0 at the
// sources), two passes. Each row first takes the terms of the row before (independent per pixel,
// so they vectorise), then the sweep along the row; min is order-free, so this is the usual pass
// exactly.
void ChamferDistance(int w, int h, std::vector<float>* distance) {
  std::vector<float>& dist = *distance;
  for (int v = 0; v < h; ++v) {
    float* row = &dist[static_cast<size_t>(v) * w];
    if (v > 0) {
      const float* up = row - w;
      for (int u = 0; u < w; ++u) {
        float d = std::min(row[u], up[u] + 1.f);
        if (u > 0) d = std::min(d, up[u - 1] + 1.4f);
        if (u + 1 < w) d = std::min(d, up[u + 1] + 1.4f);
        row[u] = d;
      }
    }
    for (int u = 1; u < w; ++u) row[u] = std::min(row[u], row[u - 1] + 1.f);
  }
  for (int v = h - 1; v >= 0; --v) {
    float* row = &dist[static_cast<size_t>(v) * w];
    if (v + 1 < h) {
      const float* down = row + w;
      for (int u = 0; u < w; ++u) {
        float d = std::min(row[u], down[u] + 1.f);
        if (u > 0) d = std::min(d, down[u - 1] + 1.4f);
        if (u + 1 < w) d = std::min(d, down[u + 1] + 1.4f);
        row[u] = d;
      }
    }
    for (int u = w - 2; u >= 0; --u) row[u] = std::min(row[u], row[u + 1] + 1.f);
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
  const float factor = static_cast<float>(params.max_depth_change_factor);
  const float far = static_cast<float>(w + h);
  std::vector<float> near_dist(n, far), far_dist(n, far);
  // The finite flags and plain pointers: a pixel's depth is finite exactly when its point is.
  const uint8_t* const ok = finite.data();
  const float* const dep = depth.data();
  float* const near_d = near_dist.data();
  float* const far_d = far_dist.data();
  auto jump = [=](size_t a, size_t b) {  // a is a finite pixel
    const float da = dep[a], db = dep[b];
    return ok[b] && std::abs(da - db) > 2.f * factor * (std::abs(da) + 1.f);
  };
  // With one threshold for both kinds (PCL's rule) the kinds need not be told apart: every edge
  // pixel goes into far_dist, near_dist stays `far`, and one distance transform is saved.
  const bool two_kinds = params.min_edge_distance_px != params.min_far_edge_distance_px;
  auto mark_jump = [=](size_t a, size_t b) {
    if (!jump(a, b)) return;
    (two_kinds && dep[a] < dep[b] ? near_d[a] : far_d[a]) = 0;
    (two_kinds && dep[b] < dep[a] ? near_d[b] : far_d[b]) = 0;
  };
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!ok[i]) {
        far_d[i] = 0;
        continue;
      }
      // A valid pixel next to an invalid one: PCL's rule counts the pair as a jump; the valid
      // pixel is then an edge pixel of the far kind (nothing occludes it that the sensor saw).
      if ((u + 1 < w && !ok[i + 1]) || (v + 1 < h && !ok[i + w]) || (u > 0 && !ok[i - 1]) || (v > 0 && !ok[i - w]))
        far_d[i] = 0;
      if (u + 1 < w) mark_jump(i, i + 1);
      if (v + 1 < h) mark_jump(i, i + w);
    }
  if (two_kinds) ChamferDistance(w, h, &near_dist);
  ChamferDistance(w, h, &far_dist);

  // Central differences along rows (dx) and columns (dy); zero on the image's outer rows and
  // columns (as in PCL), where the window below is clamped. A difference is finite exactly when
  // both its points are (coordinates in metres do not overflow), which the flags tell without
  // testing its three components.
  auto central = [&](size_t step) {  // step 1: along the row; w: along the column
    return [&p, &finite, step, w, h](int u, int v, Eigen::Vector3f* x) {
      if (u == 0 || v == 0 || u + 1 == w || v + 1 == h) {
        x->setZero();
        return true;
      }
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!(finite[i + step] & finite[i - step])) return false;
      *x = 0.5f * (p[i + step] - p[i - step]);
      return true;
    };
  };
  const IntegralImage3 sum_dx(w, h, central(1)), sum_dy(w, h, central(static_cast<size_t>(w)));

  // Mean gradients over PCL's window: s x s pixels from floor(s / 2) before the pixel, s the
  // window size limited by the distance to the nearest edge; the differences then reach at most
  // floor(s / 2) + 1 <= s pixels from the centre, never across an edge.
  const float size = static_cast<float>(params.smoothing_size_px);
  const float fine_size = static_cast<float>(params.fine_smoothing_size_px);
  const float min_near = static_cast<float>(params.min_edge_distance_px);
  const float min_far = static_cast<float>(params.min_far_edge_distance_px);
  // The (unnormalised) normal of the s px window at (u, v): s px from s/2 px before the pixel.
  auto window_normal = [&](int u, int v, float s) {
    const int size_px = static_cast<int>(s), half = size_px / 2;
    const int u0 = std::max(0, u - half), u1 = std::min(w - 1, u - half + size_px - 1);
    const int v0 = std::max(0, v - half), v1 = std::min(h - 1, v - half + size_px - 1);
    const Eigen::Vector3d gx = sum_dx.Sum(u0, v0, u1, v1), gy = sum_dy.Sum(u0, v0, u1, v1);
    return Eigen::Vector3d(gy.cross(gx));
  };
  // Row by row in two passes: the window sums and their cross product first, then the square
  // roots, divisions and orientation, whose latency held up every pixel when both were one loop
  // (a third of this function's time); the second pass's pixels do not wait on each other. The
  // fine window's normals are stored as they come (unnormalised).
  std::vector<Eigen::Vector3d> row_normal(static_cast<size_t>(w));
  std::vector<double> row_norm2(static_cast<size_t>(w));
  Eigen::Vector3f* const fine_out = fine ? fine_normals->data() : nullptr;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      row_norm2[static_cast<size_t>(u)] = 0;  // no normal
      // The nearest edge pixel decides the pixel's side (and threshold); the window, the distance
      // to the nearest edge pixel of either kind (0, 1, 1.4, 2, ...), never reaches over one.
      const float edge = std::min(near_dist[i], far_dist[i]);
      if (!(edge > (near_dist[i] <= far_dist[i] ? min_near : min_far)) || edge < 1.f) continue;
      const float s = std::min(edge, size);
      const Eigen::Vector3d normal = window_normal(u, v, s);
      row_normal[static_cast<size_t>(u)] = normal;
      row_norm2[static_cast<size_t>(u)] = normal.squaredNorm();
      // Where the edge already limits the window to the fine size, the fine normal is this one.
      if (fine_out) fine_out[i] = (s <= fine_size ? normal : window_normal(u, v, fine_size)).cast<float>();
    }
    for (int u = 0; u < w; ++u) {
      const double norm = std::sqrt(row_norm2[static_cast<size_t>(u)]);  // Eigen's norm()
      if (!(norm > 0)) continue;
      const size_t i = static_cast<size_t>(v) * w + u;
      Eigen::Vector3d normal = row_normal[static_cast<size_t>(u)] / norm;
      if (normal.dot((eye - p[i]).cast<double>()) < 0) normal = -normal;
      auto& out = (*normals)[i];
      out.getNormalVector3fMap() = normal.cast<float>();
      out.curvature = 0;
    }
  }
}

}  // namespace primscene::perception
