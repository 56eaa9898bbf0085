#include "primscene/perception/graph/scene_graph.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "primscene/perception/core/config.h"

namespace primscene::perception {
namespace {

std::array<Eigen::Vector3d, 8> Corners(const Obb& b) {
  std::array<Eigen::Vector3d, 8> c;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d s((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
    c[i] = b.centre + b.rotation * s.cwiseProduct(b.half_extents_m);
  }
  return c;
}

// Half extent of the box's projection on a world axis.
double Reach(const Obb& b, const Eigen::Vector3d& axis) {
  return b.half_extents_m.x() * std::abs(b.rotation.col(0).dot(axis)) +
         b.half_extents_m.y() * std::abs(b.rotation.col(1).dot(axis)) +
         b.half_extents_m.z() * std::abs(b.rotation.col(2).dot(axis));
}

using Poly = std::vector<Eigen::Vector2d>;

double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// Andrew's monotone chain; collinear points dropped.
Poly Hull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  if (p.size() < 3) return p;
  Poly h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && Cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && Cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

// Strict overlap of two convex polygons (separating-axis test); degenerate hulls (segments,
// points) are handled by also testing their direction and its normal.
bool Overlap2d(const Poly& a, const Poly& b) {
  std::vector<Eigen::Vector2d> axes;
  for (const Poly* q : {&a, &b}) {
    for (size_t i = 0; i < q->size(); ++i) {
      const Eigen::Vector2d e = (*q)[(i + 1) % q->size()] - (*q)[i];
      if (e.norm() > 1e-12) {
        axes.emplace_back(-e.y(), e.x());
        axes.push_back(e);
      }
    }
  }
  axes.emplace_back(1, 0);
  axes.emplace_back(0, 1);
  for (const auto& ax : axes) {
    double a0 = std::numeric_limits<double>::infinity(), a1 = -a0, b0 = a0, b1 = -a0;
    for (const auto& p : a) a0 = std::min(a0, ax.dot(p)), a1 = std::max(a1, ax.dot(p));
    for (const auto& p : b) b0 = std::min(b0, ax.dot(p)), b1 = std::max(b1, ax.dot(p));
    if (a1 <= b0 || b1 <= a0) return false;
  }
  return true;
}

Poly Footprint(const Obb& b) {
  std::vector<Eigen::Vector2d> p;
  for (const auto& c : Corners(b)) p.push_back(c.head<2>());
  return Hull(p);
}

}  // namespace

void Read(ConfigReader& r, SceneGraphConfig* c) {
  r.Read("eps_m", &c->eps_m, 0.0);
  r.Read("horizontal_tolerance_rad", &c->horizontal_tolerance_rad, 0.0, M_PI / 2);
  r.Read("floor_min_area_m2", &c->floor_min_area_m2, 0.0);
}

std::vector<std::string> Validate(const SceneGraphConfig& c) {
  std::vector<std::string> errors;
  if (!(c.eps_m >= 0)) errors.push_back("graph.eps_m must be >= 0");
  if (!(c.horizontal_tolerance_rad >= 0 && c.horizontal_tolerance_rad <= M_PI / 2))
    errors.push_back("graph.horizontal_tolerance_rad must be in [0, pi/2]");
  if (!(c.floor_min_area_m2 >= 0)) errors.push_back("graph.floor_min_area_m2 must be >= 0");
  return errors;
}

bool IsHorizontalPlane(const Primitive& p, double tolerance_rad) {
  if (p.type != PrimitiveType::kPlane || p.coefficients.size() != 4) return false;
  const Eigen::Vector3d n = p.PlaneNormal();
  if (n.norm() < 1e-9) return false;
  return std::abs(n.normalized().z()) >= std::cos(tolerance_rad);
}

int SelectFloor(const std::vector<Primitive>& primitives, double tolerance_rad, double min_area_m2) {
  int best = -1;
  double best_h = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < primitives.size(); ++i) {
    const Primitive& p = primitives[i];
    if (!IsHorizontalPlane(p, tolerance_rad)) continue;
    Eigen::Vector3d h = p.obb.half_extents_m;
    std::sort(h.data(), h.data() + 3);
    if (4.0 * h[1] * h[2] < min_area_m2) continue;
    const double height = p.geometric_centroid.z();
    if (height < best_h) {
      best_h = height;
      best = static_cast<int>(i);
    }
  }
  return best;
}

bool RestsOn(const Primitive& supported, const Primitive& plane, double eps_m) {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const double top = plane.obb.centre.z() + Reach(plane.obb, up);
  const double bottom = supported.obb.centre.z() - Reach(supported.obb, up);
  const double high = supported.obb.centre.z() + Reach(supported.obb, up);
  if (std::abs(bottom - top) > eps_m || high <= top) return false;
  return Overlap2d(Footprint(supported.obb), Footprint(plane.obb));
}

SceneGraph SceneGraph::Build(const std::vector<Primitive>& primitives, const SceneGraphConfig& config) {
  SceneGraph g;
  const int n = static_cast<int>(primitives.size());
  g.ids_.resize(n);
  g.types_.resize(n);
  g.adjacency_.assign(n, {});
  for (int i = 0; i < n; ++i) {
    g.ids_[i] = primitives[i].id;
    g.types_[i] = primitives[i].type;
  }
  // Sweep and prune on the x extent of the eps-extended boxes.
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX();
  std::vector<double> lo(n), hi(n);
  for (int i = 0; i < n; ++i) {
    // Obb::Intersects grows each box along its own axes, so its x reach grows by more than eps.
    Obb grown = primitives[i].obb;
    grown.half_extents_m.array() += config.eps_m;
    const double r = Reach(grown, ex);
    lo[i] = primitives[i].obb.centre.x() - r;
    hi[i] = primitives[i].obb.centre.x() + r;
  }
  // A box that is not finite (a primitive with a NaN inlier) meets nothing: it is left out of the
  // sweep, whose order a NaN reach would break.
  std::vector<int> order;
  for (int i = 0; i < n; ++i)
    if (std::isfinite(lo[i]) && std::isfinite(hi[i])) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return lo[a] < lo[b] || (lo[a] == lo[b] && a < b); });
  std::vector<int> active;
  for (int i : order) {
    active.erase(std::remove_if(active.begin(), active.end(), [&](int j) { return hi[j] < lo[i]; }), active.end());
    for (int j : active)
      if (primitives[i].obb.Intersects(primitives[j].obb, config.eps_m)) {
        g.adjacency_[i].push_back(j);
        g.adjacency_[j].push_back(i);
      }
    active.push_back(i);
  }
  for (auto& a : g.adjacency_) std::sort(a.begin(), a.end());

  g.root_ = SelectFloor(primitives, config.horizontal_tolerance_rad, config.floor_min_area_m2);
  // Support: only horizontal planes support, and only primitives touching them (neighbours).
  for (int s = 0; s < n; ++s) {
    if (!IsHorizontalPlane(primitives[s], config.horizontal_tolerance_rad)) continue;
    for (int a : g.adjacency_[s])
      if (RestsOn(primitives[a], primitives[s], config.eps_m)) g.supports_.push_back({a, s});
  }
  std::sort(g.supports_.begin(), g.supports_.end(), [](const SupportRelation& a, const SupportRelation& b) {
    return a.supported < b.supported || (a.supported == b.supported && a.support < b.support);
  });
  return g;
}

