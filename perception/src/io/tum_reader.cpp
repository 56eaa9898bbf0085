#include "primscene/perception/io/tum_reader.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

namespace fs = std::filesystem;

namespace primscene::perception {

namespace {
constexpr double kMinDepthScale = 1e-6, kMaxDepthScale = 1e9;  // tum.depth_scale's range, camera.yaml's too
}  // namespace

void Read(ConfigReader& r, TumReaderConfig* c) {
  r.ReadPath("camera_file", &c->camera_file, "");  // relative to the working directory
  c->depth_scale_given = r.Has("depth_scale");
  r.Read("depth_scale", &c->depth_scale, kMinDepthScale, kMaxDepthScale);
  r.Read("pose_file", &c->pose_file);
  r.Read("max_time_difference_s", &c->max_time_difference_s, 0, 10);
  r.Read("arm_boxes_file", &c->arm_boxes_file);
}

Intrinsics ReadCameraYaml(const std::string& path, double* depth_scale) {
  YAML::Node root;
  try {
    root = LoadYamlFile(path);
  } catch (const ConfigError& e) {
    throw std::runtime_error(e.what());
  }
  if (!root.IsMap()) throw std::runtime_error(path + ": expected a mapping of fx fy cx cy width height [depth_scale]");
  for (const auto& entry : root) {
    const std::string key = entry.first.as<std::string>();
    static const char* const kKeys[] = {"fx", "fy", "cx", "cy", "width", "height", "depth_scale"};
    if (std::none_of(std::begin(kKeys), std::end(kKeys), [&](const char* k) { return key == k; }))
      throw std::runtime_error(path + ": unknown key '" + key + "' (fx fy cx cy width height depth_scale)");
  }
  auto num = [&](const char* key) {
    if (!root[key]) throw std::runtime_error(path + ": missing '" + key + "'");
    double v = 0;
    try {
      v = root[key].as<double>();
    } catch (const YAML::Exception&) {
      throw std::runtime_error(path + ": '" + key + "' is not a number");
    }
    if (!std::isfinite(v)) throw std::runtime_error(path + ": '" + key + "' is not finite");
    return v;
  };
  auto pixels = [&](const char* key) {  // an image side: a whole number of pixels
    const double v = num(key);
    if (v != std::floor(v) || v < 1 || v > 1e5)
      throw std::runtime_error(path + ": '" + key + "' must be a whole number of pixels in [1, 100000]");
    return static_cast<int>(v);
  };
  Intrinsics K;
  K.fx_px = num("fx");
  K.fy_px = num("fy");
  K.cx_px = num("cx");
  K.cy_px = num("cy");
  K.width_px = pixels("width");
  K.height_px = pixels("height");
  if (!K.Valid()) throw std::runtime_error(path + ": fx, fy, width and height must be > 0");
  // The principal point on the image (pixel centres 0 .. side - 1): a cx of 5000 on a 640 wide
  // image was taken, and every ray turned.
  if (K.cx_px < 0 || K.cx_px > K.width_px || K.cy_px < 0 || K.cy_px > K.height_px)
    throw std::runtime_error(path + ": the principal point (cx, cy) = (" + std::to_string(K.cx_px) + ", " +
                             std::to_string(K.cy_px) + ") lies off the " + std::to_string(K.width_px) + "x" +
                             std::to_string(K.height_px) + " image");
  if (root["depth_scale"]) {
    const double scale = num("depth_scale");
    if (!(scale >= kMinDepthScale && scale <= kMaxDepthScale)) {
      std::ostringstream msg;
      msg << path << ": depth_scale " << scale << " is out of range [" << kMinDepthScale << ", " << kMaxDepthScale << "]";
      throw std::runtime_error(msg.str());
    }
    if (depth_scale) *depth_scale = scale;
  }
  return K;
}

namespace {

struct Line {
  double stamp = 0;
  int number = 0;  // in its file, from 1
  std::vector<std::string> fields;
};

// `one_per_stamp`: a timestamp given on two lines is an error naming both (a depth frame given
// twice was processed twice, its segments file written over; two poses or images for one time
// left the choice to the sort). Arm boxes have a line per box and share their timestamps.
std::vector<Line> ReadIndex(const std::string& path, size_t min_fields, bool one_per_stamp = true) {
  // A folder opens as a stream of no lines: "no pose within 0.02 s of depth frame 0" said nothing of
  // the folder given for the pose file.
  if (fs::is_directory(path)) throw std::runtime_error(path + ": a folder, not an index file");
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open " + path);
  std::vector<Line> lines;
  std::string text;
  for (int n = 1; std::getline(f, text); ++n) {
    // Blank lines (spaces, or the \r of a CRLF file) and comments are skipped, as TUM's
    // associate.py does.
    const size_t first = text.find_first_not_of(" \t\r");
    if (first == std::string::npos || text[first] == '#') continue;
    std::istringstream ss(text);
    Line line;
    line.number = n;
    std::string stamp;  // whole: `>>` into a double took "1.5abc" as 1.5 and "abc" as the next field
    if (!(ss >> stamp) || !ParseNumber(stamp, &line.stamp) || !std::isfinite(line.stamp))
      throw std::runtime_error(path + ":" + std::to_string(n) + ": expected a timestamp");
    for (std::string field; ss >> field;) line.fields.push_back(field);
    if (line.fields.size() < min_fields)
      throw std::runtime_error(path + ":" + std::to_string(n) + ": expected " + std::to_string(min_fields + 1) +
                               " fields");
    lines.push_back(line);
  }
  // Stable: the lines of one timestamp (arm boxes) keep their order.
  std::stable_sort(lines.begin(), lines.end(), [](const Line& a, const Line& b) { return a.stamp < b.stamp; });
  if (one_per_stamp)
    for (size_t j = 1; j < lines.size(); ++j)
      if (lines[j].stamp == lines[j - 1].stamp)
        throw std::runtime_error(path + ":" + std::to_string(std::max(lines[j].number, lines[j - 1].number)) +
                                 ": timestamp given again (first on line " +
                                 std::to_string(std::min(lines[j].number, lines[j - 1].number)) + ")");
  return lines;
}

// Field `k` of `line` as a finite number; the error names the file, the line and the field.
double Number(const std::string& path, const Line& line, size_t k, const char* field) {
  const std::string& text = line.fields[k];
  double v = 0;
  const std::string at = path + ":" + std::to_string(line.number) + ": " + field + " ";
  if (!ParseNumber(text, &v)) throw std::runtime_error(at + "'" + text + "' is not a number");
  if (!std::isfinite(v)) throw std::runtime_error(at + "'" + text + "' is not finite");
  return v;
}

constexpr double kQuaternionNormTolerance = 0.01;

// Fields k .. k + 6 of `line` as tx ty tz qx qy qz qw; the quaternion must be a unit one.
Eigen::Isometry3d PoseFields(const std::string& path, const Line& line, size_t k) {
  TumPose pose;
  pose.t = {Number(path, line, k, "tx"), Number(path, line, k + 1, "ty"), Number(path, line, k + 2, "tz")};
  pose.q = Eigen::Quaterniond(Number(path, line, k + 6, "qw"), Number(path, line, k + 3, "qx"),
                              Number(path, line, k + 4, "qy"), Number(path, line, k + 5, "qz"));
  // A unit quaternion to the file's printed precision (TUM's 4 decimals leave it within 1e-4 of
  // 1); one of norm 0.6 was normalised and taken. TUM's order is qx qy qz qw.
  if (!(std::abs(pose.q.norm() - 1) <= kQuaternionNormTolerance))
    throw std::runtime_error(path + ":" + std::to_string(line.number) + ": qx qy qz qw is not a rotation (norm " +
                             std::to_string(pose.q.norm()) + ", not 1; TUM's order is tx ty tz qx qy qz qw)");
  return pose.ToIsometry();
}

// The arm boxes of one timestamp: camera-frame pose and half extents.
struct BoxSet {
  double stamp = 0;
  std::vector<ArmBox> boxes;  // T_world_box holds T_camera_box here
};

// The file's boxes grouped by timestamp, ascending; a file without any is an error.
std::vector<BoxSet> ReadArmBoxes(const std::string& path) {
  std::vector<BoxSet> sets;
  for (const Line& line : ReadIndex(path, 10, /*one_per_stamp=*/false)) {
    ArmBox box;
    box.T_world_box = PoseFields(path, line, 0);
    box.half_extents_m = {Number(path, line, 7, "hx"), Number(path, line, 8, "hy"), Number(path, line, 9, "hz")};
    if ((box.half_extents_m.array() < 0).any())
      throw std::runtime_error(path + ":" + std::to_string(line.number) + ": hx hy hz must be >= 0");
    if (sets.empty() || sets.back().stamp != line.stamp) sets.push_back({line.stamp, {}});
    sets.back().boxes.push_back(box);
  }
  if (sets.empty()) throw std::runtime_error(path + ": no boxes");
  return sets;
}

// A box set's boxes in the world: each camera-frame pose placed by the camera's.
std::vector<ArmBox> Placed(const BoxSet& set, const Eigen::Isometry3d& T_world_camera) {
  std::vector<ArmBox> boxes = set.boxes;
  for (ArmBox& box : boxes) box.T_world_box = T_world_camera * box.T_world_box;
  return boxes;
}

// Index of the entry nearest to `t` within `tol`, or -1 (`lines` sorted by stamp).
template <typename Stamped>
int Nearest(const std::vector<Stamped>& lines, double t, double tol) {
  auto it = std::lower_bound(lines.begin(), lines.end(), t, [](const Stamped& l, double s) { return l.stamp < s; });
  int best = -1;
  // The tolerance as written, not as its binary sum: 3.02 - 3.0 is 0.0200000000000002, and at a
  // recording's stamps (1.3e9 s) an ulp is 2.4e-7 s. A few ulps of the stamp are let through.
  double best_dt = tol + 4 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t));
  for (auto cand : {it, it == lines.begin() ? it : it - 1}) {
    if (cand == lines.end()) continue;
    const double dt = std::abs(cand->stamp - t);
    if (dt <= best_dt) {
      best_dt = dt;
      best = static_cast<int>(cand - lines.begin());
    }
  }
  return best;
}

