// ExtractSupervoxels: PCL 1.13's SupervoxelClustering (segmentation/impl/supervoxel_clustering.hpp,
// octree/impl/octree_pointcloud*.hpp) step for step over flat arrays. What must match PCL, and how:
// - Voxels: the adjacency octree's box is the points' bounding box, centred in a cube of 2^depth
//   voxels (OctreePointCloud::getKeyBitSize); a point's key is floor((p - min) / resolution) in
//   double. Voxels are numbered in the octree's depth-first leaf order, which is the Morton order
//   of their keys with x the most significant bit of each level. Centroids, colours and normals
//   are float sums in input order, divided as PCL divides them.
// - Neighbours: the 27 keys around a voxel (itself included), dx, dy, dz from -1 to 1.
// - Seeds: PCL's seed octree grows its box point by point from the first voxel centroid
//   (adoptBoundingBoxToPoint); the centres of its occupied cells, in depth-first order, each pick
//   their nearest voxel centroid, kept when more than PCL's min_points centroids lie within half a
//   seed spacing. These searches, and the refinement's reseeding, use PCL's own kd-tree over the
//   same centroid cloud, so that a tie in distance (common when reseeding: a two-voxel
//   supervoxel's centroid lies halfway between them) goes the same way.
// - Expansion: 1.8 x seed / voxel resolution minus one rounds; in each, every supervoxel in label
//   order claims the neighbours of its voxels (in voxel order) that are nearer to its centroid
//   than to their owner's (voxelDataDistance), then the emptied ones go and the others' centroids
//   are recomputed. The first round measures from a zero centroid, as PCL's does. A voxel two
//   seeds chose stays in the first seed's voxel set too (PCL's std::set) without being owned.
// - Refinement (refineSupervoxels(2)): twice, every voxel's normal from a plane through its
//   supervoxel's part of its neighbourhood, then each supervoxel restarts from the voxel nearest
//   its centroid and grows again from that centroid.
#include "primscene/perception/segment/supervoxels.h"

#include <pcl/common/point_tests.h>
#include <pcl/features/normal_3d.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

namespace primscene::perception {
namespace {

constexpr float kFloatEps = std::numeric_limits<float>::epsilon();  // PCL's minValue
constexpr unsigned kMaxDepth = 21;  // 3 x 21 key bits in a 64-bit Morton code

using Key = std::array<uint32_t, 3>;

// An octree's geometry as OctreePointCloud keeps it.
struct OctreeBox {
  double min[3] = {0, 0, 0}, max[3] = {0, 0, 0};
  double resolution = 1;
  unsigned depth = 0;

  Key KeyOf(const float p[3]) const {
    Key k;
    for (int a = 0; a < 3; ++a) k[a] = static_cast<uint32_t>((p[a] - min[a]) / resolution);
    return k;
  }
  uint32_t MaxKey() const { return (1u << depth) - 1u; }

  // getKeyBitSize on an empty octree: the depth whose cube covers the box, the box centred in it.
  void Fit() {
    uint32_t max_voxels = 2;
    for (int a = 0; a < 3; ++a)
      max_voxels = std::max(max_voxels, static_cast<uint32_t>(std::ceil((max[a] - min[a] - kFloatEps) / resolution)));
    depth = static_cast<unsigned>(std::min<double>(32, std::ceil(std::log2(max_voxels) - kFloatEps)));
    const double side = static_cast<double>(1u << depth) * resolution;
    for (int a = 0; a < 3; ++a) {
      const double oversize = (side - (max[a] - min[a])) / 2.0;
      if (oversize > kFloatEps) {
        min[a] -= oversize;
        max[a] += oversize;
      }
    }
  }

