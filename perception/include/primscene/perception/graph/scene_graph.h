// Scene graph of the first paper, section III-B. Nodes are primitives. The root is the floor
// plane, eq. (3): rho = argmin_{p in S} height(p) over the horizontal planes S (here: planes whose
// normal is within horizontal_tolerance_rad of world up, +z, or down; height = z of the plane's
// geometric centroid). An edge joins two primitives iff their oriented bounding boxes intersect,
// eq. (4), each box extended by eps_m "to account for perceptual inaccuracies" — so two boxes
// whose gap is below 2 * eps_m are joined (Obb::Intersects(other, eps_m)).
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "primscene/perception/core/primitive.h"

namespace primscene {
class ConfigReader;
}

namespace primscene::perception {

// graph: scene-graph construction.
struct SceneGraphConfig {
  double eps_m = 0.05;                      // OBB extension for edges and support contact [m], >= 0 (paper: 5 cm)
  double horizontal_tolerance_rad = 0.1745;  // max angle between a horizontal plane's normal and +-z [rad], [0, pi/2]
  double floor_min_area_m2 = 0.0;           // root candidates need 4*h0*h1 of their OBB >= this [m^2], >= 0 (0 = eq. 3 as written)
};
// Reads the keys above from `reader` (the graph section); throws ConfigError.
void Read(ConfigReader& reader, SceneGraphConfig* config);
std::vector<std::string> Validate(const SceneGraphConfig& config);

// `supported` rests on the horizontal plane `support`: the lowest corner of supported's OBB is
// within eps_m of the highest corner of support's OBB, supported's OBB reaches above that plane,
// and the two boxes' footprints (convex hulls of their corners projected on xy) overlap.
struct SupportRelation {
  int supported = -1;  // node index
  int support = -1;    // node index of a horizontal plane
};

class SceneGraph {
 public:
  SceneGraph() = default;
  // Node i is primitives[i]. Candidate pairs come from a sweep over the boxes' x extents, so the
  // cost is O(n log n + pairs), not n^2 separating-axis tests.
  static SceneGraph Build(const std::vector<Primitive>& primitives, const SceneGraphConfig& config);

  int size() const { return static_cast<int>(ids_.size()); }
  int root() const { return root_; }                  // node index of the floor plane, -1 if none
  int id(int node) const { return ids_[node]; }       // the primitive's id
  PrimitiveType type(int node) const { return types_[node]; }
  const std::vector<int>& Neighbours(int node) const { return adjacency_[node]; }  // ascending
  std::vector<std::pair<int, int>> Edges() const;     // (a, b), a < b, ascending
  const std::vector<SupportRelation>& Supports() const { return supports_; }  // ascending (supported, support)
  std::vector<int> SupportsOf(int node) const;        // planes that `node` rests on
  std::vector<int> SupportedBy(int node) const;       // primitives resting on plane `node`
  // Connected components, each ascending, ordered by their smallest node.
  std::vector<std::vector<int>> ConnectedComponents() const;

  // {"root": id|null, "nodes": [{"id", "type", "root"}], "edges": [[id, id]], "supports":
  //  [{"supported": id, "support": id}]} — primitive ids, not node indices.
  nlohmann::json ToJson() const;
  // GraphViz: undirected edges for eq. (4), dashed arrows for support, the root drawn as a box.
  std::string ToDot() const;

 private:
  std::vector<int> ids_;
  std::vector<PrimitiveType> types_;
  std::vector<std::vector<int>> adjacency_;
  std::vector<SupportRelation> supports_;
  int root_ = -1;
};

// True for a plane whose unit normal is within tolerance_rad of +z or -z.
bool IsHorizontalPlane(const Primitive& p, double tolerance_rad);
// Eq. (3): index of the lowest horizontal plane (OBB area >= min_area_m2), -1 when there is none.
int SelectFloor(const std::vector<Primitive>& primitives, double tolerance_rad, double min_area_m2 = 0.0);
// The support test of SupportRelation for one pair.
bool RestsOn(const Primitive& supported, const Primitive& plane, double eps_m);

}  // namespace primscene::perception