// What a PNG file's header (its IHDR chunk) says: its size, bits per sample and colour type (0
// grey, 2 RGB, 3 palette, 4 grey and alpha, 6 RGBA).
struct PngHeader {
  int width = 0, height = 0, bit_depth = 0, colour_type = 0;
  // As the index file's reader would put it: "16-bit grey", "8-bit RGB", ...
  std::string Format() const {
    static const char* const kTypes[] = {"grey", "?", "RGB", "palette", "grey and alpha", "?", "RGBA"};
    const char* type = colour_type >= 0 && colour_type <= 6 ? kTypes[colour_type] : "?";
    return std::to_string(bit_depth) + "-bit " + type;
  }
};

// The header of a PNG file; false when the file is not a PNG.
bool ReadPngHeader(const std::string& path, PngHeader* header) {
  unsigned char head[26];
  std::ifstream in(path, std::ios::binary);
  if (!in.read(reinterpret_cast<char*>(head), sizeof head)) return false;
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (std::memcmp(head, kSignature, 8) != 0 || std::memcmp(head + 12, "IHDR", 4) != 0) return false;
  auto be32 = [&](int at) {
    return static_cast<int>((static_cast<uint32_t>(head[at]) << 24) | (static_cast<uint32_t>(head[at + 1]) << 16) |
                            (static_cast<uint32_t>(head[at + 2]) << 8) | static_cast<uint32_t>(head[at + 3]));
  };
  header->width = be32(16);
  header->height = be32(20);
  header->bit_depth = head[24];
  header->colour_type = head[25];
  return true;
}

}  // namespace

