#include "primscene/perception/fusion/fusion.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <tuple>

#include "primscene/perception/core/cell_key.h"
#include "primscene/perception/core/key_index.h"
#include "primscene/perception/core/config.h"
#include "primscene/perception/eval/point_grid.h"

namespace primscene::perception {
namespace {

double Clamp1(double x) { return std::max(-1.0, std::min(1.0, x)); }

double AngleUnsigned(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double na = a.norm(), nb = b.norm();
  if (na < 1e-12 || nb < 1e-12) return M_PI;
  return std::acos(std::abs(Clamp1(a.dot(b) / (na * nb))));
}

double DistanceToLine(const Eigen::Vector3d& p, const Eigen::Vector3d& o, const Eigen::Vector3d& a) {
  const Eigen::Vector3d v = p - o;
  return (v - v.dot(a) * a).norm();
}

void OrthoBasis(const Eigen::Vector3d& a, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  const Eigen::Vector3d t = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  *u = a.cross(t).normalized();
  *v = a.cross(*u);
}

// Kasa algebraic circle/sphere fit then Gauss-Newton on |q - c| - r. D = 2 or 3.
template <int D>
bool FitRound(const std::vector<Eigen::Matrix<double, D, 1>>& q, Eigen::Matrix<double, D, 1>* c, double* r) {
  using Vec = Eigen::Matrix<double, D, 1>;
  const int n = static_cast<int>(q.size());
  if (n < D + 1) return false;
  Vec mean = Vec::Zero();
  for (const auto& p : q) mean += p;
  mean /= n;
  Eigen::MatrixXd A(n, D + 1);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const Vec p = q[i] - mean;  // centred for conditioning
    A.row(i).head<D>() = 2.0 * p.transpose();
    A(i, D) = 1.0;
    b[i] = p.squaredNorm();
  }
  const Eigen::VectorXd x = A.colPivHouseholderQr().solve(b);
  Vec cc = x.template head<D>();
  const double rr = x[D] + cc.squaredNorm();
  if (!(rr > 0) || !x.allFinite()) return false;
  double rad = std::sqrt(rr);
  for (int it = 0; it < 3; ++it) {
    Eigen::MatrixXd J(n, D + 1);
    Eigen::VectorXd f(n);
    for (int i = 0; i < n; ++i) {
      const Vec d = (q[i] - mean) - cc;
      const double len = std::max(d.norm(), 1e-12);
      f[i] = len - rad;
      J.row(i).head<D>() = -(d / len).transpose();
      J(i, D) = -1.0;
    }
    const Eigen::VectorXd step = (J.transpose() * J).ldlt().solve(-J.transpose() * f);
    if (!step.allFinite()) break;
    cc += step.template head<D>();
    rad += step[D];
  }
  if (!(rad > 0) || !cc.allFinite()) return false;
  *c = cc + mean;
  *r = rad;
  return true;
}

bool RefitCoefficients(const Primitive& p, Eigen::VectorXd* out) {
  const Eigen::Index n = p.inliers_world.cols();
  const Eigen::Matrix3Xd pts = p.inliers_world.cast<double>();
  Eigen::VectorXd k = p.coefficients;
  switch (p.type) {
    case PrimitiveType::kPlane: {
      if (n < 3) return false;
      const Eigen::Vector3d mean = pts.rowwise().mean();
      const Eigen::Matrix3Xd c = pts.colwise() - mean;
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c * c.transpose());
      if (eig.info() != Eigen::Success) return false;
      Eigen::Vector3d nrm = eig.eigenvectors().col(0).normalized();
      if (nrm.dot(p.coefficients.head<3>()) < 0) nrm = -nrm;
      k.head<3>() = nrm;
      k[3] = -nrm.dot(mean);
      break;
    }
    case PrimitiveType::kSphere: {
      std::vector<Eigen::Vector3d> q(n);
      for (Eigen::Index i = 0; i < n; ++i) q[i] = pts.col(i);
      Eigen::Vector3d c;
      double r;
      if (!FitRound<3>(q, &c, &r)) return false;
      k.head<3>() = c;
      k[3] = r;
      break;
    }
    case PrimitiveType::kCylinder: {
      const Eigen::Vector3d o = p.coefficients.head<3>(), a = p.coefficients.segment<3>(3).normalized();
      Eigen::Vector3d u, v;
      OrthoBasis(a, &u, &v);
      std::vector<Eigen::Vector2d> q(n);
      for (Eigen::Index i = 0; i < n; ++i) q[i] = {u.dot(pts.col(i) - o), v.dot(pts.col(i) - o)};
      Eigen::Vector2d c;
      double r;
      if (!FitRound<2>(q, &c, &r)) return false;
      Eigen::Vector3d axis_point = o + c.x() * u + c.y() * v;
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (Eigen::Index i = 0; i < n; ++i) {
        const double t = (pts.col(i) - axis_point).dot(a);
        lo = std::min(lo, t);
        hi = std::max(hi, t);
      }
      axis_point += 0.5 * (lo + hi) * a;
      k.head<3>() = axis_point;
      k.segment<3>(3) = a;
      k[6] = r;
      break;
    }
    case PrimitiveType::kCone: {
      const Eigen::Vector3d apex = p.coefficients.head<3>(), d = p.coefficients.segment<3>(3).normalized();
      double sum = 0;
      int m = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        const Eigen::Vector3d w = pts.col(i) - apex;
        const double t = w.dot(d);
        if (t <= 0) continue;
        sum += std::atan2((w - t * d).norm(), t);
        ++m;
      }
      if (m < 1) return false;
      k[6] = sum / m;
      break;
    }
    default: return false;
  }
  if (!k.allFinite()) return false;
  *out = k;
  return true;
}

