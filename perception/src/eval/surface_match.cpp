#include "primscene/perception/eval/surface_match.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "primscene/perception/core/scatter.h"

namespace primscene::perception {

SurfaceMatchResult MatchSurfaces(const std::vector<uint32_t>& point_labels, const std::vector<int>& point_primitive,
                                 const std::vector<Primitive>& primitives,
                                 const std::map<uint32_t, SurfaceTruth>& truth, const SurfaceMatchConfig& config) {
  // Points per (surface, primitive).
  std::map<uint32_t, std::unordered_map<int, int>> counts;
  std::map<uint32_t, int> sizes;
  std::unordered_map<int, int> primitive_sizes;  // points per primitive, any label
  const size_t n = std::min(point_labels.size(), point_primitive.size());
  for (size_t i = 0; i < n; ++i) {
    if (point_primitive[i] >= 0) ++primitive_sizes[point_primitive[i]];
    const uint32_t label = point_labels[i];
    if (label == 0 || !truth.count(label)) continue;
    ++sizes[label];
    if (point_primitive[i] >= 0) ++counts[label][point_primitive[i]];
  }
  SurfaceMatchResult result;
  for (const auto& [label, size] : sizes) {
    if (size < config.min_points) continue;
    SurfaceMatch m;
    m.label = label;
    m.points = size;
    for (const auto& [j, c] : counts[label]) {
      if (c > m.best_count || (c == m.best_count && j < m.best_primitive)) {
        m.best_count = c;
        m.best_primitive = j;
      }
      m.iou = std::max(m.iou, static_cast<double>(c) / static_cast<double>(size + primitive_sizes[j] - c));
    }
    const SurfaceTruth& t = truth.at(label);
    // Whether primitive j is of the surface's type (`type`) with parameters close to its truth.
    auto judge = [&](int j, bool* type, bool* parameters) {
      *type = *parameters = false;
      if (j < 0 || j >= static_cast<int>(primitives.size())) return;
      const Primitive& p = primitives[static_cast<size_t>(j)];
      *type = p.type == t.type;
      if (*type) {
        switch (t.type) {
          case PrimitiveType::kPlane: {
            const double c = std::abs(p.PlaneNormal().normalized().dot(t.normal.normalized()));
            *parameters = std::acos(std::min(1.0, c)) <= config.max_normal_deg * M_PI / 180;
            break;
          }
          case PrimitiveType::kCylinder:
          case PrimitiveType::kSphere:
            *parameters = std::abs(p.Radius() - t.radius_m) <= config.max_radius_m;
            break;
          case PrimitiveType::kCone:
            *parameters = p.coefficients.size() == 7 &&
                          std::abs(p.coefficients(6) - t.half_angle_rad) <= config.max_half_angle_deg * M_PI / 180;
            break;
          default:
            break;
        }
      }
    };
    judge(m.best_primitive, &m.right_type, &m.parameters_ok);
    const bool held = m.best_count >= config.min_fraction * m.points;
    m.matched = held && m.right_type && m.parameters_ok;
    // Another primitive holding the share too (two at exactly half): the surface is matched when
    // one of them is the right primitive, the lowest index among them reported.
    if (held && !m.matched)
      for (const auto& [j, c] : counts[label]) {
        bool type = false, parameters = false;
        if (j == m.best_primitive || c < config.min_fraction * m.points) continue;
        judge(j, &type, &parameters);
        if (type && parameters && (!m.matched || j < m.best_primitive)) {
          m.matched = m.right_type = m.parameters_ok = true;
          m.best_primitive = j;
          m.best_count = c;
        }
      }
    ++result.judged;
    result.matched += m.matched ? 1 : 0;
    result.iou_sum += m.iou;
    result.surfaces.push_back(m);
  }
  return result;
}

namespace {

// Least-squares plane of points[i] for the i with keep[i] (all when keep is empty): centroid and
// the eigen decomposition of the covariance (WeightedScatter, 0/1 weights).
struct PlaneFit {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  // ascending
  int n = 0;
};
PlaneFit FitPlane(const std::vector<Eigen::Vector3d>& points, const std::vector<uint8_t>& keep) {
  PlaneFit f;
  auto weight = [&](size_t i) { return keep.empty() || keep[i] ? 1.0 : 0.0; };
  for (size_t i = 0; i < points.size(); ++i)
    if (weight(i) > 0) {
      f.centroid += points[i];
      ++f.n;
    }
  if (f.n < 3) return f;
  f.centroid /= f.n;
  const Eigen::Matrix3d cov =
      WeightedScatter(points.size(), f.centroid, [&](size_t i) { return points[i]; }, weight) / f.n;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  f.normal = eig.eigenvectors().col(0);
  f.eigenvalues = eig.eigenvalues().cwiseMax(0.0);
  return f;
}

// The plane m . x = 1 of the normal equations A m = b (inverse range or inverse depth over rays
// x), as (m / |m|, 1 / |m|); zeros when A is singular to double precision (rays in one plane:
// points in a line) or m is not finite. The rays of a patch seen from afar are nearly parallel,
// so A is ill-conditioned (1e4-1e6 for a few cm at 2 m), which double precision takes.
Eigen::Vector4d PlaneOfNormalEquations(const Eigen::Matrix3d& A, const Eigen::Vector3d& b) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  const Eigen::Vector3d ev = eig.eigenvalues();  // ascending
  if (!(ev(0) > 1e-14 * ev(2))) return Eigen::Vector4d::Zero();
  const Eigen::Vector3d m = eig.eigenvectors() * (eig.eigenvectors().transpose() * b).cwiseQuotient(ev);
  const double norm = m.norm();
  if (!(norm > 0) || !m.allFinite()) return Eigen::Vector4d::Zero();
  Eigen::Vector4d plane;
  plane.head<3>() = m / norm;
  plane(3) = 1 / norm;
  return plane;
}

}  // namespace

