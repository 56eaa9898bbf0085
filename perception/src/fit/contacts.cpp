#include "primscene/perception/fit/contacts.h"

#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2 (every x86-64)
#endif

namespace primscene::perception {

PixelContacts CountContacts(int width, int height, const std::vector<int>& owner, const std::vector<uint8_t>& edge) {
  const size_t pixels = static_cast<size_t>(std::max(0, width)) * static_cast<size_t>(std::max(0, height));
  if (width < 0 || height < 0 || owner.size() != pixels || edge.size() != pixels)
    throw std::invalid_argument("CountContacts: a " + std::to_string(width) + " x " + std::to_string(height) +
                                " image needs that many owners and edge marks, got " + std::to_string(owner.size()) +
                                " and " + std::to_string(edge.size()));
  PixelContacts contacts;
  const int w = width, h = height;
  // The last pair's entry: along a border between two primitives most visits are of one pair, and
  // an unordered_map's entries stay where they are as others are added.
  uint64_t last_key = 0;
  Contacts* last = nullptr;
  // Pixel i (owner a) and j, `step` pixels on (1 or 2; mid the pixel between them, i itself at 1).
  auto visit = [&](int i, int a, int j, int mid, int step) {
    const int b = owner[static_cast<size_t>(j)];
    if (b < 0 || b == a) return;
    if (step == 2 && owner[static_cast<size_t>(mid)] >= 0 && !edge[static_cast<size_t>(mid)]) return;
    const uint64_t key = ContactKey(std::min(a, b), std::max(a, b));
    if (!last || key != last_key) {
      last = &contacts[key];
      last_key = key;
    }
    Contacts& c = *last;
    if (edge[static_cast<size_t>(i)] || edge[static_cast<size_t>(j)] || edge[static_cast<size_t>(mid)]) ++c.across;
    else ++c.plain;
  };
  auto pixel = [&](int u, int v) {
    const int i = v * w + u, a = owner[static_cast<size_t>(i)];
    if (a < 0) return;
    if (u + 1 < w) visit(i, a, i + 1, i, 1);
    if (v + 1 < h) visit(i, a, i + w, i, 1);
    if (u + 2 < w) visit(i, a, i + 2, i + 1, 2);
    if (v + 2 < h) visit(i, a, i + 2 * w, i + w, 2);
  };
  for (int v = 0; v < h; ++v) {
    int u = 0;
#if defined(__SSE2__)
    // Four pixels at a time where all their neighbours exist: they are visited (in the same order,
    // so the counts and the map's entries are the same) only when one of them has a neighbour of
    // another primitive. Most of a view's pixels have none, and testing them one by one left the
    // loop waiting on mispredicted branches at every unowned pixel.
    if (v + 2 < h) {
      const int* const row = owner.data() + static_cast<size_t>(v) * w;
      const __m128i none = _mm_set1_epi32(-1);
      for (; u + 6 <= w; u += 4) {  // the pixels u..u+3 and their neighbours up to u+5
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + u));
        __m128i other = _mm_setzero_si128();  // lanes with a neighbour owned by another primitive
        for (const int d : {1, w, 2, 2 * w}) {
          const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + u + d));
          other = _mm_or_si128(other, _mm_andnot_si128(_mm_cmpeq_epi32(a, b), _mm_cmpgt_epi32(b, none)));
        }
        if (_mm_movemask_epi8(_mm_and_si128(other, _mm_cmpgt_epi32(a, none))) == 0) continue;
        for (int k = 0; k < 4; ++k) pixel(u + k, v);
      }
    }
#endif
    for (; u < w; ++u) pixel(u, v);
  }
  return contacts;
}

}  // namespace primscene::perception