  // adoptBoundingBoxToPoint: the first point centres a two-voxel cube; a point outside doubles
  // the cube towards it until it fits.
  void Adopt(const float p[3], bool* defined) {
    while (true) {
      bool outside = !*defined, upper[3];
      for (int a = 0; a < 3; ++a) {
        upper[a] = p[a] >= max[a];
        outside = outside || p[a] < min[a] || upper[a];
      }
      if (!outside) return;
      if (!*defined) {
        for (int a = 0; a < 3; ++a) {
          min[a] = p[a] - resolution / 2;
          max[a] = p[a] + resolution / 2;
        }
        Fit();
        *defined = true;
        continue;
      }
      const double side = static_cast<double>(1u << depth) * resolution;
      for (int a = 0; a < 3; ++a)
        if (!upper[a]) min[a] -= side;
      ++depth;
      const double len = static_cast<double>(1u << depth) * resolution - kFloatEps;
      for (int a = 0; a < 3; ++a) max[a] = min[a] + len;
    }
  }
};

// The key's bits interleaved, x y z from the highest level down: sorting by it is the octree's
// depth-first order.
uint64_t Spread(uint32_t v) {
  uint64_t x = v & 0x1fffffu;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}
uint64_t Morton(const Key& k) { return Spread(k[0]) << 2 | Spread(k[1]) << 1 | Spread(k[2]); }

// Morton code -> index, open addressing (codes are < 2^63, so ~0 marks an empty slot).
class CodeIndex {
 public:
  explicit CodeIndex(size_t most) {  // at most `most` codes: the table stays at most half full
    size_t cap = 16;
    while (cap < 2 * most) cap *= 2;
    codes_.assign(cap, kEmpty);
    values_.assign(cap, -1);
  }
  int& operator[](uint64_t code) {  // inserted as -1 when new
    size_t s = Slot(code);
    while (codes_[s] != code && codes_[s] != kEmpty) s = (s + 1) & (codes_.size() - 1);
    codes_[s] = code;
    return values_[s];
  }
  int Find(uint64_t code) const {
    for (size_t s = Slot(code);; s = (s + 1) & (codes_.size() - 1)) {
      if (codes_[s] == code) return values_[s];
      if (codes_[s] == kEmpty) return -1;
    }
  }

 private:
  static constexpr uint64_t kEmpty = ~0ULL;
  size_t Slot(uint64_t c) const {
    c ^= c >> 33;
    c *= 0xff51afd7ed558ccdULL;
    c ^= c >> 33;
    return static_cast<size_t>(c) & (codes_.size() - 1);
  }
  std::vector<uint64_t> codes_;
  std::vector<int> values_;
};

// Voxel numbers by Morton code in bricks of 4 x 4 x 4 voxels (the code's low 6 bits): a hash
// lookup per brick, an array index within it. A voxel's 27 neighbour keys span at most 8 bricks,
// so the neighbour search mostly stays in one brick's 256 bytes.
class BrickIndex {
 public:
  explicit BrickIndex(const std::vector<uint64_t>& sorted_codes) : bricks_(sorted_codes.size()) {
    for (size_t v = 0; v < sorted_codes.size(); ++v) {
      int& b = bricks_[sorted_codes[v] >> 6];
      if (b < 0) {
        b = static_cast<int>(cells_.size() / 64);
        cells_.resize(cells_.size() + 64, -1);
      }
      cells_[static_cast<size_t>(b) * 64 + (sorted_codes[v] & 63)] = static_cast<int>(v);
    }
  }
  int Find(uint64_t code) {  // -1: no voxel there; remembers the last brick
    const uint64_t brick = code >> 6;
    if (brick != last_brick_) {
      last_brick_ = brick;
      last_index_ = bricks_.Find(brick);
    }
    return last_index_ < 0 ? -1 : cells_[static_cast<size_t>(last_index_) * 64 + (code & 63)];
  }