Eigen::Matrix3Xf HCat(const Eigen::Matrix3Xf& a, const Eigen::Matrix3Xf& b) {
  Eigen::Matrix3Xf out(3, a.cols() + b.cols());
  out << a, b;
  return out;
}

void Absorb(Primitive* into, const Primitive& other) {
  into->first_seen_s = std::min(into->first_seen_s, other.first_seen_s);
  into->last_seen_s = std::max(into->last_seen_s, other.last_seen_s);
  into->stamp_s = std::max(into->stamp_s, other.stamp_s);
  into->observation_count += other.observation_count;
}

}  // namespace

void Read(ConfigReader& r, FusionConfig* c) {
  r.Read("lambda_o", &c->lambda_o, 0.0, 1.0);
  r.Read("lambda_p", &c->lambda_p, 0.0, 1.0);
  r.Read("eps_m", &c->eps_m, 0.0);
  r.Read("contained_ratio", &c->contained_ratio, 0.0, 1.0);
  r.Read("merge_covering", &c->merge_covering);
  r.Read("merge_min_coverage", &c->merge_min_coverage, 0.0, 1.0);
  r.Read("merge_voxel_m", &c->merge_voxel_m, 0.0);
  r.Read("stored_voxel_m", &c->stored_voxel_m, 0.0, 1.0);
  r.Read("consolidate", &c->consolidate);
  r.Read("consolidate_radius_m", &c->consolidate_radius_m, 0.0);
  r.Read("consolidate_min_overlap", &c->consolidate_min_overlap, 0.0, 1.0);
  r.Read("within_frame", &c->within_frame);
  r.Read("respect_frame_splits", &c->respect_frame_splits);
  r.Read("grid_cell_m", &c->grid_cell_m, 0.0);
  ConfigReader t = r.Child("tolerances");
  ModelTolerances& m = c->tolerances;
  t.Read("plane_angle_rad", &m.plane_angle_rad, 0.0, M_PI / 2);
  t.Read("plane_offset_m", &m.plane_offset_m, 0.0);
  t.Read("plane_angle_sigmas", &m.plane_angle_sigmas, 0.0);
  t.Read("plane_angle_max_rad", &m.plane_angle_max_rad, 0.0, M_PI / 2);
  t.Read("plane_offset_sigmas", &m.plane_offset_sigmas, 0.0);
  t.Read("axis_angle_rad", &m.axis_angle_rad, 0.0, M_PI / 2);
  t.Read("axis_distance_m", &m.axis_distance_m, 0.0);
  t.Read("radius_m", &m.radius_m, 0.0);
  t.Read("sphere_centre_m", &m.sphere_centre_m, 0.0);
  t.Read("cone_half_angle_rad", &m.cone_half_angle_rad, 0.0, M_PI / 2);
  t.Read("cone_apex_m", &m.cone_apex_m, 0.0);
  for (const std::string& e : Validate(*c)) throw ConfigError(e + " (" + r.Origin() + ")");
}

