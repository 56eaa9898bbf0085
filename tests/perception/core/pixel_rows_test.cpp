// PixelRows::Row against the integer division, for every pixel of images of many widths (every
// index up to 640 x 480 and beyond, where a reciprocal's rounding would first show), and
// core/select.h's selection against a plain filter.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "primscene/perception/core/pixel_rows.h"
#include "primscene/perception/core/select.h"

namespace primscene::perception {
namespace {

TEST(PixelRows, IsTheIntegerDivision) {
  long checked = 0;
  for (const int w : {1, 2, 3, 7, 160, 320, 321, 640, 641, 1023, 4096}) {
    const PixelRows rows(w);
    const int n = 2 * 640 * 480 + 17;
    for (int i = 0; i < n; ++i) {
      ASSERT_EQ(rows.Row(i), i / w) << "width " << w << " pixel " << i;
      ++checked;
    }
  }
  // The largest indices an int holds, at the widths where the reciprocal is inexact.
  for (const int w : {3, 7, 321, 641, 1023})
    for (int i = 2147483647 - 1000; i > 0 && i <= 2147483647 - 1; ++i) ASSERT_EQ(PixelRows(w).Row(i), i / w) << w;
  EXPECT_EQ(checked, 11L * (2 * 640 * 480 + 17));
}

TEST(Selected, KeepsTheEntriesThatPassInOrder) {
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> value(0, 999);
  for (const size_t n : {0u, 1u, 2u, 3u, 100u, 1001u}) {
    std::vector<int> in(n);
    for (int& x : in) x = value(rng);
    auto odd = [](int x) { return (x & 1) != 0; };
    std::vector<int> expected;
    for (int x : in)
      if (odd(x)) expected.push_back(x);
    EXPECT_EQ(Selected(in, odd), expected) << n;
    std::vector<int> out = {-1, -2};  // AppendSelected keeps what is there
    AppendSelected(in, odd, &out);
    expected.insert(expected.begin(), {-1, -2});
    EXPECT_EQ(out, expected) << n;
  }
}

}  // namespace
}  // namespace primscene::perception