 private:
  CodeIndex bricks_;
  std::vector<int> cells_;
  uint64_t last_brick_ = ~0ULL;
  int last_index_ = -1;
};

// SupervoxelClustering::VoxelData, the fields the algorithm reads.
struct Voxel {
  Eigen::Vector3f xyz = Eigen::Vector3f::Zero(), rgb = Eigen::Vector3f::Zero();
  Eigen::Vector4f normal = Eigen::Vector4f::Zero();
  float curvature = 0;
};

uint32_t PackRgb(const Eigen::Vector3f& rgb) {  // VoxelData::getPoint's rgba
  return static_cast<uint32_t>(rgb[0]) << 16 | static_cast<uint32_t>(rgb[1]) << 8 | static_cast<uint32_t>(rgb[2]);
}

// The adjacency octree's leaves: voxels in PCL's leaf order, with their keys, and each input
// point's voxel (-1: not finite).
struct VoxelGrid {
  std::vector<Voxel> voxels;
  std::vector<Key> keys;
  std::vector<uint64_t> codes;  // Morton codes, ascending
  std::vector<uint32_t> points;  // per voxel
  std::vector<int> point_voxel;
  uint32_t max_key = 0;
};

// Voxels with their centroids and mean colours (addPointsFromInputCloud, addPoint, computeData);
// false with `why` when there is nothing to voxelise.
bool Voxelise(const pcl::PointCloud<Supervoxels::Point>& cloud, double resolution, VoxelGrid* grid, std::string* why) {
  // The box: the finite points' bounding box.
  float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  size_t finite = 0;
  for (const auto& p : cloud) {
    if (!pcl::isFinite(p)) continue;
    ++finite;
    const float c[3] = {p.x, p.y, p.z};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], c[a]);
      hi[a] = std::max(hi[a], c[a]);
    }
  }
  if (finite == 0) {
    *why = "no finite points";
    return false;
  }
  OctreeBox box;
  box.resolution = resolution;
  for (int a = 0; a < 3; ++a) {
    box.min[a] = lo[a];
    box.max[a] = hi[a];
  }
  box.Fit();
  if (box.depth > kMaxDepth) {
    *why = "the cloud spans more than 2^21 voxels";
    return false;
  }
  grid->max_key = box.MaxKey();

  // Voxels in first-seen order, then renumbered in Morton (PCL's leaf) order.
  CodeIndex index(finite);
  grid->point_voxel.assign(cloud.size(), -1);
  std::vector<uint64_t> codes;
  std::vector<Key> seen_keys;
  uint64_t last_code = ~0ULL;
  int last_voxel = -1;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud[i];
    if (!pcl::isFinite(p)) continue;
    const float c[3] = {p.x, p.y, p.z};
    const Key k = box.KeyOf(c);
    const uint64_t code = Morton(k);
    if (code != last_code) {  // neighbouring points mostly share a voxel
      int& v = index[code];
      if (v < 0) {
        v = static_cast<int>(codes.size());
        codes.push_back(code);
        seen_keys.push_back(k);
      }
      last_code = code;
      last_voxel = v;
    }
    grid->point_voxel[i] = last_voxel;
  }
  const size_t n = codes.size();
  std::vector<int> by_code(n);
  std::iota(by_code.begin(), by_code.end(), 0);
  std::sort(by_code.begin(), by_code.end(), [&](int a, int b) { return codes[a] < codes[b]; });
  std::vector<int> rank(n);
  grid->keys.resize(n);
  grid->codes.resize(n);
  for (size_t r = 0; r < n; ++r) {
    rank[by_code[r]] = static_cast<int>(r);
    grid->keys[r] = seen_keys[by_code[r]];
    grid->codes[r] = codes[by_code[r]];
  }
  for (int& v : grid->point_voxel)
    if (v >= 0) v = rank[v];

  grid->voxels.assign(n, Voxel());
  grid->points.assign(n, 0);
  for (size_t i = 0; i < cloud.size(); ++i) {  // OctreePointCloudAdjacencyContainer::addPoint
    const int k = grid->point_voxel[i];
    if (k < 0) continue;
    const auto& p = cloud[i];
    Voxel& v = grid->voxels[static_cast<size_t>(k)];
    ++grid->points[static_cast<size_t>(k)];
    v.xyz[0] += p.x;
    v.xyz[1] += p.y;
    v.xyz[2] += p.z;
    v.rgb[0] += static_cast<float>(p.r);
    v.rgb[1] += static_cast<float>(p.g);
    v.rgb[2] += static_cast<float>(p.b);
  }
  for (size_t v = 0; v < n; ++v) {  // computeData
    const float c = static_cast<float>(grid->points[v]);
    for (int a = 0; a < 3; ++a) grid->voxels[v].rgb[a] /= c;
    for (int a = 0; a < 3; ++a) grid->voxels[v].xyz[a] /= c;
  }
  return true;
}

// Neighbours of each voxel (itself included) within 1 in every key, in PCL's order.
struct Adjacency {
  std::vector<int> offset, neighbour;  // CSR: voxel v's are neighbour[offset[v] .. offset[v + 1])
};
Adjacency Neighbours(const VoxelGrid& grid) {
  BrickIndex index(grid.codes);
  Adjacency adj;
  adj.offset.reserve(grid.keys.size() + 1);
  adj.neighbour.reserve(grid.keys.size() * 16);
  adj.offset.push_back(0);
  for (const Key& k : grid.keys) {
    // The spread bits of key - 1, key, key + 1 on each axis (PCL's bounds: none below 0 or above
    // the octree's largest key).
    uint64_t spread[3][3];
    int first[3], last[3];
    for (int a = 0; a < 3; ++a) {
      first[a] = k[a] > 0 ? 0 : 1;
      last[a] = k[a] == grid.max_key ? 1 : 2;
      for (int d = first[a]; d <= last[a]; ++d) spread[a][d] = Spread(k[a] + d - 1) << (2 - a);
    }
    for (int dx = first[0]; dx <= last[0]; ++dx)
      for (int dy = first[1]; dy <= last[1]; ++dy)
        for (int dz = first[2]; dz <= last[2]; ++dz) {
          const int n = index.Find(spread[0][dx] | spread[1][dy] | spread[2][dz]);
          if (n >= 0) adj.neighbour.push_back(n);
        }
    adj.offset.push_back(static_cast<int>(adj.neighbour.size()));
  }
  return adj;
}

