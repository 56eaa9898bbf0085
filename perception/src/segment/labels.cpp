// segment.labels: the points' own label field as the segmentation (see segmentation.h).
#include <map>

#include "primscene/perception/segment/segmentation.h"

namespace primscene::perception {

Segmentation SegmentLabels(const PreprocessedCloud& in, const LabelsConfig& config) {
  Segmentation out;
  if (!in.cloud) {
    out.ok = false;
    out.reason = "segment.labels: no cloud";
    return out;
  }
  std::map<uint32_t, std::vector<int>> by_label;  // ascending label: a deterministic segment order
  for (int i : in.valid) {
    const uint32_t label = (*in.cloud)[static_cast<size_t>(i)].label;
    if (label != 0) by_label[label].push_back(i);
  }
  if (by_label.empty()) {
    out.ok = false;
    out.reason = "segment.labels: no valid point has a label (the input needs a per-point label field)";
    return out;
  }
  for (auto& [label, indices] : by_label) {
    if (static_cast<int>(indices.size()) < config.min_points) continue;
    Segment seg;
    seg.indices = std::move(indices);
    out.segments.push_back(std::move(seg));
  }
  return out;
}

}  // namespace primscene::perception
