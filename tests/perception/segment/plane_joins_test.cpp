// RowPlaneJoins (segment.organized's region rule for a whole row, four pixels at a time) against
// PlaneJoins pixel by pixel: random rows of every width modulo 4, NaN points, colour edges, and
// normals and offsets at the rule's thresholds, where a different rounding would flip a flag.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "primscene/perception/segment/plane_joins.h"

namespace primscene::perception {
namespace {

struct Image {
  int w = 0, h = 0;
  std::vector<pcl::PointXYZ> pt;
  std::vector<pcl::Normal> nr;
  std::vector<float> d;
  std::vector<uint8_t> edge;
};

// A tilted plane with noise, some pixels NaN, some on an edge; normals turned about the rule's
// angle so that many pairs sit near cos_threshold, and offsets near the distance threshold.
Image MakeImage(int w, int h, const PlaneJoinRule& rule, std::mt19937_64& rng) {
  std::uniform_real_distribution<float> unit(-1.f, 1.f);
  std::bernoulli_distribution hole(0.08), mark(0.1);
  const float angle = std::acos(rule.cos_threshold);
  Image im;
  im.w = w;
  im.h = h;
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  im.pt.resize(n);
  im.nr.resize(n);
  im.d.resize(n);
  im.edge.resize(n);
  const Eigen::Vector3f base = Eigen::Vector3f(0.2f, -0.3f, -1.f).normalized();
  for (size_t i = 0; i < n; ++i) {
    const float z = 1.f + 1.5f * (0.5f + 0.5f * unit(rng));
    im.pt[i].x = unit(rng);
    im.pt[i].y = unit(rng);
    im.pt[i].z = z;
    // Turned by about half the rule's angle each, so neighbours differ by about the angle.
    const Eigen::Vector3f axis = Eigen::Vector3f(unit(rng), unit(rng), unit(rng)).normalized();
    const Eigen::Vector3f normal = Eigen::AngleAxisf(0.5f * angle * (1.f + 0.1f * unit(rng)), axis) * base;
    im.nr[i].normal_x = normal.x();
    im.nr[i].normal_y = normal.y();
    im.nr[i].normal_z = normal.z();
    im.nr[i].curvature = 0;
    // Offsets about the threshold at this depth apart.
    im.d[i] = 0.5f * rule.distance_threshold * z * z * (1.f + unit(rng));
    if (hole(rng)) {
      im.pt[i].x = im.pt[i].y = im.pt[i].z = std::numeric_limits<float>::quiet_NaN();
      im.nr[i].normal_x = im.nr[i].normal_y = im.nr[i].normal_z = std::numeric_limits<float>::quiet_NaN();
      im.d[i] = std::numeric_limits<float>::quiet_NaN();
    }
    im.edge[i] = mark(rng) ? 1 : 0;
  }
  // Every third pixel at the thresholds against its left neighbour: its normal that one's turned
  // by the rule's angle, its offset that one's plus the threshold at that one's depth, each to
  // within a few units in the last place, where the order of a sum decides.
  for (size_t i = 1; i < n; i += 3) {
    const Eigen::Vector3f a(im.nr[i - 1].normal_x, im.nr[i - 1].normal_y, im.nr[i - 1].normal_z);
    if (!a.allFinite()) continue;
    const Eigen::Vector3f across = a.cross(Eigen::Vector3f(unit(rng), unit(rng), unit(rng))).normalized();
    const Eigen::Vector3f b = Eigen::AngleAxisf(angle, across) * a;
    im.nr[i].normal_x = b.x();
    im.nr[i].normal_y = b.y();
    im.nr[i].normal_z = b.z();
    // The offset exactly the threshold off (from 0), or one unit in the last place either side.
    const float z = im.pt[i].z, threshold = rule.distance_threshold * (z * z);  // at pixel i, which tests
    const float step = unit(rng);
    im.d[i - 1] = 0;
    im.d[i] = step < -0.3f ? std::nextafter(threshold, 0.f) : step > 0.3f ? std::nextafter(threshold, 1.f) : threshold;
  }
  return im;
}

// Whether the dot product's order (x + (y + z), Eigen's, against (x + y) + z) or the threshold's
// ((t z) z against t (z z)) decides pixel a's join with b: pairs that a kernel with the other
// order would get wrong.
bool OrderDecides(const Image& im, const PlaneJoinRule& rule, size_t a, size_t b) {
  const auto& n = im.nr[a];
  const auto& m = im.nr[b];
  const float eigen = n.normal_x * m.normal_x + (n.normal_y * m.normal_y + n.normal_z * m.normal_z);
  const float other = (n.normal_x * m.normal_x + n.normal_y * m.normal_y) + n.normal_z * m.normal_z;
  const float z = im.pt[a].z, diff = std::fabs(im.d[a] - im.d[b]);
  return (eigen > rule.cos_threshold) != (other > rule.cos_threshold) ||
         (diff < rule.distance_threshold * (z * z)) != (diff < (rule.distance_threshold * z) * z);
}

TEST(RowPlaneJoins, IsThePixelRuleFlagByFlag) {
  std::mt19937_64 rng(23);
  const PlaneJoinRule rule{0.02f, std::cos(3.f * static_cast<float>(M_PI) / 180.f)};
  long flags = 0, joined = 0, decided_by_order = 0;
  for (int w = 1; w <= 40; ++w)
    for (const bool with_edges : {false, true}) {
      const Image im = MakeImage(w, 6, rule, rng);
      const uint8_t* edge = with_edges ? im.edge.data() : nullptr;
      std::vector<uint8_t> left(static_cast<size_t>(w), 7), up(static_cast<size_t>(w), 7);
      for (int v = 0; v < im.h; ++v) {
        RowPlaneJoins(im.pt.data(), im.nr.data(), im.d.data(), edge, w, v, rule, left.data(), up.data());
        for (int u = 0; u < w; ++u) {
          const size_t i = static_cast<size_t>(v * w + u);
          const bool l = u > 0 && PlaneJoins(im.pt.data(), im.nr.data(), im.d.data(), edge, rule, i, i - 1);
          const bool a = v > 0 && PlaneJoins(im.pt.data(), im.nr.data(), im.d.data(), edge, rule, i, i - w);
          EXPECT_EQ(left[static_cast<size_t>(u)], l ? 1 : 0) << "w " << w << " v " << v << " u " << u;
          EXPECT_EQ(up[static_cast<size_t>(u)], a ? 1 : 0) << "w " << w << " v " << v << " u " << u;
          flags += 2;
          joined += l + a;
          decided_by_order += (u > 0 && OrderDecides(im, rule, i, i - 1)) + (v > 0 && OrderDecides(im, rule, i, i - w));
        }
      }
    }
  std::printf("[figure] %ld flags, %ld joins, %ld decided by the order of a sum or product\n", flags, joined,
              decided_by_order);
  EXPECT_GT(decided_by_order, 5);  // the comparison can tell the orders apart
  // Both outcomes, in numbers: the images sit about the thresholds.
  EXPECT_GT(joined, flags / 5);
  EXPECT_LT(joined, 4 * flags / 5);
}

// PlaneJoins is PCL's rule: offsets within the depth-scaled threshold and normals within the
// angle join; a colour edge or a NaN point does not.
TEST(PlaneJoins, TheRuleOnTwoPixels) {
  const PlaneJoinRule rule{0.02f, std::cos(3.f * static_cast<float>(M_PI) / 180.f)};
  pcl::PointXYZ pt[2];
  pcl::Normal nr[2];
  for (auto& p : pt) p.x = p.y = 0, p.z = 2;
  for (auto& n : nr) n.normal_x = n.normal_y = 0, n.normal_z = 1;
  float d[2] = {1.f, 1.f + 0.07f};  // threshold at 2 m: 0.08
  uint8_t edge[2] = {0, 0};
  EXPECT_TRUE(PlaneJoins(pt, nr, d, edge, rule, 0, 1));
  d[1] = 1.f + 0.09f;
  EXPECT_FALSE(PlaneJoins(pt, nr, d, edge, rule, 0, 1));
  d[1] = 1.f;
  edge[1] = 1;
  EXPECT_FALSE(PlaneJoins(pt, nr, d, edge, rule, 0, 1));
  EXPECT_TRUE(PlaneJoins(pt, nr, d, nullptr, rule, 0, 1));
  nr[1].normal_y = std::sin(4.f * static_cast<float>(M_PI) / 180.f);
  nr[1].normal_z = std::cos(4.f * static_cast<float>(M_PI) / 180.f);
  EXPECT_FALSE(PlaneJoins(pt, nr, d, nullptr, rule, 0, 1));
  nr[1].normal_y = 0;
  nr[1].normal_z = 1;
  pt[0].z = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(PlaneJoins(pt, nr, d, nullptr, rule, 0, 1));
}

}  // namespace
}  // namespace primscene::perception