// PCL's voxel_centroid_cloud_.
pcl::PointCloud<Supervoxels::Point> CentroidCloud(const std::vector<Voxel>& voxels) {
  pcl::PointCloud<Supervoxels::Point> centroids;
  centroids.resize(voxels.size());
  for (size_t v = 0; v < voxels.size(); ++v) {
    auto& c = centroids[v];
    c.rgba = PackRgb(voxels[v].rgb);
    c.x = voxels[v].xyz[0];
    c.y = voxels[v].xyz[1];
    c.z = voxels[v].xyz[2];
  }
  return centroids;
}

// Voxel normals (computeVoxelData): the points' normals summed and normalised, or without them
// a plane through the voxel's neighbours and theirs (`centroids`, the voxels' CentroidCloud).
void VoxelNormals(const pcl::PointCloud<pcl::Normal>* normals, const Adjacency& adj,
                  const pcl::PointCloud<Supervoxels::Point>& centroids, VoxelGrid* grid) {
  std::vector<Voxel>& voxels = grid->voxels;
  const size_t n = voxels.size();
  if (normals) {
    for (size_t i = 0; i < normals->size(); ++i) {
      if (grid->point_voxel[i] < 0) continue;
      Voxel& v = voxels[static_cast<size_t>(grid->point_voxel[i])];
      v.normal += (*normals)[i].getNormalVector4fMap();
      v.curvature += (*normals)[i].curvature;
    }
    for (size_t v = 0; v < n; ++v) {
      voxels[v].normal.normalize();
      voxels[v].curvature /= static_cast<float>(grid->points[v]);
    }
    return;
  }
  pcl::Indices around;
  for (size_t v = 0; v < n; ++v) {
    around.clear();
    around.push_back(static_cast<int>(v));
    for (int k = adj.offset[v]; k < adj.offset[v + 1]; ++k) {
      const int u = adj.neighbour[k];
      around.push_back(u);
      for (int m = adj.offset[u]; m < adj.offset[u + 1]; ++m) around.push_back(adj.neighbour[m]);
    }
    pcl::computePointNormal(centroids, around, voxels[v].normal, voxels[v].curvature);
    pcl::flipNormalTowardsViewpoint(centroids[v], 0.0f, 0.0f, 0.0f, voxels[v].normal);
    voxels[v].normal[3] = 0.0f;
    voxels[v].normal.normalize();
  }
}