std::vector<std::string> Validate(const FusionConfig& c) {
  std::vector<std::string> e;
  if (!(c.lambda_o > 0 && c.lambda_o <= 1)) e.push_back("fusion.lambda_o must be in (0, 1]");
  if (!(c.lambda_p >= 0 && c.lambda_p < c.lambda_o)) e.push_back("fusion.lambda_p must be in [0, lambda_o)");
  if (!(c.eps_m >= 0)) e.push_back("fusion.eps_m must be >= 0");
  if (!(c.contained_ratio > 0 && c.contained_ratio <= 1)) e.push_back("fusion.contained_ratio must be in (0, 1]");
  if (!(c.merge_min_coverage >= c.lambda_p && c.merge_min_coverage < 1))
    e.push_back("fusion.merge_min_coverage must be in [lambda_p, 1)");
  if (!(c.merge_voxel_m > 0)) e.push_back("fusion.merge_voxel_m must be > 0");
  if (!(c.grid_cell_m > 0)) e.push_back("fusion.grid_cell_m must be > 0");
  if (!(c.consolidate_radius_m > 0)) e.push_back("fusion.consolidate_radius_m must be > 0");
  if (!(c.consolidate_min_overlap >= 0 && c.consolidate_min_overlap < 1))
    e.push_back("fusion.consolidate_min_overlap must be in [0, 1)");
  const ModelTolerances& t = c.tolerances;
  for (auto [name, v, hi] : {std::tuple<const char*, double, double>{"plane_angle_rad", t.plane_angle_rad, M_PI / 2},
                             {"plane_offset_m", t.plane_offset_m, INFINITY},
                             {"plane_angle_sigmas", t.plane_angle_sigmas, INFINITY},
                             {"plane_angle_max_rad", t.plane_angle_max_rad, M_PI / 2},
                             {"plane_offset_sigmas", t.plane_offset_sigmas, INFINITY},
                             {"axis_angle_rad", t.axis_angle_rad, M_PI / 2},
                             {"axis_distance_m", t.axis_distance_m, INFINITY},
                             {"radius_m", t.radius_m, INFINITY},
                             {"sphere_centre_m", t.sphere_centre_m, INFINITY},
                             {"cone_half_angle_rad", t.cone_half_angle_rad, M_PI / 2},
                             {"cone_apex_m", t.cone_apex_m, INFINITY}})
    if (!(v >= 0 && v <= hi)) e.push_back(std::string("fusion.tolerances.") + name + " out of range");
  return e;
}

double InlierRatio(const Primitive& a, const Primitive& b, double eps_m) {
  const Eigen::Index n = a.inliers_world.cols();
  if (n == 0) return 0;
  const Eigen::Matrix3d Rt = b.obb.rotation.transpose();
  const Eigen::Vector3d lim = b.obb.half_extents_m.array() + eps_m;
  Eigen::Index inside = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d l = Rt * (a.inliers_world.col(i).cast<double>() - b.obb.centre);
    inside += (l.cwiseAbs().array() <= lim.array()).all() ? 1 : 0;
  }
  return static_cast<double>(inside) / static_cast<double>(n);
}

double SurfaceOverlap(const Primitive& a, const Primitive& b, double radius_m) {
  const Eigen::Index n = a.inliers_world.cols();
  if (n == 0 || b.inliers_world.cols() == 0) return 0;
  const PointGrid grid(b.inliers_world, std::max(radius_m, 1e-3));
  Eigen::Index near = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    if (a.inliers_world.col(i).allFinite() && grid.AnyWithin(a.inliers_world.col(i).cast<double>(), radius_m)) ++near;
  return static_cast<double>(near) / static_cast<double>(n);
}

double PlaneNormalSigma(const Primitive& p) {
  const Eigen::Index n = p.inliers_world.cols();
  const Eigen::Vector3d& v = p.obb.variance_m2;
  if (p.type != PrimitiveType::kPlane || n < 3 || !(v[1] > 0)) return 0;
  // First-order spread of a sample covariance's eigenvector: the variance of its tilt towards the
  // next eigenvector is s0 s1 / (N (s1 - s0)^2).
  const double gap = v[1] - v[2];
  if (!(gap > 0)) return std::numeric_limits<double>::infinity();
  return std::sqrt(v[2] * v[1] / static_cast<double>(n)) / gap;
}

