#include "primscene/perception/core/scatter.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace primscene::perception {
namespace {

double NthByCopy(const std::vector<double>& values, size_t k) {
  std::vector<double> copy = values;
  std::nth_element(copy.begin(), copy.begin() + static_cast<std::ptrdiff_t>(k), copy.end());
  return copy[k];
}

}  // namespace

double NthSmallest(const std::vector<double>& values, size_t k) {
  const size_t n = values.size();
  constexpr size_t kSmall = 64;  // below this, nth_element on a copy is as quick
  if (n < kSmall) return NthByCopy(values, k);
  double low = values[0], high = values[0];
  for (double v : values) {
    low = std::min(low, v);
    high = std::max(high, v);
  }
  if (!(low >= 0) || !std::isfinite(high)) return NthByCopy(values, k);  // NaN fails low >= 0
  if (high == 0) return 0;
  // Buckets by value: bucket(v) = floor(v * scale), capped at the last. Rounded multiplication by a
  // positive constant and truncation are both monotone, so a smaller value never lands in a later
  // bucket, and the k-th smallest is in the bucket where the running count passes k.
  constexpr size_t kBuckets = 1024;
  const double scale = static_cast<double>(kBuckets) / high;
  auto bucket = [&](double v) { return std::min(kBuckets - 1, static_cast<size_t>(v * scale)); };
  uint32_t count[kBuckets] = {};
  for (double v : values) ++count[bucket(v)];
  size_t b = 0, before = 0;
  while (before + count[b] <= k) before += count[b++];
  std::vector<double> in_bucket;
  in_bucket.reserve(count[b]);
  for (double v : values)
    if (bucket(v) == b) in_bucket.push_back(v);
  const auto rank = in_bucket.begin() + static_cast<std::ptrdiff_t>(k - before);
  std::nth_element(in_bucket.begin(), rank, in_bucket.end());
  return *rank;
}

}  // namespace primscene::perception