// The centres of PCL's seed octree's occupied cells (seed resolution, over the voxel centroids),
// in its depth-first order; false when the octree would be too deep.
bool SeedCellCentres(const std::vector<Voxel>& voxels, double resolution, std::vector<std::array<float, 3>>* centres) {
  OctreeBox box;
  box.resolution = resolution;
  bool defined = false;
  for (const Voxel& v : voxels) box.Adopt(v.xyz.data(), &defined);
  if (box.depth > kMaxDepth) return false;
  std::vector<std::pair<uint64_t, Key>> cells;
  cells.reserve(voxels.size());
  for (const Voxel& v : voxels) {
    const Key k = box.KeyOf(v.xyz.data());
    cells.emplace_back(Morton(k), k);
  }
  std::sort(cells.begin(), cells.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  cells.erase(std::unique(cells.begin(), cells.end(), [](const auto& x, const auto& y) { return x.first == y.first; }),
              cells.end());
  centres->clear();
  for (const auto& [code, k] : cells) {  // genLeafNodeCenterFromOctreeKey
    std::array<float, 3> c;
    for (int a = 0; a < 3; ++a)
      c[a] = static_cast<float>((static_cast<double>(k[a]) + 0.5f) * box.resolution + box.min[a]);
    centres->push_back(c);
  }
  return true;
}

// selectInitialSupervoxelSeeds: each occupied cell's centre picks its nearest centroid, kept when
// more than PCL's min_points centroids lie within half a seed spacing. The searches go through
// PCL's kd-tree over the same centroid cloud, as PCL's do (FLANN breaks a tie in distance by its
// traversal order). The seed voxels in label order (one voxel may come twice).
std::vector<int> SelectSeeds(const std::vector<std::array<float, 3>>& centres, pcl::search::KdTree<Supervoxels::Point>& tree,
                             const SupervoxelParams& params) {
  const float search_radius = 0.5f * params.seed_resolution;
  const float min_points = 0.05f * search_radius * search_radius * 3.1415926536f /
                           (params.voxel_resolution * params.voxel_resolution);
  pcl::Indices nearest(1), neighbours;
  std::vector<float> distance(1), sqr_distances;
  std::vector<int> seeds;
  for (const auto& c : centres) {
    Supervoxels::Point q;
    q.x = c[0];
    q.y = c[1];
    q.z = c[2];
    tree.nearestKSearch(q, 1, nearest, distance);
    const int within = tree.radiusSearch(nearest[0], search_radius, neighbours, sqr_distances);
    if (within > min_points) seeds.push_back(nearest[0]);
  }
  return seeds;
}

// SupervoxelHelper: a label, a centroid and the voxel set (sorted voxel numbers).
struct Helper {
  uint32_t label = 0;
  Voxel centroid;  // zero until the first update, as in PCL
  std::vector<int> voxels;
};

void Erase(std::vector<int>* sorted, int v) {
  const auto it = std::lower_bound(sorted->begin(), sorted->end(), v);
  if (it != sorted->end() && *it == v) sorted->erase(it);
}

// The supervoxels while they grow: helpers (label h + 1 at index h), the live ones in label
// order, and each voxel's owner (-1 none) and distance to it.
struct Growth {
  std::vector<Helper> helpers;
  std::vector<int> alive;
  std::vector<int> owner;
  std::vector<float> distance;
};

// createSupervoxelHelpers: one helper per seed, holding its seed voxel (addLeaf).
Growth StartGrowth(size_t voxels, const std::vector<int>& seeds) {
  Growth g;
  g.helpers.resize(seeds.size());
  g.owner.assign(voxels, -1);
  g.distance.assign(voxels, std::numeric_limits<float>::max());
  for (size_t h = 0; h < seeds.size(); ++h) {
    g.helpers[h].label = static_cast<uint32_t>(h + 1);
    g.helpers[h].voxels.push_back(seeds[h]);
    g.owner[seeds[h]] = static_cast<int>(h);
    g.alive.push_back(static_cast<int>(h));
  }
  return g;
}

// expandSupervoxels: rounds of claiming, dropping the emptied and moving the centroids.
void Expand(const std::vector<Voxel>& voxels, const Adjacency& adj, const SupervoxelParams& params, Growth* g) {
  std::vector<Helper>* helpers = &g->helpers;
  std::vector<int>* owner = &g->owner;
  std::vector<float>& distance = g->distance;
  std::vector<int>& alive = g->alive;
  // voxelDataDistance. Without colour importance its term is +0 (colours are finite), and adding
  // it changes no comparison: it is left out.
  const float seed_res = params.seed_resolution;
  const bool colour_counts = params.color_importance != 0.f;
  auto voxel_distance = [&](const Voxel& a, const Voxel& b) {
    const float spatial = (a.xyz - b.xyz).norm() / seed_res;
    const float cos_angle = 1.0f - std::abs(a.normal.dot(b.normal));
    const float colour = colour_counts ? (a.rgb - b.rgb).norm() / 255.0f * params.color_importance : 0.f;
    return cos_angle * params.normal_importance + colour + spatial * params.spatial_importance;
  };
  std::vector<int> claimed, merged, still;
  const int rounds = static_cast<int>(1.8f * params.seed_resolution / params.voxel_resolution);
  for (int round = 1; round < rounds; ++round) {
    for (int h : alive) {  // SupervoxelHelper::expand
      Helper& self = (*helpers)[static_cast<size_t>(h)];
      claimed.clear();
      for (int v : self.voxels)
        for (int k = adj.offset[v]; k < adj.offset[v + 1]; ++k) {
          const int u = adj.neighbour[k];
          int& o = (*owner)[u];
          if (o == h) continue;
          const float d = voxel_distance(self.centroid, voxels[u]);
          if (d < distance[u]) {
            distance[u] = d;
            if (o >= 0) Erase(&(*helpers)[static_cast<size_t>(o)].voxels, u);
            o = h;
            claimed.push_back(u);
          }
        }
      std::sort(claimed.begin(), claimed.end());
      merged.clear();
      std::set_union(self.voxels.begin(), self.voxels.end(), claimed.begin(), claimed.end(), std::back_inserter(merged));
      self.voxels.swap(merged);
    }
    still.clear();
    for (int h : alive) {  // the emptied go, the others' centroids move (updateCentroid)
      Helper& self = (*helpers)[static_cast<size_t>(h)];
      if (self.voxels.empty()) continue;
      still.push_back(h);
      Voxel& c = self.centroid;
      c.normal = Eigen::Vector4f::Zero();
      c.xyz = Eigen::Vector3f::Zero();
      c.rgb = Eigen::Vector3f::Zero();
      for (int v : self.voxels) {
        c.normal += voxels[v].normal;
        c.xyz += voxels[v].xyz;
        c.rgb += voxels[v].rgb;
      }
      c.normal.normalize();
      c.xyz /= static_cast<float>(self.voxels.size());
      c.rgb /= static_cast<float>(self.voxels.size());
    }
    alive.swap(still);
  }
}

// refineSupervoxels' passes: each voxel's normal from a plane through its own supervoxel's part
// of its neighbourhood (refineNormals), every supervoxel emptied and restarted from the voxel
// nearest to its centroid (reseedSupervoxels), and grown again.
void Refine(const Adjacency& adj, const pcl::PointCloud<Supervoxels::Point>& centroids,
            pcl::search::KdTree<Supervoxels::Point>& tree, const SupervoxelParams& params, std::vector<Voxel>* voxels,
            Growth* g) {
  pcl::Indices nearest(1);
  std::vector<float> distance(1);
  pcl::Indices around;
  for (int pass = 0; pass < 2; ++pass) {
    for (int h : g->alive)
      for (int v : g->helpers[static_cast<size_t>(h)].voxels) {
        around.clear();
        around.push_back(v);
        for (int k = adj.offset[v]; k < adj.offset[v + 1]; ++k) {
          const int u = adj.neighbour[k];
          if (g->owner[u] != h) continue;
          around.push_back(u);
          for (int m = adj.offset[u]; m < adj.offset[u + 1]; ++m)
            if (g->owner[adj.neighbour[m]] == h) around.push_back(adj.neighbour[m]);
        }
        Voxel& x = (*voxels)[static_cast<size_t>(v)];
        pcl::computePointNormal(centroids, around, x.normal, x.curvature);
        pcl::flipNormalTowardsViewpoint(centroids[static_cast<size_t>(v)], 0.0f, 0.0f, 0.0f, x.normal);
        x.normal[3] = 0.0f;
        x.normal.normalize();
      }
    for (int h : g->alive)  // removeAllLeaves
      for (int v : g->helpers[static_cast<size_t>(h)].voxels) {
        g->owner[v] = -1;
        g->distance[v] = std::numeric_limits<float>::max();
      }
    for (int h : g->alive) {
      Helper& self = g->helpers[static_cast<size_t>(h)];
      self.voxels.clear();
      Supervoxels::Point q;
      q.x = self.centroid.xyz[0];
      q.y = self.centroid.xyz[1];
      q.z = self.centroid.xyz[2];
      tree.nearestKSearch(q, 1, nearest, distance);
      const int seed = nearest[0];
      self.voxels.push_back(seed);
      g->owner[seed] = h;
    }
    Expand(*voxels, adj, params, g);
  }
}

}  // namespace

