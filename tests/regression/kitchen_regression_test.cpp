// Metric regression on a reduced kitchen run (experiments/configs/kitchen_regression.yaml: the
// kitchen scene, 8 views): the pipeline is deterministic (two runs, identical metrics.csv apart
// from timings; the second from the first one's resolved config.yaml, so that file repeats the
// run, and with experiment.pipeline off, so perceiving view t on a worker while view t + 1
// renders must change nothing), and its final metrics match the golden values in
// results/reference/kitchen_regression.json within the tolerances recorded there (each with its
// reason). Regenerate the reference only for an intended change, and say why in the commit.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "../sim/sim_test_util.h"

namespace {
namespace fs = std::filesystem;
using primscene::sim::testing::RunCli;

// metrics.csv rows as column -> value strings.
std::vector<std::map<std::string, std::string>> ReadCsv(const fs::path& path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) header.push_back(c);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(f, line)) {
    std::stringstream ls(line);
    std::map<std::string, std::string> row;
    size_t i = 0;
    for (std::string v; std::getline(ls, v, ',') && i < header.size(); ++i) row[header[i]] = v;
    rows.push_back(row);
  }
  return rows;
}

TEST(KitchenRegression, DeterministicAndMatchesTheReference) {
  const fs::path dir = fs::temp_directory_path() / "primscene_kitchen_regression";
  fs::remove_all(dir);
  const std::string config = std::string(PRIMSCENE_SOURCE_DIR) + "/experiments/configs/kitchen_regression.yaml";
  std::string out;
  // With the figures: the pipelined run's plotter starts before the first view and draws them at
  // the end; the serial run below (plots on in the resolved config) draws them there and then.
  ASSERT_EQ(RunCli("run " + config + " --out " + (dir / "a").string() + " --set experiment.plots=true", &out), 0)
      << out;
  // The second run starts from the first one's resolved config (written next to its results), so
  // that file must repeat the run exactly.
  const std::string resolved = (dir / "a" / "config.yaml").string();
  ASSERT_EQ(RunCli("run " + resolved + " --out " + (dir / "b").string() + " --set experiment.pipeline=false", &out), 0)
      << out;
  for (const char* run : {"a", "b"})
    for (const char* fig : {"fig6.png", "fig7.png"}) {
      std::ifstream png(dir / run / fig, std::ios::binary);
      char magic[8] = {};
      png.read(magic, 8);
      EXPECT_EQ(std::string(magic + 1, 3), "PNG") << run << "/" << fig;
    }
  // The snapshots show the memory after their view: the pipelined run takes it once that view's
  // perception is recorded and draws it while the next view is perceived; the serial one at once.
  auto bytes = [](const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  for (const char* snapshot : {"view_003.png", "view_007.png"}) {
    const std::string in_a = bytes(dir / "a" / "snapshots" / snapshot);
    EXPECT_GT(in_a.size(), 1000u) << snapshot;
    EXPECT_EQ(in_a, bytes(dir / "b" / "snapshots" / snapshot)) << snapshot << " differs between the pipelined and the serial run";
  }
  // The final model and its graph to the byte: metrics.csv's six decimals would let a small drift
  // through.
  for (const char* file : {"primitives.json", "scene_graph.json"}) {
    const std::string in_a = bytes(dir / "a" / file);
    EXPECT_GT(in_a.size(), 1000u) << file;
    EXPECT_EQ(in_a, bytes(dir / "b" / file)) << file << " differs between the pipelined and the serial run";
  }
  const auto a = ReadCsv(dir / "a" / "metrics.csv"), b = ReadCsv(dir / "b" / "metrics.csv");
  ASSERT_EQ(a.size(), 8u);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    for (const auto& [key, value] : a[i]) {
      if (key.size() > 3 && key.compare(key.size() - 3, 3, "_ms") == 0) continue;  // timings vary
      EXPECT_EQ(value, b[i].at(key)) << "view " << i << " column " << key << " differs between the pipelined run and the serial one from its resolved config";
    }

  // segment_scores.csv: one row per ground-truth segment, the same in both runs, and its columns
  // average to the final indices (eqs. 8 and 9).
  const auto seg_a = ReadCsv(dir / "a" / "segment_scores.csv"), seg_b = ReadCsv(dir / "b" / "segment_scores.csv");
  ASSERT_FALSE(seg_a.empty());
  ASSERT_EQ(seg_a.size(), seg_b.size());
  double inlier_sum = 0, overlap_sum = 0;
  for (size_t i = 0; i < seg_a.size(); ++i) {
    EXPECT_EQ(seg_a[i], seg_b[i]) << "segment row " << i << " differs between two runs";
    EXPECT_FALSE(seg_a[i].at("object").empty()) << "segment " << seg_a[i].at("label") << " has no surface-table entry";
    inlier_sum += std::stod(seg_a[i].at("inlier"));
    overlap_sum += std::stod(seg_a[i].at("overlap"));
    // The IoU is the size-weighted mean of the best primitive's coverage and purity, so it lies
    // between the two.
    const double iou = std::stod(seg_a[i].at("overlap")), coverage = std::stod(seg_a[i].at("overlap_coverage")),
                 purity = std::stod(seg_a[i].at("overlap_purity"));
    EXPECT_LE(std::min(coverage, purity), iou + 1e-6) << "segment " << seg_a[i].at("label");
    EXPECT_GE(std::max(coverage, purity), iou - 1e-6) << "segment " << seg_a[i].at("label");
  }
  // The summary's split of the shortfall adds up to 1 - OverlappingIndex.
  {
    const size_t at = out.find("OverlappingIndex shortfall ");
    ASSERT_NE(at, std::string::npos) << out;
    const std::string line = out.substr(at, out.find('\n', at) - at);
    double total = 0, parts = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "OverlappingIndex shortfall %lf", &total), 1) << line;
    std::stringstream words(line);
    std::vector<double> numbers;
    for (std::string w; words >> w;)
      if (w.find('(') == std::string::npos && w.find('.') != std::string::npos) numbers.push_back(std::stod(w));
    ASSERT_EQ(numbers.size(), 5u) << line;  // the total and four parts
    for (size_t k = 1; k < numbers.size(); ++k) parts += numbers[k];
    EXPECT_NEAR(parts, total, 0.003) << line;  // each printed to 3 decimals
    EXPECT_NEAR(total, 1 - std::stod(b.back().at("overlapping_index")), 0.001) << line;
  }
  const double m = static_cast<double>(seg_a.size());
  EXPECT_NEAR(inlier_sum / m, std::stod(a.back().at("inlier_index")), 1e-5);
  EXPECT_NEAR(overlap_sum / m, std::stod(a.back().at("overlapping_index")), 1e-5);

  std::ifstream ref_file(std::string(PRIMSCENE_SOURCE_DIR) + "/results/reference/kitchen_regression.json");
  ASSERT_TRUE(ref_file) << "results/reference/kitchen_regression.json missing";
  const auto ref = nlohmann::json::parse(ref_file);
  const auto& last = a.back();
  for (const auto& [name, entry] : ref.at("metrics").items()) {
    const double expected = entry.at("value"), tolerance = entry.at("tolerance");
    const double measured = std::stod(last.at(name));
    std::printf("[ regression ] %-18s measured %.4f, reference %.4f +- %.4f (%s)\n", name.c_str(), measured, expected,
                tolerance, entry.at("reason").get<std::string>().c_str());
    EXPECT_NEAR(measured, expected, tolerance) << name << ": " << entry.at("reason").get<std::string>();
  }
  fs::remove_all(dir);
}

