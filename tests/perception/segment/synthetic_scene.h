// A small analytic tabletop for segmentation tests: a floor (z = 0) with two boxes, a capped
// cylinder and (optionally) an upright cone on it, ray-cast into an organized depth image. The
// cloud's `label` field carries the ground truth (1 floor, 2 box A, 3 box B, 4 cylinder, 5 cone);
// perception never reads it.
#pragma once

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <random>

#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/preprocess/preprocess.h"

namespace primscene::perception::test {

enum SceneLabel : std::uint32_t { kFloor = 1, kBoxA = 2, kBoxB = 3, kCylinder = 4, kCone = 5 };

struct SyntheticBox {
  Eigen::Isometry3d T_world_box;
  Eigen::Vector3d half;
};
struct SyntheticScene {
  SyntheticBox box_a{Eigen::Isometry3d(Eigen::Translation3d(-0.3, 0.0, 0.1)), {0.1, 0.1, 0.1}};
  SyntheticBox box_b{Eigen::Translation3d(0.05, 0.3, 0.075) * Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()),
                     {0.075, 0.1, 0.075}};
  Eigen::Vector3d cylinder_base{0.3, 0.0, 0.0};
  double cylinder_radius_m = 0.06;
  double cylinder_height_m = 0.25;
  double floor_half_m = 1.5;
  // Upright cone standing on the floor: base centre, base radius (0 = none), height; apex above.
  Eigen::Vector3d cone_base{0.0, 0.3, 0.0};
  double cone_radius_m = 0;
  double cone_height_m = 0.12;
};

// The floor alone (no boxes, no cylinder, no cone): a start for single-object scenes.
inline SyntheticScene FloorOnly() {
  SyntheticScene s;
  s.box_a.half.setZero();
  s.box_b.half.setZero();
  s.cylinder_radius_m = 0;
  s.cone_radius_m = 0;
  return s;
}

inline Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

inline Eigen::Isometry3d DefaultCamera() { return LookAt({0.0, -1.1, 0.9}, {0.0, 0.1, 0.05}); }

// Ray o + t d (world); returns the nearest hit t > 0 and its label.
inline void RayBox(const SyntheticBox& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d, std::uint32_t label,
                   double* best_t, std::uint32_t* best_label) {
  const Eigen::Isometry3d inv = b.T_world_box.inverse();
  const Eigen::Vector3d lo = inv * o, ld = inv.linear() * d;
  double t0 = -1e30, t1 = 1e30;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(ld[i]) < 1e-12) {
      if (std::abs(lo[i]) > b.half[i]) return;
      continue;
    }
    double a = (-b.half[i] - lo[i]) / ld[i], c = (b.half[i] - lo[i]) / ld[i];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
  }
  if (t0 <= t1 && t0 > 0 && t0 < *best_t) {
    *best_t = t0;
    *best_label = label;
  }
}

