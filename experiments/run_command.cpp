// primscene run CONFIG: the first paper's experiment IV-A end to end. Per view: render -> perceive
// -> fuse -> score against the ground truth of the WHOLE trajectory (so the curves rise as the
// scene is covered, like Fig. 6). Writes results/<name>/ (metrics.csv, fig6.png, fig7.png, the
// final model, snapshots, config.yaml) and prints a summary table.
#include <algorithm>
#include <cmath>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <optional>
#include <set>
#include <thread>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include "commands.h"
#include "perception_loop.h"
#include "primitive_mesh.h"
#include "primscene/perception/core/staging_dir.h"
#include "primscene/perception/eval/ground_truth.h"
#include "primscene/sim/ground_truth_cloud.h"
#include "primscene/sim/sim_error.h"
#include "primscene/sim/simulator.h"

#ifndef PRIMSCENE_PLOT_SCRIPT
#define PRIMSCENE_PLOT_SCRIPT "experiments/plot_kitchen.py"
#endif

namespace primscene::cli {
namespace {
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

struct ExperimentSettings {
  // 0-based views drawn with the fused primitives. The defaults (the 58-view kitchen's) that a
  // shorter trajectory lacks are skipped; a view given in the config must be on the trajectory.
  std::vector<int> snapshot_views{9, 29, 57};
  bool snapshot_views_given = false;
  bool plots = true;       // fig6.png / fig7.png through matplotlib
  int repeat = 1;          // run the trajectory this many times (memory-growth studies), >= 1
  int score_every = 1;     // score every k-th view (and always the last), >= 1
  // Perceive, fuse and score view t on a worker thread while the main thread renders view t + 1
  // (and, for the ground truth, voxelise view i while rendering view i + 1). The results are the
  // same either way; only the wall time and the per-stage times (which then overlap) change.
  bool pipeline = true;
};

void Read(ConfigReader& root, ExperimentSettings* s) {
  ConfigReader r = root.Child("experiment");
  std::vector<double> views(s->snapshot_views.begin(), s->snapshot_views.end());
  s->snapshot_views_given = r.Has("snapshot_views");
  r.Read("snapshot_views", &views);
  for (size_t k = 0; k < views.size(); ++k)  // the trajectory's length is checked once it is known
    if (!(views[k] >= 0) || views[k] != std::floor(views[k]) || views[k] > 1e9) {
      char value[32];
      std::snprintf(value, sizeof value, "%g", views[k]);
      throw ConfigError("experiment.snapshot_views[" + std::to_string(k) + "]: " + value +
                        " is not a view index (an integer >= 0) (" + root.Source("experiment.snapshot_views") +
                        ")");
    }
  s->snapshot_views.assign(views.begin(), views.end());
  r.Read("plots", &s->plots);
  r.Read("repeat", &s->repeat, 1, 1000);
  r.Read("score_every", &s->score_every, 1, 100000);
  r.Read("pipeline", &s->pipeline);
}

const char* kPython = "/usr/bin/python3";  // Debian's python3-matplotlib lives here

// fig6 / fig7 through plot_kitchen.py. With Start() the script runs from the first view on, at the
// lowest priority, so that its matplotlib import (about a second) takes the cores' idle time rather
// than the wall time after the last view; Finish() hands it the paths and waits for it. Without
// Start(), Finish() runs the script there and then.
class Plotter {
 public:
  ~Plotter() {
    if (pipe_) pclose(pipe_);  // stdin closes first: the script exits without drawing
  }
  void Start() {
    pipe_ = popen(("nice -n 19 " + std::string(kPython) + " " + PRIMSCENE_PLOT_SCRIPT + " --wait").c_str(), "w");
  }
  // The exit status of the script (0 = both figures written).
  int Finish(const std::string& csv, const std::string& out_dir) {
    if (!pipe_) return std::system(Command(csv, out_dir).c_str());
    // A script that failed early has closed its stdin: no SIGPIPE, the status says it.
    void (*previous)(int) = std::signal(SIGPIPE, SIG_IGN);
    std::fprintf(pipe_, "%s\n%s\n", csv.c_str(), out_dir.c_str());
    std::fflush(pipe_);
    const int status = pclose(pipe_);
    pipe_ = nullptr;
    std::signal(SIGPIPE, previous);
    return status;
  }
  static std::string Command(const std::string& csv, const std::string& out_dir) {
    return std::string(kPython) + " " + PRIMSCENE_PLOT_SCRIPT + " '" + csv + "' '" + out_dir + "'";
  }

