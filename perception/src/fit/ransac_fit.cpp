#include "primscene/perception/fit/ransac_fit.h"

#include <Eigen/Eigenvalues>
#include <pcl/sample_consensus/sac_model_cone.h>
#include <pcl/sample_consensus/sac_model_cylinder.h>
#include <pcl/sample_consensus/sac_model_normal_plane.h>
#include <pcl/sample_consensus/sac_model_normal_sphere.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2 (every x86-64): PlaneInliersInPairs, CurvedInliersInPairs
#endif

#include "primscene/perception/core/double_pairs.h"
#include "primscene/perception/core/float_lanes.h"
#include "primscene/perception/core/pixel_rows.h"
#include "primscene/perception/core/scatter.h"
#include "primscene/perception/core/select.h"
#include "primscene/perception/fit/hypothesis_score.h"
#include "primscene/perception/fit/surface_distance.h"
#include "primscene/perception/fit/weighted_inliers.h"

namespace primscene::perception {
namespace {

using Model = pcl::SampleConsensusModel<pcl::PointXYZ>;
constexpr double kDegToRad = M_PI / 180.0;
// The curved refit stops once a step lowers the squared-distance cost by less than this share
// (the RMS by about half of it). At 1e-10 the 4,333 refits over the 58 kitchen frames ran 11.5
// iterations each, mostly to the cap; at 1e-4 7.7, with the bench's matched rate unchanged. At
// 1e-3 (2026-12-21) the refits' instructions fell by 14 % against 1e-4 (32.2M -> 27.8M per
// kitchen frame), the kitchen's and the tabletop's matched surfaces unchanged (906 / 1345, 221 / 230).
constexpr double kRefitConvergedShare = 1e-3;
constexpr int kRefitRounds = 2;  // refit -> re-select inliers, twice: the band moves with the model

uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Degrees of freedom above a plane's 3, for the complexity margin.
int ExtraDof(PrimitiveType t) {
  switch (t) {
    case PrimitiveType::kSphere: return 1;
    case PrimitiveType::kCylinder: return 2;
    case PrimitiveType::kCone: return 3;
    default: return 0;
  }
}

// cos and sin of a cone's half-angle k[6], once per model (1 and 0 for the other types).
struct ConeTrig {
  double c = 1, s = 0;
  ConeTrig(PrimitiveType type, const Eigen::VectorXd& k) {
    if (type == PrimitiveType::kCone && k.size() == 7) {
      c = std::cos(k[6]);
      s = std::sin(k[6]);
    }
  }
};

// A cylinder's or cone's coefficients in PCL's layout: a point (axis point, apex), the axis, and
// the radius or half-angle.
Eigen::VectorXf AxialModel(const Eigen::Vector3d& point, const Eigen::Vector3d& axis, double last) {
  Eigen::VectorXf k(7);
  k.head<3>() = point.cast<float>();
  k.segment<3>(3) = axis.cast<float>();
  k[6] = static_cast<float>(last);
  return k;
}

// The refit's linearisation at one model: weighted residuals r (their squared norm is the cost)
// and the normal equations J^T J, J^T r, the Jacobian in closed form (surface_distance.h).
struct Linearisation {
  Eigen::VectorXd r;
  Eigen::Matrix<double, 6, 6> JtJ;  // entries past LocalDof are 0
  Eigen::Matrix<double, 6, 1> Jtr;
};

// The refit's unknowns for a model of type T (LocalDof).
template <PrimitiveType T>
constexpr int RefitDof() {
  return T == PrimitiveType::kSphere ? 4 : T == PrimitiveType::kCylinder ? 5 : 6;
}

// The gradient rows (n x RefitDof, row-major) of the last LineariseResiduals call on this thread,
// for SumNormalEquations: a trial step's sums are needed only when the step is accepted and is not
// the refit's last, so they are taken after its cost has been compared.
thread_local std::vector<double> t_refit_rows;

// One pass over `pts` (weights `sqrt_w`, or 1 when null) for a model of type T: the weighted
// residuals r and each point's gradient row g (in t_refit_rows). r must have pts.size() entries.
// No dependence between points, so the square roots and divisions of several points overlap.
template <PrimitiveType T>
void LineariseResiduals(const SurfaceGradient& surface, const std::vector<Eigen::Vector3d>& pts,
                        const std::vector<double>* sqrt_w, Linearisation* l) {
  constexpr int kDof = RefitDof<T>();
  std::vector<double>& rows = t_refit_rows;
  const size_t n = pts.size();
  rows.resize(n * kDof);
  double* const r = l->r.data();
  size_t i = 0;
#if defined(__SSE2__)
  for (; i + 2 <= n; i += 2)  // two points at a time (GradientPair), then the last of an odd count
    surface.GradientPair<T>(pts[i], pts[i + 1], &rows[i * kDof], &rows[(i + 1) * kDof], &r[i], &r[i + 1]);
#endif
  for (; i < n; ++i) r[i] = surface.Gradient<T>(pts[i], &rows[i * kDof]);
  if (sqrt_w)
    for (size_t j = 0; j < n; ++j) {
      const double w = (*sqrt_w)[j];
      r[j] *= w;
      for (int a = 0; a < kDof; ++a) rows[j * kDof + a] *= w;
    }
}

// The normal equations of the last LineariseResiduals pass (whose residuals `l` holds): the sums
// of g g^T and r g over the rows, in point order; only J^T J's upper triangle is summed (each
// entry's sum in point order, so the result is the full product's to the bit), and the n x dof
// Jacobian is never formed.
template <PrimitiveType T>
void SumNormalEquations(Linearisation* l) {
  constexpr int kDof = RefitDof<T>();
  const std::vector<double>& rows = t_refit_rows;
  const size_t n = static_cast<size_t>(l->r.size());
  double upper[kDof * (kDof + 1) / 2] = {}, jtr[kDof] = {};
  // The cone's in two passes over the rows, each summing the entries of some rows of J^T J (and
  // their J^T r terms): in one pass its 27 sums did not fit the registers, and those kept in
  // memory made every point wait on their last store (the cone's sums 15 % quicker in two; the
  // cylinder's 20 were slower in two). Each sum is still taken in point order.
  const double* const r = l->r.data();
  auto sum_rows = [&](int a0, int a1) {
    for (size_t i = 0; i < n; ++i) {
      const double* g = &rows[i * kDof];
      const double ri = r[i];
      for (int a = a0; a < a1; ++a) {
        jtr[a] += ri * g[a];
        int m = a * kDof - a * (a - 1) / 2;  // upper's index of (a, a)
        for (int b = a; b < kDof; ++b) upper[m++] += g[a] * g[b];
      }
    }
  };
  constexpr int kSplit = kDof == 6 ? 2 : kDof;
  sum_rows(0, kSplit);
  if (kSplit < kDof) sum_rows(kSplit, kDof);
  l->JtJ.setZero();
  l->Jtr.setZero();
  int m = 0;
  for (int a = 0; a < kDof; ++a) {
    l->Jtr[a] = jtr[a];
    for (int b = a; b < kDof; ++b) l->JtJ(a, b) = l->JtJ(b, a) = upper[m++];
  }
}

struct Candidate {
  PrimitiveType type = PrimitiveType::kNone;
  Eigen::VectorXf coefficients;
  double support = 0;  // inlier fraction of the scoring subset
  double score = 0;    // what ranks hypotheses, per scoring point: the MSAC weight (see Evaluate) or,
                       // with scoring normal_weighted, the inlier fraction
  bool from_normals = false;  // a start from all of a part's normals, not a sampled hypothesis
};

}  // namespace

std::vector<std::string> Validate(const FitConfig& c) {
  std::vector<std::string> e;
  if (c.distance_threshold_m <= 0) e.push_back("fit.ransac: distance_threshold_m must be > 0");
  if (c.min_radius_m >= c.max_radius_m) e.push_back("fit.ransac: min_radius_m must be < max_radius_m");
  if (c.min_cone_half_angle_deg >= c.max_cone_half_angle_deg)
    e.push_back("fit.ransac: min_cone_half_angle_deg must be < max_cone_half_angle_deg");
  if (c.finish_share < 0 || c.finish_share > 1) e.push_back("fit.ransac: finish_share must be in [0, 1]");
  if (c.scoring != "msac" && c.scoring != "normal_weighted")
    e.push_back("fit.ransac: scoring must be msac or normal_weighted");
  for (const auto& [key, value] : {std::pair<const char*, const std::string&>{"cone_start", c.cone_start},
                                    {"cylinder_start", c.cylinder_start}})
    if (value != "sampled" && value != "normals" && value != "both")
      e.push_back(std::string("fit.ransac: ") + key + " must be sampled, normals or both");
  if (c.plane_accept_support <= 0 || c.plane_accept_support > 1)
    e.push_back("fit.ransac: plane_accept_support must be in (0, 1]");
  if (!c.fit_planes && !c.fit_cylinders && !c.fit_spheres && !c.fit_cones)
    e.push_back("fit.ransac: every model type is disabled");
  return e;
}

struct PrimitiveFitter::Impl {
  // Why a finish rejected its hypothesis (FitCounts).
  enum class Rejection { kNone, kSupport, kShape };
  // A finish's `return false`, with its reason.
  static bool Rejected(Rejection reason, Rejection* why) {
    *why = reason;
    return false;
  }
  FitConfig config;
  ScoreRule score_rule;  // the hypotheses' scoring rule (config.scoring == "msac" and its limits), resolved once
  bool sampled_cones = true, direct_cones = true;          // config.cone_start, resolved once
  bool sampled_cylinders = true, direct_cylinders = true;  // config.cylinder_start
  Eigen::Vector3d sensor;
  AxialModelLimits axial_limits;  // as the PCL cylinder and cone models were given them
  const PreprocessedCloud* in = nullptr;
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz;
  // Models hold per-call index state: one fitter must not be used from two threads at once.
  std::vector<std::pair<PrimitiveType, std::shared_ptr<Model>>> models;
  // Per-point marks for set operations within one call: a point is marked when its entry equals
  // the current generation, so a new set costs no clearing of a cloud-sized buffer.
  mutable std::vector<uint32_t> mark;
  mutable uint32_t generation = 0;
  uint32_t NewMarks() const {
    if (mark.size() != xyz->size() || ++generation == 0) {
      mark.assign(xyz->size(), 0);
      generation = 1;
    }
    return generation;
  }
  // Organized clouds: pixels with a band pixel (finite, no normal) among their 8 neighbours; only
  // those start a segment's border growth (BorderPoints).
  std::vector<char> near_band;
  // Per point: finite coordinates and a finite normal, the points Fit works on (one byte test per
  // segment point instead of four floats read through the clouds).
  std::vector<uint8_t> usable;
  // Per point: all three normal components finite (a border point has none): the inlier tests'
  // normal check, read as a byte instead of tested on the converted normal at every test.
  std::vector<uint8_t> has_normal;
  // Per point: the final inlier band at its range, Band(p), taken once per cloud instead of in every
  // inlier test of every hypothesis.
  std::vector<double> band_of;