Eigen::Vector4d InverseRangePlane(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_centre) {
  // Normal equations of m . t_i = 1 / r_i over the unit rays t_i from the sensor.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  int used = 0;
  for (const auto& p : points) {
    const Eigen::Vector3d q = p - sensor_centre;
    const double r = q.norm();
    if (!(r > 0) || !std::isfinite(r)) continue;
    const Eigen::Vector3d t = q / r;
    A += t * t.transpose();
    b += t / r;
    ++used;
  }
  if (used < 3) return Eigen::Vector4d::Zero();
  Eigen::Vector4d plane = PlaneOfNormalEquations(A, b);  // n . (x - c) = 1 / |m|
  if (plane.head<3>().isZero()) return plane;
  plane(3) += plane.head<3>().dot(sensor_centre);
  return plane;
}

Eigen::Vector4d ShiftCorrectedPlane(const std::vector<ShiftedPixel>& pixels, const Intrinsics& K) {
  if (pixels.size() < 3 || !K.Valid()) return Eigen::Vector4d::Zero();
  // Second moments of x = K^-1 (u, v, 1) and first moments of x / z, less the shifts' share of the
  // second moments: x's error is (delta_u / fx, delta_v / fy, 0).
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double shift_variance = 0;
  for (const ShiftedPixel& p : pixels) {
    if (!(p.depth_m > 0) || !std::isfinite(p.depth_m) || !(p.shift_variance_px2 >= 0)) return Eigen::Vector4d::Zero();
    const Eigen::Vector3d x = K.Backproject(p.u_px, p.v_px, 1.0);
    A += x * x.transpose();
    b += x / p.depth_m;
    shift_variance += p.shift_variance_px2;
  }
  A(0, 0) -= shift_variance / (K.fx_px * K.fx_px);
  A(1, 1) -= shift_variance / (K.fy_px * K.fy_px);
  // The corrected moments must still be those of a plane's worth of pixels: their centred 2 x 2
  // part (the spread across the image) positive definite, and A itself well conditioned enough.
  const double n = static_cast<double>(pixels.size());
  const Eigen::Vector2d mean = A.block<2, 1>(0, 2) / n;
  const Eigen::Matrix2d spread = A.topLeftCorner<2, 2>() / n - mean * mean.transpose();
  if (!(spread.determinant() > 0) || !(spread.trace() > 0)) return Eigen::Vector4d::Zero();
  return PlaneOfNormalEquations(A, b);  // m . x = 1 for every point x of the plane: n . x = 1 / |m| > 0
}