std::vector<ArmBox> ReadCloudArmBoxes(const std::string& path, const Eigen::Isometry3d& T_world_camera) {
  if (!fs::exists(path)) throw std::runtime_error("arm boxes file not found: " + path);
  const std::vector<BoxSet> sets = ReadArmBoxes(path);
  if (sets.size() > 1)
    throw std::runtime_error(path + ": " + std::to_string(sets.size()) +
                             " timestamps; a single cloud takes the boxes of one (a sequence: a TUM folder)");
  return Placed(sets.front(), T_world_camera);
}

TumSequence TumSequence::Open(const std::string& folder, const TumReaderConfig& config) {
  if (!fs::is_directory(folder)) throw std::runtime_error("TUM folder not found: " + folder);
  TumSequence seq;
  seq.folder_ = folder;
  seq.depth_scale_ = config.depth_scale;
  const std::string camera = config.camera_file.empty() ? (fs::path(folder) / "camera.yaml").string() : config.camera_file;
  double camera_scale = 0;
  seq.K_ = ReadCameraYaml(camera, &camera_scale);
  if (camera_scale > 0) {  // the recording's own scale; a config that names another is an error
    if (config.depth_scale_given && camera_scale != config.depth_scale) {
      std::ostringstream msg;
      msg << "tum.depth_scale " << config.depth_scale << " disagrees with " << camera << "'s depth_scale "
          << camera_scale << ": give one of them";
      throw std::runtime_error(msg.str());
    }
    seq.depth_scale_ = camera_scale;
  }

  const auto depth = ReadIndex((fs::path(folder) / "depth.txt").string(), 1);
  std::vector<Line> rgb, labels;
  if (fs::exists(fs::path(folder) / "rgb.txt")) rgb = ReadIndex((fs::path(folder) / "rgb.txt").string(), 1);
  if (fs::exists(fs::path(folder) / "labels.txt")) labels = ReadIndex((fs::path(folder) / "labels.txt").string(), 1);
  const std::string pose_path = (fs::path(folder) / config.pose_file).string();
  const auto poses = ReadIndex(pose_path, 7);
  const bool labelled = !labels.empty();
  seq.has_colour_ = !rgb.empty();
  std::string arm_path;
  if (!config.arm_boxes_file.empty()) {
    arm_path = (fs::path(folder) / config.arm_boxes_file).string();
    if (!fs::exists(arm_path)) throw std::runtime_error("tum.arm_boxes_file: " + arm_path + " not found");
  } else if (fs::exists(fs::path(folder) / "arm_boxes.txt")) {
    arm_path = (fs::path(folder) / "arm_boxes.txt").string();
  }
  const std::vector<BoxSet> arm_sets = arm_path.empty() ? std::vector<BoxSet>{} : ReadArmBoxes(arm_path);
  seq.has_arm_boxes_ = !arm_sets.empty();
  // Every image a frame will read must exist and, a PNG, have the camera's size (read from its
  // header): a missing or wrong-sized one is found here, before any frame is processed, with the
  // index file's line (not when its frame's turn comes; a colour or label image of another size
  // than the depth was read beyond its rows). A depth PNG must hold 16-bit grey samples (depth in
  // 1 / depth_scale m), a label PNG 16-bit or 8-bit grey ones (a label per pixel); a colour PNG may
  // be of any format, read as 8-bit BGR.
  enum class Samples { kDepth, kLabels, kColour };
  auto image = [&](const char* index, const Line& line, Samples samples) {
    const std::string path = (fs::path(folder) / line.fields[0]).string();
    const std::string where = (fs::path(folder) / index).string() + ":" + std::to_string(line.number) + ": " + line.fields[0];
    if (!fs::is_regular_file(path)) throw std::runtime_error(where + ": no such file");
    PngHeader png;
    if (!ReadPngHeader(path, &png)) {  // another format OpenCV reads: its size and samples are checked on loading
      if (!cv::haveImageReader(path)) throw std::runtime_error(where + ": not an image file (no decoder for it)");
      return path;
    }
    if (png.width != seq.K_.width_px || png.height != seq.K_.height_px)
      throw std::runtime_error(where + ": " + std::to_string(png.width) + "x" + std::to_string(png.height) +
                               ", not the camera's " + std::to_string(seq.K_.width_px) + "x" +
                               std::to_string(seq.K_.height_px));
    if (samples == Samples::kDepth && (png.bit_depth != 16 || png.colour_type != 0))
      throw std::runtime_error(where + ": a PNG of " + png.Format() + " samples, not 16-bit grey");
    if (samples == Samples::kLabels && ((png.bit_depth != 16 && png.bit_depth != 8) || png.colour_type != 0))
      throw std::runtime_error(where + ": a PNG of " + png.Format() + " samples, not 16-bit or 8-bit grey");
    return path;
  };
  for (const auto& line : depth) {
    Entry e;
    e.stamp_s = line.stamp;
    e.depth = image("depth.txt", line, Samples::kDepth);
    const int p = Nearest(poses, line.stamp, config.max_time_difference_s);
    if (p < 0) {
      std::ostringstream msg;
      msg.precision(6);
      msg << std::fixed << pose_path << ": no pose within " << config.max_time_difference_s << " s of depth frame "
          << line.stamp;
      throw std::runtime_error(msg.str());
    }
    e.T_world_camera = PoseFields(pose_path, poses[p], 0);
    if (seq.has_arm_boxes_) {
      const int a = Nearest(arm_sets, line.stamp, config.max_time_difference_s);
      if (a < 0) {
        std::ostringstream msg;
        msg.precision(6);
        msg << std::fixed << arm_path << ": no arm boxes within " << config.max_time_difference_s
            << " s of depth frame " << line.stamp;
        throw std::runtime_error(msg.str());
      }
      e.arm_boxes = Placed(arm_sets[a], e.T_world_camera);
    }
    const int c = Nearest(rgb, line.stamp, config.max_time_difference_s);
    if (c >= 0) e.rgb = image("rgb.txt", rgb[c], Samples::kColour);
    else if (!rgb.empty()) ++seq.frames_without_colour_;
    if (labelled) {
      // A frame without one leaves the sequence unlabelled, which only segment.labels minds
      // (RequireLabelsForCeiling names the frame): an incomplete labels.txt refused every run.
      const int l = Nearest(labels, line.stamp, config.max_time_difference_s);
      if (l >= 0) e.labels = image("labels.txt", labels[l], Samples::kLabels);
      else if (seq.frame_without_labels_.empty()) seq.frame_without_labels_ = line.fields[0];  // the first
    }
    seq.entries_.push_back(e);
  }
  if (seq.entries_.empty()) throw std::runtime_error(folder + "/depth.txt: no frames");
  seq.has_labels_ = labelled && seq.frame_without_labels_.empty();
  if (!seq.has_labels_)
    for (Entry& e : seq.entries_) e.labels.clear();  // all of them or none
  return seq;
}