bool WithinNormalUncertainty(const Primitive& a, const Primitive& b, double angle_rad, double sigmas, double max_rad) {
  if (!(sigmas > 0) || angle_rad > max_rad) return false;  // the cap first: no sigmas needed then
  return angle_rad <= sigmas * std::hypot(PlaneNormalSigma(a), PlaneNormalSigma(b));
}

bool CompareModelParameters(const Primitive& a, const Primitive& b, const ModelTolerances& t) {
  if (a.type != b.type) return false;
  const int nc = CoefficientCount(a.type);
  if (nc == 0 || a.coefficients.size() != nc || b.coefficients.size() != nc) return false;
  const Eigen::VectorXd &ka = a.coefficients, &kb = b.coefficients;
  switch (a.type) {
    case PrimitiveType::kPlane: {
      // Beyond the fixed angle, the normals' uncertainty may still admit the pair (taken only then:
      // most pairs that reach this test pass the fixed angle).
      const double angle = AngleUnsigned(ka.head<3>(), kb.head<3>());
      if (angle > t.plane_angle_rad && !WithinNormalUncertainty(a, b, angle, t.plane_angle_sigmas, t.plane_angle_max_rad))
        return false;
      const double da = std::abs(kb.head<3>().dot(a.visual_centroid) + kb[3]);  // a's centroid to b's plane
      const double db = std::abs(ka.head<3>().dot(b.visual_centroid) + ka[3]);
      if (!(t.plane_offset_sigmas > 0)) return std::max(da, db) <= t.plane_offset_m;
      // Each plane, evaluated at the other's centroid, errs by its tilt times their distance.
      const double reach = t.plane_offset_sigmas * (a.visual_centroid - b.visual_centroid).norm();
      auto tilt = [&](const Primitive& p) { return std::min(PlaneNormalSigma(p), t.plane_angle_max_rad); };
      const double widen = t.plane_offset_m + reach * std::min(tilt(a), tilt(b));
      return std::max(da, db) <= widen;
    }
    case PrimitiveType::kCylinder: {
      const Eigen::Vector3d aa = ka.segment<3>(3).normalized(), ab = kb.segment<3>(3).normalized();
      if (AngleUnsigned(aa, ab) > t.axis_angle_rad) return false;
      if (std::abs(ka[6] - kb[6]) > t.radius_m) return false;
      const double d = std::max(DistanceToLine(ka.head<3>(), kb.head<3>(), ab), DistanceToLine(kb.head<3>(), ka.head<3>(), aa));
      return d <= t.axis_distance_m;
    }
    case PrimitiveType::kSphere:
      return (ka.head<3>() - kb.head<3>()).norm() <= t.sphere_centre_m && std::abs(ka[3] - kb[3]) <= t.radius_m;
    case PrimitiveType::kCone: {
      const Eigen::Vector3d aa = ka.segment<3>(3).normalized(), ab = kb.segment<3>(3).normalized();
      if (std::acos(Clamp1(aa.dot(ab))) > t.axis_angle_rad) return false;  // signed: apex -> opening
      if (std::abs(ka[6] - kb[6]) > t.cone_half_angle_rad) return false;
      return (ka.head<3>() - kb.head<3>()).norm() <= t.cone_apex_m;
    }
    default: return false;
  }
}

bool RefitModel(Primitive* p) {
  Eigen::VectorXd k;
  bool changed = false;
  if (RefitCoefficients(*p, &k) && RmsDistance(p->type, k, p->inliers_world) <= RmsDistance(p->type, p->coefficients, p->inliers_world)) {
    changed = !(k.array() == p->coefficients.array()).all();
    p->coefficients = k;
  }
  FinalizeGeometry(p);
  return changed;
}