inline double RayCast(const SyntheticScene& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, std::uint32_t* label) {
  double best = std::numeric_limits<double>::infinity();
  *label = 0;
  if (d.z() < 0) {  // floor
    const double t = -o.z() / d.z();
    const Eigen::Vector3d p = o + t * d;
    if (std::abs(p.x()) < s.floor_half_m && std::abs(p.y()) < s.floor_half_m) {
      best = t;
      *label = kFloor;
    }
  }
  RayBox(s.box_a, o, d, kBoxA, &best, label);
  RayBox(s.box_b, o, d, kBoxB, &best, label);
  // Cylinder side (vertical axis) and top cap.
  const Eigen::Vector2d oc = o.head<2>() - s.cylinder_base.head<2>(), dd = d.head<2>();
  const double a = dd.squaredNorm(), b = 2 * oc.dot(dd), c = oc.squaredNorm() - s.cylinder_radius_m * s.cylinder_radius_m;
  const double disc = b * b - 4 * a * c;
  if (disc >= 0 && a > 0) {
    const double t = (-b - std::sqrt(disc)) / (2 * a);
    const double z = o.z() + t * d.z();
    if (t > 0 && t < best && z >= 0 && z <= s.cylinder_height_m) {
      best = t;
      *label = kCylinder;
    }
  }
  if (s.cone_radius_m > 0) {
    // Cone side: |p_xy - base_xy| = (height - p_z) tan(h) for 0 <= p_z <= height.
    const double k2 = std::pow(s.cone_radius_m / s.cone_height_m, 2);
    const Eigen::Vector2d q = o.head<2>() - s.cone_base.head<2>();
    const double w = s.cone_height_m - o.z();  // apex height above the ray's origin
    const double qa = dd.squaredNorm() - k2 * d.z() * d.z(), qb = 2 * q.dot(dd) + 2 * k2 * w * d.z(),
                 qc = q.squaredNorm() - k2 * w * w;
    const double qd = qb * qb - 4 * qa * qc;
    if (qd >= 0 && std::abs(qa) > 1e-12)
      for (const double t : {(-qb - std::sqrt(qd)) / (2 * qa), (-qb + std::sqrt(qd)) / (2 * qa)}) {
        const double z = o.z() + t * d.z();
        if (t > 0 && t < best && z >= 0 && z <= s.cone_height_m) {
          best = t;
          *label = kCone;
        }
      }
  }
  if (d.z() < 0) {
    const double t = (s.cylinder_height_m - o.z()) / d.z();
    const Eigen::Vector3d p = o + t * d;
    if (t > 0 && t < best && (p.head<2>() - s.cylinder_base.head<2>()).norm() <= s.cylinder_radius_m) {
      best = t;
      *label = kCylinder;
    }
  }
  return best;
}

// Organized world-frame cloud (width x height) seen from T_world_camera with a 525 px focal length
// (scaled with the width), depth noise sigma_m along the ray (seeded).
inline LabelledCloud::Ptr RenderScene(const SyntheticScene& s, const Eigen::Isometry3d& T_world_camera, int width,
                                      int height, double sigma_m, uint64_t seed) {
  LabelledCloud::Ptr cloud(new LabelledCloud);
  cloud->resize(static_cast<size_t>(width) * height);
  cloud->width = width;
  cloud->height = height;
  cloud->is_dense = false;
  const double f = 525.0 * width / 640.0, cx = (width - 1) / 2.0, cy = (height - 1) / 2.0;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma_m);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      auto& p = (*cloud)[v * width + u];
      const Eigen::Vector3d ray_cam((u - cx) / f, (v - cy) / f, 1.0);
      const Eigen::Vector3d d = (T_world_camera.linear() * ray_cam).normalized();
      std::uint32_t label = 0;
      const double t = RayCast(s, T_world_camera.translation(), d, &label);
      p.r = p.g = p.b = 128;
      p.a = 255;
      if (!std::isfinite(t)) {
        p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
        p.label = 0;
        continue;
      }
      const Eigen::Vector3d q = T_world_camera.translation() + (t + (sigma_m > 0 ? noise(rng) : 0.0)) * d;
      p.x = static_cast<float>(q.x());
      p.y = static_cast<float>(q.y());
      p.z = static_cast<float>(q.z());
      p.label = label;
      p.r = static_cast<std::uint8_t>(60 * label);
    }
  return cloud;
}

// The default scene seen from DefaultCamera at 320 x 240 with depth noise sigma_m (seeded),
// preprocessed with the defaults at its own resolution (subsample step 1): organized, with the
// gradient normals and the fine ones.
inline PreprocessedCloud PreprocessedTabletop(double sigma_m, uint64_t seed) {
  const auto cloud = RenderScene(SyntheticScene{}, DefaultCamera(), 320, 240, sigma_m, seed);
  PreprocessConfig config;
  config.subsample.step_px = 1;
  return Preprocess(*cloud, DefaultCamera(), {}, config);
}

}  // namespace primscene::perception::test
