#include "primscene/perception/core/primitive.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "primscene/perception/core/scatter.h"

namespace primscene::perception {

bool Obb::Contains(const Eigen::Vector3d& p, double eps_m) const {
  const Eigen::Vector3d local = rotation.transpose() * (p - centre);
  return (local.cwiseAbs().array() <= (half_extents_m.array() + eps_m)).all();
}

// Boxes closer than this count as touching (rounding in the projections).
constexpr double kTouchTolM = 1e-9;

bool Obb::Intersects(const Obb& other, double eps_m) const {
  // Ericson, Real-Time Collision Detection, 4.4.1, with the axes normalised so that near-parallel
  // edge pairs (tiny cross products) are skipped instead of giving false separations.
  const Eigen::Vector3d ea = half_extents_m.array() + eps_m;
  const Eigen::Vector3d eb = other.half_extents_m.array() + eps_m;
  const Eigen::Matrix3d& A = rotation;
  const Eigen::Matrix3d& B = other.rotation;
  const Eigen::Vector3d t = other.centre - centre;
  auto separated = [&](Eigen::Vector3d axis) {
    const double n = axis.norm();
    if (n < 1e-9) return false;  // degenerate axis: covered by the face axes
    axis /= n;
    const double ra = ea.x() * std::abs(A.col(0).dot(axis)) + ea.y() * std::abs(A.col(1).dot(axis)) +
                      ea.z() * std::abs(A.col(2).dot(axis));
    const double rb = eb.x() * std::abs(B.col(0).dot(axis)) + eb.y() * std::abs(B.col(1).dot(axis)) +
                      eb.z() * std::abs(B.col(2).dot(axis));
    // Not "within reach" separates: a box with a NaN centre, extent or axis meets nothing.
    return !(std::abs(t.dot(axis)) <= ra + rb + kTouchTolM);
  };
  for (int i = 0; i < 3; ++i) {
    if (separated(A.col(i))) return false;
    if (separated(B.col(i))) return false;
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (separated(A.col(i).cross(B.col(j)))) return false;
  return true;
}

namespace {

// The PCA box of `points` (non-empty) about their `mean`: a pass for the scatter, one for the
// extents; `visit(x)` sees each point (as double) in the second pass, so a caller can fold its
// own per-point sums into it instead of reading the points again.
template <typename Visit>
Obb BoxAbout(const Eigen::Matrix3Xf& points, const Eigen::Vector3d& mean, Visit&& visit) {
  Obb box;
  const Eigen::Index n = points.cols();
  Eigen::Matrix3d cov = WeightedScatter(
      static_cast<size_t>(n), mean,
      [&](size_t j) { return Eigen::Vector3d(points.col(static_cast<Eigen::Index>(j)).cast<double>()); },
      [](size_t) { return 1.0; });
  cov /= static_cast<double>(n);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Matrix3d R;
  // Eigen sorts ascending; put the largest first, and make the frame right-handed.
  R.col(0) = eig.eigenvectors().col(2);
  R.col(1) = eig.eigenvectors().col(1);
  R.col(2) = R.col(0).cross(R.col(1)).normalized();
  const Eigen::Matrix3d Rt = R.transpose();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::Vector3d x = points.col(j).cast<double>();
    const Eigen::Vector3d local = Rt * (x - mean);
    lo = lo.cwiseMin(local);
    hi = hi.cwiseMax(local);
    visit(x);
  }
  box.rotation = R;
  box.centre = mean + R * (0.5 * (lo + hi));
  box.half_extents_m = 0.5 * (hi - lo);
  box.variance_m2 = Eigen::Vector3d(eig.eigenvalues()[2], eig.eigenvalues()[1], eig.eigenvalues()[0]).cwiseMax(0.0);
  return box;
}

// The mean of the points, summed in order (as every centroid here).
Eigen::Vector3d Mean(const Eigen::Matrix3Xf& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (Eigen::Index j = 0; j < points.cols(); ++j) mean += points.col(j).cast<double>();
  return mean / static_cast<double>(points.cols());
}

// A cylinder or cone with its 7 coefficients.
bool Axial(PrimitiveType type, const Eigen::VectorXd& k) {
  return (type == PrimitiveType::kCylinder || type == PrimitiveType::kCone) && k.size() == CoefficientCount(type);
}

// The range [lo, hi] of points' positions along an axial model's axis, one point at a time.
struct AxialSpan {
  explicit AxialSpan(const Eigen::VectorXd& k) : o(k.head<3>()), a(k.segment<3>(3)) {}
  void Add(const Eigen::Vector3d& x) {
    const double t = (x - o).dot(a);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  Eigen::Vector3d o, a;
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
};

// GeometricCentroid from the inliers' mean and, for a cylinder or cone, the range [lo, hi] of
// their positions along the axis.
Eigen::Vector3d CentroidFrom(PrimitiveType type, const Eigen::VectorXd& k, const Eigen::Vector3d& mean, double lo,
                             double hi) {
  if (k.size() != CoefficientCount(type) || k.size() == 0) return mean;
  switch (type) {
    case PrimitiveType::kSphere: return k.head<3>();
    case PrimitiveType::kPlane: {
      const Eigen::Vector3d n = k.head<3>();
      return mean - (n.dot(mean) + k[3]) * n;
    }
    case PrimitiveType::kCylinder:
    case PrimitiveType::kCone: return k.head<3>() + 0.5 * (lo + hi) * k.segment<3>(3);
    default: return mean;
  }
}

}  // namespace

Obb Obb::FromPoints(const Eigen::Matrix3Xf& points) {
  if (points.cols() == 0) return Obb();
  return BoxAbout(points, Mean(points), [](const Eigen::Vector3d&) {});
}

int CoefficientCount(PrimitiveType type) {
  switch (type) {
    case PrimitiveType::kPlane: return 4;
    case PrimitiveType::kCylinder: return 7;
    case PrimitiveType::kSphere: return 4;
    case PrimitiveType::kCone: return 7;
    default: return 0;
  }
}

double Primitive::Radius() const {
  if (type == PrimitiveType::kCylinder && coefficients.size() == 7) return coefficients[6];
  if (type == PrimitiveType::kSphere && coefficients.size() == 4) return coefficients[3];
  return 0;
}

Eigen::Vector3d Primitive::Axis() const {
  if ((type == PrimitiveType::kCylinder || type == PrimitiveType::kCone) && coefficients.size() == 7)
    return coefficients.segment<3>(3);
  if (type == PrimitiveType::kPlane && coefficients.size() == 4) return coefficients.head<3>();
  return Eigen::Vector3d::Zero();
}

double DistanceToModel(PrimitiveType type, const Eigen::VectorXd& k, const Eigen::Vector3d& p) {
  return ModelDistance(type, k)(p);
}

double RmsDistance(PrimitiveType type, const Eigen::VectorXd& k, const Eigen::Matrix3Xf& points) {
  if (points.cols() == 0) return 0;
  const ModelDistance distance(type, k);
  double sq = 0;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const double d = distance(points.col(i).cast<double>());
    sq += d * d;
  }
  return std::sqrt(sq / static_cast<double>(points.cols()));
}

ModelDistance::ModelDistance(PrimitiveType type, const Eigen::VectorXd& k)
    : type_(type), valid_(k.size() == CoefficientCount(type) && k.size() > 0) {
  if (!valid_) return;
  switch (type) {
    case PrimitiveType::kPlane:
      a_ = k.head<3>();
      s_ = k[3];
      break;
    case PrimitiveType::kSphere:
      a_ = k.head<3>();
      s_ = k[3];
      break;
    case PrimitiveType::kCylinder:
      a_ = k.head<3>();
      b_ = k.segment<3>(3);
      s_ = k[6];
      break;
    case PrimitiveType::kCone:
      a_ = k.head<3>();
      b_ = k.segment<3>(3);
      cos_h_ = std::cos(k[6]);
      sin_h_ = std::sin(k[6]);
      break;
    default:
      valid_ = false;
  }
}

Eigen::Vector3d GeometricCentroid(PrimitiveType type, const Eigen::VectorXd& k, const Eigen::Matrix3Xf& inliers) {
  const bool axial = Axial(type, k);
  if (inliers.cols() == 0) return axial ? Eigen::Vector3d(k.head<3>()) : CentroidFrom(type, k, Eigen::Vector3d::Zero(), 0, 0);
  if (!axial) return CentroidFrom(type, k, Mean(inliers), 0, 0);
  AxialSpan span(k);
  for (Eigen::Index i = 0; i < inliers.cols(); ++i) span.Add(inliers.col(i).cast<double>());
  return CentroidFrom(type, k, Mean(inliers), span.lo, span.hi);
}

// The box, both centroids and the RMS distance in three passes over the inliers: their mean
// (the visual centroid and the box's centre of scatter), the scatter, and one pass for the box's
// extents, the RMS sum and the axial range, each summed in the order of the separate functions.
void FinalizeGeometry(Primitive* p) {
  const Eigen::Matrix3Xf& points = p->inliers_world;
  if (points.cols() == 0) {
    p->obb = Obb();
    p->visual_centroid = Eigen::Vector3d::Zero();
    p->geometric_centroid = GeometricCentroid(p->type, p->coefficients, points);
    p->rms_error_m = 0;
    return;
  }
  const Eigen::Vector3d mean = Mean(points);
  const ModelDistance distance(p->type, p->coefficients);
  const bool axial = Axial(p->type, p->coefficients);
  AxialSpan span(axial ? p->coefficients : Eigen::VectorXd::Zero(7));
  double sq = 0;
  // The box pass with the model's distance for its type, chosen once, not at every point (kNone:
  // no valid model, ModelDistance's own dispatch, every distance infinite).
  auto box_with = [&](auto type) {
    constexpr PrimitiveType kType = decltype(type)::value;
    return BoxAbout(points, mean, [&](const Eigen::Vector3d& x) {
      double d;
      if constexpr (kType == PrimitiveType::kNone) d = distance(x);
      else d = distance.At<kType>(x);
      sq += d * d;
      if constexpr (kType == PrimitiveType::kCylinder || kType == PrimitiveType::kCone) span.Add(x);
    });
  };
  using P = PrimitiveType;
  switch (distance.valid() ? p->type : P::kNone) {
    case P::kPlane: p->obb = box_with(std::integral_constant<P, P::kPlane>()); break;
    case P::kSphere: p->obb = box_with(std::integral_constant<P, P::kSphere>()); break;
    case P::kCylinder: p->obb = box_with(std::integral_constant<P, P::kCylinder>()); break;
    case P::kCone: p->obb = box_with(std::integral_constant<P, P::kCone>()); break;
    default: p->obb = box_with(std::integral_constant<P, P::kNone>());
  }
  p->visual_centroid = mean;
  p->geometric_centroid = CentroidFrom(p->type, p->coefficients, mean, span.lo, span.hi);
  p->rms_error_m = std::sqrt(sq / static_cast<double>(points.cols()));
}

}  // namespace primscene::perception
