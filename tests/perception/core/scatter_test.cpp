// NthSmallest against std::nth_element on a copy: the same value for every rank tried, on inputs
// like the refits' distances (many values, ties, zeros) and on the ones it hands to nth_element.
#include "primscene/perception/core/scatter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace primscene::perception {
namespace {

double ByNthElement(std::vector<double> v, size_t k) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

void ExpectSameForRanks(const std::vector<double>& v, const char* what) {
  const size_t n = v.size();
  for (size_t k : {size_t{0}, size_t{1}, n / 4, n / 2, n / 2 + 1, (3 * n) / 4, n - 2, n - 1}) {
    if (k >= n) continue;
    const double got = NthSmallest(v, k), want = ByNthElement(v, k);
    if (std::isnan(want)) EXPECT_TRUE(std::isnan(got)) << what << ", n = " << n << ", k = " << k;
    else EXPECT_EQ(got, want) << what << ", n = " << n << ", k = " << k;
  }
}

TEST(NthSmallest, EqualsNthElementOnDistancesLikeTheRefits) {
  std::mt19937_64 rng(7);
  for (size_t n : {1, 2, 127, 128, 129, 131, 1000, 20001}) {
    std::normal_distribution<double> noise(0, 0.002);
    std::vector<double> d(n);
    for (auto& x : d) x = std::abs(noise(rng));  // half-normal, as |point - plane|
    ExpectSameForRanks(d, "half-normal");
    // Heavy ties: distances rounded to 0.1 mm, and a tenth of them exactly 0.
    for (size_t j = 0; j < n; ++j) d[j] = j % 10 == 0 ? 0.0 : std::round(d[j] * 1e4) / 1e4;
    ExpectSameForRanks(d, "rounded with zeros");
    // A few far outliers stretch the histogram: most values fall into its first bucket.
    for (size_t j = 0; j < n; j += 97) d[j] = 1e6;
    ExpectSameForRanks(d, "outliers");
  }
}

TEST(NthSmallest, ConstantZeroNegativeAndNonFiniteInputs) {
  ExpectSameForRanks(std::vector<double>(500, 0.25), "constant");
  ExpectSameForRanks(std::vector<double>(500, 0.0), "all zero");
  std::vector<double> mixed(500);
  for (size_t j = 0; j < mixed.size(); ++j) mixed[j] = static_cast<double>(j % 37) - 18.0;  // negatives
  ExpectSameForRanks(mixed, "negative values");
  std::vector<double> with_inf(500, 1.0);
  with_inf[3] = std::numeric_limits<double>::infinity();
  ExpectSameForRanks(with_inf, "an infinity");
  std::vector<double> with_nan(500, 2.0);
  with_nan[0] = with_nan[250] = std::numeric_limits<double>::quiet_NaN();
  ExpectSameForRanks(with_nan, "NaNs");
  std::vector<double> subnormal(500, 0.0);
  subnormal[7] = std::numeric_limits<double>::denorm_min();
  subnormal[8] = 2 * std::numeric_limits<double>::denorm_min();
  ExpectSameForRanks(subnormal, "a subnormal maximum");
}

TEST(NthSmallest, LeavesItsInputAsItWas) {
  std::vector<double> v(300);
  for (size_t j = 0; j < v.size(); ++j) v[j] = static_cast<double>((j * 7919) % 301);
  const std::vector<double> before = v;
  NthSmallest(v, 150);
  EXPECT_EQ(v, before);
  EXPECT_EQ(TrimLimit(3.0, v), 3.0 * 1.4826 * ByNthElement(v, 150));
}

}  // namespace
}  // namespace primscene::perception
