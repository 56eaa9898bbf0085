#include "primscene/perception/segment/sensor_frame.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2 (every x86-64)
#endif

#include "primscene/perception/core/float_lanes.h"

namespace primscene::perception {

void ToSensorFrame(const LabelledCloud& cloud, const pcl::PointCloud<pcl::Normal>& normals, const Eigen::Isometry3f& T_sw,
                   pcl::PointCloud<pcl::PointXYZ>* xyz, pcl::PointCloud<pcl::Normal>* sensor_normals,
                   bool four_at_a_time) {
  if (normals.size() != cloud.size())
    throw std::invalid_argument("ToSensorFrame: " + std::to_string(normals.size()) + " normals for " +
                                std::to_string(cloud.size()) + " points");
  const size_t n = cloud.size();
  xyz->resize(n);
  xyz->width = cloud.width;
  xyz->height = cloud.height;
  xyz->is_dense = false;
  sensor_normals->resize(n);
  sensor_normals->width = cloud.width;
  sensor_normals->height = cloud.height;
  const Eigen::Matrix3f R_sw = T_sw.linear();
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  size_t first = 0;  // the points from here on take the one-point loop
#if defined(__SSE2__)
  if (four_at_a_time) {
    auto all = [](float x) { return _mm_set1_ps(x); };
    __m128 m[3][3], t[3];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) m[r][c] = all(R_sw(r, c));
      t[r] = all(T_sw.translation()[r]);
    }
    // Row r of R v as Eigen's Matrix3f product sums it, m0 v0 + (m1 v1 + m2 v2), and of T p as its
    // Isometry3f product does, ((m0 p0 + m1 p1) + m2 p2) + t.
    auto row = [&](int r, __m128 x, __m128 y, __m128 z) { return lanes::Dot3(m[r][0], m[r][1], m[r][2], x, y, z); };
    auto affine_row = [&](int r, __m128 x, __m128 y, __m128 z) {
      return _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(m[r][0], x), _mm_mul_ps(m[r][1], y)), _mm_mul_ps(m[r][2], z)),
                        t[r]);
    };
    const __m128 nan = all(kNaN), one = all(1.f);
    const LabelledPoint* const in = cloud.points.data();
    const pcl::Normal* const in_n = normals.points.data();
    pcl::PointXYZ* const out = xyz->points.data();
    pcl::Normal* const out_n = sensor_normals->points.data();
    for (; first + 4 <= n; first += 4) {
      const size_t i = first;
      __m128 px = _mm_loadu_ps(&in[i].x), py = _mm_loadu_ps(&in[i + 1].x), pz = _mm_loadu_ps(&in[i + 2].x),
             pw = _mm_loadu_ps(&in[i + 3].x);
      _MM_TRANSPOSE4_PS(px, py, pz, pw);  // lanes: the four points
      __m128 nx = _mm_loadu_ps(in_n[i].data_n), ny = _mm_loadu_ps(in_n[i + 1].data_n),
             nz = _mm_loadu_ps(in_n[i + 2].data_n), pad = _mm_loadu_ps(in_n[i + 3].data_n);
      _MM_TRANSPOSE4_PS(nx, ny, nz, pad);  // data_n's fourth float is padding; the curvature follows it
      const __m128 valid = _mm_and_ps(lanes::Finite(px), lanes::Finite(nx));  // std::isfinite of x and normal_x
      auto keep = [&](__m128 v) { return _mm_or_ps(_mm_and_ps(valid, v), _mm_andnot_ps(valid, nan)); };
      __m128 qx = keep(affine_row(0, px, py, pz)), qy = keep(affine_row(1, px, py, pz)),
             qz = keep(affine_row(2, px, py, pz)), qw = one;
      __m128 sx = keep(row(0, nx, ny, nz)), sy = keep(row(1, nx, ny, nz)), sz = keep(row(2, nx, ny, nz)), sp = pad;
      _MM_TRANSPOSE4_PS(qx, qy, qz, qw);  // back to one point per register: (x, y, z, 1)
      _MM_TRANSPOSE4_PS(sx, sy, sz, sp);  // (normal, padding)
      _mm_storeu_ps(&out[i].x, qx);
      _mm_storeu_ps(&out[i + 1].x, qy);
      _mm_storeu_ps(&out[i + 2].x, qz);
      _mm_storeu_ps(&out[i + 3].x, qw);
      _mm_storeu_ps(out_n[i].data_n, sx);
      _mm_storeu_ps(out_n[i + 1].data_n, sy);
      _mm_storeu_ps(out_n[i + 2].data_n, sz);
      _mm_storeu_ps(out_n[i + 3].data_n, sp);
      for (size_t k = 0; k < 4; ++k) out_n[i + k].curvature = in_n[i + k].curvature;
    }
  }
#endif
  for (size_t i = first; i < n; ++i) {
    const pcl::Normal& nn = normals[i];
    pcl::Normal& q = (*sensor_normals)[i];
    q.curvature = nn.curvature;
    if (!std::isfinite(nn.normal_x) || !std::isfinite(cloud[i].x)) {
      (*xyz)[i].x = (*xyz)[i].y = (*xyz)[i].z = kNaN;
      q.normal_x = q.normal_y = q.normal_z = kNaN;
      continue;
    }
    (*xyz)[i].getVector3fMap() = T_sw * cloud[i].getVector3fMap();
    q.getNormalVector3fMap() = R_sw * nn.getNormalVector3fMap();
  }
}

}  // namespace primscene::perception