  bool Valid(PrimitiveType type, const Eigen::VectorXf& k) const {
    if (!k.allFinite()) return false;
    switch (type) {
      case PrimitiveType::kPlane: return k.size() == 4 && k.head<3>().norm() > 0.5f;
      case PrimitiveType::kCylinder:
        return k.size() == 7 && k[6] >= config.min_radius_m && k[6] <= config.max_radius_m &&
               k.segment<3>(3).norm() > 1e-6f;
      case PrimitiveType::kSphere: return k.size() == 4 && k[3] >= config.min_radius_m && k[3] <= config.max_radius_m;
      case PrimitiveType::kCone: {
        if (k.size() != 7 || k.segment<3>(3).norm() < 1e-6f) return false;
        const double h = std::min<double>(k[6], M_PI - k[6]);
        return h >= config.min_cone_half_angle_deg * kDegToRad && h <= config.max_cone_half_angle_deg * kDegToRad;
      }
      default: return false;
    }
  }

  // Our canonical layout (see primitive.h) from PCL's coefficients.
  Eigen::VectorXd Canonical(PrimitiveType type, const Eigen::VectorXf& kf, const std::vector<int>& inliers) const {
    Eigen::VectorXd k = kf.cast<double>();
    if (type == PrimitiveType::kPlane) {
      k /= k.head<3>().norm();
      if (k.head<3>().dot(sensor) + k[3] < 0) k = -k;
    } else if (type == PrimitiveType::kCylinder) {
      Eigen::Vector3d a = k.segment<3>(3).normalized();
      int big;
      a.cwiseAbs().maxCoeff(&big);
      if (a[big] < 0) a = -a;
      const Eigen::Vector3d o = k.head<3>();
      double lo = INFINITY, hi = -INFINITY;
      for (int i : inliers) {
        const double t = ((*xyz)[i].getVector3fMap().cast<double>() - o).dot(a);
        lo = std::min(lo, t);
        hi = std::max(hi, t);
      }
      if (lo <= hi) k.head<3>() = o + 0.5 * (lo + hi) * a;  // no inliers: the axis point stays
      k.segment<3>(3) = a;
    } else if (type == PrimitiveType::kCone) {
      Eigen::Vector3d d = k.segment<3>(3).normalized();
      double h = k[6];
      if (h > M_PI / 2) {  // PCL may return the axis pointing away from the cone
        h = M_PI - h;
        d = -d;
      }
      double mean_t = 0;
      for (int i : inliers) mean_t += ((*xyz)[i].getVector3fMap().cast<double>() - k.head<3>()).dot(d);
      if (mean_t < 0) d = -d;
      k.segment<3>(3) = d;
      k[6] = h;
    }
    return k;
  }

  // Hypotheses are scored on a seeded partial shuffle of at most max_sample_points points, sorted
  // so model evaluation walks memory in order.
  std::vector<int> ScoringSubset(const std::vector<int>& points, std::mt19937_64& rng) const {
    std::vector<int> subset = points;
    if (static_cast<int>(subset.size()) > config.max_sample_points) {
      for (int j = 0; j < config.max_sample_points; ++j) {
        std::uniform_int_distribution<size_t> pick(static_cast<size_t>(j), subset.size() - 1);
        std::swap(subset[static_cast<size_t>(j)], subset[pick(rng)]);
      }
      subset.resize(static_cast<size_t>(config.max_sample_points));
      std::sort(subset.begin(), subset.end());
    }
    return subset;
  }

  // The scoring subset (ScoreHypothesis' layout).
  ScoringSet MakeScoringSet(const std::vector<int>& subset) const {
    ScoringSet s;
    s.resize(subset.size());
    for (size_t j = 0; j < subset.size(); ++j) {
      const int i = subset[j];
      const pcl::PointXYZ& q = (*xyz)[i];
      const pcl::Normal& nq = (*in->normals)[i];
      s.px[j] = q.x, s.py[j] = q.y, s.pz[j] = q.z;
      s.nx[j] = nq.normal_x, s.ny[j] = nq.normal_y, s.nz[j] = nq.normal_z;
      s.curvature[j] = nq.curvature;
      s.band[j] = static_cast<float>(band_of[static_cast<size_t>(i)]);
    }
    return s;
  }

  // The final inlier band at a point: distance_threshold_m plus distance_threshold_per_m2 times the
  // squared range (the axial noise of a structured-light sensor grows with z^2).
  double Band(const Eigen::Vector3d& p) const {
    return config.distance_threshold_m + config.distance_threshold_per_m2 * (p - sensor).squaredNorm();
  }

  // A hypothesis's value on the scoring set (ScoreHypothesis, by config.scoring), and how many
  // points it counts as inliers; a value <= beat when it cannot beat `beat`.
  HypothesisScore Evaluate(PrimitiveType type, const Eigen::VectorXf& k, const ScoringSet& s, double beat) const {
    return ScoreHypothesis(type, k, s, score_rule, beat);
  }

  // Seeded RANSAC with adaptive stopping over `subset` (hypotheses from PCL's minimal-sample
  // solvers, scored by Evaluate).
  Candidate Ransac(PrimitiveType type, Model& model, const std::vector<int>& subset, const ScoringSet& scoring,
                   std::mt19937_64& rng) const {
    Candidate best;
    best.type = type;
    model.setIndices(subset);
    const unsigned s = model.getSampleSize();
    if (subset.size() < s) return best;
    std::uniform_int_distribution<size_t> pick(0, subset.size() - 1);
    double needed = config.max_iterations;
    double best_value = 0;
    size_t best_count = 0;
    pcl::Indices sample(s);
    for (int it = 0; it < config.max_iterations && it < needed; ++it) {
      // Distinct, well-separated sample points (PCL logs an error on coincident ones).
      bool ok = true;
      for (unsigned j = 0; j < s && ok; ++j) {
        sample[j] = subset[pick(rng)];
        for (unsigned m = 0; m < j; ++m)
          if (((*xyz)[sample[j]].getVector3fMap() - (*xyz)[sample[m]].getVector3fMap()).squaredNorm() < 1e-6f) ok = false;
      }
      if (!ok) continue;
      Eigen::VectorXf k;
      if (!model.computeModelCoefficients(sample, k) || !Valid(type, k)) continue;
      const HypothesisScore e = Evaluate(type, k, scoring, best_value);
      if (e.value > best_value) {
        best_value = e.value;
        best_count = e.count;
        best.coefficients = k;
        const double w = static_cast<double>(e.count) / static_cast<double>(subset.size());
        const double p_good = std::pow(w, s);
        // log1p: with a large scoring subset and few inliers p_good can be below 1e-16, where
        // log(1 - p_good) is 0 and the quotient -inf would stop the search at once.
        if (p_good >= 1.0) needed = 0;
        else if (p_good > 0) needed = std::log1p(-config.probability) / std::log1p(-p_good);
      }
    }
    best.support = subset.empty() ? 0 : static_cast<double>(best_count) / static_cast<double>(subset.size());
    best.score = subset.empty() ? 0 : best_value / static_cast<double>(subset.size());
    return best;
  }

  // Purely geometric least squares (Levenberg-Marquardt on point-to-surface distances, no normals)
  // of a curved model on `indices`, starting from `k` (canonical). Smoothed normals are biased on
  // small curved parts, so the final parameters must not depend on them. Uses every stride-th
  // point, the stride the count over config.max_refit_points rounded down (deterministic; so up to
  // twice that many points). False when it does not converge
  // to a valid model; `k` is then unchanged.
  bool GeometricRefit(PrimitiveType type, const std::vector<int>& indices, Eigen::VectorXd* k) const {
    const int dof = LocalDof(type);
    if (dof == 0 || static_cast<int>(indices.size()) < 2 * dof) return false;
    const size_t stride = std::max<size_t>(1, indices.size() / static_cast<size_t>(config.max_refit_points));
    std::vector<Eigen::Vector3d> pts;
    std::vector<double> sqrt_w;  // robust_refit: square roots of the Tukey weights at the start
    pts.reserve((indices.size() + stride - 1) / stride);
    for (size_t j = 0; j < indices.size(); j += stride) {
      pts.push_back((*xyz)[indices[j]].getVector3fMap().cast<double>());
    }
    if (config.robust_refit) {
      const ModelDistance start(type, *k);
      for (size_t j = 0; j < pts.size(); ++j) sqrt_w.push_back(std::sqrt(TukeyWeight(start, pts[j])));
    }
    const Eigen::Index n = static_cast<Eigen::Index>(pts.size());
    // The normal equations at most 6 x 6 (LocalDof), on the stack.
    using Normal = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
    using Step = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
    // A trial step is evaluated by one pass (LineariseResiduals) and, when it is accepted and is
    // not the last, its rows' sums (SumNormalEquations) are the next iteration's normal equations:
    // a rejected step costs no sums, nor does the final one.
    const bool weighted = config.robust_refit;  // else every weight is 1 and sqrt_w is empty
    auto linearise = [&](const Eigen::VectorXd& c, Linearisation* l) {
      l->r.resize(n);
      const double cos_h = type == PrimitiveType::kCone ? std::cos(c[6]) : 1;
      const double sin_h = type == PrimitiveType::kCone ? std::sin(c[6]) : 0;
      const SurfaceGradient surface(type, c, cos_h, sin_h);
      const std::vector<double>* w = weighted ? &sqrt_w : nullptr;
      switch (type) {
        case PrimitiveType::kSphere: LineariseResiduals<PrimitiveType::kSphere>(surface, pts, w, l); break;
        case PrimitiveType::kCylinder: LineariseResiduals<PrimitiveType::kCylinder>(surface, pts, w, l); break;
        default: LineariseResiduals<PrimitiveType::kCone>(surface, pts, w, l); break;
      }
    };
    auto sum = [&](Linearisation* l) {  // the rows of the last linearise call
      switch (type) {
        case PrimitiveType::kSphere: SumNormalEquations<PrimitiveType::kSphere>(l); break;
        case PrimitiveType::kCylinder: SumNormalEquations<PrimitiveType::kCylinder>(l); break;
        default: SumNormalEquations<PrimitiveType::kCone>(l); break;
      }
    };
    Eigen::VectorXd cur = *k;
    Linearisation at, trial;
    linearise(cur, &at);
    sum(&at);
    double cost = at.r.squaredNorm(), lambda = 1e-3;
    for (int it = 0; it < config.refit_iterations; ++it) {
      const Normal JtJ = at.JtJ.topLeftCorner(dof, dof);
      const Step Jtr = at.Jtr.head(dof);
      bool improved = false;
      for (int tries = 0; tries < 8 && !improved; ++tries) {
        Normal A = JtJ;
        A.diagonal() += lambda * (JtJ.diagonal().array() + 1e-12).matrix();
        const Eigen::VectorXd delta = Step(A.ldlt().solve(-Jtr));
        if (!delta.allFinite()) break;
        const Eigen::VectorXd next = LocalStep(type, cur, delta);
        linearise(next, &trial);
        const double c2 = trial.r.squaredNorm();
        if (c2 < cost) {
          const bool small = cost - c2 < kRefitConvergedShare * cost || delta.norm() < 1e-8;
          if (!small && it + 1 < config.refit_iterations) sum(&trial);  // else no iteration reads it
          cur = next;
          std::swap(at, trial);
          cost = c2;
          lambda = std::max(1e-9, lambda * 0.3);
          improved = true;
          if (small) it = config.refit_iterations;
        } else {
          lambda *= 10;
        }
      }
      if (!improved) break;
    }
    if (type == PrimitiveType::kCone && cur[6] < 0) return false;
    if (!Valid(type, cur.cast<float>())) return false;
    *k = cur;
    return true;
  }