// plot_kitchen.py --wait (how a pipelined run starts it): the paths come on stdin; a run that fails
// before the end closes stdin and nothing is drawn; a malformed CSV is exit 2.
TEST(KitchenRegression, PlotterWaitsForItsPathsOnStdin) {
  const fs::path dir = fs::temp_directory_path() / "primscene_plotter";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream csv(dir / "metrics.csv");
    csv << "view,inlier_index,overlapping_index,added,removed,modified\n0,0.3,0.2,10,0,0\n1,0.5,0.4,5,1,3\n";
    std::ofstream bad(dir / "bad.csv");
    bad << "view,inlier_index\n0,0.3\n";
  }
  const std::string script = "/usr/bin/python3 " + std::string(PRIMSCENE_SOURCE_DIR) + "/experiments/plot_kitchen.py --wait";
  auto run = [&](const std::string& input) {
    return std::system(("printf '" + input + "' | " + script + " > /dev/null 2>&1").c_str());
  };
  EXPECT_EQ(run(""), 0);
  EXPECT_FALSE(fs::exists(dir / "fig6.png")) << "closed stdin: nothing drawn";
  EXPECT_EQ(run((dir / "metrics.csv").string() + "\\n" + dir.string() + "\\n"), 0);
  EXPECT_TRUE(fs::exists(dir / "fig6.png"));
  EXPECT_TRUE(fs::exists(dir / "fig7.png"));
  EXPECT_NE(run((dir / "bad.csv").string() + "\\n" + dir.string() + "\\n"), 0);
  fs::remove_all(dir);
}

// The same run with the renderer's labels as the segments (segment.labels, the ceiling): the labels
// reach the run's perception (every view extracts), and fusion over perfect parts ends above the
// default segmenter's reference OverlappingIndex (measured 0.664 against 0.645 on 8 views; 0.851
// against 0.807 on kitchen58's 58).
TEST(KitchenRegression, LabelsCeilingSegmentsEveryViewAndEndsAboveTheDefault) {
  const fs::path dir = fs::temp_directory_path() / "primscene_kitchen_regression_labels";
  fs::remove_all(dir);
  const std::string config = std::string(PRIMSCENE_SOURCE_DIR) + "/experiments/configs/kitchen_regression.yaml";
  std::string out;
  ASSERT_EQ(RunCli("run " + config + " --out " + dir.string() + " --set perception.segmenter=segment.labels", &out), 0)
      << out;
  EXPECT_NE(out.find("segment.labels: the renderer's surface labels are the segments"), std::string::npos) << out;
  const auto rows = ReadCsv(dir / "metrics.csv");
  ASSERT_EQ(rows.size(), 8u);
  for (const auto& row : rows) EXPECT_EQ(row.at("status"), "ok") << "view " << row.at("view");
  std::ifstream ref_file(std::string(PRIMSCENE_SOURCE_DIR) + "/results/reference/kitchen_regression.json");
  ASSERT_TRUE(ref_file);
  const double reference = nlohmann::json::parse(ref_file).at("metrics").at("overlapping_index").at("value");
  const double ceiling = std::stod(rows.back().at("overlapping_index"));
  std::printf("[ regression ] labels ceiling: OverlappingIndex %.4f against the default's reference %.4f\n", ceiling,
              reference);
  EXPECT_GT(ceiling, reference);
  fs::remove_all(dir);
}

}  // namespace
