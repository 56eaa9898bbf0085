// The scatter matrix of a point set about a given mean: sum_j w_j d_j d_j^T with d_j = p_j - mean,
// the building block of every PCA here (plane fits, oriented boxes). One pass, nothing copied.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cstddef>
#include <vector>

namespace primscene::perception {

// `point(j)`: the j-th point as an Eigen::Vector3d, `weight(j)`: its weight (return 1.0 for
// none: the products are then exact and the sums the unweighted ones). The lower triangle is
// summed term by term as (w d) d^T and mirrored.
template <typename PointAt, typename WeightAt>
Eigen::Matrix3d WeightedScatter(size_t n, const Eigen::Vector3d& mean, PointAt&& point, WeightAt&& weight) {
  double c00 = 0, c10 = 0, c20 = 0, c11 = 0, c21 = 0, c22 = 0;
  for (size_t j = 0; j < n; ++j) {
    const Eigen::Vector3d d = point(j) - mean;
    const Eigen::Vector3d wd = weight(j) * d;
    c00 += wd[0] * d[0];
    c10 += wd[1] * d[0];
    c20 += wd[2] * d[0];
    c11 += wd[1] * d[1];
    c21 += wd[2] * d[1];
    c22 += wd[2] * d[2];
  }
  Eigen::Matrix3d scatter;
  scatter << c00, c10, c20, c10, c11, c21, c20, c21, c22;
  return scatter;
}

// The trim limit of a robust refit: `sigmas` robust standard deviations of `distances` (absolute
// point-to-model distances), the standard deviation estimated as 1.4826 x their median (the
// consistent estimator for Gaussian noise). `distances` is taken by value: nth_element reorders it.
// Non-empty input.
inline double TrimLimit(double sigmas, std::vector<double> distances) {
  const auto middle = distances.begin() + static_cast<std::ptrdiff_t>(distances.size() / 2);
  std::nth_element(distances.begin(), middle, distances.end());
  return sigmas * 1.4826 * *middle;
}

}  // namespace primscene::perception