RgbdFrame TumSequence::Load(size_t i, cv::Mat* labels) const {
  const Entry& e = entries_.at(i);
  const cv::Mat raw = cv::imread(e.depth, cv::IMREAD_UNCHANGED);
  if (raw.empty()) throw std::runtime_error("cannot read depth image " + e.depth);
  if (raw.type() != CV_16UC1) throw std::runtime_error(e.depth + ": expected a 16-bit single-channel PNG");
  if (raw.cols != K_.width_px || raw.rows != K_.height_px)
    throw std::runtime_error(e.depth + ": size " + std::to_string(raw.cols) + "x" + std::to_string(raw.rows) +
                             " differs from the camera's");
  RgbdFrame frame;
  frame.K = K_;
  frame.stamp_s = e.stamp_s;
  frame.index = static_cast<int>(i);
  frame.T_world_camera = e.T_world_camera;
  frame.depth_m.create(raw.rows, raw.cols, CV_32FC1);
  const float inv = static_cast<float>(1.0 / depth_scale_);
  for (int v = 0; v < raw.rows; ++v) {
    const uint16_t* src = raw.ptr<uint16_t>(v);
    float* dst = frame.depth_m.ptr<float>(v);
    for (int u = 0; u < raw.cols; ++u)
      dst[u] = src[u] == 0 ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(src[u]) * inv;
  }
  auto same_size = [&](const cv::Mat& image, const std::string& path) {
    if (image.cols != raw.cols || image.rows != raw.rows)
      throw std::runtime_error(path + ": size " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                               " differs from the depth image's");
  };
  if (!e.rgb.empty()) {
    frame.bgr = cv::imread(e.rgb, cv::IMREAD_COLOR);
    if (frame.bgr.empty()) throw std::runtime_error("cannot read colour image " + e.rgb);
    same_size(frame.bgr, e.rgb);
  }
  if (labels && !e.labels.empty()) {
    *labels = cv::imread(e.labels, cv::IMREAD_UNCHANGED);
    if (!labels->empty() && labels->type() == CV_8UC1) labels->convertTo(*labels, CV_16UC1);  // the same labels
    if (labels->empty() || labels->type() != CV_16UC1)
      throw std::runtime_error("cannot read label image " + e.labels + " (16-bit or 8-bit grey)");
    same_size(*labels, e.labels);
  }
  return frame;
}

}  // namespace primscene::perception
