// One integer per cell of a regular 3D grid (voxel grids, hash grids): 21 bits per axis after an
// offset of 2^20, x in the high bits, so sorting the keys orders the cells as (x, y, z)
// lexicographically. Exact within +-2^20 cells per axis (+-10 km at 1 cm); cells beyond wrap around
// and may share a key with a cell inside, which callers with an exact test then filter.
#pragma once

#include <cstdint>

namespace primscene::perception {

inline uint64_t PackCellKey(int64_t x, int64_t y, int64_t z) {
  constexpr int64_t kOffset = int64_t{1} << 20;
  constexpr uint64_t kMask = (uint64_t{1} << 21) - 1;
  return ((static_cast<uint64_t>(x + kOffset) & kMask) << 42) | ((static_cast<uint64_t>(y + kOffset) & kMask) << 21) |
         (static_cast<uint64_t>(z + kOffset) & kMask);
}

}  // namespace primscene::perception