  // Unit surface normal of a curved canonical model at p (orientation ignored by the caller);
  // cos_h, sin_h: of a cone's half-angle k[6] (ConeTrig). CurvedDistanceAndNormal's normal (the
  // compiler drops the distance it does not return).
  template <PrimitiveType T>
  static Eigen::Vector3d SurfaceNormalAs(const Eigen::VectorXd& k, const Eigen::Vector3d& p, double cos_h, double sin_h) {
    Eigen::Vector3d normal;
    CurvedDistanceAndNormal<T>(k, p, cos_h, sin_h, &normal);
    return normal;
  }

  // The final inliers' normal test of a point that has a normal, against the model's unit
  // surface normal there: within max_normal_angle_deg. With the cloud's fine normals
  // (FitConfig::fine_normal_veto_deg) the fine normal may pass it instead, and a fine normal more
  // than fine_normal_veto_deg off fails the point whatever its smoothed normal. The fine normals are
  // unnormalised: squared cosines against their squared lengths. Planes' inliers only: on the
  // curved models' the same rule gained nothing (kitchen organized 1046 either way, labels -2).
  struct NormalTest {
    explicit NormalTest(const Impl& m)
        : normals(m.in->normals->points.data()),
          fine(m.in->fine_normals.size() == m.xyz->size() ? m.in->fine_normals.data() : nullptr),
          min_cos(std::cos(m.config.max_normal_angle_deg * kDegToRad)),
          min_cos2(min_cos * min_cos),
          veto_cos2(m.config.fine_normal_veto_deg > 0
                        ? std::pow(std::cos(m.config.fine_normal_veto_deg * kDegToRad), 2)
                        : -1.0) {}
    // Every test is computed and the answer put together without a branch (the callers keep a
    // point by it without one too).
    bool operator()(int i, const Eigen::Vector3d& surface) const {
      const bool smoothed_ok = std::abs(normals[i].getNormalVector3fMap().cast<double>().dot(surface)) >= min_cos;
      if (!fine) return smoothed_ok;
      const Eigen::Vector3d f = fine[i].cast<double>();
      const double f2 = f.squaredNorm();
      const double c = f.dot(surface);
      const bool not_vetoed = !(c * c < veto_cos2 * f2);
      const bool fine_ok = not_vetoed & (smoothed_ok | (c * c >= min_cos2 * f2));
      return f2 > 0 ? fine_ok : smoothed_ok;  // no fine normal: the smoothed one decides
    }
    const pcl::Normal* normals;
    const Eigen::Vector3f* fine;
    double min_cos, min_cos2, veto_cos2;
  };

  // Geometric inliers: distance to the surface within the band and a loose normal check. PCL's
  // normal-weighted distance (scoring = normal_weighted; the cylinders' and cones' first inliers)
  // drops points whose estimated normals are poor (thin parts, borders) although they lie on the
  // surface; these would bias the centroids.
  // `plane_distances` (planes only): each inlier's distance to the plane, in the inliers' order
  // (the trimmed refit about this plane reads them instead of computing them again).
  std::vector<int> GeometricInliers(PrimitiveType type, const Eigen::VectorXd& k, const std::vector<int>& candidates,
                                    std::vector<double>* plane_distances = nullptr) const {
    std::vector<int> inliers;
    if (!k.allFinite()) return inliers;  // a NaN distance would pass every band test below
    const pcl::PointCloud<pcl::PointXYZ>& points = *xyz;
    const ConeTrig trig(type, k);
    if (type == PrimitiveType::kPlane && k.size() == 4) {
      // The same tests, with the plane's normal taken once (most calls are planes). The model is
      // copied into locals and the results written through plain pointers: with push_back the
      // compiler reloaded them from memory at every point, as the vectors' stores might have
      // changed them.
      const Eigen::Vector3d a = k.head<3>();
      const double offset = k[3];
      const double* const bands = band_of.data();
      inliers.resize(candidates.size());
      int* out = inliers.data();
      double* out_distance = nullptr;
      if (plane_distances) {
        plane_distances->resize(candidates.size());
        out_distance = plane_distances->data();
      }
      const uint8_t* const with_normal = has_normal.data();
      const NormalTest normal_ok(*this);
      // Each candidate is written at the next slot, which moves on only when it is kept: no branch
      // on the tests, whose outcome near the band's edge is noise.
      size_t m = 0;
      size_t first = 0;  // the candidates from here on take the scalar loop
#if defined(__SSE2__)
      if (normal_ok.fine)
        first = PlaneInliersInPairs<true>(a, offset, candidates, normal_ok, &m, out, out_distance);
      else
        first = PlaneInliersInPairs<false>(a, offset, candidates, normal_ok, &m, out, out_distance);
#endif
      for (size_t j = first; j < candidates.size(); ++j) {
        const int i = candidates[j];
        const Eigen::Vector3d p = points[i].getVector3fMap().cast<double>();
        const double d = std::abs(a.dot(p) + offset);
        // ModelDistance's plane rule; a point without a normal (the border) skips the normal test.
        const bool near = !(d > bands[i]);
        const bool facing = !with_normal[i] | normal_ok(i, a);
        const bool keep = near & facing;
        out[m] = i;
        if (out_distance) out_distance[m] = d;
        m += keep;
      }
      inliers.resize(m);
      if (plane_distances) plane_distances->resize(m);
      return inliers;
    }
    if (k.size() != CoefficientCount(type)) return inliers;  // ModelDistance: infinitely far
    switch (type) {
      case PrimitiveType::kSphere: CurvedInliers<PrimitiveType::kSphere>(k, trig, candidates, &inliers); break;
      case PrimitiveType::kCylinder: CurvedInliers<PrimitiveType::kCylinder>(k, trig, candidates, &inliers); break;
      case PrimitiveType::kCone: CurvedInliers<PrimitiveType::kCone>(k, trig, candidates, &inliers); break;
      default: break;  // no other model type has coefficients
    }
    return inliers;
  }
#if defined(__SSE2__)
  // GeometricInliers' plane loop for two candidates at a time, one in each lane of SSE2's double
  // pairs: in each lane the scalar loop's operations in its order (Eigen's dot products and squared
  // norms of 3-vectors sum (x + y) + z), so the same inliers and distances to the bit. Returns the
  // index of the first candidate left to the scalar loop (the last one of an odd count).
  template <bool kFine>
  size_t PlaneInliersInPairs(const Eigen::Vector3d& a, double offset, const std::vector<int>& candidates,
                             const NormalTest& normal_ok, size_t* kept, int* out, double* out_distance) const {
    const pcl::PointXYZ* const points = xyz->points.data();
    const double* const bands = band_of.data();
    const uint8_t* const with_normal = has_normal.data();
    const __m128d a0 = _mm_set1_pd(a[0]), a1 = _mm_set1_pd(a[1]), a2 = _mm_set1_pd(a[2]), off = _mm_set1_pd(offset);
    const __m128d sign = _mm_set1_pd(-0.0);
    const __m128d min_cos = _mm_set1_pd(normal_ok.min_cos), min_cos2 = _mm_set1_pd(normal_ok.min_cos2),
                  veto_cos2 = _mm_set1_pd(normal_ok.veto_cos2), zero = _mm_setzero_pd();
    const auto lanes = pairs::FromFloats;
    auto dot = [&](__m128d x, __m128d y, __m128d z) { return pairs::Dot(x, y, z, a0, a1, a2); };  // with a
    // A Vector3f read without reading past it (the fine normals' last one ends the array): x and y
    // as one unaligned 8-byte load (_mm_loadl_epi64 takes any address; _mm_load_sd a double's).
    auto load3 = [](const Eigen::Vector3f& v) {
      const __m128 xy = _mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(v.data())));
      return _mm_movelh_ps(xy, _mm_load_ss(v.data() + 2));
    };
    size_t m = *kept, j = 0;
    for (; j + 2 <= candidates.size(); j += 2) {
      const int i0 = candidates[j], i1 = candidates[j + 1];
      __m128d x, y, z;
      lanes(_mm_loadu_ps(&points[i0].x), _mm_loadu_ps(&points[i1].x), &x, &y, &z);
      // d = |a.p + offset|: the same products and sums as Eigen's, in double
      const __m128d d = _mm_andnot_pd(sign, _mm_add_pd(dot(x, y, z), off));
      const __m128d band = _mm_loadh_pd(_mm_load_sd(&bands[i0]), &bands[i1]);
      const int near = _mm_movemask_pd(_mm_cmpngt_pd(d, band));  // !(d > band), NaN included
      // NormalTest: the smoothed normal's |n.a| >= min_cos, and with the fine normal f its veto
      // and its own test (c = f.a against the squared norm f2; no fine normal: the smoothed one).
      __m128d nx, ny, nz;
      lanes(_mm_loadu_ps(&normal_ok.normals[i0].normal_x), _mm_loadu_ps(&normal_ok.normals[i1].normal_x), &nx, &ny,
            &nz);
      const __m128d smoothed_ok = _mm_cmpge_pd(_mm_andnot_pd(sign, dot(nx, ny, nz)), min_cos);
      __m128d facing = smoothed_ok;
      if constexpr (kFine) {
        __m128d fx, fy, fz;
        lanes(load3(normal_ok.fine[i0]), load3(normal_ok.fine[i1]), &fx, &fy, &fz);
        const __m128d f2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(fx, fx), _mm_mul_pd(fy, fy)), _mm_mul_pd(fz, fz));
        const __m128d c = dot(fx, fy, fz), c2 = _mm_mul_pd(c, c);
        const __m128d not_vetoed = _mm_cmpnlt_pd(c2, _mm_mul_pd(veto_cos2, f2));  // !(c2 < veto_cos2 f2)
        const __m128d fine_ok =
            _mm_and_pd(not_vetoed, _mm_or_pd(smoothed_ok, _mm_cmpge_pd(c2, _mm_mul_pd(min_cos2, f2))));
        const __m128d has_fine = _mm_cmpgt_pd(f2, zero);
        facing = _mm_or_pd(_mm_and_pd(has_fine, fine_ok), _mm_andnot_pd(has_fine, smoothed_ok));
      }
      const int facing_bits = _mm_movemask_pd(facing) | (with_normal[i0] ? 0 : 1) | (with_normal[i1] ? 0 : 2);
      const int keep = near & facing_bits;
      out[m] = i0;
      if (out_distance) out_distance[m] = _mm_cvtsd_f64(d);
      m += keep & 1;
      out[m] = i1;
      if (out_distance) out_distance[m] = _mm_cvtsd_f64(_mm_unpackhi_pd(d, d));
      m += keep >> 1;
    }
    *kept = m;
    return j;
  }
