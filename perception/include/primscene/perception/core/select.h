// Index lists filtered by a per-entry test without a branch per entry: where the test's outcome is
// noise (points near a band's edge, scattered invalid pixels, a part's border), a branch on it is
// mispredicted at every change, and the extractor's loops over index lists are many.
#pragma once

#include <cstddef>
#include <vector>

namespace primscene::perception {

// Appends to `out` the entries i of `in`, in order, for which keep(i) is true. Each entry is
// written at out's next free slot, which moves on only when it is kept. `keep` must be cheap and
// safe to call on every entry (it is called on all of them) and should not branch itself.
template <typename Keep>
void AppendSelected(const std::vector<int>& in, Keep&& keep, std::vector<int>* out) {
  size_t m = out->size();
  out->resize(m + in.size());
  int* const slot = out->data();
  for (const int i : in) {
    slot[m] = i;
    m += keep(i) ? 1 : 0;
  }
  out->resize(m);
}

// The entries i of `in`, in order, for which keep(i) is true (AppendSelected to an empty list).
template <typename Keep>
std::vector<int> Selected(const std::vector<int>& in, Keep&& keep) {
  std::vector<int> out;
  AppendSelected(in, keep, &out);
  return out;
}

}  // namespace primscene::perception