 private:
  FILE* pipe_ = nullptr;
};

std::vector<sim::OverlayShape> Overlays(const std::vector<perception::Primitive>& primitives) {
  std::vector<sim::OverlayShape> out;
  for (const auto& p : primitives) {
    sim::OverlayShape o;
    const Eigen::VectorXd& c = p.coefficients;
    const Eigen::Vector3f colour = TypeColour(p.type);
    o.rgba = Eigen::Vector4f(colour.x(), colour.y(), colour.z(), 0.55f);
    switch (p.type) {
      case perception::PrimitiveType::kPlane: {
        o.kind = sim::OverlayShape::Kind::kBox;
        o.centre = p.obb.centre;
        o.rotation = p.obb.rotation;
        o.size = p.obb.half_extents_m.cwiseMax(0.004);  // a plane drawn as a 8 mm slab
        int thin = 0;
        p.obb.half_extents_m.minCoeff(&thin);
        o.size(thin) = 0.004;
        break;
      }
      case perception::PrimitiveType::kCylinder:
      case perception::PrimitiveType::kCone: {  // a cone is drawn as the cylinder of its mean radius
        o.kind = sim::OverlayShape::Kind::kCylinder;
        const Eigen::Vector3d axis = c.segment<3>(3).normalized();
        const Eigen::Vector3d origin = c.head<3>();
        double lo = 1e9, hi = -1e9;
        for (int i = 0; i < p.inliers_world.cols(); ++i) {
          const double t = (p.inliers_world.col(i).cast<double>() - origin).dot(axis);
          lo = std::min(lo, t);
          hi = std::max(hi, t);
        }
        if (hi < lo) continue;
        o.centre = origin + 0.5 * (lo + hi) * axis;
        const Eigen::Vector3d helper = std::abs(axis.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
        const Eigen::Vector3d x = axis.cross(helper).normalized();
        o.rotation.col(0) = x;
        o.rotation.col(1) = axis.cross(x);
        o.rotation.col(2) = axis;
        const double radius = p.type == perception::PrimitiveType::kCylinder ? c(6) : 0.5 * (lo + hi) * std::tan(c(6));
        o.size = Eigen::Vector3d(radius, 0.5 * (hi - lo), 0);
        break;
      }
      case perception::PrimitiveType::kSphere:
        o.kind = sim::OverlayShape::Kind::kSphere;
        o.centre = c.head<3>();
        o.size = Eigen::Vector3d(c(3), 0, 0);
        break;
      default:
        continue;
    }
    out.push_back(o);
  }
  return out;
}

}  // namespace

int RunExperiment(const RunOptions& options) {
  sim::SimConfig sim_config;
  PerceptionSettings perception_settings;
  ExperimentSettings settings;
  YAML::Node resolved;
  std::unique_ptr<sim::Simulator> simulator;
  try {
    ConfigReader reader = OpenConfig(options.config, options.overrides);
    Read(reader, &sim_config);
    Read(reader, sim_config.seed, &perception_settings);
    Read(reader, &settings);
    reader.Finish();
    RequireComputedNormals(perception_settings, reader.Source("perception.preprocess.normals.method"));
    resolved = reader.Resolved();
    // The plotting check (a Python start, a third of a second) runs beside the simulator's set-up.
    std::future<int> matplotlib;
    if (settings.plots)
      matplotlib = std::async(std::launch::async, [] {
        return std::system((std::string(kPython) + " -c 'import matplotlib' 2>/dev/null").c_str());
      });
    // Perception reads colour only for its colour edges; without them the colour pass is skipped
    // per view (snapshots render their own colour image).
    sim_config.render.rgb = perception_settings.extraction.preprocess.colour_edges.enabled;
    resolved["render"]["rgb"] = sim_config.render.rgb;  // the value used, whatever the config said
    simulator = std::make_unique<sim::Simulator>(sim_config);
    // Snapshot views: one given in the config must be on the trajectory; the defaults it lacks are
    // dropped, and the resolved config then lists the views drawn, so that it repeats the run.
    const size_t views = simulator->num_views();
    for (size_t k = 0; settings.snapshot_views_given && k < settings.snapshot_views.size(); ++k)
      if (static_cast<size_t>(settings.snapshot_views[k]) >= views)
        throw ConfigError("experiment.snapshot_views[" + std::to_string(k) + "]: view " +
                          std::to_string(settings.snapshot_views[k]) + " is beyond the trajectory's " +
                          std::to_string(views) + " views (0-based) (" +
                          reader.Source("experiment.snapshot_views") + ")");
    const size_t given = settings.snapshot_views.size();
    settings.snapshot_views.erase(std::remove_if(settings.snapshot_views.begin(), settings.snapshot_views.end(),
                                                 [&](int v) { return static_cast<size_t>(v) >= views; }),
                                  settings.snapshot_views.end());
    if (settings.snapshot_views.size() != given) {
      YAML::Node drawn(YAML::NodeType::Sequence);
      for (int v : settings.snapshot_views) drawn.push_back(v);
      drawn.SetStyle(YAML::EmitterStyle::Flow);
      resolved["experiment"]["snapshot_views"] = drawn;
    }
    if (matplotlib.valid() && matplotlib.get() != 0)
      throw ConfigError("experiment.plots: " + std::string(kPython) +
                        " with matplotlib is needed for fig6/fig7 (scripts/setup.sh installs python3-matplotlib), "
                        "or set experiment.plots: false");
  } catch (const std::runtime_error& e) {  // ConfigError, sim::SimError, an unreadable input: a setup error
    std::fprintf(stderr, "primscene run: %s\n", e.what());
    return kExitSetup;
  }
  const std::string name = std::filesystem::path(options.config).stem().string();
  const std::string out_dir = options.out_dir.empty() ? "results/" + name : options.out_dir;
  if (!OutputFolderUsable("primscene run", out_dir)) return kExitSetup;
  const bool tty = isatty(fileno(stdout));
  try {
    sim::Simulator& sim = *simulator;
    const size_t n = sim.num_views();
    const auto run_start = Clock::now();
    Plotter plotter;  // a failed run closes its stdin: the script then exits without drawing
    if (settings.plots && settings.pipeline) plotter.Start();
    std::printf("primscene run: %s, %zu views x %d (GL: %s), segmenter %s -> %s\n", name.c_str(), n, settings.repeat,
                sim.renderer().gl().renderer().c_str(), perception_settings.extraction.segmenter.c_str(),
                out_dir.c_str());
    if (perception::ReadsPointLabels(perception_settings.extraction.segmenter))
      std::printf("segment.labels: the renderer's surface labels are the segments (a ceiling for fit, fusion and "
                  "metrics, not a method)\n");

    // One pass over the views: each is rendered once. Its noise-free depth and labels go into the
    // ground truth G, its noisy copy to perception. The metrics compare every view's memory to the
    // G of the whole trajectory (so the curves rise as the scene is covered, like Fig. 6), and G is
    // whole only after the last view: the first pass's memory states are kept (each primitive
    // version once) and scored then, on every core. Later passes (experiment.repeat) are scored as
    // they run.
    sim::GroundTruthCloud gt_voxels = sim::MakeGroundTruthCloud(sim_config);
    const perception::Intrinsics K = sim.scene().intrinsics();
    StagingDir dir(out_dir);
    std::filesystem::create_directories(dir.File("snapshots"));
    PerceptionLoop loop(perception_settings);
    std::unique_ptr<perception::MetricsTracker> scorer;  // made once G is whole
    perception::ModelHistory history;                    // the scored views' memory until then
    // Per-view rows, written once the loop is done (the CSV lives in the staging folder anyway).
    struct Row {
      double stamp_s = 0;
      int added = 0, removed = 0, modified = 0, merged = 0;
      size_t primitives = 0, extracted = 0;
      double render_ms = 0, cloud_ms = 0, pre_ms = 0, seg_ms = 0, fit_ms = 0, fuse_ms = 0, score_ms = 0;
      std::string status;
      bool scored = false;
      double inlier = NAN, overlap = NAN;
    };
    std::vector<Row> rows;
    perception::MetricsResult last_metrics;
    std::map<std::string, int> statuses;
    const size_t total = n * settings.repeat;
    // Every 10th view and the last (every view on a terminal); with experiment.score_every > 1
    // every scored view.
    auto progress = [&](const char* what, size_t t, const Row& row, bool indices) {
      const bool shown = indices && settings.score_every > 1 && row.scored;
      if (!(tty || shown || (t + 1) % 10 == 0 || t + 1 == total)) return;
      std::printf("%s  %s %3zu/%zu", tty ? "\r" : "", what, t + 1, total);
      if (indices && row.scored) std::printf("  inlier %.3f  overlap %.3f", row.inlier, row.overlap);
      std::printf("  primitives %4zu  +%d -%d ~%d%s", row.primitives, row.added, row.removed, row.modified,
                  tty ? "   " : "\n");
      std::fflush(stdout);
    };
    // View t's ground truth -> perceive -> fuse -> score (or keep, before G is whole); touches only
    // G, the loop, the scorer, the history and last_metrics, so it may run on a worker while the
    // main thread renders the next view into the other frame. Views run in order either way.
    auto perceive = [&](const sim::SimFrame* frame, std::vector<perception::ArmBox> boxes, size_t t,
                        double render_ms) {
      if (t < n) gt_voxels.Add(frame->ideal.depth_m, frame->ideal.labels, K, frame->T_world_camera_true);
      const auto step = loop.Process(frame->frame, boxes, &frame->labels);
      Row row;
      const auto& fs = step.fusion.stats;
      row.stamp_s = frame->frame.stamp_s;
      row.added = fs.added;
      row.removed = fs.removed;
      row.modified = fs.modified;
      row.merged = fs.merged;
      row.primitives = loop.memory().size();
      row.extracted = step.extraction.primitives.size();
      row.render_ms = render_ms;
      row.cloud_ms = step.cloud_ms;
      row.pre_ms = step.extraction.preprocess_ms;
      row.seg_ms = step.extraction.segment_ms;
      row.fit_ms = step.extraction.fit_ms;
      row.fuse_ms = step.fuse_ms;
      row.status = perception::ToString(step.extraction.status);
      row.scored = (t % settings.score_every == 0) || t + 1 == total;
      if (row.scored && scorer) {
        const auto s0 = Clock::now();
        last_metrics = scorer->Score(loop.memory().Snapshot());
        row.score_ms = Ms(s0, Clock::now());
        row.inlier = last_metrics.inlier_index;
        row.overlap = last_metrics.overlapping_index;
      } else if (row.scored) {
        history.Add(loop.memory().Snapshot());
      }
      return row;
    };
    // On the main thread, once view t's worker is done (and before the next one starts).
    auto record = [&](Row row) {
      statuses[row.status]++;
      progress(scorer ? "view" : "perceived view", rows.size(), row, scorer != nullptr);
      rows.push_back(std::move(row));
    };
    // Once the first pass is perceived: G is whole; score the kept states in order.
    auto score_first_pass = [&] {
      if (tty) std::printf("\n");
      const perception::GroundTruthCloud G = perception::ToGroundTruth(gt_voxels.ToCloud());
      std::printf("ground truth: %zu points (%.0f mm voxels) on %zu surfaces; scoring %zu views (%zu primitive "
                  "versions)\n",
                  G.labels.size(), 1000 * sim_config.export_config.gt_voxel_m, sim.scene().surfaces().size(),
                  history.size(), history.versions());
      const int threads = settings.pipeline ? static_cast<int>(std::max(1u, std::thread::hardware_concurrency())) : 1;
      scorer = std::make_unique<perception::MetricsTracker>(G, perception_settings.metrics, threads);
      std::vector<double> score_ms;
      const auto results = scorer->ScoreAll(history, &score_ms);
      size_t k = 0;
      for (size_t t = 0; t < rows.size(); ++t) {
        Row& row = rows[t];
        if (!row.scored) continue;
        last_metrics = results[k];
        row.score_ms = score_ms[k++];
        row.inlier = last_metrics.inlier_index;
        row.overlap = last_metrics.overlapping_index;
        progress("view", t, row, true);
      }
      history.Clear();
    };
    // Snapshot: the fused primitives over the scene, drawn from view `view`'s camera. With
    // experiment.pipeline a snapshot view's memory is taken once its perception is recorded and
    // drawn while the worker perceives the next view, rather than stopping the pipeline for it.
    auto draw_snapshot = [&](size_t view, const std::vector<sim::OverlayShape>& overlays) {
      Apply(sim.views()[view], &sim.scene());  // the next Render() applies its own view
      cv::Mat bgr;
      sim.renderer().RenderRgb(&bgr, &overlays);
      char file[64];
      std::snprintf(file, sizeof file, "snapshots/view_%03zu.png", view);
      cv::imwrite(dir.File(file), bgr);
    };
    auto is_snapshot_view = [&](size_t t) {
      return t < n && std::find(settings.snapshot_views.begin(), settings.snapshot_views.end(), static_cast<int>(t)) !=
                          settings.snapshot_views.end();
    };
    constexpr size_t kNoView = static_cast<size_t>(-1);
    size_t snapshot_due = kNoView;  // a snapshot view still in perception
    sim::SimFrame frames[2];
    std::future<Row> pending;  // after frames: destroyed (joined) first
    for (size_t t = 0; t < total; ++t) {
      const size_t i = t % n;  // later loops revisit the same poses with fresh sensor noise
      sim::SimFrame& frame = frames[settings.pipeline ? t % 2 : 0];  // the worker may still read the other
      const auto t0 = Clock::now();
      sim.Render(i, &frame);
      frame.frame.stamp_s += static_cast<double>(t / n) * n * sim_config.trajectory.period_s;
      frame.frame.index = static_cast<int>(t);
      const double render_ms = Ms(t0, Clock::now());
      if (pending.valid()) record(pending.get());
      std::optional<std::pair<size_t, std::vector<sim::OverlayShape>>> snapshot;  // the memory after view t - 1
      if (snapshot_due != kNoView) snapshot.emplace(snapshot_due, Overlays(loop.memory().Snapshot()));
      snapshot_due = kNoView;
      if (t == n) score_first_pass();  // the first pass is perceived: G is whole
      if (settings.pipeline)
        pending = std::async(std::launch::async, perceive, &frame, frame.ArmBoxes(), t, render_ms);
      else
        record(perceive(&frame, frame.ArmBoxes(), t, render_ms));
      if (snapshot) draw_snapshot(snapshot->first, snapshot->second);
      if (is_snapshot_view(t)) {
        if (settings.pipeline) snapshot_due = t;
        else draw_snapshot(t, Overlays(loop.memory().Snapshot()));
      }
    }
    if (pending.valid()) record(pending.get());
    if (snapshot_due != kNoView) draw_snapshot(snapshot_due, Overlays(loop.memory().Snapshot()));
    if (!scorer) score_first_pass();
    std::ofstream csv(dir.File("metrics.csv"));
    csv << "view,stamp_s,inlier_index,overlapping_index,added,removed,modified,merged,primitives,"
           "extracted,render_ms,cloud_ms,preprocess_ms,segment_ms,fit_ms,fuse_ms,score_ms,status\n";
    double sum_render = 0, sum_pre = 0, sum_seg = 0, sum_fit = 0, sum_fuse = 0, sum_score = 0, sum_cloud = 0;
    std::vector<std::array<double, 4>> table;  // view, inlier, overlap, primitives for the summary
    for (size_t t = 0; t < rows.size(); ++t) {
      const Row& r = rows[t];
      sum_render += r.render_ms;
      sum_cloud += r.cloud_ms;
      sum_pre += r.pre_ms;
      sum_seg += r.seg_ms;
      sum_fit += r.fit_ms;
      sum_fuse += r.fuse_ms;
      sum_score += r.score_ms;
      char line[512];
      std::snprintf(line, sizeof line, "%zu,%.6f,%.6f,%.6f,%d,%d,%d,%d,%zu,%zu,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%s\n", t,
                    r.stamp_s, r.inlier, r.overlap, r.added, r.removed, r.modified, r.merged, r.primitives,
                    r.extracted, r.render_ms, r.cloud_ms, r.pre_ms, r.seg_ms, r.fit_ms, r.fuse_ms, r.score_ms,
                    r.status.c_str());
      csv << line;
      if (r.scored) table.push_back({double(t), r.inlier, r.overlap, double(r.primitives)});
    }
    if (tty) std::printf("\n");
    FinishFile(csv, dir.File("metrics.csv"));
    // fig6 / fig7: with experiment.pipeline the plotter (started before the first view) draws
    // them beside the model export.
    std::future<int> plotting;
    if (settings.plots)
      plotting = std::async(settings.pipeline ? std::launch::async : std::launch::deferred,
                            [&] { return plotter.Finish(dir.File("metrics.csv"), dir.path()); });
    loop.WriteModel(dir);
    const std::vector<perception::Primitive> final_model = loop.memory().Snapshot();  // by ascending id
    {
      // Where the final indices come from: one row per ground-truth segment (eqs. 7-9), joined with
      // the simulator's surface table.
      std::map<uint32_t, const sim::Surface*> surfaces;
      for (const auto& surface : simulator->scene().surfaces()) surfaces[surface.label] = &surface;
      const auto& memory = final_model;
      std::ofstream seg_csv(dir.File("segment_scores.csv"));
      seg_csv.precision(9);
      seg_csv << "label,object,part,type,gt_points,inlier,inlier_primitive_id,overlap,overlap_primitive_id,"
                 "overlap_primitive_type,overlap_coverage,overlap_purity\n";
      for (const auto& sc : last_metrics.per_segment) {
        const auto it = surfaces.find(sc.label);
        const bool known = it != surfaces.end();
        auto id = [&](int k) { return k >= 0 && k < static_cast<int>(memory.size()) ? memory[k].id : -1; };
        seg_csv << sc.label << "," << (known ? it->second->object : "") << "," << (known ? it->second->part : "") << ","
                << (known ? perception::ToString(it->second->type) : "") << "," << sc.points << "," << sc.inlier << ","
                << id(sc.inlier_primitive) << "," << sc.overlap << "," << id(sc.overlap_primitive) << ","
                << (sc.overlap_primitive >= 0 ? perception::ToString(memory[sc.overlap_primitive].type) : "") << ","
                << sc.OverlapCoverage() << "," << sc.OverlapPurity() << "\n";
      }
      FinishFile(seg_csv, dir.File("segment_scores.csv"));
    }
    WriteYamlFile(resolved, dir.File("config.yaml"));
    if (plotting.valid() && plotting.get() != 0)
      throw std::runtime_error("plotting failed: " + Plotter::Command(dir.File("metrics.csv"), dir.path()));
    dir.Commit();
    const double wall_s = Ms(run_start, Clock::now()) / 1000;

    // Summary.
    std::printf("\n%6s %12s %17s %11s\n", "view", "InlierIndex", "OverlappingIndex", "primitives");
    for (size_t k = 0; k < table.size(); ++k) {
      const bool show = table.size() <= 12 || k % std::max<size_t>(1, table.size() / 10) == 0 || k + 1 == table.size();
      if (show) std::printf("%6.0f %12.3f %17.3f %11.0f\n", table[k][0] + 1, table[k][1], table[k][2], table[k][3]);
    }
    const double v = static_cast<double>(total);
    std::printf("final: InlierIndex %.3f, OverlappingIndex %.3f over %d ground-truth segments; %zu fused primitives\n",
                last_metrics.inlier_index, last_metrics.overlapping_index, last_metrics.segments, loop.memory().size());
    // Both indices are means over every segment, the slivers a sensor barely sees among them: the
    // split by segment size shows how much of each comes from the small ones.
    {
      constexpr int kSmallPoints = 100;  // ground-truth points (1 cm voxels: 100 cm^2)
      int n[2] = {0, 0};
      double inlier[2] = {0, 0}, overlap[2] = {0, 0};
      for (const auto& sc : last_metrics.per_segment) {
        const int k = sc.points >= kSmallPoints;
        ++n[k];
        inlier[k] += sc.inlier;
        overlap[k] += sc.overlap;
      }
      std::printf("by segment size: %d with >= %d ground-truth points: InlierIndex %.3f, OverlappingIndex %.3f; "
                  "%d smaller: %.3f, %.3f\n",
                  n[1], kSmallPoints, n[1] ? inlier[1] / n[1] : 0.0, n[1] ? overlap[1] / n[1] : 0.0, n[0],
                  n[0] ? inlier[0] / n[0] : 0.0, n[0] ? overlap[0] / n[0] : 0.0);
      std::printf("%s\n", perception::DescribeOverlapShortfall(last_metrics).c_str());
      // Neither index counts a primitive that is no segment's best match, so a model can raise both
      // by holding more, smaller primitives: the model's size beside them shows that cost.
      std::set<int> best;
      for (const auto& sc : last_metrics.per_segment)
        if (sc.overlap_primitive >= 0) best.insert(sc.overlap_primitive);
      const auto& model = final_model;
      const size_t fused = model.size();
      const auto once = std::count_if(model.begin(), model.end(), [](const auto& p) { return p.observation_count <= 1; });
      auto share = [fused](size_t k) { return fused > 0 ? 100.0 * static_cast<double>(k) / static_cast<double>(fused) : 0.0; };
      std::printf("model size: %zu fused primitives, %.2f per ground-truth segment; %zu of them (%.0f %%) are the "
                  "best IoU match of some segment, %zu (%.0f %%) were observed in one view only\n",
                  fused, last_metrics.segments > 0 ? static_cast<double>(fused) / last_metrics.segments : 0.0,
                  best.size(), share(best.size()), static_cast<size_t>(once), share(static_cast<size_t>(once)));
    }
    std::printf("ms per view: render %.1f, cloud %.1f, preprocess %.1f, segment %.1f, fit %.1f, fuse %.1f, score %.1f\n",
                sum_render / v, sum_cloud / v, sum_pre / v, sum_seg / v, sum_fit / v, sum_fuse / v, sum_score / v);
    std::string status_line;
    for (const auto& kv : statuses) status_line += " " + kv.first + "=" + std::to_string(kv.second);
    std::printf("frames by extraction status:%s\n", status_line.c_str());
    std::printf("wall time %.1f s, peak RSS %.0f MiB, output %s\n", wall_s, PeakRssMiB(), out_dir.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "primscene run: %s\n", e.what());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace primscene::cli
