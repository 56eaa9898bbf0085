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

// The k-th smallest of `values` (k < size), the element std::nth_element would put at k: the same
// value, found without reordering or copying the input. A histogram over [0, max] narrows the
// search to one bucket, and nth_element runs on that bucket's few values only: a plane refit's
// median distance over 10^4 inliers took 5 % of the organized path's time by nth_element on a
// copy. Inputs with negative or non-finite values go to nth_element on a copy.
double NthSmallest(const std::vector<double>& values, size_t k);

// The trim limit of a robust refit: `sigmas` robust standard deviations of `distances` (absolute
// point-to-model distances), the standard deviation estimated as 1.4826 x their median (the
// consistent estimator for Gaussian noise), the median being the element of rank size / 2.
// Non-empty input.
inline double TrimLimit(double sigmas, const std::vector<double>& distances) {
  return sigmas * 1.4826 * NthSmallest(distances, distances.size() / 2);
}

}  // namespace primscene::perception
