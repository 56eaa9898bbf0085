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
  constexpr size_t kSmall = 128;  // below this, nth_element on a copy is as quick
  if (n < kSmall) return NthByCopy(values, k);
  // The loops below keep four independent chains (bounds, counts): one chain waits on its own
  // last step every value, which made this as slow as the nth_element it replaces.
  double low[4], high[4], probe[4] = {};  // probe: 0 while every value is finite (v * 0 is NaN otherwise)
  for (int l = 0; l < 4; ++l) low[l] = high[l] = values[0];
  size_t j = 0;
  for (; j + 4 <= n; j += 4)
    for (int l = 0; l < 4; ++l) {
      low[l] = std::min(low[l], values[j + l]);
      high[l] = std::max(high[l], values[j + l]);
      probe[l] += values[j + l] * 0.0;
    }
  for (; j < n; ++j) {
    low[0] = std::min(low[0], values[j]);
    high[0] = std::max(high[0], values[j]);
    probe[0] += values[j] * 0.0;
  }
  const double lowest = std::min(std::min(low[0], low[1]), std::min(low[2], low[3]));
  const double highest = std::max(std::max(high[0], high[1]), std::max(high[2], high[3]));
  if (!(lowest >= 0) || !(probe[0] + probe[1] + probe[2] + probe[3] == 0)) return NthByCopy(values, k);
  if (highest == 0) return 0;
  // Buckets by value: bucket(v) = floor(v * scale), capped at the last. Rounded multiplication by a
  // positive constant and truncation are both monotone, so a smaller value never lands in a later
  // bucket, and the k-th smallest is in the bucket where the running count passes k.
  constexpr size_t kBuckets = 1024;
  const double scale = static_cast<double>(kBuckets) / highest;
  if (!std::isfinite(scale)) return NthByCopy(values, k);  // a subnormal maximum
  // v * scale is at most kBuckets (plus rounding): a signed conversion, one instruction (an unsigned
  // 64-bit one needs a test and a branch on x86-64).
  auto bucket = [&](double v) {
    return static_cast<uint16_t>(std::min(static_cast<int32_t>(kBuckets) - 1, static_cast<int32_t>(v * scale)));
  };
  thread_local std::vector<uint16_t> id_store;
  id_store.resize(n);
  uint16_t* const ids = id_store.data();
  uint32_t count[4][kBuckets] = {};
  for (j = 0; j + 4 <= n; j += 4)
    for (int l = 0; l < 4; ++l) ++count[l][ids[j + l] = bucket(values[j + l])];
  for (; j < n; ++j) ++count[0][ids[j] = bucket(values[j])];
  uint16_t b = 0;
  size_t before = 0, in_b = 0;
  for (;; ++b) {
    in_b = static_cast<size_t>(count[0][b]) + count[1][b] + count[2][b] + count[3][b];
    if (before + in_b > k) break;
    before += in_b;
  }
  // The bucket's values, without a branch per value: each is written, and kept when it belongs.
  std::vector<double> in_bucket(in_b + 1);
  size_t taken = 0;
  for (j = 0; j < n; ++j) {
    in_bucket[taken] = values[j];
    taken += ids[j] == b;
  }
  in_bucket.pop_back();
  const auto rank = in_bucket.begin() + static_cast<std::ptrdiff_t>(k - before);
  std::nth_element(in_bucket.begin(), rank, in_bucket.end());
  return *rank;
}

}  // namespace primscene::perception