std::vector<std::pair<int, int>> SceneGraph::Edges() const {
  std::vector<std::pair<int, int>> e;
  for (int a = 0; a < size(); ++a)
    for (int b : adjacency_[a])
      if (a < b) e.emplace_back(a, b);
  return e;
}

std::vector<int> SceneGraph::SupportsOf(int node) const {
  std::vector<int> out;
  for (const auto& s : supports_)
    if (s.supported == node) out.push_back(s.support);
  return out;
}

std::vector<int> SceneGraph::SupportedBy(int node) const {
  std::vector<int> out;
  for (const auto& s : supports_)
    if (s.support == node) out.push_back(s.supported);
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::vector<int>> SceneGraph::ConnectedComponents() const {
  std::vector<int> comp(size(), -1);
  std::vector<std::vector<int>> out;
  for (int s = 0; s < size(); ++s) {
    if (comp[s] >= 0) continue;
    std::vector<int> members, stack{s};
    comp[s] = static_cast<int>(out.size());
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      members.push_back(v);
      for (int w : adjacency_[v])
        if (comp[w] < 0) {
          comp[w] = comp[s];
          stack.push_back(w);
        }
    }
    std::sort(members.begin(), members.end());
    out.push_back(std::move(members));
  }
  return out;
}

nlohmann::json SceneGraph::ToJson() const {
  nlohmann::json j;
  j["root"] = root_ >= 0 ? nlohmann::json(ids_[root_]) : nlohmann::json(nullptr);
  j["nodes"] = nlohmann::json::array();
  for (int i = 0; i < size(); ++i)
    j["nodes"].push_back({{"id", ids_[i]}, {"type", ToString(types_[i])}, {"root", i == root_}});
  j["edges"] = nlohmann::json::array();
  for (const auto& [a, b] : Edges()) j["edges"].push_back({ids_[a], ids_[b]});
  j["supports"] = nlohmann::json::array();
  for (const auto& s : supports_) j["supports"].push_back({{"supported", ids_[s.supported]}, {"support", ids_[s.support]}});
  return j;
}

std::string SceneGraph::ToDot() const {
  std::ostringstream o;
  o << "graph scene {\n";
  for (int i = 0; i < size(); ++i)
    o << "  p" << ids_[i] << " [label=\"" << ToString(types_[i]) << " " << ids_[i] << "\""
      << (i == root_ ? ", shape=box, style=bold" : "") << "];\n";
  for (const auto& [a, b] : Edges()) o << "  p" << ids_[a] << " -- p" << ids_[b] << ";\n";
  for (const auto& s : supports_)
    o << "  p" << ids_[s.supported] << " -- p" << ids_[s.support] << " [style=dashed, dir=forward, label=\"on\"];\n";
  o << "}\n";
  return o.str();
}

}  // namespace primscene::perception