#endif

  // GeometricInliers' loop for one curved type, with no dispatch per point (locals and plain
  // pointers as in the plane's loop).
  template <PrimitiveType T>
  void CurvedInliers(const Eigen::VectorXd& k, const ConeTrig& trig, const std::vector<int>& candidates,
                     std::vector<int>* inliers) const {
    const double min_cos = std::cos(config.max_normal_angle_deg * kDegToRad);
    const pcl::PointCloud<pcl::PointXYZ>& points = *xyz;
    const pcl::PointCloud<pcl::Normal>& normals = *in->normals;
    const double cos_h = trig.c, sin_h = trig.s;
    const double* const bands = band_of.data();
    const uint8_t* const with_normal = has_normal.data();
    inliers->resize(candidates.size());
    int* out = inliers->data();
    size_t m = 0, first = 0;  // the candidates from `first` on take the scalar loop
#if defined(__SSE2__)
    first = CurvedInliersInPairs<T>(k, cos_h, sin_h, min_cos, candidates, &m, out);
#endif
    for (size_t j = first; j < candidates.size(); ++j) {  // written at the next slot, kept or not
      const int i = candidates[j];
      const Eigen::Vector3d p = points[i].getVector3fMap().cast<double>();
      Eigen::Vector3d surface;
      const bool near = !(CurvedDistanceAndNormal<T>(k, p, cos_h, sin_h, &surface) > bands[i]);
      const bool facing =  // border points have no normal and skip the test
          !with_normal[i] || !(std::abs(normals[i].getNormalVector3fMap().cast<double>().dot(surface)) < min_cos);
      out[m] = i;
      m += near & facing;
    }
    inliers->resize(m);
  }
#if defined(__SSE2__)
  // CurvedInliers' loop for two candidates at a time, one in each lane of SSE2's double pairs:
  // CurvedDistanceAndNormal's and the normal test's operations in their order in each lane (Eigen
  // sums a double 3-vector's dot product and squared norm as (x + y) + z), so the same inliers.
  // Returns the index of the first candidate left to the scalar loop (the last of an odd count).
  template <PrimitiveType T>
  size_t CurvedInliersInPairs(const Eigen::VectorXd& k, double cos_h, double sin_h, double min_cos,
                              const std::vector<int>& candidates, size_t* kept, int* out) const {
    using pairs::V;
    using pairs::All;
    using pairs::Select;
    const pcl::PointXYZ* const points = xyz->points.data();
    const pcl::Normal* const normals = in->normals->points.data();
    const double* const bands = band_of.data();
    const uint8_t* const with_normal = has_normal.data();
    auto sub = [](V a, V b) { return _mm_sub_pd(a, b); };
    auto mul = [](V a, V b) { return _mm_mul_pd(a, b); };
    // A point's or a normal's x, y, z (and the fourth float after them, unread) of two candidates.
    auto lanes = [](const float* a, const float* b, V* x, V* y, V* z) {
      pairs::FromFloats(_mm_loadu_ps(a), _mm_loadu_ps(b), x, y, z);
    };
    const V sign = All(-0.0), zero = _mm_setzero_pd(), cx = All(k[0]), cy = All(k[1]), cz = All(k[2]);
    const V ax = All(k.size() >= 7 ? k[3] : 0), ay = All(k.size() >= 7 ? k[4] : 0), az = All(k.size() >= 7 ? k[5] : 0);
    const V limit = All(min_cos);
    size_t m = *kept, j = 0;
    for (; j + 2 <= candidates.size(); j += 2) {
      const int i0 = candidates[j], i1 = candidates[j + 1];
      V x, y, z;
      lanes(&points[i0].x, &points[i1].x, &x, &y, &z);
      const V vx = sub(x, cx), vy = sub(y, cy), vz = sub(z, cz);
      V distance, sx, sy, sz;  // sx, sy, sz: the surface normal
      if constexpr (T == PrimitiveType::kSphere) {
        const V n2 = pairs::SquaredNorm(vx, vy, vz), len = _mm_sqrt_pd(n2);
        const V positive = _mm_cmpgt_pd(n2, zero);
        sx = Select(positive, _mm_div_pd(vx, len), vx);
        sy = Select(positive, _mm_div_pd(vy, len), vy);
        sz = Select(positive, _mm_div_pd(vz, len), vz);
        distance = _mm_andnot_pd(sign, sub(len, All(k[3])));
      } else {
        const pairs::AcrossAxis c = pairs::Across(vx, vy, vz, ax, ay, az);
        const V r = _mm_sqrt_pd(c.n2), positive = _mm_cmpgt_pd(c.n2, zero);
        const V rx = Select(positive, _mm_div_pd(c.wx, r), c.wx), ry = Select(positive, _mm_div_pd(c.wy, r), c.wy),
                rz = Select(positive, _mm_div_pd(c.wz, r), c.wz);
        if constexpr (T == PrimitiveType::kCylinder) {
          sx = rx;
          sy = ry;
          sz = rz;
          distance = _mm_andnot_pd(sign, sub(r, All(k[6])));
        } else {
          static_assert(T == PrimitiveType::kCone);
          const V cos = All(cos_h), sin = All(sin_h);
          const V ux = sub(mul(cos, rx), mul(sin, ax)), uy = sub(mul(cos, ry), mul(sin, ay)),
                  uz = sub(mul(cos, rz), mul(sin, az));
          const V u2 = pairs::SquaredNorm(ux, uy, uz), root = _mm_sqrt_pd(u2);
          const V nonzero = _mm_cmpgt_pd(u2, zero);  // Eigen's normalized()
          sx = Select(nonzero, _mm_div_pd(ux, root), ux);
          sy = Select(nonzero, _mm_div_pd(uy, root), uy);
          sz = Select(nonzero, _mm_div_pd(uz, root), uz);
          const V along = _mm_add_pd(mul(c.t, cos), mul(r, sin));
          const V apex = _mm_sqrt_pd(pairs::SquaredNorm(vx, vy, vz));  // v.norm()
          distance = Select(_mm_cmplt_pd(along, zero), apex, _mm_andnot_pd(sign, sub(mul(r, cos), mul(c.t, sin))));
        }
      }
      const V band = _mm_loadh_pd(_mm_load_sd(&bands[i0]), &bands[i1]);
      const int near = _mm_movemask_pd(_mm_cmpngt_pd(distance, band));  // !(d > band), NaN included
      V nx, ny, nz;
      lanes(normals[i0].normal, normals[i1].normal, &nx, &ny, &nz);
      const V dot = pairs::Dot(nx, ny, nz, sx, sy, sz);
      const int facing = _mm_movemask_pd(_mm_cmpnlt_pd(_mm_andnot_pd(sign, dot), limit)) |  // !(|n.s| < min_cos)
                         (with_normal[i0] ? 0 : 1) | (with_normal[i1] ? 0 : 2);          // border: no test
      const int keep = near & facing;
      out[m] = i0;
      m += keep & 1;
      out[m] = i1;
      m += keep >> 1;
    }
    *kept = m;
    return j;
  }
