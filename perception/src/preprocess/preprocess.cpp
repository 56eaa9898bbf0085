#include "primscene/perception/preprocess/preprocess.h"

#include <pcl/common/common.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/search/kdtree.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2 (every x86-64): SumBlockOfFour, GreyOfFour
#endif

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

#include "primscene/perception/core/float_lanes.h"
#include "primscene/perception/preprocess/organized_normals.h"

namespace primscene::perception {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

bool Finite(const LabelledPoint& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }
void Invalidate(LabelledPoint* p) { p->x = p->y = p->z = kNaN; }

#if defined(__SSE2__)
// The subsampling loop's sums (Preprocess, step 1) for a whole 2 x 2 block at once, to the bit:
// the four pixels' coordinates transposed into lanes, the same operations in the same order
// ((dx dx + dy dy) + dz dz, each row's running sum from 0, then the rows' sums), which IEEE
// arithmetic gives exactly in each lane. The counts are small integers, exact in any order.
// `row0`, `row1`: the block's two input rows; `map0`, `map1`: their entries of from_input.
struct BlockSums {
  float sx, sy, sz, count, mapped;
};
inline __attribute__((always_inline)) BlockSums SumBlockOfFour(const LabelledPoint* row0, const LabelledPoint* row1,
                                                                __m128 anchor, float max_d2, float mean_d2, int index,
                                                                int* map0, int* map1) {
  __m128 x = _mm_loadu_ps(&row0[0].x), y = _mm_loadu_ps(&row0[1].x);
  __m128 z = _mm_loadu_ps(&row1[0].x), rest = _mm_loadu_ps(&row1[1].x);
  _MM_TRANSPOSE4_PS(x, y, z, rest);  // lanes: pixel (0, 0), (0, 1), (1, 0), (1, 1)
  const __m128 dx = _mm_sub_ps(x, _mm_shuffle_ps(anchor, anchor, _MM_SHUFFLE(0, 0, 0, 0)));
  const __m128 dy = _mm_sub_ps(y, _mm_shuffle_ps(anchor, anchor, _MM_SHUFFLE(1, 1, 1, 1)));
  const __m128 dz = _mm_sub_ps(z, _mm_shuffle_ps(anchor, anchor, _MM_SHUFFLE(2, 2, 2, 2)));
  const __m128 d2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
  const __m128 near = _mm_cmple_ps(d2, _mm_set1_ps(max_d2));  // false for NaN, as the scalar test
  const __m128 join = _mm_cmple_ps(d2, _mm_set1_ps(mean_d2));
  const int near_bits = _mm_movemask_ps(near), join_bits = _mm_movemask_ps(join);
  map0[0] = (near_bits & 1) ? index : -1;
  map0[1] = (near_bits & 2) ? index : -1;
  map1[0] = (near_bits & 4) ? index : -1;
  map1[1] = (near_bits & 8) ? index : -1;
  // Each row's sum (0 + a) + b, then (0 + row 0) + row 1. A masked-out lane is +0 as the scalar
  // `join ? x : 0`; 0 + a is never -0, so (0 + a) + b = (0 + a) + (0 + b) and 0 + row 0 = row 0.
  auto sum = [&](__m128 v) {
    const __m128 m = _mm_add_ps(_mm_setzero_ps(), _mm_and_ps(join, v));
    const __m128 rows = _mm_add_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(2, 3, 0, 1)));  // lanes 0, 2: the rows
    return _mm_cvtss_f32(_mm_add_ss(rows, _mm_movehl_ps(rows, rows)));
  };
  return {sum(x), sum(y), sum(z), lanes::kSetLanes<float>[join_bits], lanes::kSetLanes<float>[near_bits]};
}

