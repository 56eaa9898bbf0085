#include "primscene/perception/fit/extraction.h"

#include <pcl/common/point_tests.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "primscene/perception/core/select.h"
#include "primscene/perception/fit/contacts.h"
#include "primscene/perception/fusion/fusion.h"

namespace primscene::perception {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Each preprocessed point in one primitive's inliers. A part's normal-less border points
// (fit.ransac.border_px) are candidates of every part they touch, so two primitives' bands can
// both take one (a part's fit does not see what an earlier part's took). Such a point
// goes to the primitive whose model lies nearest to it (the later on a tie), its label
// `pre_primitive` with it; the others drop it from their inliers (their models stand). Then every
// primitive gets its box, centroids and RMS from its inliers (FinalizeGeometry; the fits left them
// to this pass). One left with none of its points is dropped, and the primitives are renumbered
// 0..n-1 in order. `held[k]`: primitive k's points as its fit returned them.
void KeepEachPointInOnePrimitive(const PreprocessedCloud& pre, const std::vector<std::vector<int>>& held,
                                 std::vector<Primitive>* primitives, std::vector<int>* pre_primitive) {
  const size_t n = primitives->size();
  std::vector<ModelDistance> distance;
  distance.reserve(n);
  for (const Primitive& p : *primitives) distance.emplace_back(p.type, p.coefficients);
  std::vector<int>& owner = *pre_primitive;  // made anew from the claims
  std::fill(owner.begin(), owner.end(), -1);
  for (size_t k = 0; k < n; ++k)
    for (int i : held[k]) {
      int& o = owner[static_cast<size_t>(i)];
      if (o >= 0) {  // claimed twice: the nearer model keeps it
        const Eigen::Vector3d x = (*pre.cloud)[static_cast<size_t>(i)].getVector3fMap().cast<double>();
        if (distance[k](x) > distance[static_cast<size_t>(o)](x)) continue;
      }
      o = static_cast<int>(k);
    }
  std::vector<int> new_id(n, -1);
  std::vector<Primitive> out;
  out.reserve(n);
  for (size_t k = 0; k < n; ++k) {
    const int id = static_cast<int>(k);
    const std::vector<int>& points = held[k];
    const auto own = std::count_if(points.begin(), points.end(), [&](int i) { return owner[static_cast<size_t>(i)] == id; });
    if (own == 0) continue;
    Primitive& p = (*primitives)[k];
    if (static_cast<size_t>(own) < points.size()) {
      p.inliers_world.resize(3, static_cast<Eigen::Index>(own));
      Eigen::Index j = 0;
      for (int i : points)
        if (owner[static_cast<size_t>(i)] == id) p.inliers_world.col(j++) = (*pre.cloud)[static_cast<size_t>(i)].getVector3fMap();
    }
    FinalizeGeometry(&p);
    new_id[k] = static_cast<int>(out.size());
    p.id = new_id[k];
    out.push_back(std::move(p));
  }
  if (out.size() < n)
    for (int& j : owner)
      if (j >= 0) j = new_id[static_cast<size_t>(j)];
  primitives->swap(out);
}

// fit.coplanar (see CoplanarConfig): merges groups of plane primitives, renumbers the primitives
// 0..n-1 in order and maps `pre_primitive` (per preprocessed point) to the new ids.
// With colour edges (organized clouds), two coplanar planes stay apart when they are separate parts
// of one plane: when they meet mostly along a colour edge (two drawer fronts with the gap between
// them), when the image line between their pixel centroids crosses a third plane on the same
// plane (the top and bottom drawer with the middle one between them), or (keep_apart_across_recess)
// when the stretch of that line between them crosses more recess than occluder (the two fridge
// doors, 2 cm apart, with the lower one's top face and the carcass between them). A wall seen on both sides of
// a cabinet (the line crosses the cabinet, in front of the wall) and fragments of one face (they
// meet without an edge, at kMinTouchingPairs pixel pairs or more) are still merged.
void MergeCoplanar(const CoplanarConfig& config, const PreprocessedCloud& pre, std::vector<Primitive>* primitives,
                   std::vector<int>* pre_primitive) {
  const size_t n = primitives->size();
  std::vector<int> parent(n);
  for (size_t i = 0; i < n; ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  const double min_cos = std::cos(config.max_angle_deg * M_PI / 180.0);
  const double max_sigma_angle = config.max_sigma_angle_deg * M_PI / 180.0;
  auto on_plane = [&](const Primitive& plane, const Primitive& other) {
    const Eigen::Vector3d nrm = plane.PlaneNormal().normalized();
    return std::abs(nrm.dot(other.visual_centroid) + plane.coefficients(3) / plane.PlaneNormal().norm()) <=
           config.max_offset_m;
  };
  auto coplanar = [&](const Primitive& a, const Primitive& b) {
    if (a.type != PrimitiveType::kPlane || b.type != PrimitiveType::kPlane) return false;
    const double c = std::abs(a.PlaneNormal().normalized().dot(b.PlaneNormal().normalized()));
    // Beyond the fixed angle, the fits' uncertainty may still admit the pair (fusion's rule).
    if (c < min_cos &&
        !WithinNormalUncertainty(a, b, std::acos(std::min(1.0, c)), config.angle_sigmas, max_sigma_angle))
      return false;
    return on_plane(a, b) && on_plane(b, a);
  };
  std::vector<std::pair<int, int>> pairs;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      if (coplanar((*primitives)[i], (*primitives)[j])) pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
  // The pixel tests, only when there is something to merge and the cloud has colour edges.
  const bool use_edges = !pairs.empty() && pre.organized && pre.cloud->height >= 2 &&
                         pre.colour_edge.size() == pre_primitive->size();
  PixelContacts contacts;
  std::vector<Eigen::Vector2d> pixel_mean(n, Eigen::Vector2d::Zero());  // (u, v) centroid of each one's points
  std::vector<int> pixel_count(n, 0);
  const int w = static_cast<int>(pre.cloud->width);
  if (use_edges) {
    contacts = CountContacts(w, static_cast<int>(pre.cloud->height), *pre_primitive, pre.colour_edge);
    // Summed run by run of one primitive along a row, in integers (exact, as the double sums of
    // integers were): adding each pixel to its primitive's sum in memory made every pixel wait on
    // the last one's store.
    std::vector<int64_t> sum_u(n, 0), sum_v(n, 0);
    const int h = static_cast<int>(pre.cloud->height);
    for (int v = 0; v < h; ++v) {
      const int* row = &(*pre_primitive)[static_cast<size_t>(v) * w];
      for (int u = 0; u < w;) {
        const int k = row[u], first = u;
        while (u < w && row[u] == k) ++u;
        if (k < 0) continue;
        const int64_t length = u - first;
        sum_u[static_cast<size_t>(k)] += length * (first + u - 1) / 2;  // first + ... + (u - 1)
        sum_v[static_cast<size_t>(k)] += length * v;
        pixel_count[static_cast<size_t>(k)] += static_cast<int>(length);
      }
    }
    for (size_t k = 0; k < n; ++k)
      if (pixel_count[k] > 0)
        pixel_mean[k] = Eigen::Vector2d(static_cast<double>(sum_u[k]), static_cast<double>(sum_v[k])) / pixel_count[k];
  }
  // What the image line between the two pixel centroids crosses outside the two planes: pixels of a
  // third plane coplanar with `a` (anywhere on the line), and, between the last pixel of `a` and
  // the first of `b` after it (the stretch that separates them, so a handle on a door does not
  // count), what lies there relative to `a`'s plane as seen from the sensor: `in_front`, points
  // nearer than the plane by more than max_offset_m (an occluder: a cabinet in front of a wall);
  // `behind`, points beyond it by more than that (a recess: the carcass seen through the gap
  // between two doors) or points of another, non-coplanar primitive within it on its far side (the
  // 4 cm top face of the lower fridge door seen through the gap below the upper one). Unassigned
  // points on the plane, invalid points, and another primitive's points within it on the sensor's
  // side (the foot of an object standing on a counter top: a kettle's base between two parts of
  // the top kept them apart as a recess) count as neither.
  struct Between {
    int coplanar = 0, behind = 0, in_front = 0;
  };
  const Eigen::Vector3d sensor = pre.T_world_sensor.translation();
  auto between = [&](int a, int b) {
    Between out;
    const Primitive& plane = (*primitives)[static_cast<size_t>(a)];
    const double scale = plane.PlaneNormal().norm();
    auto side = [&](const Eigen::Vector3d& x) { return (plane.PlaneNormal().dot(x) + plane.coefficients(3)) / scale; };
    const bool sensor_positive = side(sensor) > 0;
    const Eigen::Vector2d pa = pixel_mean[static_cast<size_t>(a)], pb = pixel_mean[static_cast<size_t>(b)];
    const int steps = static_cast<int>(std::ceil((pb - pa).cwiseAbs().maxCoeff()));
    std::vector<size_t> line;  // line[t - 1]: the pixel at step t
    int last_a = 0;
    for (int t = 1; t < steps; ++t) {
      const Eigen::Vector2d q = pa + (pb - pa) * (static_cast<double>(t) / steps);
      line.push_back(static_cast<size_t>(std::lround(q.y()) * w + std::lround(q.x())));
      const int k = (*pre_primitive)[line.back()];
      if (k == a) last_a = t;
      if (k >= 0 && k != a && k != b && coplanar(plane, (*primitives)[static_cast<size_t>(k)])) ++out.coplanar;
    }
    int first_b = last_a + 1;  // the first pixel of b after a's last
    while (first_b < steps && (*pre_primitive)[line[static_cast<size_t>(first_b - 1)]] != b) ++first_b;
    for (int t = last_a + 1; t < first_b; ++t) {
      const size_t idx = line[static_cast<size_t>(t - 1)];
      const int k = (*pre_primitive)[idx];
      const auto& x = (*pre.cloud)[idx];
      if (k == a || k == b || !pcl::isFinite(x)) continue;
      const double s = side(x.getVector3fMap().cast<double>()) * (sensor_positive ? 1 : -1);  // > 0: in front
      if (s > config.max_offset_m) ++out.in_front;
      else if (s < -config.max_offset_m || (k >= 0 && s < 0)) ++out.behind;
    }
    return out;
  };
  // A single stray pixel on that line does not separate them.
  constexpr int kMinPixelsBetween = 2;
  // Fewer contacts than this do not make two planes fragments of one face (2026-12-23: with 2 or 8,
  // the side of drawer_w3 in the regression views, results/reference/kitchen_regression.json,
  // fused into another plane, IoU 1.0 -> 0.47; from 16 on it stays apart; bench perception,
  // organized / lccp kitchen matched, 918 / 905 with 2, 917 / 903 with 16; the 58-view kitchen
  // run's OverlappingIndex 0.867 with 2, 0.868 with 16).
  constexpr int kMinTouchingPairs = 16;
  auto kept_apart = [&](int i, int j) {
    if (!use_edges) return false;
    const auto it = contacts.find(ContactKey(i, j));  // i < j
    if (it != contacts.end() && it->second.across > it->second.plain) return true;
    // Two that meet without an edge along kMinTouchingPairs pixel pairs or more are fragments of
    // one face, whatever the line between their centroids crosses: two pieces of a counter top's
    // 4 cm front, touching at 22 pairs, were kept apart as across a recess by 4 pixels of a third
    // piece on that line, a small plane tilted beyond the coplanar tolerance whose points lay 1-5
    // mm behind theirs.
    if (it != contacts.end() && it->second.plain >= kMinTouchingPairs) return false;
    if (pixel_count[static_cast<size_t>(i)] == 0 || pixel_count[static_cast<size_t>(j)] == 0) return false;
    const Between on_line = between(i, j);
    if (on_line.coplanar >= kMinPixelsBetween) return true;
    return config.keep_apart_across_recess && on_line.behind >= kMinPixelsBetween && on_line.behind > on_line.in_front;
  };
  std::vector<std::pair<int, int>> apart;
  for (const auto& [i, j] : pairs) {
    if (kept_apart(i, j)) {
      apart.emplace_back(i, j);
      continue;
    }
    const int a = find(i), b = find(j);
    parent[std::max(a, b)] = std::min(a, b);  // every group's root is its lowest id, whose data it keeps
  }
  std::vector<int> new_id(n, -1);
  std::vector<Primitive> out;
  for (size_t i = 0; i < n; ++i) {
    const int root = find(static_cast<int>(i));
    if (new_id[root] < 0) {
      new_id[root] = static_cast<int>(out.size());
      out.push_back(std::move((*primitives)[root]));  // a root is never read again below
      out.back().id = new_id[root];
    }
    new_id[i] = new_id[root];
    if (root == static_cast<int>(i)) continue;
    Primitive& into = out[new_id[root]];
    const Primitive& from = (*primitives)[i];
    Eigen::Matrix3Xf both(3, into.inliers_world.cols() + from.inliers_world.cols());
    both << into.inliers_world, from.inliers_world;
    into.inliers_world = std::move(both);
  }
  // Least-squares plane of each merged union (the fusion's refit: PCA, the root's side kept).
  std::vector<int> members(out.size(), 0);
  for (size_t i = 0; i < n; ++i) ++members[new_id[i]];
  for (size_t k = 0; k < out.size(); ++k)
    if (members[k] > 1) RefitModel(&out[k]);
  for (int& j : *pre_primitive)
    if (j >= 0) j = new_id[j];
  // The frame's evidence of different faces, between the merged primitives (ids ascending).
  for (const auto& [i, j] : apart) {
    const int a = new_id[static_cast<size_t>(i)], b = new_id[static_cast<size_t>(j)];
    if (a == b) continue;  // joined through others after all
    out[static_cast<size_t>(a)].kept_apart_from.push_back(b);
    out[static_cast<size_t>(b)].kept_apart_from.push_back(a);
  }
  for (auto& p : out) {
    std::sort(p.kept_apart_from.begin(), p.kept_apart_from.end());
    p.kept_apart_from.erase(std::unique(p.kept_apart_from.begin(), p.kept_apart_from.end()), p.kept_apart_from.end());
  }
  primitives->swap(out);
}

// The unit up vector of GravityPriorConfig::up (validated by the registry's choice).
Eigen::Vector3d UpAxis(const std::string& up) {
  const double sign = !up.empty() && up[0] == '-' ? -1.0 : 1.0;
  const char axis = up.empty() ? 'z' : up.back();
  return sign * Eigen::Vector3d(axis == 'x', axis == 'y', axis == 'z');
}

// A plane primitive turned to unit normal n through its inliers' mean (fit.shift_refit,
// fit.gravity_prior), and what depends on the model by FinalizeGeometry's own rules (the box is
// the inliers' own and stays): the patch centre and the rms distance.
void SetPlaneNormal(const Eigen::Vector3d& n, Primitive* p) {
  p->coefficients.head<3>() = n;
  p->coefficients[3] = -n.dot(p->visual_centroid);
  p->geometric_centroid = GeometricCentroid(p->type, p->coefficients, p->inliers_world);
  p->rms_error_m = RmsDistance(p->type, p->coefficients, p->inliers_world);
}

// fit.shift_refit on one frame (see shift_refit.h): the organized cloud's pixels in the sensor's
// optical frame, the plane primitives at full resolution (an input pixel holds its processed
// point's primitive), the refit, and each refitted plane put back through its inliers' mean.
int RefitForShifts(const ShiftRefitConfig& config, const LabelledCloud& cloud, const Eigen::Isometry3d& T_world_sensor,
                   const PreprocessedCloud& pre, const std::vector<int>& pre_primitive, std::vector<Primitive>* primitives) {
  if (!config.enabled || !cloud.isOrganized() || cloud.height < 2 || pre.from_input.size() != cloud.size()) return 0;
  const int W = static_cast<int>(cloud.width), H = static_cast<int>(cloud.height);
  const Eigen::Matrix3d Rt = T_world_sensor.rotation().transpose();
  const Eigen::Vector3d t = T_world_sensor.translation();
  ShiftRefitInput in;
  in.inverse_depth.assign(cloud.size(), std::numeric_limits<float>::quiet_NaN());
  in.owner.assign(cloud.size(), -1);
  // The camera's rays from the cloud's own points: x / z = (u - cx) / fx, y / z = (v - cy) / fy
  // hold exactly for a pinhole, whatever the depth noise; least squares over every point.
  double su = 0, sx = 0, suu = 0, sux = 0, sv = 0, sy = 0, svv = 0, svy = 0, count = 0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const size_t i = static_cast<size_t>(v) * W + u;
      const LabelledPoint& q = cloud[i];
      if (!pcl::isFinite(q)) continue;
      const Eigen::Vector3d c = Rt * (q.getVector3fMap().cast<double>() - t);
      if (!(c.z() > 0)) continue;
      in.inverse_depth[i] = static_cast<float>(1 / c.z());
      const double x = c.x() / c.z(), y = c.y() / c.z();
      su += u, sx += x, suu += double(u) * u, sux += u * x;
      sv += v, sy += y, svv += double(v) * v, svy += v * y;
      count += 1;
      const int j = pre.from_input[i];
      const int id = j >= 0 ? pre_primitive[static_cast<size_t>(j)] : -1;
      if (id >= 0 && (*primitives)[static_cast<size_t>(id)].type == PrimitiveType::kPlane) in.owner[i] = id;
    }
  const double du = count * suu - su * su, dv = count * svv - sv * sv;
  if (count < 3 || !(du > 0) || !(dv > 0)) return 0;
  const double au = (count * sux - su * sx) / du, av = (count * svy - sv * sy) / dv;
  if (!(au > 0) || !(av > 0)) return 0;
  in.K.fx_px = 1 / au;
  in.K.fy_px = 1 / av;
  in.K.cx_px = -((sx - au * su) / count) / au;
  in.K.cy_px = -((sy - av * sv) / count) / av;
  in.K.width_px = W;
  in.K.height_px = H;
  // m of each plane in the optical frame: n . x + d = 0 in the world, m . x_c = 1.
  in.planes.assign(primitives->size(), Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  for (size_t k = 0; k < primitives->size(); ++k) {
    const Primitive& p = (*primitives)[k];
    if (p.type != PrimitiveType::kPlane || p.coefficients.size() != 4) continue;
    const Eigen::Vector3d n = p.coefficients.head<3>();
    const double d_c = p.coefficients[3] + n.dot(t);
    if (std::abs(d_c) > 0) in.planes[k] = -(Rt * n) / d_c;
  }
  int refitted = 0;
  const std::vector<Eigen::Vector3d> planes = RefitPlanesForShifts(in, config, &refitted);
  for (size_t k = 0; k < primitives->size(); ++k) {
    if (planes[k] == in.planes[k] || !planes[k].allFinite()) continue;
    Primitive& p = (*primitives)[k];
    const Eigen::Vector3d before = p.coefficients.head<3>().normalized();
    Eigen::Vector3d n = (T_world_sensor.rotation() * planes[k]).normalized();
    if (n.dot(before) < 0) n = -n;
    SetPlaneNormal(n, &p);
  }
  return refitted;
}

// An angle reduced to [-pi/4, pi/4] (an odd multiple of pi/4 may land on either end): a
// horizontal direction's offset from the nearest of four directions at right angles.
double WrapQuarter(double a) {
  const double q = M_PI / 2;
  return a - q * std::round(a / q);
}

// fit.gravity_prior.manhattan: the frame's dominant horizontal direction, modulo 90 degrees, from
// the azimuths of its well-determined vertical planes (the anchors: normal sigma at most
// anchor_sigma), each weighted by its normal's information (1 / sigma^2). The mode: the anchor
// whose window (3 anchor sigmas either side) holds the most weight (the first of equals), then
// the weighted circular mean of that window's azimuths on the quarter circle (angles times
// four). Anchors further off are faces turned on purpose and do not pull it. NaN when no plane
// qualifies.
double DominantAzimuth(const std::vector<double>& azimuth, const std::vector<double>& sigma, double anchor_sigma) {
  const double window = 3 * anchor_sigma;
  std::vector<size_t> anchors;
  for (size_t i = 0; i < azimuth.size(); ++i)
    if (std::isfinite(azimuth[i]) && sigma[i] > 0 && sigma[i] <= anchor_sigma) anchors.push_back(i);
  if (anchors.empty()) return std::numeric_limits<double>::quiet_NaN();
  size_t best = anchors.front();
  double best_weight = -1;
  for (size_t i : anchors) {
    double weight = 0;
    for (size_t j : anchors)
      if (std::abs(WrapQuarter(azimuth[j] - azimuth[i])) <= window) weight += 1 / (sigma[j] * sigma[j]);
    if (weight > best_weight) best_weight = weight, best = i;
  }
  double c = 0, s = 0;
  for (size_t j : anchors) {
    const double d = WrapQuarter(azimuth[j] - azimuth[best]);
    if (std::abs(d) > window) continue;
    const double w = 1 / (sigma[j] * sigma[j]);
    c += w * std::cos(4 * d);
    s += w * std::sin(4 * d);
  }
  return azimuth[best] + std::atan2(s, c) / 4;
}

}  // namespace

int ApplyGravityPrior(const GravityPriorConfig& config, std::vector<Primitive>* primitives, int* to_manhattan) {
  if (to_manhattan) *to_manhattan = 0;
  if (!config.enabled) return 0;
  const Eigen::Vector3d up = UpAxis(config.up);
  const double max_angle = config.max_angle_deg * M_PI / 180.0;
  const double near_up = std::cos(max_angle), near_level = std::sin(max_angle);  // |cosine to up|
  // Per primitive: the aligned normal (NaN where the prior does not apply) and, for the
  // near-vertical planes, the azimuth of the levelled normal in the horizontal basis (e1, e2).
  const Eigen::Vector3d e1 = up.unitOrthogonal(), e2 = up.cross(e1);
  const size_t n_prims = primitives->size();
  std::vector<Eigen::Vector3d> target(n_prims, Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  std::vector<double> azimuth(n_prims, std::numeric_limits<double>::quiet_NaN()), sigma(n_prims, 0);
  for (size_t k = 0; k < n_prims; ++k) {
    const Primitive& p = (*primitives)[k];
    if (p.type != PrimitiveType::kPlane || p.coefficients.size() != 4 || p.inliers_world.cols() < 3) continue;
    const Eigen::Vector3d n = p.coefficients.head<3>().normalized();
    if (!n.allFinite()) continue;
    const double vertical = n.dot(up);  // the cosine to the up axis
    if (std::abs(vertical) >= near_up) {
      target[k] = vertical > 0 ? up : Eigen::Vector3d(-up);
    } else if (std::abs(vertical) <= near_level) {
      target[k] = (n - vertical * up).normalized();
      azimuth[k] = std::atan2(target[k].dot(e2), target[k].dot(e1));
    } else {
      continue;
    }
    sigma[k] = PlaneNormalSigma(p);
  }
  const double dominant = config.manhattan ? DominantAzimuth(azimuth, sigma, config.manhattan_anchor_sigma_deg * M_PI / 180.0)
                                           : std::numeric_limits<double>::quiet_NaN();
  int aligned = 0;
  for (size_t k = 0; k < n_prims; ++k) {
    if (!target[k].allFinite()) continue;
    Primitive& p = (*primitives)[k];
    const Eigen::Vector3d n = p.coefficients.head<3>().normalized();
    const auto within_gate = [&](const Eigen::Vector3d& to) {
      const double angle = std::acos(std::min(1.0, to.dot(n)));
      return config.sigmas == 0 || angle <= config.sigmas * sigma[k];
    };
    // A vertical plane takes the dominant direction's nearest quarter where it is within
    // max_angle of it and the gate allows; otherwise (or then not) it is only levelled.
    if (std::isfinite(azimuth[k]) && std::isfinite(dominant)) {
      const double offset = WrapQuarter(azimuth[k] - dominant);
      if (std::abs(offset) <= max_angle) {
        const double a = azimuth[k] - offset;
        const Eigen::Vector3d to = std::cos(a) * e1 + std::sin(a) * e2;
        if (within_gate(to)) {
          SetPlaneNormal(to, &p);
          ++aligned;
          if (to_manhattan) ++*to_manhattan;
          continue;
        }
      }
    }
    if (!within_gate(target[k])) continue;
    SetPlaneNormal(target[k], &p);
    ++aligned;
  }
  return aligned;
}

const char* ToString(ExtractionStatus s) {
  switch (s) {
    case ExtractionStatus::kOk: return "ok";
    case ExtractionStatus::kEmptyCloud: return "empty_cloud";
    case ExtractionStatus::kAllInvalid: return "all_invalid";
    case ExtractionStatus::kTooFewPoints: return "too_few_points";
    case ExtractionStatus::kSegmentationFailed: return "segmentation_failed";
    case ExtractionStatus::kNoPrimitives: return "no_primitives";
    case ExtractionStatus::kPreprocessFailed: return "preprocess_failed";
  }
  return "unknown";
}

ExtractionResult Extract(const LabelledCloud& cloud_world, const Eigen::Isometry3d& T_world_sensor,
                         const std::vector<ArmBox>& arm_boxes, const ExtractionConfig& config, double stamp_s,
                         const pcl::PointCloud<pcl::Normal>* input_normals) {
  ExtractionResult r;
  r.point_segment.assign(cloud_world.size(), -1);
  r.point_primitive.assign(cloud_world.size(), -1);
  if (cloud_world.empty()) {
    r.status = ExtractionStatus::kEmptyCloud;
    r.reason = "the input cloud has no points";
    return r;
  }
  if (std::none_of(cloud_world.begin(), cloud_world.end(), [](const LabelledPoint& p) { return pcl::isFinite(p); })) {
    r.status = ExtractionStatus::kAllInvalid;
    r.reason = "every input point is NaN or infinite";
    return r;
  }

  auto t0 = std::chrono::steady_clock::now();
  const PreprocessedCloud pre = Preprocess(cloud_world, T_world_sensor, arm_boxes, config.preprocess, input_normals);
  r.preprocess_ms = MsSince(t0);
  if (!pre.error.empty()) {
    r.status = ExtractionStatus::kPreprocessFailed;
    r.reason = pre.error;
    return r;
  }
  r.valid_points = static_cast<int>(pre.valid.size());
  r.removed_by_arm = pre.removed_by_arm;
  r.removed_by_crop = pre.removed_by_crop;
  const int min_points = std::max(3, config.fit.min_inliers);
  if (r.valid_points < min_points) {
    r.status = ExtractionStatus::kTooFewPoints;
    r.reason = std::to_string(r.valid_points) + " valid points after preprocessing (fit.ransac.min_inliers = " +
               std::to_string(config.fit.min_inliers) + ")";
    const auto& normals = config.preprocess.normals;
    if (normals.enabled && normals.method == "file" && !(input_normals && input_normals->size() == cloud_world.size()))
      r.reason += ": preprocess.normals.method is file but the input has no normals";
    return r;
  }

  t0 = std::chrono::steady_clock::now();
  Segmentation seg;
  const std::string& s = config.segmenter;
  if (s == "segment.organized") seg = SegmentOrganized(pre, config.organized);
  else if (s == "segment.lccp") seg = SegmentLccp(pre, config.lccp);
  else if (s == "segment.region_growing") seg = SegmentRegionGrowing(pre, config.region_growing);
  else if (s == "segment.euclidean") seg = SegmentEuclidean(pre, config.euclidean, config.seed);
  else if (s == "segment.supports") seg = SegmentSupports(pre, config.supports, config.seed);
  else if (s == "segment.labels") seg = SegmentLabels(pre, config.labels);
  else {
    seg.ok = false;
    seg.reason = "unknown segmenter '" + s + "'";
  }
  r.segment_ms = MsSince(t0);
  if (!seg.ok) {
    r.status = ExtractionStatus::kSegmentationFailed;
    r.reason = seg.reason;
    return r;
  }
  r.segment_count = static_cast<int>(seg.segments.size());

  t0 = std::chrono::steady_clock::now();
  std::vector<int> pre_segment(pre.cloud->size(), -1), pre_primitive(pre.cloud->size(), -1);
  {
    PrimitiveFitter fitter(pre, T_world_sensor.translation(), config.fit);
    std::vector<std::vector<int>> held;  // per primitive: its points in `pre`, as its fit returned them
    // A point keeps the segmenter's segment; a residual part only labels the points no segment had.
    auto fit_segment = [&](const Segment& segment, int k, bool curved, int min_inliers, double curved_border_ratio) {
      for (int i : segment.indices) pre_segment[i] = pre_segment[i] < 0 ? k : pre_segment[i];
      // Their boxes and centroids come once their inliers are final (KeepEachPointInOnePrimitive).
      for (auto& fr : fitter.Fit(segment, k, config.seed, curved, min_inliers, &r.fit_counts, curved_border_ratio,
                                 /*finalize=*/false)) {
        fr.primitive.id = static_cast<int>(r.primitives.size());
        fr.primitive.stamp_s = fr.primitive.first_seen_s = fr.primitive.last_seen_s = stamp_s;
        fr.primitive.observation_count = 1;
        for (int i : fr.indices) pre_primitive[i] = fr.primitive.id;
        held.push_back(std::move(fr.indices));
        r.primitives.push_back(std::move(fr.primitive));
      }
    };
    for (size_t k = 0; k < seg.segments.size(); ++k)
      fit_segment(seg.segments[k], static_cast<int>(k), true, config.fit.min_inliers, 0);
    if (config.residual.enabled) {
      // Which parts also get curved models (beyond fit.residual.curved_models): those more than
      // half of whose points count as curved. In the first round
      // (fit.residual.curved_from_curved_segments) a point counts when its segment was not a
      // segmenter's plane region (the fit tried curved models on it) or, when the segmenter marked
      // no plane region, when it had no segment; in later rounds (fit.residual.rounds) when the
      // part it was left by had curved models.
      const bool planes_marked = std::any_of(seg.segments.begin(), seg.segments.end(),
                                             [](const Segment& s) { return s.hint == PrimitiveType::kPlane; });
      const int segmenter_segments = r.segment_count;
      std::vector<uint8_t> part_was_curved;  // per point, from the second round on
      auto mostly_curved = [&](const std::vector<int>& part, int round) {
        size_t curved = 0;
        for (int i : part) {
          if (round > 0) {
            curved += part_was_curved[static_cast<size_t>(i)];
            continue;
          }
          const int k = pre_segment[static_cast<size_t>(i)];
          if (k < 0 || k >= segmenter_segments) curved += !planes_marked;
          else curved += seg.segments[static_cast<size_t>(k)].hint != PrimitiveType::kPlane;
        }
        return 2 * curved > part.size();
      };
      // fit.residual.rounds: the points a part that gave a primitive left are split and fitted again.
      const int* const primitive_of = pre_primitive.data();
      std::vector<int> rest = Selected(pre.valid, [primitive_of](int i) { return primitive_of[i] < 0; });
      for (int round = 0; round < config.residual.rounds && !rest.empty(); ++round) {
        const auto parts = ConnectedParts(pre, rest, config.residual.distance_threshold_m, config.residual.depth_dependent,
                                          config.residual.min_points, config.residual.min_distance_m);
        std::vector<int> left;  // the points that parts with a primitive left, for the next round
        for (const auto& part : parts) {
          Segment segment;
          segment.indices = part;
          const bool curved = config.residual.curved_models ||
                              ((round > 0 || config.residual.curved_from_curved_segments) && mostly_curved(part, round));
          const size_t before = r.primitives.size();
          fit_segment(segment, r.segment_count + r.residual_segments++, curved, config.residual.min_points,
                      config.residual.curved_border_ratio);
          if (r.primitives.size() == before || round + 1 == config.residual.rounds) continue;
          if (part_was_curved.empty()) part_was_curved.assign(pre_primitive.size(), 0);
          for (int i : part)
            if (pre_primitive[static_cast<size_t>(i)] < 0) {
              left.push_back(i);
              part_was_curved[static_cast<size_t>(i)] = curved;
            }
        }
        std::sort(left.begin(), left.end());
        rest = std::move(left);
      }
      r.segment_count += r.residual_segments;
    }
    KeepEachPointInOnePrimitive(pre, held, &r.primitives, &pre_primitive);
    if (config.coplanar.enabled) MergeCoplanar(config.coplanar, pre, &r.primitives, &pre_primitive);
    r.shift_refitted = RefitForShifts(config.shift_refit, cloud_world, T_world_sensor, pre, pre_primitive, &r.primitives);
    r.gravity_aligned = ApplyGravityPrior(config.gravity_prior, &r.primitives, &r.manhattan_aligned);
  }
  {
    // Through plain pointers, which the stores would otherwise make the loop reload; an input
    // point without a processed point (-1) reads entry 0 and writes -1.
    const int* const from = pre.from_input.data();
    const int* const segment_of = pre_segment.data();  // not empty: valid_points >= min_points
    const int* const primitive_of = pre_primitive.data();
    int* const point_segment = r.point_segment.data();
    int* const point_primitive = r.point_primitive.data();
    for (size_t i = 0; i < pre.from_input.size(); ++i) {
      const int j = from[i];
      const size_t k = j < 0 ? 0 : static_cast<size_t>(j);
      const int s = segment_of[k], p = primitive_of[k];
      point_segment[i] = j < 0 ? -1 : s;
      point_primitive[i] = j < 0 ? -1 : p;
    }
  }
  r.fit_ms = MsSince(t0);
  if (r.primitives.empty()) {
    r.status = ExtractionStatus::kNoPrimitives;
    r.reason = std::to_string(r.segment_count) + " segments, none gave an acceptable primitive";
  }
  return r;
}

}  // namespace primscene::perception