#endif
  // A curved model's distance at p (ModelDistance::At<T>, to the bit) and its unit surface normal
  // there (orientation ignored), at once: both start from the offset of p from the model's point and
  // its part across the axis, whose length is the one square root of the two (as Eigen's norm() and
  // normalized() take the square root of the same squaredNorm()). cos_h and sin_h are the cone's
  // half-angle's (ConeTrig's, ModelDistance's own values).
  template <PrimitiveType T>
  static double CurvedDistanceAndNormal(const Eigen::VectorXd& k, const Eigen::Vector3d& p, double cos_h, double sin_h,
                                        Eigen::Vector3d* surface) {
    const Eigen::Vector3d v = p - k.head<3>();
    if constexpr (T == PrimitiveType::kSphere) {
      const double n2 = v.squaredNorm(), len = std::sqrt(n2);
      *surface = n2 > 0 ? Eigen::Vector3d(v / len) : v;
      return std::abs(len - k[3]);
    } else {
      static_assert(T == PrimitiveType::kCylinder || T == PrimitiveType::kCone);
      const Eigen::Vector3d a = k.segment<3>(3);
      const double t = v.dot(a);
      const Eigen::Vector3d w = v - t * a;
      const double n2 = w.squaredNorm(), r = std::sqrt(n2);
      const Eigen::Vector3d radial = n2 > 0 ? Eigen::Vector3d(w / r) : w;
      if constexpr (T == PrimitiveType::kCylinder) {
        *surface = radial;
        return std::abs(r - k[6]);
      } else {
        *surface = (cos_h * radial - sin_h * a).normalized();
        // In the (t, r) half-plane the surface is the ray (cos h, sin h) from the apex.
        const double along = t * cos_h + r * sin_h;
        if (along < 0) return v.norm();
        return std::abs(r * cos_h - t * sin_h);
      }
    }
  }

  // MSAC weight of a point about a model (canonical layout): 1 - (d / band)^2 within the band, 0
  // outside (Evaluate's rule, in double).
  // `band`: Band(p), or the point's entry of band_of.
  static double MsacWeight(const ModelDistance& distance, const Eigen::Vector3d& p, double band) {
    const double x = distance(p) / band;
    return std::max(0.0, 1.0 - x * x);
  }

  // Tukey's biweight, the MSAC weight squared: points near the band's edge (a handle's root, the
  // next face's first pixels) then hardly pull a refit.
  double TukeyWeight(const ModelDistance& distance, const Eigen::Vector3d& p) const {
    const double t = MsacWeight(distance, p, Band(p));
    return t * t;
  }

  // MSAC value of a finished fit: the sum of its inliers' MSAC weights.
  double MsacValue(PrimitiveType type, const Eigen::VectorXd& k, const std::vector<int>& inliers) const {
    double value = 0;
    const ModelDistance distance(type, k);
    for (int i : inliers)
      value += MsacWeight(distance, (*xyz)[i].getVector3fMap().cast<double>(), band_of[static_cast<size_t>(i)]);
    return value;
  }

  // Mean and scatter matrix (sum of outer products about the mean) of the points `indices`, each
  // weighted by weights[j] when given; false when the weights sum to zero.
  bool Scatter(const std::vector<int>& indices, Eigen::Vector3d* mean, Eigen::Matrix3d* cov,
               const std::vector<double>* weights = nullptr) const {
    auto w = [&](size_t j) { return weights ? (*weights)[j] : 1.0; };
    *mean = Eigen::Vector3d::Zero();
    double sum = 0;
    for (size_t j = 0; j < indices.size(); ++j) {
      *mean += w(j) * (*xyz)[indices[j]].getVector3fMap().cast<double>();
      sum += w(j);
    }
    if (sum <= 0) return false;
    *mean /= sum;
    // The lower triangle is the only part the eigen solvers read; WeightedScatter mirrors it.
    *cov = WeightedScatter(
        indices.size(), *mean, [&](size_t j) { return Eigen::Vector3d((*xyz)[indices[j]].getVector3fMap().cast<double>()); },
        w);
    return true;
  }

  // A plane's normal is only determined across its width: inliers that form a strip hardly wider
  // than their own thickness (a 2 cm edge seen at 2 m, where the depth noise is as large) give a
  // normal that turns freely about the strip. Demand in-plane spread (second principal axis) of at
  // least config.min_plane_aspect times the spread across the plane (third axis).
  bool WidePlane(const std::vector<int>& inliers) const {
    if (config.min_plane_aspect <= 0 || inliers.size() < 3) return true;
    Eigen::Vector3d mean;
    Eigen::Matrix3d cov;
    Scatter(inliers, &mean, &cov);
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov, Eigen::EigenvaluesOnly).eigenvalues();
    // ascending: ev(0) across the plane, ev(1) the narrower in-plane direction
    return std::sqrt(std::max(0.0, ev(1))) >= config.min_plane_aspect * std::sqrt(std::max(0.0, ev(0)));
  }

  // Thin strips of planes (box edges, leftovers) admit cylinders and cones of any radius: demand
  // that the inliers go some way round the axis and that the radius is not larger than they are.
  // The diagonal of the points' axis-aligned box (0 for none).
  double BoxDiagonal(const std::vector<int>& points) const {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
    for (int i : points) {
      const Eigen::Vector3d p = (*xyz)[i].getVector3fMap().cast<double>();
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    return points.empty() ? 0.0 : (hi - lo).norm();
  }

  bool PlausibleShape(PrimitiveType type, const Eigen::VectorXd& k, const std::vector<int>& inliers) const {
    if (type == PrimitiveType::kPlane) return WidePlane(inliers);
    if (type != PrimitiveType::kCylinder && type != PrimitiveType::kCone && type != PrimitiveType::kSphere) return true;
    const double extent = BoxDiagonal(inliers);
    if (type == PrimitiveType::kSphere) return k[3] <= extent && NormalsAgree(type, k, inliers);
    const Eigen::Vector3d o = k.head<3>(), a = k.segment<3>(3).normalized();
    Eigen::Vector3d u = a.unitOrthogonal(), v = a.cross(u);
    constexpr int kBins = 72;
    std::vector<int> hist(kBins, 0);
    double max_radius = 0;
    for (int i : inliers) {
      const Eigen::Vector3d q = (*xyz)[i].getVector3fMap().cast<double>() - o;
      const Eigen::Vector3d radial = q - q.dot(a) * a;
      max_radius = std::max(max_radius, radial.norm());
      const double ang = std::atan2(radial.dot(v), radial.dot(u));
      if (!std::isfinite(ang)) return false;  // a degenerate axis (casting NaN to int is undefined)
      const int b = std::clamp(static_cast<int>((ang + M_PI) / (2 * M_PI) * kBins), 0, kBins - 1);
      hist[b]++;
    }
    // A bin counts when it holds a fair share of the points (a few stray inliers do not make an arc).
    const int min_count = std::max(1, static_cast<int>(0.1 * static_cast<double>(inliers.size()) / kBins));
    int occupied = 0;
    for (int h : hist) occupied += h >= min_count;
    const double arc_deg = 360.0 * occupied / kBins;
    const double radius = type == PrimitiveType::kCylinder ? k[6] : max_radius;
    return arc_deg >= config.min_arc_deg && radius <= extent && NormalsAgree(type, k, inliers);
  }

  // A curved model wrapped round a convex edge of a box (its least-squares fit through two faces)
  // leaves the face normals constant while its own sweep: demand that most inliers that have a
  // normal agree with the model's normal to within config.curved_normal_tol_deg.
  bool NormalsAgree(PrimitiveType type, const Eigen::VectorXd& k, const std::vector<int>& inliers) const {
    switch (type) {  // the loop per type, with no dispatch per point
      case PrimitiveType::kSphere: return NormalsAgreeAs<PrimitiveType::kSphere>(k, inliers);
      case PrimitiveType::kCylinder: return NormalsAgreeAs<PrimitiveType::kCylinder>(k, inliers);
      case PrimitiveType::kCone: return NormalsAgreeAs<PrimitiveType::kCone>(k, inliers);
      default: return true;  // PlausibleShape asks it of curved fits only
    }
  }
  template <PrimitiveType T>
  bool NormalsAgreeAs(const Eigen::VectorXd& k, const std::vector<int>& inliers) const {
    const double min_cos = std::cos(config.curved_normal_tol_deg * kDegToRad);
    int with_normal = 0, agree = 0;
    const ConeTrig trig(T, k);
    for (int i : inliers) {
      const Eigen::Vector3d n = (*in->normals)[i].getNormalVector3fMap().cast<double>();
      if (!n.allFinite()) continue;
      ++with_normal;
      const Eigen::Vector3d p = (*xyz)[i].getVector3fMap().cast<double>();
      agree += std::abs(n.dot(SurfaceNormalAs<T>(k, p, trig.c, trig.s))) >= min_cos;
    }
    return with_normal == 0 || agree >= config.min_curved_normal_agreement * with_normal;
  }

  // The points of `part` that have a normal, and those normals (double).
  void PointsWithNormals(const std::vector<int>& part, std::vector<Eigen::Vector3d>* p,
                         std::vector<Eigen::Vector3d>* n) const {
    p->reserve(p->size() + part.size());
    n->reserve(n->size() + part.size());
    for (int i : part) {
      const Eigen::Vector3d ni = (*in->normals)[i].getNormalVector3fMap().cast<double>();
      if (!ni.allFinite()) continue;
      p->push_back((*xyz)[i].getVector3fMap().cast<double>());
      n->push_back(ni);
    }
  }

  // Where the lines p_j + s n_j, projected along `axis` onto the plane (u, v) across it, meet in
  // the least-squares sense: the axis point of a surface of revolution, in (u, v) coordinates.
  // False when the lines are (nearly) parallel.
  static bool NormalLinesMeet(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& n,
                              const Eigen::Vector3d& u, const Eigen::Vector3d& v, Eigen::Vector2d* c) {
    Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    for (size_t j = 0; j < p.size(); ++j) {
      Eigen::Vector2d m(n[j].dot(u), n[j].dot(v));
      const double len = m.norm();
      if (len < 1e-6) continue;
      m /= len;
      const Eigen::Matrix2d P = Eigen::Matrix2d::Identity() - m * m.transpose();
      const Eigen::Vector2d q(p[j].dot(u), p[j].dot(v));
      A += P;
      rhs += P * q;
    }
    if (std::abs(A.determinant()) < 1e-9 * std::max(1.0, A.squaredNorm())) return false;
    *c = A.ldlt().solve(rhs);
    return true;
  }

  // A cone start (PCL's layout: apex, axis, half-angle) from all of a part's points and normals,
  // not from a minimal sample: on a cone every (outward) normal makes the same angle with the axis, so the
  // axis is the direction in which the normals vary least (the smallest eigenvector of their
  // covariance); across it, the normals point away from the axis, which is where their lines
  // meet (linear least squares); the half-angle and apex come from the least-squares line of each
  // point's distance r from the axis against its position t along it, r = r0 + t tan(h). PCL's
  // three-point hypotheses rest on three smoothed normals and scatter widely on small cones; this
  // start averages them all, and the geometric refit then frees all six parameters. False when
  // the estimate is degenerate or its half-angle lies outside the cone limits.
  //
  // The normals must share one orientation: those of a single view do (towards the sensor), those
  // of a part seen from several sides (a merged scan) may not, and then lie on two opposite cones.
  // away_from_centroid turns each normal away from the part's centroid first, which makes them
  // agree on such parts but flips some on a single view's elongated cone (along its axis the
  // centroid is far off); ConeStart decides.
  // *spread: the normals' smallest variance over their middle one (0 on an exact cone).
  // `p`, `n`: a part's points with normals (PointsWithNormals).
  bool ConeFromNormals(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& normals,
                       bool away_from_centroid, Eigen::VectorXf* cone, double* spread) const {
    if (p.size() < 10) return false;
    std::vector<Eigen::Vector3d> turned;  // a copy only when some normals are turned
    if (away_from_centroid) {
      turned = normals;
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (const auto& pj : p) centroid += pj;
      centroid /= static_cast<double>(p.size());
      for (size_t j = 0; j < p.size(); ++j)
        if (turned[j].dot(p[j] - centroid) < 0) turned[j] = -turned[j];
    }
    const std::vector<Eigen::Vector3d>& n = away_from_centroid ? turned : normals;
    Eigen::Vector3d mean_n = Eigen::Vector3d::Zero();
    for (const auto& ni : n) mean_n += ni;
    mean_n /= static_cast<double>(n.size());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(
        WeightedScatter(n.size(), mean_n, [&](size_t j) { return n[j]; }, [](size_t) { return 1.0; }));
    if (es.info() != Eigen::Success) return false;
    if (!(es.eigenvalues()[1] > 0)) return false;
    *spread = es.eigenvalues()[0] / es.eigenvalues()[1];
    Eigen::Vector3d axis = es.eigenvectors().col(0);
    const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
    Eigen::Vector2d c;
    if (!NormalLinesMeet(p, n, u, v, &c)) return false;
    double st = 0, sr = 0, stt = 0, str = 0;
    for (const auto& pj : p) {
      const double t = pj.dot(axis), r = (Eigen::Vector2d(pj.dot(u), pj.dot(v)) - c).norm();
      st += t;
      sr += r;
      stt += t * t;
      str += t * r;
    }
    const double count = static_cast<double>(p.size());
    const double var_t = stt / count - (st / count) * (st / count);
    if (!(var_t > 1e-10)) return false;
    double slope = (str / count - (st / count) * (sr / count)) / var_t;
    const double r0 = sr / count - slope * st / count;
    const double apex_t = -r0 / slope;
    const Eigen::Vector3d apex = c[0] * u + c[1] * v + apex_t * axis;
    if (slope < 0) {  // the axis from the apex into the opening
      axis = -axis;
      slope = -slope;
    }
    const double h = std::atan(slope);
    if (!(h >= config.min_cone_half_angle_deg * kDegToRad && h <= config.max_cone_half_angle_deg * kDegToRad)) return false;
    *cone = AxialModel(apex, axis, h);
    return cone->allFinite();
  }

  // A cylinder start (PCL's layout: axis point, axis, radius) from all of a part's points and
  // normals, as ConeFromNormals: the normals of a cylinder are perpendicular to its axis, which is
  // the direction of their least second moment (orientation does not matter); the axis point is
  // where their lines meet across it, the radius the points' mean distance from that line. False
  // when degenerate or outside the radius limits.
  bool CylinderFromNormals(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& n,
                           Eigen::VectorXf* cylinder) const {
    if (p.size() < 10) return false;
    // The second moment: the scatter about zero.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(WeightedScatter(
        n.size(), Eigen::Vector3d::Zero(), [&](size_t j) { return n[j]; }, [](size_t) { return 1.0; }));
    if (es.info() != Eigen::Success) return false;
    const Eigen::Vector3d axis = es.eigenvectors().col(0);
    const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
    Eigen::Vector2d c;
    if (!NormalLinesMeet(p, n, u, v, &c)) return false;
    double radius = 0;
    for (const auto& pj : p) radius += (Eigen::Vector2d(pj.dot(u), pj.dot(v)) - c).norm();
    radius /= static_cast<double>(p.size());
    if (!(radius >= config.min_radius_m && radius <= config.max_radius_m)) return false;
    *cylinder = AxialModel(c[0] * u + c[1] * v, axis, radius);
    return cylinder->allFinite();
  }

  // An organized cloud is one view, its normals turned towards the sensor: ConeFromNormals as they
  // are. Otherwise, of its two starts the one whose normals lie closer to a cone (the smaller
  // spread). False when there is none.
  bool ConeStart(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& n,
                 Eigen::VectorXf* cone) const {
    bool found = false;
    double best = INFINITY;
    for (const bool away : {false, true}) {
      if (away && in->organized) break;
      Eigen::VectorXf k;
      double spread = INFINITY;
      if (!ConeFromNormals(p, n, away, &k, &spread) || !(spread < best)) continue;
      best = spread;
      *cone = k;
      found = true;
    }
    return found;
  }

  // Least-squares plane (centroid + smallest eigenvector) of `indices`; false when degenerate.
  // With `weights_from` (a plane in our layout, the refit's start): with config.plane_trim_sigmas,
  // only the points within that many robust standard deviations (1.4826 x the median absolute
  // distance) of it, when at least half remain; with config.robust_refit, each point weighted by
  // its Tukey weight about it. `distances`: the points' distances to `weights_from` when the caller
  // has them (GeometricInliers' plane_distances), else computed here.
  bool LeastSquaresPlane(const std::vector<int>& indices, Eigen::Vector4d* plane,
                         const Eigen::VectorXd* weights_from = nullptr, const std::vector<double>* distances = nullptr) const {
    if (weights_from && config.plane_trim_sigmas > 0 && indices.size() >= 10) {
      std::vector<double> computed;
      if (!distances || distances->size() != indices.size()) {
        const Eigen::Vector3d a = weights_from->head<3>();
        const double offset = (*weights_from)[3];
        computed.reserve(indices.size());
        for (int i : indices) computed.push_back(std::abs(a.dot((*xyz)[i].getVector3fMap().cast<double>()) + offset));
        distances = &computed;
      }
      const std::vector<double>& distance = *distances;
      const double limit = TrimLimit(config.plane_trim_sigmas, distance);
      std::vector<int> kept;
      kept.reserve(indices.size());
      for (size_t j = 0; j < indices.size(); ++j)
        if (distance[j] <= limit) kept.push_back(indices[j]);
      if (2 * kept.size() >= indices.size()) return LeastSquaresPlaneOn(kept, plane, weights_from);
    }
    return LeastSquaresPlaneOn(indices, plane, weights_from);
  }
  bool LeastSquaresPlaneOn(const std::vector<int>& indices, Eigen::Vector4d* plane,
                           const Eigen::VectorXd* weights_from) const {
    if (indices.size() < 3) return false;
    Eigen::Vector3d mean;
    Eigen::Matrix3d cov;
    std::vector<double> tukey;
    if (weights_from && config.robust_refit) {
      const ModelDistance distance(PrimitiveType::kPlane, *weights_from);
      for (int i : indices) tukey.push_back(TukeyWeight(distance, (*xyz)[i].getVector3fMap().cast<double>()));
    }
    if (!Scatter(indices, &mean, &cov, tukey.empty() ? nullptr : &tukey)) return false;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    if (es.info() != Eigen::Success || es.eigenvalues()[1] <= 0) return false;
    const Eigen::Vector3d n = es.eigenvectors().col(0);
    plane->head<3>() = n;
    (*plane)[3] = -n.dot(mean);
    return plane->allFinite();
  }

  // A finished fit's support: at least min_inliers inliers, and min_inlier_ratio of the part.
  bool Supported(const std::vector<int>& inliers, const std::vector<int>& remaining, int min_inliers) const {
    return static_cast<int>(inliers.size()) >= min_inliers &&
           static_cast<double>(inliers.size()) >= config.min_inlier_ratio * static_cast<double>(remaining.size());
  }

  // A plane the segmenter found: least squares on its points, geometric inliers, one refit.
  bool FinishHintedPlane(const Eigen::Vector4d& hint, const std::vector<int>& remaining, const std::vector<int>& candidates,
                         int min_inliers, Model* plane_model, std::mt19937_64& rng, FitResult* out,
                         Rejection* why, bool finalize) const {
    Eigen::Vector4d plane;
    if (!LeastSquaresPlane(remaining, &plane)) plane = hint;
    // A segmenter's plane region can hold a parallel surface a few cm off (a counter top's front
    // edge over the drawer fronts below it: the step is too small to break the normals); a least
    // squares fit over both is tilted. A plane RANSAC over the region finds the dominant one and
    // is kept when it has more support than the least-squares plane.
    if (config.hinted_plane_ransac && plane_model) {
      const std::vector<int> subset = ScoringSubset(remaining, rng);
      const ScoringSet scoring = MakeScoringSet(subset);
      const Candidate c = Ransac(PrimitiveType::kPlane, *plane_model, subset, scoring, rng);
      const double ls_value = Evaluate(PrimitiveType::kPlane, plane.cast<float>(), scoring, 0).value;
      if (c.support > 0 && c.score * static_cast<double>(subset.size()) > ls_value)
        plane = c.coefficients.cast<double>();
    }
    Eigen::VectorXd kc = Canonical(PrimitiveType::kPlane, plane.cast<float>(), remaining);
    std::vector<double> distances;
    std::vector<int> inliers = GeometricInliers(PrimitiveType::kPlane, kc, candidates, &distances);
    if (config.refit && LeastSquaresPlane(inliers, &plane, &kc, &distances)) {
      kc = Canonical(PrimitiveType::kPlane, plane.cast<float>(), inliers);
      inliers = GeometricInliers(PrimitiveType::kPlane, kc, candidates);
    }
    if (!Supported(inliers, remaining, min_inliers)) return Rejected(Rejection::kSupport, why);
    if (!WidePlane(inliers)) return Rejected(Rejection::kShape, why);
    *why = Rejection::kNone;
    Store(PrimitiveType::kPlane, kc, std::move(inliers), candidates.size(), out, finalize);
    return true;
  }

  // finalize: FinalizeGeometry (box, centroids, rms); the msac ranking finishes every leading
  // hypothesis and finalizes only the one it keeps.
  // `pool_size`: the points the inliers were chosen from (the part and its border points), the
  // inlier ratio's denominator.
  void Store(PrimitiveType type, const Eigen::VectorXd& kc, std::vector<int> inliers, size_t pool_size,
             FitResult* out, bool finalize = true) const {
    out->indices = std::move(inliers);
    Primitive& p = out->primitive;
    p.type = type;
    p.coefficients = kc;
    p.inliers_world.resize(3, static_cast<Eigen::Index>(out->indices.size()));
    for (size_t j = 0; j < out->indices.size(); ++j)
      p.inliers_world.col(static_cast<Eigen::Index>(j)) = (*xyz)[out->indices[j]].getVector3fMap();
    p.inlier_ratio = static_cast<double>(out->indices.size()) / static_cast<double>(pool_size);
    if (finalize) FinalizeGeometry(&p);
  }

  // Full inliers among `remaining`, geometric refit, re-select; false when the fit is rejected.
  // Organized clouds: finite points without a normal within config.border_px pixels of the segment
  // (8-connected growth through such points only), each no farther from the sensor than the pixel
  // it grew from by more than config.border_max_step_per_m2 times that pixel's squared range: the
  // band on the far side of a depth jump is the background cut off by the segment's silhouette
  // (the table round a cone's or a fruit's base), not the segment's own edge. Normal estimation leaves a band of a few pixels
  // along every depth edge without normals; on a small cylinder that band is most of the silhouette,
  // and a fit without it sees a narrow arc and gets too small a radius.
  std::vector<int> BorderPoints(const std::vector<int>& segment) const {
    std::vector<int> border;
    if (!in->organized || config.border_px <= 0 || in->cloud->height < 2) return border;
    const int w = static_cast<int>(in->cloud->width), h = static_cast<int>(in->cloud->height);
    const double max_step = config.border_max_step_per_m2;
    const PixelRows rows(w);
    std::vector<int> frontier, next;
    const uint32_t seen = NewMarks();
    uint32_t* const marks = mark.data();  // plain pointers: see GeometricInliers
    const char* const band = near_band.data();
    for (int i : segment) marks[static_cast<size_t>(i)] = seen;
    frontier = Selected(segment, [band](int i) { return band[static_cast<size_t>(i)] != 0; });  // the others reach no band pixel
    for (int step = 0; step < config.border_px && !frontier.empty(); ++step) {
      next.clear();
      for (int i : frontier) {
        const int v = rows.Row(i), u = i - v * w;
        const double ri = max_step > 0 ? ((*xyz)[i].getVector3fMap().cast<double>() - sensor).norm() : 0;
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) {
            const int uu = u + du, vv = v + dv;
            if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
            const int j = vv * w + uu;
            if (mark[static_cast<size_t>(j)] == seen) continue;
            const auto& p = (*xyz)[j];
            if (!std::isfinite(p.x) || has_normal[static_cast<size_t>(j)]) continue;
            // Not behind the pixel it grows from: the far side of a depth jump.
            if (max_step > 0 && (p.getVector3fMap().cast<double>() - sensor).norm() - ri > max_step * ri * ri) continue;
            mark[static_cast<size_t>(j)] = seen;
            next.push_back(j);
            border.push_back(j);
          }
      }
      frontier.swap(next);
    }
    std::sort(border.begin(), border.end());
    return border;
  }

  // The points a curved model's first refit reads: with config.refit_first_with_normals, only the
  // inliers that have a normal (the ones the normal test vetted), gathered in `with_normals`, when
  // they are at least half of them; otherwise all. A border point (BorderPoints) is accepted on
  // its distance alone, and the band of a start that is too thin takes border points of the next
  // face: a pot's flat top, at its rim, lies within the band of a cylinder 2 cm too thin, and
  // those few points (15 of 494 in one kitchen view), at the end of a 120 degree arc, hold the
  // least-squares radius there (the pot, r = 0.1 m, refitted to 0.081 -> 0.087 -> 0.091 m in two
  // rounds). The later rounds read every inlier again. On a small cylinder most inliers are border
  // points, and its normal-bearing arc alone is too narrow to refit: those keep all their points
  // from the start.
  const std::vector<int>& FirstRefitPoints(const std::vector<int>& inliers, std::vector<int>* with_normals) const {
    if (!config.refit_first_with_normals) return inliers;
    with_normals->clear();
    const uint8_t* const normal = has_normal.data();
    AppendSelected(inliers, [normal](int i) { return normal[static_cast<size_t>(i)] != 0; }, with_normals);
    return 2 * with_normals->size() >= inliers.size() ? *with_normals : inliers;
  }

  // `candidates`: `remaining` plus the segment's border points without normals (see BorderPoints).
  bool Finish(PrimitiveType type, const Eigen::VectorXf& k, const std::vector<int>& remaining,
              const std::vector<int>& candidates, int min_inliers, FitResult* out, Rejection* why,
              bool finalize = true) const {
    if (!Valid(type, k)) return Rejected(Rejection::kShape, why);
    // Only a cylinder's and a cone's canonical form depends on the inliers (the axis extent, the
    // nappe): PCL's normal-weighted inliers are selected for those alone, by NormalWeightedInliers
    // (the same inliers as PCL's selectWithinDistance, with the limits the PCL models were given).
    std::vector<int> first;
    if (type == PrimitiveType::kCylinder || type == PrimitiveType::kCone)
      first = NormalWeightedInliers(type, *xyz, *in->normals, k, remaining, config.distance_threshold_m,
                                    config.normal_distance_weight, axial_limits);
    Eigen::VectorXd kc = Canonical(type, k, first);
    std::vector<double> distances;  // planes: the inliers' distances to kc
    std::vector<int> inliers = GeometricInliers(type, kc, candidates, &distances);
    std::vector<int> with_normals;  // FirstRefitPoints' list
    if (config.refit)
      for (int round = 0; round < kRefitRounds; ++round) {
        if (type == PrimitiveType::kPlane) {
          Eigen::Vector4d plane;
          if (!LeastSquaresPlane(inliers, &plane, &kc, &distances)) break;
          kc = Canonical(type, plane.cast<float>(), inliers);
        } else if (!GeometricRefit(type, round == 0 ? FirstRefitPoints(inliers, &with_normals) : inliers, &kc)) {
          break;
        }
        inliers = GeometricInliers(type, kc, candidates, &distances);
      }
    if (!Supported(inliers, remaining, min_inliers)) return Rejected(Rejection::kSupport, why);
    kc = Canonical(type, kc.cast<float>(), inliers);  // re-centre the cylinder on its inliers
    if (!kc.allFinite() || !PlausibleShape(type, kc, inliers)) return Rejected(Rejection::kShape, why);
    *why = Rejection::kNone;
    Store(type, kc, std::move(inliers), candidates.size(), out, finalize);
    return true;
  }
};