Eigen::Matrix3Xf VoxelDownsample(const Eigen::Matrix3Xf& pts, double voxel_m) {
  // One accumulator per occupied voxel (KeyIndex on packed voxel keys, cell_key.h), points added
  // in index order; then only the voxels are sorted by key, which orders them as (x, y, z)
  // lexicographically: tens of points share a voxel, so this sorts far fewer items than the points.
  struct Voxel {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
  };
  std::vector<Voxel> voxels;
  KeyIndex index;
  uint64_t last_key = 0;
  Voxel* last = nullptr;  // the previous point's voxel: neighbouring inliers mostly share one
  for (Eigen::Index i = 0; i < pts.cols(); ++i) {
    if (!pts.col(i).allFinite()) continue;
    auto cell = [&](int a) { return static_cast<int64_t>(std::floor(pts(a, i) / voxel_m)); };
    const uint64_t key = PackCellKey(cell(0), cell(1), cell(2));
    if (!last || key != last_key) {
      bool inserted = false;
      const uint32_t v = index.FindOrInsert(key, &inserted);
      if (inserted) voxels.emplace_back();
      last = &voxels[v];
      last_key = key;
    }
    last->sum += pts.col(i).cast<double>();
    ++last->count;
  }
  std::vector<uint32_t> order(voxels.size());
  for (size_t v = 0; v < order.size(); ++v) order[v] = static_cast<uint32_t>(v);
  const auto& keys = index.keys();
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return keys[a] < keys[b]; });
  Eigen::Matrix3Xf m(3, static_cast<Eigen::Index>(voxels.size()));
  for (size_t k = 0; k < order.size(); ++k) {
    const Voxel& v = voxels[order[k]];
    m.col(static_cast<Eigen::Index>(k)) = (v.sum / static_cast<double>(v.count)).cast<float>();
  }
  return m;
}

void MergeInto(Primitive* into, const Primitive& other, double voxel_m) {
  const Eigen::Vector3d old_axis = into->Axis();
  if (other.inliers_world.cols() > into->inliers_world.cols()) into->coefficients = other.coefficients;
  // Keep the stored primitive's normal / axis orientation (cones have a meaningful sign anyway).
  if ((into->type == PrimitiveType::kPlane || into->type == PrimitiveType::kCylinder) && into->Axis().dot(old_axis) < 0) {
    if (into->type == PrimitiveType::kPlane) into->coefficients = -into->coefficients;
    else into->coefficients.segment<3>(3) = -into->coefficients.segment<3>(3);
  }
  into->inliers_world = VoxelDownsample(HCat(into->inliers_world, other.inliers_world), voxel_m);
  RefitModel(into);
  Absorb(into, other);
}

const char* ToString(FusionCase c) {
  switch (c) {
    case FusionCase::kContained: return "contained";
    case FusionCase::kNewCovered: return "new_covered";
    case FusionCase::kOldCovered: return "old_covered";
    case FusionCase::kMerged: return "merged";
    case FusionCase::kConsolidated: return "consolidated";
    case FusionCase::kFrameSplit: return "frame_split";
    default: return "kept_both";
  }
}