SupervoxelParams SupervoxelParamsOf(const LccpConfig& config) {
  SupervoxelParams params;
  params.voxel_resolution = static_cast<float>(config.voxel_resolution_m);
  params.seed_resolution = static_cast<float>(config.seed_resolution_m);
  params.color_importance = static_cast<float>(config.color_importance);
  params.spatial_importance = static_cast<float>(config.spatial_importance);
  params.normal_importance = static_cast<float>(config.normal_importance);
  params.refine = config.use_supervoxel_refinement;
  return params;
}

SupervoxelInput SupervoxelInputOf(const PreprocessedCloud& in, bool with_normals, bool fine_cluster_normals) {
  SupervoxelInput out;
  out.cloud.reset(new pcl::PointCloud<Supervoxels::Point>);
  out.cloud->reserve(in.valid.size());
  for (int i : in.valid) {  // NaNs stripped: only finite points reach the voxels
    const auto& p = (*in.cloud)[i];
    Supervoxels::Point q;
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    q.r = p.r;
    q.g = p.g;
    q.b = p.b;
    q.a = 255;
    out.cloud->push_back(q);
  }
  out.cloud->width = static_cast<std::uint32_t>(out.cloud->size());
  out.cloud->height = 1;
  out.cloud->is_dense = true;
  if (!with_normals || !in.normals) return out;
  // The preprocessed normals, averaged per voxel, instead of PCL's estimate over each voxel's
  // neighbours' neighbours (the larger part of PCL's supervoxel time). PCL sums the 4-vector
  // normal_x, normal_y, normal_z, data_n[3] per voxel and normalises it: the padding must be 0 (the
  // normal estimators leave it uninitialised).
  out.normals.reset(new pcl::PointCloud<pcl::Normal>);
  out.normals->reserve(in.valid.size());
  for (int i : in.valid) {
    const auto& src = (*in.normals)[i];
    pcl::Normal n(src.normal_x, src.normal_y, src.normal_z);
    n.data_n[3] = 0.f;
    n.curvature = std::isfinite(src.curvature) ? src.curvature : 0.f;
    out.normals->push_back(n);
  }
  if (!fine_cluster_normals || in.fine_normals.size() != in.cloud->size()) return out;
  out.cluster_normals.reset(new pcl::PointCloud<pcl::Normal>(*out.normals));
  for (size_t k = 0; k < in.valid.size(); ++k) {
    const Eigen::Vector3f f = in.fine_normals[static_cast<size_t>(in.valid[k])];  // unnormalised, 0: none
    if (!(f.squaredNorm() > 0)) continue;
    pcl::Normal& n = (*out.cluster_normals)[k];
    const Eigen::Vector3f u = f.normalized();
    n.getNormalVector3fMap() = u.dot(n.getNormalVector3fMap()) < 0 ? Eigen::Vector3f(-u) : u;
  }
  return out;
}

