// Dense indices 0, 1, 2, ... for 64-bit keys (packed cell keys, cell_key.h) in the order they first
// appear: an open-addressing table (linear probing, multiplicative hash, at most half full) of
// indices into the list of keys. Voxel grids keep their voxels in a vector beside it, indexed alike.
// In a profile of the kitchen run the std::unordered_map it replaced took 6.3 % of the samples,
// this table 4.1 % (sim::GroundTruthCloud).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace primscene::perception {

class KeyIndex {
 public:
  // 2^log2_slots slots to start with (the table doubles whenever it is half full), log2_slots >= 1.
  explicit KeyIndex(int log2_slots = 6) : table_(size_t{1} << log2_slots, 0), shift_(64 - log2_slots) {}

  // The index of `key`; a key not seen before gets the next index and *inserted = true.
  uint32_t FindOrInsert(uint64_t key, bool* inserted) {
    const size_t mask = table_.size() - 1;
    for (size_t slot = Slot(key);; slot = (slot + 1) & mask) {
      const uint32_t entry = table_[slot];
      if (entry != 0 && keys_[entry - 1] == key) {
        *inserted = false;
        return entry - 1;
      }
      if (entry != 0) continue;
      table_[slot] = static_cast<uint32_t>(keys_.size()) + 1;
      keys_.push_back(key);
      if (2 * keys_.size() > table_.size()) Grow();
      *inserted = true;
      return static_cast<uint32_t>(keys_.size()) - 1;
    }
  }
  const std::vector<uint64_t>& keys() const { return keys_; }  // by index
  size_t size() const { return keys_.size(); }

 private:
  size_t Slot(uint64_t key) const { return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_); }
  // Every key into a table twice the size.
  void Grow() {
    table_.assign(table_.size() * 2, 0);
    --shift_;
    const size_t mask = table_.size() - 1;
    for (size_t i = 0; i < keys_.size(); ++i) {
      size_t slot = Slot(keys_[i]);
      while (table_[slot] != 0) slot = (slot + 1) & mask;
      table_[slot] = static_cast<uint32_t>(i) + 1;
    }
  }

  std::vector<uint32_t> table_;  // slot -> index + 1, 0 = empty; size a power of two
  std::vector<uint64_t> keys_;   // per index
  int shift_;                    // 64 - log2(table_.size())
};

}  // namespace primscene::perception
