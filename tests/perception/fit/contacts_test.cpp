// CountContacts (fit.coplanar's pixel contacts): its rule on small images written out, and the
// counts of random images of blobs, holes and edges, of every width modulo 4, against the rule
// applied pixel by pixel.
#include <gtest/gtest.h>

#include <cstdio>
#include <array>
#include <random>
#include <stdexcept>
#include <vector>

#include "primscene/perception/fit/contacts.h"

namespace primscene::perception {
namespace {

// The rule, pixel pair by pixel pair.
PixelContacts Plain(int w, int h, const std::vector<int>& owner, const std::vector<uint8_t>& edge) {
  PixelContacts out;
  auto pair = [&](int i, int j, int mid) {
    const int a = owner[i], b = owner[j];
    if (a < 0 || b < 0 || a == b) return;
    if (mid != i && owner[mid] >= 0 && !edge[mid]) return;
    Contacts& c = out[ContactKey(std::min(a, b), std::max(a, b))];
    if (edge[i] || edge[j] || edge[mid]) ++c.across;
    else ++c.plain;
  };
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const int i = v * w + u;
      if (u + 1 < w) pair(i, i + 1, i);
      if (v + 1 < h) pair(i, i + w, i);
      if (u + 2 < w) pair(i, i + 2, i + 1);
      if (v + 2 < h) pair(i, i + 2 * w, i + w);
    }
  return out;
}

void ExpectSame(const PixelContacts& expected, const PixelContacts& got) {
  ASSERT_EQ(expected.size(), got.size());
  for (const auto& [key, c] : expected) {
    const auto it = got.find(key);
    ASSERT_NE(it, got.end()) << "pair " << (key >> 32) << " " << (key & 0xffffffffu);
    EXPECT_EQ(c.across, it->second.across) << "pair " << (key >> 32) << " " << (key & 0xffffffffu);
    EXPECT_EQ(c.plain, it->second.plain) << "pair " << (key >> 32) << " " << (key & 0xffffffffu);
  }
}

TEST(CountContacts, RowOfPixels) {
  // 0 0 1 1: one plain contact (the middle pair); the 2-apart pairs (0, 1) have an owned pixel
  // between them without an edge.
  PixelContacts c = CountContacts(4, 1, {0, 0, 1, 1}, {0, 0, 0, 0});
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[ContactKey(0, 1)].plain, 1);
  EXPECT_EQ(c[ContactKey(0, 1)].across, 0);
  // 0 -1 1: the unowned pixel between them makes a plain contact 2 apart.
  c = CountContacts(3, 1, {0, -1, 1}, {0, 0, 0});
  EXPECT_EQ(c[ContactKey(0, 1)].plain, 1);
  // 0 2 1 with an edge on the middle pixel: three contacts across (0-2, 2-1, and 0-1 past it).
  c = CountContacts(3, 1, {0, 2, 1}, {0, 1, 0});
  EXPECT_EQ(c[ContactKey(0, 1)].across, 1);
  EXPECT_EQ(c[ContactKey(0, 2)].across, 1);
  EXPECT_EQ(c[ContactKey(1, 2)].across, 1);
  EXPECT_EQ(c[ContactKey(0, 1)].plain + c[ContactKey(0, 2)].plain + c[ContactKey(1, 2)].plain, 0);
  // A column counts the same as a row.
  c = CountContacts(1, 4, {0, 0, 1, 1}, {0, 0, 0, 0});
  EXPECT_EQ(c[ContactKey(0, 1)].plain, 1);
  EXPECT_TRUE(CountContacts(0, 0, {}, {}).empty());
}

TEST(CountContacts, RandomImagesAreTheRulePixelByPixel) {
  std::mt19937_64 rng(41);
  int pairs = 0, touching = 0;
  std::vector<int> widths;
  for (int w = 1; w <= 23; ++w) widths.push_back(w);
  widths.insert(widths.end(), {61, 64});
  for (const int w : widths)
    for (const int h : {1, 2, 3, 9, 17, 40}) {
      // Regions of a few primitives (each pixel the nearest of 6 seeds, two seeds may share an
      // id), then holes and edge marks.
      std::vector<int> owner(static_cast<size_t>(w * h), -1);
      std::vector<uint8_t> edge(owner.size(), 0);
      std::uniform_int_distribution<int> su(0, w - 1), sv(0, h - 1), id(0, 4);
      std::vector<std::array<int, 3>> seeds;
      for (int k = 0; k < 6; ++k) seeds.push_back({su(rng), sv(rng), id(rng)});
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
          int best = 1 << 30;
          for (const auto& [a, b, k] : seeds)
            if ((u - a) * (u - a) + (v - b) * (v - b) < best) {
              best = (u - a) * (u - a) + (v - b) * (v - b);
              owner[static_cast<size_t>(v * w + u)] = k;
            }
        }
      std::bernoulli_distribution hole(0.1), mark(0.15);
      for (size_t i = 0; i < owner.size(); ++i) {
        if (hole(rng)) owner[i] = -1;
        edge[i] = mark(rng);
      }
      const PixelContacts expected = Plain(w, h, owner, edge);
      pairs += static_cast<int>(expected.size());
      for (const auto& [key, c] : expected) touching += c.across + c.plain;
      ExpectSame(expected, CountContacts(w, h, owner, edge));
    }
  std::printf("[figure] %d primitive pairs touching at %d pixel pairs\n", pairs, touching);
  EXPECT_GT(touching, 3000);  // the images do touch
}

TEST(CountContacts, SizesThatDisagreeThrow) {
  EXPECT_THROW(CountContacts(3, 2, std::vector<int>(5, 0), std::vector<uint8_t>(6, 0)), std::invalid_argument);
  EXPECT_THROW(CountContacts(3, 2, std::vector<int>(6, 0), std::vector<uint8_t>(5, 0)), std::invalid_argument);
  EXPECT_THROW(CountContacts(-1, 2, {}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace primscene::perception