FitCounts& FitCounts::operator+=(const FitCounts& o) {
  for (int t = 0; t < kTypes; ++t) {
    finished[t] += o.finished[t];
    rejected_support[t] += o.rejected_support[t];
    rejected_shape[t] += o.rejected_shape[t];
    kept[t] += o.kept[t];
  }
  return *this;
}

PrimitiveFitter::PrimitiveFitter(const PreprocessedCloud& cloud, const Eigen::Vector3d& sensor_position_world,
                                 const FitConfig& config)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.config = config;
  m.score_rule.msac = config.scoring == "msac";
  m.score_rule.distance_threshold_m = static_cast<float>(config.distance_threshold_m);
  m.score_rule.normal_distance_weight = static_cast<float>(config.normal_distance_weight);
  m.score_rule.min_cos = static_cast<float>(std::cos(config.max_normal_angle_deg * kDegToRad));
  m.sampled_cones = config.cone_start != "normals" || !m.score_rule.msac;  // normal_weighted ranking: sampled only
  m.direct_cones = m.score_rule.msac && config.cone_start != "sampled";
  m.sampled_cylinders = config.cylinder_start != "normals" || !m.score_rule.msac;
  m.direct_cylinders = m.score_rule.msac && config.cylinder_start != "sampled";
  m.sensor = sensor_position_world;
  m.axial_limits = {config.min_radius_m, config.max_radius_m, config.min_cone_half_angle_deg * kDegToRad,
                    config.max_cone_half_angle_deg * kDegToRad};
  m.in = &cloud;
  m.xyz.reset(new pcl::PointCloud<pcl::PointXYZ>);
  if (!cloud.cloud || !cloud.normals) return;
  const size_t n = cloud.cloud->size();
  m.xyz->points.resize(n);  // (0, 0, 0) and the fourth coordinate 1, as PointXYZ(x, y, z) has it
  m.band_of.resize(n);
  m.usable.resize(n);
  m.has_normal.resize(n);
  // Plain pointers and locals: through the members, the loop reloaded them at every point.
  const LabelledPoint* const in_points = cloud.cloud->points.data();
  const pcl::Normal* const in_normals = cloud.normals->points.data();
  pcl::PointXYZ* const out_points = m.xyz->points.data();
  double* const bands = m.band_of.data();
  uint8_t* const usable = m.usable.data();
  uint8_t* const has_normal = m.has_normal.data();
  // Each point's copy, band and flags; with SSE2 two points at a time, the bands in double pairs
  // (Band's operations in its order in each lane, Eigen's squared norm (x + y) + z) and the
  // finite tests as x - x == 0 in float lanes (false for NaN and infinity alike).
  size_t first = 0;  // the points from here on take the scalar loop