namespace {
// The consolidate extension (fusion.h): the primitives of this batch that grew by a merge or were
// added meet the stored primitives near them; same-model pairs that share surface are merged into
// the older one, until nothing merges. Updates the batch's bookkeeping: `holder` (where each new
// primitive lives), the added / modified / merged ids, the events, removed ids and stats.
void Consolidate(PrimitiveMemory* memory, const FusionConfig& config, const std::vector<char>& alive,
                 std::vector<int>* holder, std::set<int>* added, std::set<int>* modified, std::set<int>* merged,
                 FusionResult* res) {
  const double eps = config.eps_m;
  // Seeds: the stored primitives that grew by a merge and the ones just added; each meets the
  // stored primitives near it. Ascending ids, so the order (and the result) is deterministic.
  std::set<int> seeds = *added;
  std::map<int, int> started_by;  // seed id -> the new primitive that made it one
  for (const FusionEvent& ev : res->events)
    if (ev.action == FusionCase::kMerged && memory->Find(ev.memory_id)) {
      seeds.insert(ev.memory_id);
      started_by.emplace(ev.memory_id, ev.new_index);
    }
  for (int k = 0; k < static_cast<int>(alive.size()); ++k)
    if (alive[k]) started_by.emplace((*holder)[k], k);
  std::map<int, int> absorbed_into;  // removed stored id -> the stored id it was merged into
  while (!seeds.empty()) {
    const int a = *seeds.begin();
    seeds.erase(seeds.begin());
    const Primitive* pa = memory->Find(a);
    if (!pa) continue;
    // Every stored box that Obb::Intersects can accept: that test grows both boxes by eps along
    // their own axes, a's here, and b's growth widens its bounds by at most sqrt(3) eps per axis.
    Obb grown = pa->obb;
    grown.half_extents_m.array() += eps;
    Eigen::AlignedBox3d box = PrimitiveMemory::Bounds(grown);
    box.min().array() -= std::sqrt(3.0) * eps;
    box.max().array() += std::sqrt(3.0) * eps;
    for (int b : memory->Near(box)) {
      if (b == a) continue;
      const Primitive* pb = memory->Find(b);
      if (!pa->obb.Intersects(pb->obb, eps) || !CompareModelParameters(*pa, *pb, config.tolerances)) continue;
      const int keep = std::min(a, b), drop = std::max(a, b);
      const Primitive& pk = *memory->Find(keep);
      const Primitive& pd = *memory->Find(drop);
      FusionEvent ev;
      ev.action = FusionCase::kConsolidated;
      ev.memory_id = keep;
      ev.absorbed_id = drop;
      ev.new_index = started_by.count(a) ? started_by[a] : -1;
      ev.r_new = SurfaceOverlap(pd, pk, config.consolidate_radius_m);
      ev.r_old = SurfaceOverlap(pk, pd, config.consolidate_radius_m);
      if (std::max(ev.r_new, ev.r_old) <= config.consolidate_min_overlap) continue;
      Primitive joined = pk;
      MergeInto(&joined, pd, config.merge_voxel_m);
      memory->Update(keep, std::move(joined));
      memory->Remove(drop);
      res->events.push_back(ev);
      absorbed_into[drop] = keep;
      started_by.emplace(keep, ev.new_index);
      ++res->stats.consolidated;
      if (added->erase(drop) == 0) res->removed_ids.push_back(drop);  // new this frame: never there
      modified->erase(drop);
      merged->erase(drop);
      if (!added->count(keep)) {
        modified->insert(keep);
        merged->insert(keep);
      }
      seeds.erase(drop);
      seeds.insert(keep);  // it grew: test it again
      break;               // a changed (or is gone): query again
    }
  }
  for (int& h : *holder)
    for (int guard = 0; guard <= static_cast<int>(absorbed_into.size()) && absorbed_into.count(h); ++guard)
      h = absorbed_into[h];
}

// The frame's own split of a surface: for each new primitive, the other primitives of its frame
// that fit.coplanar kept apart from it (Primitive::kept_apart_from: a colour edge, a third plane or
// a recess between them in the image) and that lie beside it: same model, eps-boxes touching,
// neither mostly in the other's box (two drawer fronts with their gap between them; not a fragment
// of a front cut off around its handle).
using Siblings = std::vector<std::vector<const Primitive*>>;

Siblings FindSiblings(const std::vector<Primitive>& frame, const FusionConfig& config) {
  Siblings out(frame.size());
  if (!config.respect_frame_splits) return out;
  for (size_t i = 0; i < frame.size(); ++i)
    for (size_t j = 0; j < frame.size(); ++j)
      if (i != j &&
          std::binary_search(frame[i].kept_apart_from.begin(), frame[i].kept_apart_from.end(), frame[j].id) &&
          frame[i].obb.Intersects(frame[j].obb, config.eps_m) &&
          CompareModelParameters(frame[i], frame[j], config.tolerances) &&
          InlierRatio(frame[j], frame[i], config.eps_m) <= config.lambda_o &&
          InlierRatio(frame[i], frame[j], config.eps_m) <= config.lambda_o)
        out[i].push_back(&frame[j]);
  return out;
}

// True when a stored primitive spans what this frame split: a sibling of the new one lies in it
// as well, so absorbing the new one into it would undo the frame's finer segmentation.
bool SpansFrameSplit(const Primitive& stored, const std::vector<const Primitive*>& siblings,
                     const FusionConfig& config) {
  for (const Primitive* q : siblings)
    if (InlierRatio(*q, stored, config.eps_m) > config.lambda_o) return true;
  return false;
}

// Which of Algorithm 1's cases applies to a pair with these inlier ratios (kKeptBoth: none).
FusionCase Decide(double r_new, double r_old, const FusionConfig& c) {
  if (r_new >= c.contained_ratio) return FusionCase::kContained;                            // line 9
  if (r_new > c.lambda_o && r_old < c.lambda_p) return FusionCase::kNewCovered;             // line 11
  if (r_old > c.lambda_o && r_new < c.lambda_p) return FusionCase::kOldCovered;             // line 13
  if (c.merge_covering && std::max(r_new, r_old) > c.merge_min_coverage) return FusionCase::kMerged;
  return FusionCase::kKeptBoth;
}

// Algorithm 1 for one batch of new primitives (inliers already thinned, see Fuse; taken by value:
// phi may inherit history, line 13) against the memory; siblings[k]: FindSiblings for new
// primitive k (empty lists: no frame context).
FusionResult FuseBatch(PrimitiveMemory* memory, std::vector<Primitive> news, const CameraView& view,
                       const FusionConfig& config, const Siblings& siblings) {
  FusionResult res;
  FusionStats& st = res.stats;
  st.stored_before = static_cast<int>(memory->size());
  const double eps = config.eps_m;
  // Lines 1-2: read the memory, cull to the frustum.
  const std::vector<int> in_view = memory->InView(Frustum(view), eps);
  st.in_view = static_cast<int>(in_view.size());

  const int n = static_cast<int>(news.size());
  for (auto& p : news) p.kept_apart_from.clear();  // the frame's ids mean nothing in the memory
  std::vector<char> alive(n, 1);
  std::vector<int> holder(n, -1);      // stored id that absorbed phi
  std::map<int, int> replaced_by;      // removed stored id -> index of the phi that replaced it
  std::set<int> modified, merged;

  for (int id : in_view) {  // line 3
    const Primitive* stored = memory->Find(id);
    Primitive work;
    bool changed = false, removed = false;
    auto psi = [&]() -> const Primitive& { return changed ? work : *stored; };
    auto edit = [&]() -> Primitive& {
      if (!changed) work = *stored, changed = true;
      return work;
    };
    for (int k = 0; k < n && !removed; ++k) {  // line 4
      if (!alive[k]) continue;
      const Primitive& phi = news[k];
      if (!phi.obb.Intersects(psi().obb, eps)) continue;  // line 5
      ++st.obb_pairs;
      if (!CompareModelParameters(phi, psi(), config.tolerances)) continue;  // line 7
      ++st.model_matches;
      FusionEvent ev;
      ev.memory_id = id;
      ev.new_index = k;
      ev.r_new = InlierRatio(phi, psi(), eps);
      ev.r_old = InlierRatio(psi(), phi, eps);
      ev.action = Decide(ev.r_new, ev.r_old, config);
      const bool absorbs = ev.action == FusionCase::kContained || ev.action == FusionCase::kNewCovered ||
                           ev.action == FusionCase::kMerged;
      if (absorbs && SpansFrameSplit(psi(), siblings[static_cast<size_t>(k)], config))
        ev.action = FusionCase::kFrameSplit;
      if (ev.action == FusionCase::kContained || ev.action == FusionCase::kNewCovered) {
        // Lines 9 and 11: phi is already represented by psi.
        Absorb(&edit(), phi);
        alive[k] = 0;
        holder[k] = id;
        modified.insert(id);
      } else if (ev.action == FusionCase::kOldCovered) {
        // Line 13: psi is covered by phi; phi carries psi's history into memory.
        Primitive& p = news[k];
        p.first_seen_s = std::min(p.first_seen_s, psi().first_seen_s);
        p.observation_count += psi().observation_count;
        replaced_by[id] = k;
        removed = true;
      } else if (ev.action == FusionCase::kMerged) {
        MergeInto(&edit(), phi, config.merge_voxel_m);
        alive[k] = 0;
        holder[k] = id;
        modified.insert(id);
        merged.insert(id);
      }
      res.events.push_back(ev);
    }
    if (removed) {
      memory->Remove(id);
      res.removed_ids.push_back(id);
      modified.erase(id);
      merged.erase(id);
    } else if (changed) {
      memory->Update(id, std::move(work));
    }
  }
  // Line 16.
  std::set<int> added;
  for (int k = 0; k < n; ++k) {
    if (!alive[k]) continue;
    holder[k] = memory->Add(news[k]);
    added.insert(holder[k]);
  }
  // A phi absorbed by a psi that a later phi replaced now lives in that later phi's holder.
  for (int k = 0; k < n; ++k) {
    for (int guard = 0; guard <= n && replaced_by.count(holder[k]); ++guard) holder[k] = holder[replaced_by[holder[k]]];
  }
  if (config.merge_covering && config.consolidate) Consolidate(memory, config, alive, &holder, &added, &modified, &merged, &res);
  res.added_ids.assign(added.begin(), added.end());
  res.memory_id_of_new = holder;
  res.modified_ids.assign(modified.begin(), modified.end());
  st.added = static_cast<int>(res.added_ids.size());
  st.removed = static_cast<int>(res.removed_ids.size());
  st.modified = static_cast<int>(modified.size());
  st.merged = static_cast<int>(merged.size());
  st.stored_after = static_cast<int>(memory->size());
  return res;
}
}  // namespace

