// primscene fuse INPUT: the perceive -> fuse loop over a recorded RGB-D sequence (TUM RGB-D folder,
// poses from its groundtruth.txt, intrinsics and depth scale from camera.yaml or the config, the
// robot's arm boxes from its arm_boxes.txt when it has one) with
// no simulator in the loop. Writes the final model (primitives, scene graph, .glb), counts.csv
// (added / removed / modified per frame) and, when `ground_truth` names a labelled PCD/PLY, the
// InlierIndex and OverlappingIndex per frame.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "commands.h"
#include "perception_loop.h"
#include "primscene/perception/core/staging_dir.h"
#include "primscene/perception/eval/ground_truth.h"
#include "primscene/perception/eval/metrics.h"
#include "primscene/perception/io/cloud_io.h"
#include "primscene/perception/io/tum_reader.h"

namespace primscene::cli {

int RunFuse(const FuseOptions& options) {
  PerceptionSettings settings;
  perception::TumReaderConfig tum_config;
  std::string ground_truth;
  YAML::Node resolved;
  try {
    if (!std::filesystem::is_directory(options.input)) throw ConfigError("TUM folder not found: " + options.input);
    ConfigReader reader = OpenConfig(options.config, options.overrides);
    int seed = 1;
    reader.Read("seed", &seed, 0);
    Read(reader, static_cast<uint64_t>(seed), &settings);
    {
      ConfigReader t = reader.Child("tum");
      Read(t, &tum_config);
    }
    reader.ReadPath("ground_truth", &ground_truth, "");  // relative to the working directory
    reader.Finish();
    RequireComputedNormals(settings, reader.Source("perception.preprocess.normals.method"));
    resolved = reader.Resolved();
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "primscene fuse: %s\n", e.what());
    return kExitSetup;
  }
  const std::string out_dir =
      options.out_dir.empty() ? "results/fuse_" + std::filesystem::path(options.input).filename().string()
                              : options.out_dir;
  if (!OutputFolderUsable("primscene fuse", out_dir, {options.input, ground_truth})) return kExitSetup;
  try {
    perception::TumSequence seq;
    perception::GroundTruthCloud G;
    try {
      seq = perception::TumSequence::Open(options.input, tum_config);
      resolved["tum"]["depth_scale"] = seq.depth_scale();  // the one used: camera.yaml's when it gives one
      RequireLabelsForCeiling(settings.extraction.segmenter, options.input, seq.has_labels(), LabelsMissing(seq));
      NoteFramesWithoutColour("primscene fuse", seq, tum_config, settings.extraction.preprocess.colour_edges.enabled);
      if (!ground_truth.empty()) {
        // The indices read each point's segment from its label: without the field every point
        // would be segment 0 and the scores meaningless.
        perception::CloudFileInfo info;
        const auto cloud = perception::ReadCloud(ground_truth, nullptr, &info);
        if (!info.has_label)
          throw std::runtime_error("ground_truth: " + ground_truth + " has no label field (the segment of each point)");
        G = perception::ToGroundTruth(*cloud);
        // The indices are means over the labelled segments: with none (an empty cloud, or every
        // label 0 = none) both would print 0.000 over 0 segments as if that were a score.
        if (std::none_of(G.labels.begin(), G.labels.end(), [](uint32_t l) { return l != 0; }))
          throw std::runtime_error("ground_truth: " + ground_truth + " has no finite point with a label > 0 (" +
                                   std::to_string(cloud->size()) + " points; label 0 is no segment)");
        // Points without finite coordinates are left out of the scores (ToGroundTruth): said, as a
        // partly broken ground truth would otherwise score as if it were whole.
        const size_t left_out = cloud->size() - static_cast<size_t>(G.points.cols());
        if (left_out > 0)
          std::fprintf(stderr,
                       "primscene fuse: note: ground_truth: %zu of %zu points of %s are not finite; they are left "
                       "out of the scores\n",
                       left_out, cloud->size(), ground_truth.c_str());
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "primscene fuse: %s\n", e.what());
      return kExitSetup;
    }
    StagingDir dir(out_dir);
    PerceptionLoop loop(settings);
    std::ofstream csv(dir.File("counts.csv"));
    csv << "frame,stamp_s,added,removed,modified,primitives,extracted,inlier_index,overlapping_index,"
           "preprocess_ms,segment_ms,fit_ms,fuse_ms,status\n";
    perception::MetricsResult metrics;
    // Incremental scoring, as in `run`: the ground truth is indexed once and a frame pays only for
    // the primitives it added or changed (a full ComputeMetrics per frame took about 1 s per kitchen
    // frame against 687k ground-truth points). Same values (metrics_test).
    std::unique_ptr<perception::MetricsTracker> tracker;
    if (!ground_truth.empty()) tracker = std::make_unique<perception::MetricsTracker>(G, settings.metrics);
    // The label images are read only for segment.labels (the ceiling); the loop passes them on to
    // no other segmenter.
    const bool ceiling = perception::ReadsPointLabels(settings.extraction.segmenter);
    for (size_t i = 0; i < seq.size(); ++i) {
      cv::Mat labels;
      const perception::RgbdFrame frame = seq.Load(i, ceiling ? &labels : nullptr);
      const auto step = loop.Process(frame, seq.ArmBoxes(i), &labels);
      if (tracker) metrics = tracker->Score(loop.memory().Snapshot());
      const auto& fs = step.fusion.stats;
      char line[512];
      std::snprintf(line, sizeof line, "%zu,%.6f,%d,%d,%d,%zu,%zu,%.6f,%.6f,%.3f,%.3f,%.3f,%.3f,%s\n", i, frame.stamp_s,
                    fs.added, fs.removed, fs.modified, loop.memory().size(), step.extraction.primitives.size(),
                    ground_truth.empty() ? NAN : metrics.inlier_index,
                    ground_truth.empty() ? NAN : metrics.overlapping_index, step.extraction.preprocess_ms,
                    step.extraction.segment_ms, step.extraction.fit_ms, step.fuse_ms,
                    perception::ToString(step.extraction.status));
      csv << line;
      std::printf("frame %3zu/%zu: %3zu extracted, +%d -%d ~%d, %zu fused%s\n", i + 1, seq.size(),
                  step.extraction.primitives.size(), fs.added, fs.removed, fs.modified, loop.memory().size(),
                  ground_truth.empty() ? "" : (", inlier " + std::to_string(metrics.inlier_index)).c_str());
    }
    FinishFile(csv, dir.File("counts.csv"));
    loop.WriteModel(dir);
    WriteYamlFile(resolved, dir.File("config.yaml"));
    dir.Commit();
    std::printf("fused %zu frames into %zu primitives -> %s\n", seq.size(), loop.memory().size(), out_dir.c_str());
    if (!ground_truth.empty()) {
      std::printf("final: InlierIndex %.3f, OverlappingIndex %.3f over %d ground-truth segments\n",
                  metrics.inlier_index, metrics.overlapping_index, metrics.segments);
      std::printf("%s\n", perception::DescribeOverlapShortfall(metrics).c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "primscene fuse: %s\n", e.what());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace primscene::cli