#if defined(__SSE2__)
  {
    using pairs::V;
    const V threshold = pairs::All(config.distance_threshold_m), per_m2 = pairs::All(config.distance_threshold_per_m2);
    const V ex = pairs::All(m.sensor[0]), ey = pairs::All(m.sensor[1]), ez = pairs::All(m.sensor[2]);
    const __m128 xyz = _mm_castsi128_ps(_mm_setr_epi32(-1, -1, -1, 0)), w1 = _mm_setr_ps(0.f, 0.f, 0.f, 1.f);
    auto finite = [](__m128 v) { return _mm_movemask_ps(lanes::Finite(v)); };
    for (; first + 2 <= n; first += 2) {
      const size_t i = first;
      const __m128 p0 = _mm_loadu_ps(&in_points[i].x), p1 = _mm_loadu_ps(&in_points[i + 1].x);
      _mm_storeu_ps(&out_points[i].x, _mm_or_ps(_mm_and_ps(p0, xyz), w1));  // (x, y, z, 1)
      _mm_storeu_ps(&out_points[i + 1].x, _mm_or_ps(_mm_and_ps(p1, xyz), w1));
      V x, y, z;
      pairs::FromFloats(p0, p1, &x, &y, &z);
      const V d2 = pairs::SquaredNorm(_mm_sub_pd(x, ex), _mm_sub_pd(y, ey), _mm_sub_pd(z, ez));
      _mm_storeu_pd(&bands[i], _mm_add_pd(threshold, _mm_mul_pd(per_m2, d2)));
      const __m128 n0 = _mm_loadu_ps(&in_normals[i].normal_x), n1 = _mm_loadu_ps(&in_normals[i + 1].normal_x);
      const int fp0 = finite(p0), fp1 = finite(p1), fn0 = finite(n0), fn1 = finite(n1);
      usable[i] = (fp0 & 7) == 7 && (fn0 & 1);
      usable[i + 1] = (fp1 & 7) == 7 && (fn1 & 1);
      has_normal[i] = (fn0 & 7) == 7;
      has_normal[i + 1] = (fn1 & 7) == 7;
    }
  }
#endif
  for (size_t i = first; i < n; ++i) {
    const LabelledPoint& p = in_points[i];
    pcl::PointXYZ& q = out_points[i];
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    bands[i] = m.Band(q.getVector3fMap().cast<double>());
    usable[i] = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(in_normals[i].normal_x);
    has_normal[i] = in_normals[i].getNormalVector3fMap().allFinite();  // as the converted normal's test
  }
  m.xyz->width = static_cast<uint32_t>(m.xyz->size());
  m.xyz->height = 1;
  if (cloud.organized && config.border_px > 0 && cloud.cloud->height >= 2) {
    // Each border point (finite, without a normal) marks its 3 x 3 pixels: a dilation of the
    // border points, as an OR over each pixel's column of three and then along the row (no branch
    // per pixel; the same marks as marking each border point's neighbours).
    const int width = static_cast<int>(cloud.cloud->width), height = static_cast<int>(cloud.cloud->height);
    const size_t wd = static_cast<size_t>(width);
    std::vector<char> border(n);
    for (size_t i = 0; i < n; ++i) border[i] = std::isfinite(in_points[i].x) & !has_normal[i];
    m.near_band.assign(n, 0);
    std::vector<char> column(wd);
    for (int v = 0; v < height; ++v) {
      const char* const row = &border[static_cast<size_t>(v) * wd];
      const char* const up = v > 0 ? row - wd : row;
      const char* const down = v + 1 < height ? row + wd : row;
      for (size_t u = 0; u < wd; ++u) column[u] = static_cast<char>(up[u] | row[u] | down[u]);
      char* const near = &m.near_band[static_cast<size_t>(v) * wd];
      near[0] = static_cast<char>(column[0] | (wd > 1 ? column[1] : 0));
      for (size_t u = 1; u + 1 < wd; ++u) near[u] = static_cast<char>(column[u - 1] | column[u] | column[u + 1]);
      if (wd > 1) near[wd - 1] = static_cast<char>(column[wd - 2] | column[wd - 1]);
    }
  }
  const double w = config.normal_distance_weight;
  // Each model reads the cloud's normals with the same weight; constructed without
  // setInputCloud's full index list (indices are set per segment).
  auto add = [&](PrimitiveType type, auto model) {
    model->setInputNormals(cloud.normals);
    model->setNormalDistanceWeight(w);
    m.models.emplace_back(type, model);
    return model;
  };
  using Xyz = pcl::PointXYZ;
  using N = pcl::Normal;
  if (config.fit_planes)
    add(PrimitiveType::kPlane, std::make_shared<pcl::SampleConsensusModelNormalPlane<Xyz, N>>(m.xyz, pcl::Indices{}));
  if (config.fit_spheres)
    add(PrimitiveType::kSphere, std::make_shared<pcl::SampleConsensusModelNormalSphere<Xyz, N>>(m.xyz, pcl::Indices{}))
        ->setRadiusLimits(config.min_radius_m, config.max_radius_m);
  if (config.fit_cylinders)
    add(PrimitiveType::kCylinder, std::make_shared<pcl::SampleConsensusModelCylinder<Xyz, N>>(m.xyz, pcl::Indices{}))
        ->setRadiusLimits(m.axial_limits.min_radius_m, m.axial_limits.max_radius_m);
  if (config.fit_cones)
    add(PrimitiveType::kCone, std::make_shared<pcl::SampleConsensusModelCone<Xyz, N>>(m.xyz, pcl::Indices{}))
        ->setMinMaxOpeningAngle(m.axial_limits.min_half_angle_rad, m.axial_limits.max_half_angle_rad);
}

PrimitiveFitter::~PrimitiveFitter() = default;

