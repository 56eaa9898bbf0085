// Fusion benchmark (not a test): a memory of `stored` plane patches (0.6 m squares, 64 points)
// spread over a square world at a fixed density (0.5 per m^2, so what a camera sees does not grow
// with the memory), then `frames` frames of a camera walking through it, each fusing `per_frame`
// new patches in view (half re-observations of stored ones, half new). Only Fuse() is timed.
// Seeded: same arguments = same work. `primscene bench fusion` calls it with 1e3, 1e4, 1e5.
#pragma once

namespace primscene::perception {

struct BenchFusionResult {
  double ms_per_frame = 0;  // mean wall time of Fuse() [ms]
  double in_view = 0;       // mean stored primitives in view per frame
  double added = 0, removed = 0, modified = 0;  // means per frame
  int stored_after = 0;
};

BenchFusionResult BenchFusionDetailed(int stored, int per_frame, int frames, unsigned seed = 1);
// ms per frame.
double BenchFusion(int stored, int per_frame, int frames);

}  // namespace primscene::perception