// The grey values (Preprocess's grey_row rule: (77 r + 150 g + 29 b + 128) >> 8) of a 2 x 2 block's
// pixels, written to its two rows of the grey image. In 16-bit lanes: the sum is at most 65408, so
// nothing wraps and the result is the 32-bit rule's.
inline __attribute__((always_inline)) void GreyOfFour(const LabelledPoint* row0, const LabelledPoint* row1,
                                                       uint8_t* grey0, uint8_t* grey1) {
  auto colour = [](const LabelledPoint& p) { return _mm_cvtsi32_si128(static_cast<int>(p.rgba)); };
  const __m128i c = _mm_unpacklo_epi64(_mm_unpacklo_epi32(colour(row0[0]), colour(row0[1])),
                                       _mm_unpacklo_epi32(colour(row1[0]), colour(row1[1])));
  const __m128i byte = _mm_set1_epi32(0xff);
  const __m128i b = _mm_and_si128(c, byte), g = _mm_and_si128(_mm_srli_epi32(c, 8), byte),
                r = _mm_and_si128(_mm_srli_epi32(c, 16), byte);
  const __m128i sum = _mm_add_epi16(_mm_add_epi16(_mm_add_epi16(_mm_mullo_epi16(r, _mm_set1_epi32(77)),
                                                                _mm_mullo_epi16(g, _mm_set1_epi32(150))),
                                                  _mm_mullo_epi16(b, _mm_set1_epi32(29))),
                                    _mm_set1_epi32(128));
  const __m128i words = _mm_packs_epi32(_mm_srli_epi16(sum, 8), _mm_setzero_si128());
  const uint32_t four = static_cast<uint32_t>(_mm_cvtsi128_si32(_mm_packus_epi16(words, words)));
  grey0[0] = static_cast<uint8_t>(four);
  grey0[1] = static_cast<uint8_t>(four >> 8);
  grey1[0] = static_cast<uint8_t>(four >> 16);
  grey1[1] = static_cast<uint8_t>(four >> 24);
}
#endif

}  // namespace

std::vector<std::string> Validate(const PreprocessConfig& c) {
  std::vector<std::string> errors;
  if (c.subsample.step_px < 1) errors.push_back("preprocess.subsample: step_px must be >= 1");
  if (c.crop_sphere.radius_m <= 0) errors.push_back("preprocess.crop_sphere: radius_m must be > 0");
  if (c.voxel_grid.leaf_size_m <= 0) errors.push_back("preprocess.voxel_grid: leaf_size_m must be > 0");
  if (!(c.colour_edges.low_threshold >= 0) || !(c.colour_edges.high_threshold >= c.colour_edges.low_threshold))
    errors.push_back("preprocess.colour_edges: need 0 <= low_threshold <= high_threshold");
  if (c.normals.method != "auto" && c.normals.method != "gradient" && c.normals.method != "integral_image" &&
      c.normals.method != "kdtree" && c.normals.method != "file")
    errors.push_back("preprocess.normals: method must be auto, gradient, integral_image, kdtree or file");
  if (c.normals.enabled && c.normals.method == "file" && c.voxel_grid.enabled)
    errors.push_back("preprocess.normals: method file takes each point's normal from its input pixel; "
                     "preprocess.voxel_grid's centroids have none (disable one of them)");
  if (c.normals.integral_method != "covariance_matrix" && c.normals.integral_method != "average_3d_gradient" &&
      c.normals.integral_method != "average_depth_change")
    errors.push_back("preprocess.normals: integral_method must be covariance_matrix, average_3d_gradient or average_depth_change");
  return errors;
}