std::vector<FitResult> PrimitiveFitter::Fit(const Segment& segment, int segment_id, uint64_t seed, bool curved,
                                            int min_inliers, FitCounts* counts, double curved_border_ratio,
                                            bool finalize) const {
  const Impl& m = *impl_;
  using Rejection = Impl::Rejection;
  // One finished hypothesis of `type`, rejected for `why` (kNone: it passed its finish).
  auto count_finish = [&](PrimitiveType type, Rejection why) {
    if (!counts) return;
    const auto t = static_cast<size_t>(type);
    ++counts->finished[t];
    if (why == Rejection::kSupport) ++counts->rejected_support[t];
    if (why == Rejection::kShape) ++counts->rejected_shape[t];
  };
  auto count_kept = [&](PrimitiveType type) {
    if (counts) ++counts->kept[static_cast<size_t>(type)];
  };
  // Impl::Finish on the part, counted.
  auto finish = [&](PrimitiveType type, const Eigen::VectorXf& k, const std::vector<int>& part,
                    const std::vector<int>& pool, int least, FitResult* r, bool finalize) {
    Rejection why = Rejection::kNone;
    const bool ok = m.Finish(type, k, part, pool, least, r, &why, finalize);
    count_finish(type, why);
    return ok;
  };
  if (min_inliers <= 0) min_inliers = m.config.min_inliers;
  std::vector<FitResult> results;
  if (m.models.empty()) return results;
  // Only points with finite coordinates and normals take part.
  std::vector<int> remaining;
  const uint8_t* const usable = m.usable.data();
  const unsigned size = static_cast<unsigned>(m.usable.size());
  if (size > 0)  // an index outside the cloud reads entry 0 and is dropped
    remaining = Selected(segment.indices, [usable, size](int i) {
      const bool inside = static_cast<unsigned>(i) < size;
      return inside & (usable[inside ? static_cast<size_t>(i) : 0] != 0);
    });
  std::mt19937_64 rng(SplitMix64(seed ^ SplitMix64(static_cast<uint64_t>(segment_id) + 1)));
  const std::vector<int> border = m.BorderPoints(remaining);
  // At least `ratio` (> 0) border points per point of the part as it stands: its normal-less edge
  // band, which the hypotheses' scores do not read, dominates it.
  auto edge_dominated = [&](double ratio) {
    return ratio > 0 && static_cast<double>(border.size()) >= ratio * static_cast<double>(remaining.size());
  };
  if (!curved && edge_dominated(curved_border_ratio)) curved = true;
  auto candidates = [&]() {
    std::vector<int> c = remaining;
    c.insert(c.end(), border.begin(), border.end());
    return c;
  };

  auto model_of = [&](PrimitiveType t) -> Model* {
    for (const auto& [type, model] : m.models)
      if (type == t) return model.get();
    return nullptr;
  };
  auto remove = [&](const std::vector<int>& inliers) {
    const uint32_t gone = m.NewMarks();
    uint32_t* const marks = m.mark.data();
    for (int i : inliers) marks[static_cast<size_t>(i)] = gone;
    remaining = Selected(remaining, [marks, gone](int i) { return marks[static_cast<size_t>(i)] != gone; });
  };

  // A segmenter plane whose points' normals spread round it (FitConfig::hinted_plane_max_normal_deg:
  // a wide cylinder's arc, which the segmenter's distance-only refinement grows into one plane
  // region) is fitted like any other part. The spread: the root mean square of the sines.
  auto normals_spread = [&]() {
    const double limit = m.config.hinted_plane_max_normal_deg;
    if (!(limit > 0) || remaining.empty()) return false;
    const Eigen::Vector3d a = segment.plane.head<3>().normalized();
    const pcl::Normal* const normals = m.in->normals->points.data();
    double sin2 = 0;
    for (int i : remaining) {
      const double c = normals[i].getNormalVector3fMap().cast<double>().dot(a);
      sin2 += std::max(0.0, 1.0 - c * c);
    }
    return sin2 > std::pow(std::sin(limit * kDegToRad), 2) * static_cast<double>(remaining.size());
  };
  const bool hinted = segment.hint == PrimitiveType::kPlane && !normals_spread();
  // A plane the segmenter already found: refine it instead of searching.
  if (hinted && model_of(PrimitiveType::kPlane) &&
      static_cast<int>(remaining.size()) >= min_inliers) {
    FitResult r;
    bool ok = false;
    if (m.config.hinted_planes_final) {
      Rejection why = Rejection::kNone;
      ok = m.FinishHintedPlane(segment.plane, remaining, candidates(), min_inliers, model_of(PrimitiveType::kPlane), rng,
                               &r, &why, finalize);
      count_finish(PrimitiveType::kPlane, why);
    } else {
      ok = finish(PrimitiveType::kPlane, segment.plane.cast<float>(), remaining, candidates(), min_inliers, &r, finalize);
    }
    if (ok) {
      count_kept(PrimitiveType::kPlane);
      if (m.config.hinted_planes_final) {  // nothing else is fitted here: `remaining` is not read again
        r.primitive.segment_id = segment_id;
        results.push_back(std::move(r));
        return results;
      }
      remove(r.indices);
      results.push_back(std::move(r));
    }
  }

  const double part_size = static_cast<double>(remaining.size());
  auto enough_left = [&]() {
    const int n = static_cast<int>(remaining.size());
    if (n < min_inliers) return false;
    return results.empty() || static_cast<double>(n) >= m.config.min_leftover_ratio * part_size;
  };
  while (static_cast<int>(results.size()) < m.config.max_primitives_per_segment && enough_left()) {
    const std::vector<int> subset = m.ScoringSubset(remaining, rng);
    const ScoringSet scoring = m.MakeScoringSet(subset);
    std::vector<Candidate> hypotheses;
    bool plane_explains = false;
    for (const auto& [type, model] : m.models) {
      if (type != PrimitiveType::kPlane) continue;
      Candidate c = m.Ransac(type, *model, subset, scoring, rng);
      plane_explains = c.score >= m.config.plane_accept_support;
      if (c.support > 0) hypotheses.push_back(std::move(c));
    }
    const bool try_curved =
        curved && !plane_explains && static_cast<int>(remaining.size()) >= m.config.min_curved_points;
    if (try_curved)
      for (const auto& [type, model] : m.models) {
        if (type == PrimitiveType::kPlane) continue;
        if (type == PrimitiveType::kCone && !m.sampled_cones) continue;          // cone_start: normals
        if (type == PrimitiveType::kCylinder && !m.sampled_cylinders) continue;  // cylinder_start: normals
        Candidate c = m.Ransac(type, *model, subset, scoring, rng);
        if (c.support > 0) hypotheses.push_back(std::move(c));
      }
    // Starts from all of the part's normals (ConeStart, CylinderFromNormals), scored on the same
    // subset, join the sampled hypotheses.
    if (try_curved) {  // direct_cones / direct_cylinders: msac scoring only
      auto add_direct = [&](PrimitiveType type, const Eigen::VectorXf& k) {
        if (!m.Valid(type, k)) return;
        const HypothesisScore e = m.Evaluate(type, k, scoring, 0);
        if (e.count == 0 || subset.empty()) return;
        Candidate c;
        c.type = type;
        c.from_normals = true;
        c.coefficients = k;
        c.support = static_cast<double>(e.count) / static_cast<double>(subset.size());
        c.score = e.value / static_cast<double>(subset.size());
        hypotheses.push_back(std::move(c));
      };
      std::vector<Eigen::Vector3d> p, n;  // the part's points with normals, for both starts
      if (m.direct_cones || m.direct_cylinders) m.PointsWithNormals(remaining, &p, &n);
      Eigen::VectorXf k;
      if (m.direct_cones && model_of(PrimitiveType::kCone) && m.ConeStart(p, n, &k)) add_direct(PrimitiveType::kCone, k);
      if (m.direct_cylinders && model_of(PrimitiveType::kCylinder) && m.CylinderFromNormals(p, n, &k))
        add_direct(PrimitiveType::kCylinder, k);
    }
    // The hypotheses in order of score, a more complex model's discounted per extra degree of
    // freedom: with MSAC the order decides which are finished (finish_complexity_margin), and the
    // finished fits are then selected with complexity_margin; with PCL's scores it is the selection.
    const double margin = m.config.complexity_margin;
    const double rank_margin = m.score_rule.msac ? m.config.finish_complexity_margin : margin;
    auto score = [&](const Candidate& c) { return c.score / (1.0 + rank_margin * ExtraDof(c.type)); };
    std::stable_sort(hypotheses.begin(), hypotheses.end(),
                     [&](const Candidate& a, const Candidate& b) { return score(a) > score(b); });
    const std::vector<int> pool = candidates();
    std::optional<FitResult> best;
    if (m.score_rule.msac) {
      // The hypotheses' scores rest on normals and on the points that have them; on a small
      // cylinder those are its flat-looking middle (the normal-less edge band holds the curvature)
      // and the cylinder's hypotheses carry the normals' noise. So every hypothesis is finished
      // (geometric refit over the segment and its band) and the finished fits are ranked by their
      // MSAC value, discounted by complexity_margin per extra degree of freedom (0: support
      // alone). A fit must also fit its inliers at least as
      // closely (mean weight) as every simpler finished fit fits its own: a cylinder or cone laid
      // round a box's corner takes two faces, more points than either face's plane, but far from
      // its surface; a wide cone over a cup's side and rim beats the side's cylinder the same way.
      struct Finished {
        FitResult r;
        double value = 0, mean = 0;
      };
      std::vector<Finished> done;
      const double top = hypotheses.empty() ? 0 : score(hypotheses.front());
      // Finished in any case: the leading plane, as the mean-weight rule below needs a simpler fit
      // to hold a curved one to (a cylinder laid round a box corner may lead the plane of either
      // face by more than finish_share); and, on a part that looks curved (another curved
      // hypothesis within finish_share of the best), the cone from the part's normals, whose
      // start's half-angle the smoothed normals bend by several degrees, so that its score before
      // the refit says little (gated like the others it was left unfinished on most small cones:
      // kitchen bench 64.8 -> 65.9 % finished; finished on every part instead of curved-looking
      // ones only, the same matches, the LCCP path's fit 29.7 -> 34.1 ms per frame).
      const Candidate* first_plane = nullptr;
      bool looks_curved = false;
      for (const auto& c : hypotheses) {
        if (c.type == PrimitiveType::kPlane && !first_plane) first_plane = &c;
        if (c.type != PrimitiveType::kPlane && !(c.type == PrimitiveType::kCone && c.from_normals) &&
            score(c) >= m.config.finish_share * top)
          looks_curved = true;
      }
      // On an edge-dominated part (border_finish_ratio) the scores above miss its silhouette, so
      // each type's leading hypothesis is finished as well.
      const bool finish_each_type = edge_dominated(m.config.border_finish_ratio);
      std::array<bool, FitCounts::kTypes> type_seen{};
      // skip_wider_than_part: a sphere or cylinder hypothesis wider than the whole pool (the part
      // and its border: the diagonal of their box) fails PlausibleShape's radius test unless its
      // refit shrinks it below its inliers' extent; such hypotheses are not finished.
      const double pool_extent = m.config.skip_wider_than_part ? m.BoxDiagonal(pool) : 0.0;
      auto too_wide = [&](const Candidate& c) {
        if (c.type == PrimitiveType::kSphere) return c.coefficients[3] > pool_extent;
        if (c.type == PrimitiveType::kCylinder) return c.coefficients[6] > pool_extent;
        return false;
      };
      for (const auto& c : hypotheses) {
        if (m.config.skip_wider_than_part && too_wide(c)) continue;
        const bool first_of_type = !type_seen[static_cast<size_t>(c.type)];
        type_seen[static_cast<size_t>(c.type)] = true;
        const bool always =
            &c == first_plane || (looks_curved && c.from_normals && c.type == PrimitiveType::kCone) ||
            (finish_each_type && first_of_type);
        if (score(c) < m.config.finish_share * top && !always) continue;  // too far behind to win
        Finished f;
        if (!finish(c.type, c.coefficients, remaining, pool, min_inliers, &f.r, /*finalize=*/false)) continue;
        const double v = m.MsacValue(f.r.primitive.type, f.r.primitive.coefficients, f.r.indices);
        f.mean = v / static_cast<double>(std::max<size_t>(1, f.r.indices.size()));
        f.value = v / (1.0 + margin * ExtraDof(c.type));
        done.push_back(std::move(f));
      }
      auto closest_simpler = [&](PrimitiveType type) {
        double mean = -1;
        for (const auto& g : done)
          if (ExtraDof(g.r.primitive.type) < ExtraDof(type)) mean = std::max(mean, g.mean);
        return mean;
      };
      double best_value = -1;
      for (auto& f : done) {
        if (f.mean < closest_simpler(f.r.primitive.type)) continue;
        if (f.value > best_value) {
          best_value = f.value;
          best = std::move(f.r);
        }
      }
      if (best && finalize) FinalizeGeometry(&best->primitive);
    } else {
      for (const auto& c : hypotheses) {  // the first that survives its finish
        FitResult r;
        if (!finish(c.type, c.coefficients, remaining, pool, min_inliers, &r, finalize)) continue;
        best = std::move(r);
        break;
      }
    }
    if (!best) break;
    count_kept(best->primitive.type);
    remove(best->indices);
    results.push_back(std::move(*best));
  }
  for (auto& r : results) r.primitive.segment_id = segment_id;
  return results;
}

}  // namespace primscene::perception