Supervoxels ExtractSupervoxels(const pcl::PointCloud<Supervoxels::Point>& cloud,
                               const pcl::PointCloud<pcl::Normal>* normals, const SupervoxelParams& params,
                               const pcl::PointCloud<pcl::Normal>* cluster_normals) {
  Supervoxels out;
  out.point_label.assign(cloud.size(), 0);
  std::string why;
  auto fail = [&](const std::string& reason) {
    out.ok = false;
    out.reason = "supervoxels: " + reason;
    return out;
  };
  if (normals && normals->size() != cloud.size()) return fail("normal cloud size differs from the cloud's");
  if (cluster_normals && (!normals || cluster_normals->size() != cloud.size()))
    return fail("cluster normals without normals, or their cloud's size differs from the cloud's");
  VoxelGrid grid;
  if (!Voxelise(cloud, params.voxel_resolution, &grid, &why)) return fail(why);
  const Adjacency adj = Neighbours(grid);
  // The centroids (PCL's voxel_centroid_cloud_) for the normals without input ones, the seeds'
  // kd-tree and the refinement: positions only, which nothing changes from here on.
  const pcl::PointCloud<Supervoxels::Point>::Ptr centroids(
      new pcl::PointCloud<Supervoxels::Point>(CentroidCloud(grid.voxels)));
  // With cluster normals: the voxels' own (mean) normals kept for the supervoxels' normals below,
  // the cluster normals' in the voxels for the growth.
  std::vector<Eigen::Vector4f> surface_normals;
  if (cluster_normals && !params.refine) {
    VoxelNormals(normals, adj, *centroids, &grid);
    surface_normals.reserve(grid.voxels.size());
    for (Voxel& v : grid.voxels) {
      surface_normals.push_back(v.normal);
      v.normal = Eigen::Vector4f::Zero();
      v.curvature = 0;
    }
  }
  VoxelNormals(cluster_normals ? cluster_normals : normals, adj, *centroids, &grid);
  std::vector<std::array<float, 3>> centres;
  if (!SeedCellCentres(grid.voxels, params.seed_resolution, &centres))
    return fail("the cloud spans more than 2^21 seed cells");
  pcl::search::KdTree<Supervoxels::Point> tree;
  tree.setInputCloud(centroids);
  Growth growth = StartGrowth(grid.voxels.size(), SelectSeeds(centres, tree, params));
  Expand(grid.voxels, adj, params, &growth);
  if (params.refine) Refine(adj, *centroids, tree, params, &grid.voxels, &growth);
  // Each supervoxel's normal from its voxels' own normals, summed as the growth sums them.
  if (!surface_normals.empty())
    for (int h : growth.alive) {
      Helper& self = growth.helpers[static_cast<size_t>(h)];
      self.centroid.normal = Eigen::Vector4f::Zero();
      for (int v : self.voxels) self.centroid.normal += surface_normals[static_cast<size_t>(v)];
      self.centroid.normal.normalize();
    }
  const std::vector<Helper>& helpers = growth.helpers;
  const std::vector<int>& owner = growth.owner;
  const std::vector<int>& alive = growth.alive;

  // Outputs (makeSupervoxels, getSupervoxelAdjacency, getLabeledCloud).
  std::vector<uint32_t> labels_near;
  for (int h : alive) {
    const Helper& self = helpers[static_cast<size_t>(h)];
    auto sv = std::make_shared<pcl::Supervoxel<Supervoxels::Point>>();
    sv->centroid_.x = self.centroid.xyz[0];
    sv->centroid_.y = self.centroid.xyz[1];
    sv->centroid_.z = self.centroid.xyz[2];
    sv->centroid_.rgba = PackRgb(self.centroid.rgb);
    sv->normal_.normal_x = self.centroid.normal[0];
    sv->normal_.normal_y = self.centroid.normal[1];
    sv->normal_.normal_z = self.centroid.normal[2];
    sv->normal_.curvature = self.centroid.curvature;
    out.clusters[self.label] = sv;
    labels_near.clear();
    for (int v : self.voxels)
      for (int k = adj.offset[v]; k < adj.offset[v + 1]; ++k) {
        const int o = owner[adj.neighbour[k]];
        if (o >= 0 && o != h) labels_near.push_back(helpers[static_cast<size_t>(o)].label);
      }
    std::sort(labels_near.begin(), labels_near.end());
    labels_near.erase(std::unique(labels_near.begin(), labels_near.end()), labels_near.end());
    for (uint32_t l : labels_near) out.adjacency.emplace(self.label, l);
  }
  for (size_t i = 0; i < cloud.size(); ++i) {
    const int v = grid.point_voxel[i];
    if (v >= 0 && owner[v] >= 0) out.point_label[i] = helpers[static_cast<size_t>(owner[v])].label;
  }
  return out;
}

