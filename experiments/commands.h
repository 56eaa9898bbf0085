// Subcommands of the primscene CLI. Each returns the process exit code.
#pragma once

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "primscene/perception/core/config.h"
#include "primscene/perception/core/staging_dir.h"
#include "primscene/perception/io/tum_reader.h"
#include "primscene/perception/segment/segmentation.h"

namespace primscene::cli {

// Exit codes: 0 ok, 1 runtime failure, 2 setup error (bad config, missing model, no EGL).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitSetup = 2;

// False, with a message after `command`, when `out_dir` exists and is not a folder, or when the
// folder that holds it cannot be made or written in (RequireOutputFolder), or when it is or holds
// one of the command's data `inputs` (a recording `extract` reads would be replaced by its result):
// called with the setup, so that it is a setup error.
inline bool OutputFolderUsable(const char* command, const std::string& out_dir,
                               const std::vector<std::string>& inputs = {}) {
  try {
    for (const std::string& input : inputs)
      if (!input.empty() && FolderHolds(out_dir, input))
        throw std::runtime_error(out_dir + " holds the input " + input + ", which the result would replace");
    RequireOutputFolder(out_dir);
    return true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: --out %s\n", command, e.what());
    return false;
  }
}

// segment.labels (the ceiling) reads each point's label: an input without them (`has_labels`
// false; `missing` names what it lacks, e.g. "labels.txt") would fail every frame with "no valid
// point has a label". Throws std::runtime_error, a setup error.
inline void RequireLabelsForCeiling(const std::string& segmenter, const std::string& input, bool has_labels,
                                    const std::string& missing) {
  if (perception::ReadsPointLabels(segmenter) && !has_labels)
    throw std::runtime_error("perception.segmenter: segment.labels reads the points' labels, and " + input +
                             " has no " + missing);
}

// What a TUM sequence without labels lacks, for RequireLabelsForCeiling.
inline std::string LabelsMissing(const perception::TumSequence& seq) {
  return seq.frame_without_labels().empty() ? "labels.txt"
                                            : "label image for " + seq.frame_without_labels() + " in labels.txt";
}

// A note on stderr, after `command`, when some of a recorded sequence's depth frames have no
// colour image within the association tolerance, or the sequence has none at all: they are
// processed without colour edges. Nothing when preprocess.colour_edges is off (`colour_edges`).
inline void NoteFramesWithoutColour(const char* command, const perception::TumSequence& seq,
                                    const perception::TumReaderConfig& config, bool colour_edges) {
  if (!colour_edges) return;
  // A depth-only recording runs without colour edges: said, as the segments then differ (fronts of
  // one colour-separated plane merge).
  if (!seq.has_colour()) {
    std::fprintf(stderr,
                 "%s: note: %s has no colour images (no rgb.txt, or an empty one); its frames are processed "
                 "without colour edges (preprocess.colour_edges)\n",
                 command, seq.folder().c_str());
    return;
  }
  if (seq.frames_without_colour() == 0) return;
  std::fprintf(stderr,
               "%s: note: %zu of %zu depth frames have no colour image within %g s (tum.max_time_difference_s); "
               "they are processed without colour (no colour edges)\n",
               command, seq.frames_without_colour(), seq.size(), config.max_time_difference_s);
}

// The sections of an experiment's config that the simulator's commands (render, bench render) do
// not read: allowed, so that every experiment config renders as it is (the regression run's, with
// its `experiment` section, was refused as "unknown key 'experiment'"), and kept as given in the
// resolved config. `run`, `extract` and the perception benches read and check them.
inline void AllowPerceptionSections(ConfigReader& reader) {
  for (const char* section : {"perception", "fusion", "graph", "eval", "frustum", "experiment"}) reader.Raw(section);
}

struct RenderOptions {
  std::string config;
  std::string out_dir;  // default results/<config stem>
  std::vector<std::string> overrides;
  bool quiet = false;
};
int RunRender(const RenderOptions& options);

struct BenchRenderOptions {
  std::string config;  // default: experiments/configs/kitchen58.yaml
  std::vector<std::string> overrides;
  int frames = 30;
  int warmup = 3;
};
int RunBenchRender(const BenchRenderOptions& options);

struct RunOptions {
  std::string config;
  std::string out_dir;  // default results/<config stem>
  std::vector<std::string> overrides;
};
int RunExperiment(const RunOptions& options);

struct ExtractOptions {
  std::string input;   // PCD/PLY file, TUM folder or render config
  std::string config;  // perception settings for file/TUM inputs
  std::string out_dir;
  std::vector<std::string> overrides;
};
int RunExtract(const ExtractOptions& options);

struct FuseOptions {
  std::string input;   // TUM RGB-D folder
  std::string config;
  std::string out_dir;
  std::vector<std::string> overrides;
};
int RunFuse(const FuseOptions& options);

int RunStages();
int RunBenchFusion(int frames);

struct BenchPerceptionOptions {
  std::string config;
  std::vector<std::string> overrides;
  int frames = 58;  // views of the trajectory used (from the start)
  std::vector<std::string> backends;  // empty: every registered segmentation backend
  bool details = false;               // print every unmatched surface
  // Each frame's extraction runs this many times; its stage times are the minimum over the runs
  // (the rest of a run is the same: the repeats must give identical primitives, or the bench fails).
  int repeat = 1;
  // With a folder: bench_perception.json (every figure printed, per backend) and config.yaml (the
  // resolved config) are written there, for sweeps and regression scripts; nothing when empty.
  std::string out_dir;
};
int RunBenchPerception(const BenchPerceptionOptions& options);

struct BenchSupervoxelsOptions {
  std::string config;
  std::vector<std::string> overrides;
  int frames = 58;
};
int RunBenchSupervoxels(const BenchSupervoxelsOptions& options);

}  // namespace primscene::cli