FusionResult Fuse(PrimitiveMemory* memory, const std::vector<Primitive>& new_primitives, const CameraView& view,
                  const FusionConfig& config) {
  // What the memory stores of each new primitive: its inliers thinned to one per voxel, so a
  // primitive's size in memory is bounded by its area, not by how many frames saw it. The model,
  // OBB and centroids stay those fitted to all inliers. Every inlier ratio below (Algorithm 1's and
  // the siblings') is taken on these thinned inliers.
  std::vector<Primitive> frame = new_primitives;
  if (config.stored_voxel_m > 0)
    for (auto& p : frame) p.inliers_world = VoxelDownsample(p.inliers_world, config.stored_voxel_m);
  const Siblings siblings = FindSiblings(frame, config);
  if (!config.within_frame || frame.size() <= 1) return FuseBatch(memory, frame, view, config, siblings);
  // One new primitive at a time, so each also meets the frame's earlier primitives in the memory
  // (a wall split by an occluder into two segments is then fused in its first frame already).
  FusionResult total;
  std::set<int> added, modified, merged;
  // A stored id removed in this frame -> the id that took over its history (line 13: the new
  // primitive that covered it; consolidation: the one it was merged into), for memory_id_of_new.
  std::map<int, int> successor;
  for (size_t k = 0; k < frame.size(); ++k) {
    FusionResult r = FuseBatch(memory, std::vector<Primitive>(1, frame[k]), view, config, {siblings[k]});
    if (k == 0) {
      total.stats.stored_before = r.stats.stored_before;
      total.stats.in_view = r.stats.in_view;
    }
    total.stats.obb_pairs += r.stats.obb_pairs;
    total.stats.consolidated += r.stats.consolidated;
    total.stats.model_matches += r.stats.model_matches;
    for (auto& e : r.events) {
      e.new_index = static_cast<int>(k);
      total.events.push_back(e);
    }
    const int holder = r.memory_id_of_new.empty() ? -1 : r.memory_id_of_new[0];
    total.memory_id_of_new.push_back(holder);
    for (int id : r.added_ids) added.insert(id);
    for (int id : r.modified_ids) modified.insert(id);
    for (const auto& e : r.events) {
      if (e.action == FusionCase::kMerged || e.action == FusionCase::kConsolidated) merged.insert(e.memory_id);
      if (e.action == FusionCase::kOldCovered && holder >= 0) successor[e.memory_id] = holder;
      if (e.action == FusionCase::kConsolidated) successor[e.absorbed_id] = e.memory_id;
    }
    for (int id : r.removed_ids) {
      // A primitive added earlier in this frame and now replaced was never there for the frame.
      if (added.erase(id) == 0) total.removed_ids.push_back(id);
      modified.erase(id);
      merged.erase(id);
    }
  }
  // Stored ids that absorbed a new primitive may since have been replaced within the frame: the
  // primitive lives in the replacement (as in the batch form's replaced_by chain). Each id is
  // removed at most once, so the chain ends; -1 only where nothing took the history over.
  for (int& id : total.memory_id_of_new)
    while (id >= 0 && !memory->Find(id)) {
      const auto next = successor.find(id);
      id = next == successor.end() ? -1 : next->second;
    }
  for (int id : added) {  // new this frame: counted as added only, neither modified nor merged
    modified.erase(id);
    merged.erase(id);
  }
  total.added_ids.assign(added.begin(), added.end());
  total.modified_ids.assign(modified.begin(), modified.end());
  total.stats.added = static_cast<int>(added.size());
  total.stats.removed = static_cast<int>(total.removed_ids.size());
  total.stats.modified = static_cast<int>(modified.size());
  total.stats.merged = static_cast<int>(merged.size());
  total.stats.stored_after = static_cast<int>(memory->size());
  return total;
}

}  // namespace primscene::perception
