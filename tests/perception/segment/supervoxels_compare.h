// Checks that two Supervoxels results are the same to the bit: labels, centroids, normals (NaN
// equal to NaN), adjacency and every point's label.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "primscene/perception/segment/supervoxels.h"

namespace primscene::perception::test {

inline bool SameFloat(float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); }

inline void ExpectSameSupervoxels(const Supervoxels& own, const Supervoxels& pcl, const std::string& where) {
  ASSERT_TRUE(own.ok) << where << ": " << own.reason;
  ASSERT_TRUE(pcl.ok) << where << ": " << pcl.reason;
  ASSERT_EQ(own.clusters.size(), pcl.clusters.size()) << where;
  int differing = 0;
  for (auto a = own.clusters.begin(), b = pcl.clusters.begin(); a != own.clusters.end(); ++a, ++b) {
    ASSERT_EQ(a->first, b->first) << where;
    const auto& x = *a->second;
    const auto& y = *b->second;
    const bool same = SameFloat(x.centroid_.x, y.centroid_.x) && SameFloat(x.centroid_.y, y.centroid_.y) &&
                      SameFloat(x.centroid_.z, y.centroid_.z) && SameFloat(x.normal_.normal_x, y.normal_.normal_x) &&
                      SameFloat(x.normal_.normal_y, y.normal_.normal_y) &&
                      SameFloat(x.normal_.normal_z, y.normal_.normal_z);
    if (!same && differing++ < 3)
      ADD_FAILURE() << where << ", supervoxel " << a->first << ": centroid " << x.centroid_ << " vs " << y.centroid_
                    << ", normal " << x.normal_ << " vs " << y.normal_;
  }
  EXPECT_EQ(differing, 0) << where << ": supervoxels whose centroid or normal differ";
  EXPECT_TRUE(own.adjacency == pcl.adjacency) << where << ": " << own.adjacency.size() << " vs " << pcl.adjacency.size()
                                              << " adjacency entries";
  ASSERT_EQ(own.point_label.size(), pcl.point_label.size()) << where;
  size_t relabelled = 0;
  for (size_t i = 0; i < own.point_label.size(); ++i) relabelled += own.point_label[i] != pcl.point_label[i];
  EXPECT_EQ(relabelled, 0u) << where << ": points with another label, of " << own.point_label.size();
}

}  // namespace primscene::perception::test