PreprocessedCloud Preprocess(const LabelledCloud& input, const Eigen::Isometry3d& T_world_sensor,
                             const std::vector<ArmBox>& arm_boxes, const PreprocessConfig& config,
                             const pcl::PointCloud<pcl::Normal>* input_normals) {
  PreprocessedCloud out;
  const bool organized_in = input.height > 1 && input.width * input.height == input.size();
  out.cloud.reset(new LabelledCloud);
  out.from_input.resize(input.size());  // every entry is written below
  const int s = organized_in ? config.subsample.step_px : 1;
  out.organized = organized_in;
  out.T_world_sensor = T_world_sensor;

  // 2. Semi-sphere crop and 3. arm boxes: applied in place to each processed point as step 1
  // below takes it.
  const Eigen::Vector3f c = T_world_sensor.translation().cast<float>();
  const Eigen::Vector3f z = T_world_sensor.rotation().col(2).cast<float>();
  const float r2 = static_cast<float>(config.crop_sphere.radius_m * config.crop_sphere.radius_m);
  std::vector<Eigen::Isometry3f> box_from_world;
  std::vector<Eigen::Array3f> box_half;
  // The boxes' world-aligned bounds, grown by 1 mm beyond what float rounding in the exact test
  // could accept: most points lie outside them and skip the per-box transforms.
  Eigen::AlignedBox3f near_boxes;
  if (config.arm_boxes.enabled)
    for (const auto& b : arm_boxes) {
      box_from_world.push_back(b.T_world_box.inverse().cast<float>());
      const Eigen::Array3d half = b.half_extents_m.array() + config.arm_boxes.margin_m;
      box_half.push_back(half.cast<float>());
      const Eigen::Vector3d reach = b.T_world_box.rotation().cwiseAbs() * half.matrix() + Eigen::Vector3d::Constant(1e-3);
      near_boxes.extend((b.T_world_box.translation() - reach).cast<float>());
      near_boxes.extend((b.T_world_box.translation() + reach).cast<float>());
    }
  auto crop_and_arm = [&](LabelledPoint& p) {
    if (!Finite(p)) return;
    const Eigen::Vector3f q = p.getVector3fMap();
    const bool near_a_box = !box_from_world.empty() && near_boxes.contains(q);
    if (config.crop_sphere.enabled) {
      const Eigen::Vector3f d = q - c;
      if (d.squaredNorm() > r2 || (config.crop_sphere.front_half_only && d.dot(z) <= 0)) {
        Invalidate(&p);
        ++out.removed_by_crop;
        return;
      }
    }
    for (size_t b = 0; near_a_box && b < box_from_world.size(); ++b)
      if (((box_from_world[b] * q).array().abs() <= box_half[b]).all()) {
        Invalidate(&p);
        ++out.removed_by_arm;
        return;
      }
  };

  // The colour edges' grey image (ITU-R BT.601 luma in 8-bit fixed point, weights summing to 256),
  // converted in the same pass over the input as the rest; only while the cloud stays organized
  // (no voxel grid).
  const bool colour_edges = config.colour_edges.enabled && organized_in && !config.voxel_grid.enabled;
  cv::Mat grey;
  if (colour_edges) grey.create(static_cast<int>(input.height), static_cast<int>(input.width), CV_8UC1);
  auto grey_row = [&](int v) {
    uint8_t* row = grey.ptr<uint8_t>(v);
    const LabelledPoint* in_row = &input[static_cast<size_t>(v) * input.width];
    for (size_t u = 0; u < input.width; ++u)
      row[u] = static_cast<uint8_t>((77u * in_row[u].r + 150u * in_row[u].g + 29u * in_row[u].b + 128u) >> 8);
  };

  if (s > 1) {
    // 1. Organized subsampling, one block at a time: its first pixel is taken, cropped and
    // filtered, then the block's pixels are mapped back to it (each input point's processed point:
    // its block's point within the map-back distance, -1 otherwise; after the crop and the arm
    // boxes, so a removed point takes none) and, with the block mean, averaged into it. A row of
    // blocks' input rows are then turned grey while they are in the cache.
    const int w = static_cast<int>(input.width), h = static_cast<int>(input.height);
    const int ws = (w + s - 1) / s, hs = (h + s - 1) / s;
    out.cloud->points.resize(static_cast<size_t>(ws) * hs);  // every point is written below
    const float d0 = static_cast<float>(config.subsample.map_back_distance_m);
    const float k2 = static_cast<float>(config.subsample.map_back_per_m2);
    const bool block_mean = config.subsample.block_mean;
    const float m0 = static_cast<float>(config.subsample.mean_distance_m);
    const float mk2 = static_cast<float>(config.subsample.mean_per_m2);
    // Every block 2 x 2: the blocks' vector path (SumBlockOfFour) turns their pixels grey too.
#if defined(__SSE2__)
    const bool grey_in_blocks = colour_edges && s == 2 && w % 2 == 0 && h % 2 == 0;
#else
    const bool grey_in_blocks = false;
#endif
    // One row of blocks; `step` is s, a compile-time constant for s = 2.
    auto block_row = [&](auto step, int bv) {
      const int st = step;
      const int rows = std::min(st, h - bv * st);
      uint8_t* const grey0 = grey_in_blocks ? grey.ptr<uint8_t>(2 * bv) : nullptr;
      uint8_t* const grey1 = grey_in_blocks ? grey.ptr<uint8_t>(2 * bv + 1) : nullptr;
      for (int bu = 0; bu < ws; ++bu) {
        const int u0 = bu * st, cols = std::min(st, w - u0);
        const size_t first = static_cast<size_t>(bv * st) * w + static_cast<size_t>(u0);
        LabelledPoint& b = (*out.cloud)[static_cast<size_t>(bv) * ws + bu];
        b = input[first];
        crop_and_arm(b);
        // Negative when the block's point is not finite (or, the mean's, without the block mean):
        // every pixel then fails the comparisons, as a non-finite pixel always does.
        float max_d2 = -1.f, mean_d2 = -1.f;
        if (Finite(b)) {
          const float range2 = (b.getVector3fMap() - c).squaredNorm();
          const float max_d = d0 + k2 * range2, mean_d = m0 + mk2 * range2;
          max_d2 = max_d * max_d;
          if (block_mean) mean_d2 = std::min(mean_d * mean_d, max_d2);
        }
        const int index = max_d2 >= 0 ? bv * ws + bu : -1;
        const float ax = b.x, ay = b.y, az = b.z;
        // Without a branch: which pixels join the mean is noise, so a branch would often mispredict.
        // Summed row by row, then the rows' sums.
        float sx = 0, sy = 0, sz = 0, count = 0, mapped = 0;
#if defined(__SSE2__)
        if (st == 2 && rows == 2 && cols == 2) {
          const size_t second = first + static_cast<size_t>(w);
          const BlockSums sums = SumBlockOfFour(&input[first], &input[second], _mm_setr_ps(ax, ay, az, 0.f), max_d2,
                                                mean_d2, index, &out.from_input[first], &out.from_input[second]);
          sx = sums.sx;
          sy = sums.sy;
          sz = sums.sz;
          count = sums.count;
          mapped = sums.mapped;
          if (grey_in_blocks) GreyOfFour(&input[first], &input[second], grey0 + u0, grey1 + u0);
        } else
#endif
        for (int r = 0; r < rows; ++r) {
          const LabelledPoint* in = &input[first + static_cast<size_t>(r) * w];
          int* map = &out.from_input[first + static_cast<size_t>(r) * w];
          float rx = 0, ry = 0, rz = 0;
          for (int k = 0; k < cols; ++k) {
            const float x = in[k].x, y = in[k].y, z = in[k].z;
            const float d2 = (x - ax) * (x - ax) + (y - ay) * (y - ay) + (z - az) * (z - az);
            map[k] = d2 <= max_d2 ? index : -1;
            const bool join = d2 <= mean_d2;
            rx += join ? x : 0.f;
            ry += join ? y : 0.f;
            rz += join ? z : 0.f;
            count += join ? 1.f : 0.f;
            mapped += d2 <= max_d2 ? 1.f : 0.f;
          }
          sx += rx;
          sy += ry;
          sz += rz;
        }
        // The block's point is the mean of its pixels (its own among them) when every pixel that
        // maps back to it is near enough: all or none, since a mean of the pixels that happen to be
        // near its first one would take more of those whose noise pulls them towards it, and so
        // flatten a surface seen at a slant (tabletop box_1/-x: 5.8 deg off with such a mean).
        if (count > 1 && count == mapped) {
          b.x = sx / count;
          b.y = sy / count;
          b.z = sz / count;
        }
      }
    };
    auto map_back_row = [&](int v) {
      int* map = &out.from_input[static_cast<size_t>(v) * w];
      const LabelledPoint* in = &input[static_cast<size_t>(v) * w];
      const int bv = v / s, sv = 2 * (v % s) < s ? -1 : 1;
      for (int u = 0; u < w; ++u) {
#if defined(__SSE2__)
        // Most pixels are mapped: four at a time past them (a branch per pixel mispredicts at
        // every scattered unmapped one).
        while (u + 4 <= w && _mm_movemask_ps(_mm_castsi128_ps(
                                 _mm_loadu_si128(reinterpret_cast<const __m128i*>(map + u)))) == 0)
          u += 4;
        if (u == w) break;
#endif
        if (map[u] >= 0 || !Finite(in[u])) continue;
        const Eigen::Vector3f q = in[u].getVector3fMap();
        const int bu = u / s, su = 2 * (u % s) < s ? -1 : 1;
        float best_d2 = std::numeric_limits<float>::infinity();
        for (const auto& [du, dv] : {std::pair<int, int>{su, 0}, {0, sv}, {su, sv}}) {
          const int nu = bu + du, nv = bv + dv;
          if (nu < 0 || nv < 0 || nu >= ws || nv >= hs) continue;
          const LabelledPoint& b = (*out.cloud)[static_cast<size_t>(nv) * ws + nu];
          if (!Finite(b)) continue;
          const Eigen::Vector3f pb = b.getVector3fMap();
          const float max_d = d0 + k2 * (pb - c).squaredNorm();
          const float d2 = (q - pb).squaredNorm();
          if (d2 <= max_d * max_d && d2 < best_d2) {
            best_d2 = d2;
            map[u] = nv * ws + nu;
          }
        }
      }
    };
    // The input rows of block row bv (each candidate block made).
    auto map_back_block_row = [&](int bv) {
      if (!config.subsample.map_back_neighbours) return;
      for (int v = bv * s; v < std::min(h, (bv + 1) * s); ++v) map_back_row(v);
    };
    // subsample.map_back_neighbours: a finite pixel its own block did not take tries the three
    // neighbouring blocks on its side (left or right, above or below: the nearer ones), the nearest
    // point within that block's map-back distance winning. Each candidate must be final (mean,
    // crop and arm boxes applied): a row of blocks' pixels is mapped back once the row below it is
    // made, while their input rows are still in the cache (after the whole image, every read of an
    // unmapped pixel missed it).
    for (int bv = 0; bv < hs; ++bv) {
      if (s == 2) block_row(std::integral_constant<int, 2>{}, bv);
      else block_row(s, bv);
      if (colour_edges && !grey_in_blocks)
        for (int v = bv * s; v < std::min(h, (bv + 1) * s); ++v) grey_row(v);
      if (bv > 0) map_back_block_row(bv - 1);
    }
    if (hs > 0) map_back_block_row(hs - 1);
    out.cloud->width = static_cast<uint32_t>(ws);
    out.cloud->height = static_cast<uint32_t>(hs);
  } else {
    *out.cloud = input;
    for (size_t i = 0; i < out.cloud->size(); ++i) {
      crop_and_arm((*out.cloud)[i]);
      out.from_input[i] = Finite((*out.cloud)[i]) ? static_cast<int>(i) : -1;
    }
    if (colour_edges)
      for (int v = 0; v < static_cast<int>(input.height); ++v) grey_row(v);
  }
  out.cloud->is_dense = false;

  // 4. Voxel grid on the finite points.
  if (config.voxel_grid.enabled) {
    LabelledCloud::Ptr dense(new LabelledCloud);
    std::vector<int> dense_of(out.cloud->size(), -1);
    dense->reserve(out.cloud->size());
    for (size_t i = 0; i < out.cloud->size(); ++i)
      if (Finite((*out.cloud)[i])) {
        dense_of[i] = static_cast<int>(dense->size());
        dense->push_back((*out.cloud)[i]);
      }
    LabelledCloud::Ptr grid_out(new LabelledCloud);
    if (!dense->empty()) {
      const float leaf = static_cast<float>(config.voxel_grid.leaf_size_m);
      // PCL's VoxelGrid numbers its voxels with 32-bit integers. For a cloud whose box holds more
      // voxels than that (a stray point 1e30 m away, a 100 m scan at 1 mm) it skips the filter and
      // leaves its leaf layout empty, which getCentroidIndex then read out of bounds: a crash.
      // Checked here in double (PCL's own test overflows for such extents), with a margin of 2.
      Eigen::Vector4f lo, hi;
      pcl::getMinMax3D(*dense, lo, hi);
      double voxels = 1;
      for (int d = 0; d < 3; ++d) voxels *= (static_cast<double>(hi[d]) - lo[d]) / leaf + 1;
      if (!(voxels <= 0.5 * std::numeric_limits<int32_t>::max())) {
        char why[256];
        std::snprintf(why, sizeof why,
                      "preprocess.voxel_grid: the cloud's box (%.3g x %.3g x %.3g m) holds %.3g voxels of %.3g m, "
                      "more than PCL's VoxelGrid can number; crop it (preprocess.crop_sphere) or take a larger "
                      "leaf_size_m",
                      static_cast<double>(hi[0] - lo[0]), static_cast<double>(hi[1] - lo[1]),
                      static_cast<double>(hi[2] - lo[2]), voxels, static_cast<double>(leaf));
        out.error = why;
        out.cloud = grid_out;
        out.organized = false;
        for (auto& j : out.from_input) j = -1;
        return out;
      }
      pcl::VoxelGrid<LabelledPoint> grid;
      grid.setLeafSize(leaf, leaf, leaf);
      grid.setSaveLeafLayout(true);
      grid.setInputCloud(dense);
      grid.filter(*grid_out);
      for (auto& j : out.from_input) {
        if (j < 0 || dense_of[j] < 0) {
          j = -1;
          continue;
        }
        j = grid.getCentroidIndex((*dense)[dense_of[j]]);
      }
    } else {
      for (auto& j : out.from_input) j = -1;
    }
    out.cloud = grid_out;
    out.organized = false;
  }

  // 5. Normals, oriented towards the sensor.
  const size_t n = out.cloud->size();
  if (config.normals.enabled && n > 0) {
    out.normals.reset(new pcl::PointCloud<pcl::Normal>);
    const std::string& method = config.normals.method;
    if (method == "file") {
      // The input's own normals, each point's from its input pixel: itself, or at step s its
      // block's first pixel (the orientation towards the sensor is set below). Validate refuses the
      // voxel grid, whose centroids have no input pixel.
      pcl::Normal none;
      none.normal_x = none.normal_y = none.normal_z = none.curvature = kNaN;
      out.normals->points.assign(n, none);
      const size_t ws = out.cloud->width;
      auto source = [&](size_t i) {
        return s > 1 ? (i / ws) * s * input.width + (i % ws) * s : i;
      };
      if (input_normals && input_normals->size() == input.size() && !config.voxel_grid.enabled)
        for (size_t i = 0; i < n; ++i) {
          const pcl::Normal& f = (*input_normals)[source(i)];
          const Eigen::Vector3f v = f.getNormalVector3fMap();
          const float norm = v.norm();
          if (!(norm > 0) || !std::isfinite(norm)) continue;
          auto& o = (*out.normals)[i];
          o.getNormalVector3fMap() = v / norm;
          o.curvature = std::isfinite(f.curvature) ? f.curvature : 0.f;
        }
    } else if (out.organized && (method == "auto" || method == "gradient")) {
      OrganizedNormalsParams params;
      params.max_depth_change_factor = config.normals.max_depth_change_factor;
      params.smoothing_size_px = config.normals.smoothing_size_px;
      params.min_edge_distance_px = config.normals.min_edge_distance_px;
      params.min_far_edge_distance_px = config.normals.min_far_edge_distance_px;
      params.fine_smoothing_size_px = config.normals.fine_smoothing_size_px;
      OrganizedGradientNormals(*out.cloud, T_world_sensor, params, out.normals.get(), &out.fine_normals);
    } else if (out.organized && method == "integral_image") {
      // Integral-image normals use depth (z) for their smoothing: compute in the sensor frame.
      pcl::PointCloud<pcl::PointXYZ>::Ptr sensor(new pcl::PointCloud<pcl::PointXYZ>);
      sensor->resize(n);
      sensor->width = out.cloud->width;
      sensor->height = out.cloud->height;
      sensor->is_dense = false;
      const Eigen::Isometry3f T_sw = T_world_sensor.inverse().cast<float>();
      for (size_t i = 0; i < n; ++i) {
        const auto& p = (*out.cloud)[i];
        if (Finite(p)) (*sensor)[i].getVector3fMap() = T_sw * p.getVector3fMap();
        else (*sensor)[i].x = (*sensor)[i].y = (*sensor)[i].z = kNaN;
      }
      pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
      if (config.normals.integral_method == "average_3d_gradient") ne.setNormalEstimationMethod(ne.AVERAGE_3D_GRADIENT);
      else if (config.normals.integral_method == "average_depth_change") ne.setNormalEstimationMethod(ne.AVERAGE_DEPTH_CHANGE);
      else ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
      ne.setMaxDepthChangeFactor(static_cast<float>(config.normals.max_depth_change_factor));
      ne.setNormalSmoothingSize(static_cast<float>(config.normals.smoothing_size_px));
      ne.setBorderPolicy(config.normals.mirror_border ? ne.BORDER_POLICY_MIRROR : ne.BORDER_POLICY_IGNORE);
      ne.setInputCloud(sensor);
      ne.compute(*out.normals);
      const Eigen::Matrix3f R = T_world_sensor.rotation().cast<float>();
      for (auto& nn : out.normals->points) {
        if (!std::isfinite(nn.normal_x)) continue;
        nn.getNormalVector3fMap() = R * nn.getNormalVector3fMap();
      }
    } else {
      pcl::PointCloud<pcl::PointXYZ>::Ptr xyz(new pcl::PointCloud<pcl::PointXYZ>);
      pcl::IndicesPtr finite(new pcl::Indices);
      xyz->resize(n);
      for (size_t i = 0; i < n; ++i) {
        const auto& p = (*out.cloud)[i];
        (*xyz)[i].getVector3fMap() = p.getVector3fMap();
        if (Finite(p)) finite->push_back(static_cast<int>(i));
      }
      out.normals->resize(n);
      for (auto& nn : out.normals->points) nn.normal_x = nn.normal_y = nn.normal_z = nn.curvature = kNaN;
      if (finite->size() >= 3) {
        // Only finite points go into the kd-tree.
        pcl::PointCloud<pcl::PointXYZ>::Ptr dense(new pcl::PointCloud<pcl::PointXYZ>);
        dense->reserve(finite->size());
        for (int i : *finite) dense->push_back((*xyz)[i]);
        pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
        pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
        ne.setSearchMethod(tree);
        ne.setRadiusSearch(config.normals.search_radius_m);
        ne.setInputCloud(dense);
        pcl::PointCloud<pcl::Normal> dense_normals;
        ne.compute(dense_normals);
        for (size_t k = 0; k < finite->size(); ++k) (*out.normals)[(*finite)[k]] = dense_normals[k];
      }
    }
    out.normals->width = out.cloud->width;
    out.normals->height = out.cloud->height;
  }
  // The valid points (finite, with a normal when there are normals), their normals turned towards
  // the sensor on the way.
  out.valid.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const LabelledPoint& p = (*out.cloud)[i];
    if (!Finite(p)) continue;
    if (out.normals) {
      auto& nn = (*out.normals)[i];
      if (!std::isfinite(nn.normal_x)) continue;
      if (!std::isfinite(nn.curvature)) nn.curvature = 0;
      if (nn.getNormalVector3fMap().dot(c - p.getVector3fMap()) < 0) nn.getNormalVector3fMap() *= -1.f;
    }
    out.valid.push_back(static_cast<int>(i));
  }
  // 6. Colour edges at the input's resolution, marked on the processed point of their block.
  if (colour_edges) {
    const int w = static_cast<int>(input.width), h = static_cast<int>(input.height);
    const int ws = static_cast<int>(out.cloud->width);
    cv::Mat edges;
    cv::Canny(grey, edges, config.colour_edges.low_threshold, config.colour_edges.high_threshold, 3, true);
    if (config.colour_edges.dilate_px > 0)
      cv::dilate(edges, edges, cv::Mat(), cv::Point(-1, -1), config.colour_edges.dilate_px);
    out.colour_edge.assign(n, 0);
    for (int v = 0; v < h; ++v) {
      const uint8_t* row = edges.ptr<uint8_t>(v);
      uint8_t* marks = &out.colour_edge[static_cast<size_t>((v / s) * ws)];
      // Eight pixels at a time: most runs of eight hold no edge pixel and are passed over whole.
      int u = 0;
      for (; u + 8 <= w; u += 8) {
        uint64_t word;
        std::memcpy(&word, row + u, sizeof word);
        if (word == 0) continue;
        for (int j = u; j < u + 8; ++j)
          if (row[j]) marks[j / s] = 1;
      }
      for (; u < w; ++u)
        if (row[u]) marks[u / s] = 1;
    }
  }
  return out;
}

}  // namespace primscene::perception