std::map<uint32_t, VisibleShape> VisibleShapes(const std::vector<uint32_t>& point_labels, const LabelledCloud& cloud,
                                               double trim_sigmas, const Eigen::Vector3d* sensor_centre) {
  std::map<uint32_t, std::vector<Eigen::Vector3d>> points;
  const size_t n = std::min(point_labels.size(), cloud.size());
  for (size_t i = 0; i < n; ++i) {
    const auto& p = cloud[i];
    if (point_labels[i] == 0 || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    points[point_labels[i]].push_back(p.getVector3fMap().cast<double>());
  }
  std::map<uint32_t, VisibleShape> shapes;
  std::vector<double> dist;
  std::vector<uint8_t> keep;
  for (const auto& [label, pts] : points) {
    VisibleShape& shape = shapes[label];
    shape.points = static_cast<int>(pts.size());
    PlaneFit f = FitPlane(pts, {});
    if (f.n < 3) continue;
    shape.width_m = std::sqrt(12.0 * f.eigenvalues(1));
    shape.plane_normal = shape.trimmed_plane_normal = f.normal;
    if (sensor_centre) shape.range_plane_normal = InverseRangePlane(pts, *sensor_centre).head<3>();
    if (trim_sigmas <= 0) continue;
    // Trimmed refits: keep the points within trim_sigmas robust standard deviations (1.4826 x the
    // median absolute distance) of the current plane, refit, three times.
    for (int round = 0; round < 3; ++round) {
      dist.resize(pts.size());
      for (size_t i = 0; i < pts.size(); ++i) dist[i] = std::abs(f.normal.dot(pts[i] - f.centroid));
      const double limit = TrimLimit(trim_sigmas, dist);
      keep.assign(pts.size(), 0);
      for (size_t i = 0; i < pts.size(); ++i) keep[i] = dist[i] <= limit ? 1 : 0;
      const PlaneFit g = FitPlane(pts, keep);
      if (g.n < 3) break;
      f = g;
    }
    shape.trimmed_plane_normal = f.normal;
  }
  return shapes;
}

std::map<uint32_t, double> OwnRadii(const std::vector<uint32_t>& point_labels, const LabelledCloud& cloud,
                                    const std::map<uint32_t, SurfaceTruth>& truth, int min_points) {
  std::map<uint32_t, std::vector<Eigen::Vector3d>> points;
  const size_t n = std::min(point_labels.size(), cloud.size());
  for (size_t i = 0; i < n; ++i) {
    const auto& p = cloud[i];
    const auto t = truth.find(point_labels[i]);
    if (t == truth.end() || (t->second.type != PrimitiveType::kCylinder && t->second.type != PrimitiveType::kSphere))
      continue;
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    points[point_labels[i]].push_back(p.getVector3fMap().cast<double>());
  }
  std::map<uint32_t, double> radii;
  for (const auto& [label, pts] : points) {
    if (static_cast<int>(pts.size()) < std::max(3, min_points)) continue;
    const SurfaceTruth& t = truth.at(label);
    const bool cylinder = t.type == PrimitiveType::kCylinder;
    // Coordinates: a cylinder's points in the plane across its axis (2D, about the truth's axis
    // point), a sphere's about its true centre; unknowns x = (centre offset, radius).
    Eigen::Vector3d u = Eigen::Vector3d::UnitX(), v = Eigen::Vector3d::UnitY();
    if (cylinder) {
      const Eigen::Vector3d a = t.axis.normalized();
      u = a.unitOrthogonal();
      v = a.cross(u);
    }
    std::vector<Eigen::Vector3d> q;  // relative coordinates (z = 0 for a cylinder)
    q.reserve(pts.size());
    for (const auto& x : pts) {
      const Eigen::Vector3d d = x - t.center;
      q.emplace_back(cylinder ? Eigen::Vector3d(d.dot(u), d.dot(v), 0) : d);
    }
    Eigen::Vector4d x = Eigen::Vector4d::Zero();  // centre offset (x, y; and z for a sphere), radius x(3)
    x(3) = t.radius_m;
    for (int it = 0; it < 50; ++it) {
      Eigen::Matrix4d JtJ = Eigen::Matrix4d::Zero();
      Eigen::Vector4d Jtr = Eigen::Vector4d::Zero();
      for (const auto& qi : q) {
        const Eigen::Vector3d d = qi - x.head<3>();
        const double len = d.norm();
        if (!(len > 0)) continue;
        Eigen::Vector4d g;  // gradient of len - r (its third entry 0 for a cylinder: d.z() = 0)
        g << -d / len, -1;
        JtJ += g * g.transpose();
        Jtr += g * (len - x(3));
      }
      if (cylinder) JtJ(2, 2) = 1;  // the unused coordinate: no step
      const Eigen::Vector4d step = JtJ.ldlt().solve(-Jtr);
      if (!step.allFinite()) break;
      x += step;
      if (step.norm() < 1e-9) break;
    }
    if (std::isfinite(x(3)) && x(3) > 0) radii[label] = x(3);
  }
  return radii;
}

}  // namespace primscene::perception