std::string SupervoxelDifference(const Supervoxels& a, const Supervoxels& b) {
  if (a.ok != b.ok) return a.ok ? "only the first failed" : "only the second failed";
  if (a.clusters.size() != b.clusters.size())
    return std::to_string(a.clusters.size()) + " vs " + std::to_string(b.clusters.size()) + " supervoxels";
  auto same = [](float x, float y) { return x == y || (std::isnan(x) && std::isnan(y)); };
  for (auto x = a.clusters.begin(), y = b.clusters.begin(); x != a.clusters.end(); ++x, ++y) {
    if (x->first != y->first) return "label " + std::to_string(x->first) + " vs " + std::to_string(y->first);
    const auto& p = *x->second;
    const auto& q = *y->second;
    if (!same(p.centroid_.x, q.centroid_.x) || !same(p.centroid_.y, q.centroid_.y) || !same(p.centroid_.z, q.centroid_.z))
      return "supervoxel " + std::to_string(x->first) + ": another centroid";
    if (!same(p.normal_.normal_x, q.normal_.normal_x) || !same(p.normal_.normal_y, q.normal_.normal_y) ||
        !same(p.normal_.normal_z, q.normal_.normal_z))
      return "supervoxel " + std::to_string(x->first) + ": another normal";
  }
  if (a.adjacency != b.adjacency) return "another adjacency";
  if (a.point_label != b.point_label) return "other point labels";
  return "";
}

Supervoxels ExtractSupervoxelsPcl(const pcl::PointCloud<Supervoxels::Point>::ConstPtr& cloud,
                                  const pcl::PointCloud<pcl::Normal>::ConstPtr& normals, const SupervoxelParams& params) {
  Supervoxels out;
  pcl::SupervoxelClustering<Supervoxels::Point> super(params.voxel_resolution, params.seed_resolution);
  super.setUseSingleCameraTransform(false);  // world-frame cloud: no camera-at-origin transform
  super.setInputCloud(cloud);
  super.setColorImportance(params.color_importance);
  super.setSpatialImportance(params.spatial_importance);
  super.setNormalImportance(params.normal_importance);
  if (normals) super.setNormalCloud(normals);
  super.extract(out.clusters);
  if (params.refine) super.refineSupervoxels(2, out.clusters);
  super.getSupervoxelAdjacency(out.adjacency);
  const pcl::PointCloud<pcl::PointXYZL>::Ptr labelled = super.getLabeledCloud();  // per input point
  out.point_label.assign(cloud->size(), 0);
  for (size_t i = 0; i < labelled->size() && i < cloud->size(); ++i) out.point_label[i] = (*labelled)[i].label;
  return out;
}

}  // namespace primscene::perception
