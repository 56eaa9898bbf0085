// Where the primitives of one organized view touch in the image: fit.coplanar's evidence (with the
// colour edges) for keeping two coplanar planes apart or merging them.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace primscene::perception {

// One pair of primitives' pixel contacts: across a colour edge, and plain (without one).
struct Contacts {
  int across = 0, plain = 0;
};

// The key of the pair (lower id, higher id) in PixelContacts.
inline uint64_t ContactKey(int lower, int higher) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(lower)) << 32) | static_cast<uint32_t>(higher);
}

using PixelContacts = std::unordered_map<uint64_t, Contacts>;

// The contacts in a width x height image, `owner` its primitive per pixel (-1 none) and `edge` 1 on
// a colour edge (row-major, width * height entries each). Two pixels of two primitives, 1 or 2
// pixels apart in a row or column, are a contact; at 2 apart only when the pixel between them is
// owned by no primitive or lies on an edge. A contact is across an edge when either pixel, or the
// one between them, lies on one; plain otherwise. Throws std::invalid_argument when the sizes
// disagree.
PixelContacts CountContacts(int width, int height, const std::vector<int>& owner, const std::vector<uint8_t>& edge);

}  // namespace primscene::perception
