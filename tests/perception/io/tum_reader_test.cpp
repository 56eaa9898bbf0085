// TumSequence on hand-written folders: poses and arm boxes are read, associated and placed; every
// malformed line gives an exception naming the file, the line and the field, never a crash.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "primscene/perception/io/tum_reader.h"

namespace primscene::perception {
namespace {
namespace fs = std::filesystem;

class TumReader : public ::testing::Test {
 protected:
  // A two-frame folder (stamps 0 and 1, 4 x 3 depth images at 1 m): camera.yaml, depth.txt, depth/
  // and groundtruth.txt with `pose_lines` (default: the camera at (1, 2, 3) turned 90 deg about z).
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("primscene_tum_reader_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "depth");
    std::ofstream(dir_ / "camera.yaml") << "fx: 2\nfy: 2\ncx: 1.5\ncy: 1\nwidth: 4\nheight: 3\n";
    const cv::Mat depth(3, 4, CV_16UC1, cv::Scalar(5000));
    for (const char* name : {"0.000000", "1.000000"}) cv::imwrite((dir_ / "depth" / (std::string(name) + ".png")).string(), depth);
    std::ofstream(dir_ / "depth.txt") << "# depth maps\n0.000000 depth/0.000000.png\n1.000000 depth/1.000000.png\n";
    WritePoses("0.000000 1 2 3 0 0 0.7071067811865476 0.7071067811865476\n"
               "1.000000 1 2 3 0 0 0.7071067811865476 0.7071067811865476\n");
  }
  void TearDown() override { fs::remove_all(dir_); }
  void WritePoses(const std::string& lines) {
    std::ofstream(dir_ / "groundtruth.txt") << "# ground truth\n# timestamp tx ty tz qx qy qz qw\n" << lines;
  }
  void Write(const std::string& name, const std::string& text) { std::ofstream(dir_ / name) << text; }
  // Open() throws std::runtime_error whose message holds every one of `needles`.
  void ExpectError(const std::vector<std::string>& needles, const TumReaderConfig& config = {}) {
    try {
      TumSequence::Open(dir_.string(), config);
      ADD_FAILURE() << "no exception; expected one naming " << needles.front();
    } catch (const std::runtime_error& e) {
      for (const auto& n : needles) EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
    }
  }
  fs::path dir_;
};

TEST_F(TumReader, ReadsPosesAndHasNoArmBoxesWithoutAFile) {
  const auto seq = TumSequence::Open(dir_.string());
  ASSERT_EQ(seq.size(), 2u);
  EXPECT_FALSE(seq.has_arm_boxes());
  EXPECT_TRUE(seq.ArmBoxes(0).empty());
  const RgbdFrame f = seq.Load(1);
  EXPECT_NEAR((f.T_world_camera.translation() - Eigen::Vector3d(1, 2, 3)).norm(), 0, 1e-12);
  EXPECT_NEAR((f.T_world_camera.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
  EXPECT_FLOAT_EQ(f.depth_m.at<float>(2, 3), 1.f);
}

TEST_F(TumReader, MalformedPoseFieldsNameTheFileLineAndField) {
  const std::string file = (dir_ / "groundtruth.txt").string();
  WritePoses("0.000000 1 abc 3 0 0 0 1\n1.000000 1 2 3 0 0 0 1\n");
  ExpectError({file + ":3:", "ty", "'abc' is not a number"});
  WritePoses("0.000000 1 2 3 0 0 0 1\n1.000000 1 2 3 0 0 0 nan\n");
  ExpectError({file + ":4:", "qw", "'nan' is not finite"});
  WritePoses("0.000000 1 2 3 0 0 0 1\n1.000000 1 2 3.5x 0 0 0 1\n");
  ExpectError({file + ":4:", "tz", "'3.5x' is not a number"});
  WritePoses("0.000000 1 2 3 0 0 0 0\n1.000000 1 2 3 0 0 0 1\n");
  ExpectError({file + ":3:", "not a rotation"});
  WritePoses("0.000000 1 2 3 0 0 0\n");
  ExpectError({file + ":3:", "expected 8 fields"});
  WritePoses("0.000000 1 2 3 0 0 0 1\n");
  ExpectError({file, "no pose within", "1.000000"});
  // A timestamp is read whole: "1.000000x" was read as 1 with "x" as the next field.
  WritePoses("0.000000 1 2 3 0 0 0 1\n1.000000x 1 2 3 0 0 0 1\n");
  ExpectError({file + ":4: expected a timestamp"});
  WritePoses("0.000000 1 2 3 0 0 0 1\nnan 1 2 3 0 0 0 1\n");
  ExpectError({file + ":4: expected a timestamp"});
}

// A timestamp given twice in an index file is refused with both lines: a depth frame given twice
// was processed twice (its segments file written over), and two poses for one time left the choice
// to the sort. Arm boxes share their timestamps (a line per box) and stay accepted.
TEST_F(TumReader, RepeatedTimestampsNameBothLines) {
  Write("depth.txt", "# depth\n0.000000 depth/0.000000.png\n1.000000 depth/1.000000.png\n0.000000 depth/1.000000.png\n");
  ExpectError({"depth.txt:4: timestamp given again (first on line 2)"});
  Write("depth.txt", "# depth\n0.000000 depth/0.000000.png\n1.000000 depth/1.000000.png\n");
  WritePoses("0.000000 1 2 3 0 0 0 1\n1.000000 1 2 3 0 0 0 1\n1.000000 5 2 3 0 0 0 1\n");
  ExpectError({"groundtruth.txt:5: timestamp given again (first on line 4)"});
  WritePoses("0.000000 1 2 3 0 0 0 1\n1.000000 1 2 3 0 0 0 1\n");
  EXPECT_EQ(TumSequence::Open(dir_.string()).size(), 2u);
}

// An image an index file names but the folder lacks is found when the sequence is opened (before
// any frame is processed), naming the index file, its line and the image; an rgb line no depth
// frame uses is not checked.
// A folder given for an index file read as no lines ("no pose within 0.02 s of depth frame 0").
TEST_F(TumReader, AFolderForAnIndexFileIsNamed) {
  TumReaderConfig config;
  config.pose_file = "depth";
  ExpectError({(dir_ / "depth").string() + ": a folder, not an index file"}, config);
  fs::remove(dir_ / "depth.txt");
  fs::create_directories(dir_ / "depth.txt");
  ExpectError({(dir_ / "depth.txt").string() + ": a folder, not an index file"});
}

TEST_F(TumReader, MissingImagesAreFoundWhenOpening) {
  fs::create_directories(dir_ / "rgb");
  const cv::Mat colour(3, 4, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::imwrite((dir_ / "rgb" / "0.000000.png").string(), colour);
  Write("rgb.txt", "# colour\n0.000000 rgb/0.000000.png\n0.500000 rgb/unused.png\n1.000000 rgb/1.000000.png\n");
  ExpectError({"rgb.txt:4: rgb/1.000000.png: no such file"});
  cv::imwrite((dir_ / "rgb" / "1.000000.png").string(), colour);
  const auto seq = TumSequence::Open(dir_.string());
  EXPECT_FALSE(seq.Load(1).bgr.empty());
  fs::remove(dir_ / "depth" / "1.000000.png");
  ExpectError({"depth.txt:3: depth/1.000000.png: no such file"});
}

// Depth frames that find no colour image within the tolerance, although the folder has rgb.txt,
// are counted (the commands note them: such frames get no colour edges); a folder without rgb.txt
// has none to miss.
TEST_F(TumReader, FramesWithoutColourAreCounted) {
  EXPECT_EQ(TumSequence::Open(dir_.string()).frames_without_colour(), 0u);
  EXPECT_FALSE(TumSequence::Open(dir_.string()).has_colour());  // a depth-only recording
  Write("rgb.txt", "# colour, no images\n");
  EXPECT_FALSE(TumSequence::Open(dir_.string()).has_colour());
  fs::create_directories(dir_ / "rgb");
  cv::imwrite((dir_ / "rgb" / "0.000000.png").string(), cv::Mat(3, 4, CV_8UC3, cv::Scalar(10, 20, 30)));
  Write("rgb.txt", "# colour\n0.000000 rgb/0.000000.png\n1.500000 rgb/0.000000.png\n");
  const auto seq = TumSequence::Open(dir_.string());
  EXPECT_TRUE(seq.has_colour());
  EXPECT_EQ(seq.frames_without_colour(), 1u);
  EXPECT_FALSE(seq.Load(0).bgr.empty());
  EXPECT_TRUE(seq.Load(1).bgr.empty());
  TumReaderConfig wide;
  wide.max_time_difference_s = 0.6;
  EXPECT_EQ(TumSequence::Open(dir_.string(), wide).frames_without_colour(), 0u);
}

// A colour or label image of another size than the camera's (the depth's): found when opening,
// with the index file's line. MakeOrganizedCloud read such an image at the depth's pixels, beyond
// its rows.
TEST_F(TumReader, WrongSizedImagesAreFoundWhenOpening) {
  fs::create_directories(dir_ / "rgb");
  const cv::Mat colour(3, 4, CV_8UC3, cv::Scalar(10, 20, 30)), small(2, 2, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::imwrite((dir_ / "rgb" / "0.000000.png").string(), colour);
  cv::imwrite((dir_ / "rgb" / "1.000000.png").string(), small);
  Write("rgb.txt", "# colour\n0.000000 rgb/0.000000.png\n1.000000 rgb/1.000000.png\n");
  ExpectError({"rgb.txt:3: rgb/1.000000.png: 2x2, not the camera's 4x3"});
  cv::imwrite((dir_ / "rgb" / "1.000000.png").string(), colour);
  EXPECT_FALSE(TumSequence::Open(dir_.string()).Load(1).bgr.empty());
  fs::create_directories(dir_ / "labels");
  cv::imwrite((dir_ / "labels" / "0.000000.png").string(), cv::Mat(3, 5, CV_16UC1, cv::Scalar(7)));
  Write("labels.txt", "# labels\n0.000000 labels/0.000000.png\n1.000000 labels/0.000000.png\n");
  ExpectError({"labels.txt:2: labels/0.000000.png: 5x3, not the camera's 4x3"});
  // The last guard, for frames built elsewhere: a wrong-sized colour image is refused.
  RgbdFrame frame;
  frame.depth_m = cv::Mat(3, 4, CV_32FC1, cv::Scalar(1.f));
  frame.bgr = cv::Mat(2, 2, CV_8UC3);
  EXPECT_THROW(MakeOrganizedCloud(frame), std::invalid_argument);
}

// A depth PNG of other samples than 16-bit grey (an 8-bit export, an RGB one), or a file that is
// no image, failed only when its frame's turn came, after the frames before it had been processed
// (exit 1); now Open finds it from the header, with the index file's line. Label PNGs may be 8-bit
// grey as well (read as the same labels); colour PNGs of any format are read as 8-bit BGR.
TEST_F(TumReader, DepthAndLabelSampleFormatsAreFoundWhenOpening) {
  cv::imwrite((dir_ / "depth" / "1.000000.png").string(), cv::Mat(3, 4, CV_8UC1, cv::Scalar(50)));
  ExpectError({"depth.txt:3: depth/1.000000.png: a PNG of 8-bit grey samples, not 16-bit grey"});
  cv::imwrite((dir_ / "depth" / "1.000000.png").string(), cv::Mat(3, 4, CV_16UC3, cv::Scalar(5000, 5000, 5000)));
  ExpectError({"depth.txt:3: depth/1.000000.png: a PNG of 16-bit RGB samples, not 16-bit grey"});
  // A file that is no image at all (a depth.txt naming a text file) is found there too.
  Write("depth/1.000000.png", "not an image\n");
  ExpectError({"depth.txt:3: depth/1.000000.png: not an image file"});
  cv::imwrite((dir_ / "depth" / "1.000000.png").string(), cv::Mat(3, 4, CV_16UC1, cv::Scalar(5000)));
  fs::create_directories(dir_ / "labels");
  cv::imwrite((dir_ / "labels" / "0.000000.png").string(), cv::Mat(3, 4, CV_8UC3, cv::Scalar(7, 7, 7)));
  Write("labels.txt", "# labels\n0.000000 labels/0.000000.png\n1.000000 labels/0.000000.png\n");
  ExpectError({"labels.txt:2: labels/0.000000.png: a PNG of 8-bit RGB samples, not 16-bit or 8-bit grey"});
  cv::imwrite((dir_ / "labels" / "0.000000.png").string(), cv::Mat(3, 4, CV_8UC1, cv::Scalar(7)));
  fs::create_directories(dir_ / "rgb");
  cv::imwrite((dir_ / "rgb" / "0.000000.png").string(), cv::Mat(3, 4, CV_8UC4, cv::Scalar(10, 20, 30, 255)));
  Write("rgb.txt", "# colour\n0.000000 rgb/0.000000.png\n");
  const TumSequence seq = TumSequence::Open(dir_.string());
  cv::Mat labels;
  const RgbdFrame frame = seq.Load(0, &labels);
  ASSERT_EQ(labels.type(), CV_16UC1);
  EXPECT_EQ(labels.at<uint16_t>(2, 3), 7);
  ASSERT_EQ(frame.bgr.type(), CV_8UC3);
  EXPECT_EQ(frame.bgr.at<cv::Vec3b>(1, 1), cv::Vec3b(10, 20, 30));
}

// A labels.txt without an image for some depth frame leaves the sequence unlabelled and names the
// frame (segment.labels refuses it then); it no longer refuses every other use of the folder.
TEST_F(TumReader, AnIncompleteLabelsFileLeavesTheSequenceUnlabelled) {
  fs::create_directories(dir_ / "labels");
  cv::imwrite((dir_ / "labels" / "0.000000.png").string(), cv::Mat(3, 4, CV_16UC1, cv::Scalar(7)));
  Write("labels.txt", "# labels\n0.000000 labels/0.000000.png\n");
  TumSequence seq = TumSequence::Open(dir_.string());
  EXPECT_EQ(seq.size(), 2u);
  EXPECT_FALSE(seq.has_labels());
  EXPECT_EQ(seq.frame_without_labels(), "depth/1.000000.png");
  Write("labels.txt", "# labels\n5.000000 labels/0.000000.png\n");  // neither frame has one
  EXPECT_EQ(TumSequence::Open(dir_.string()).frame_without_labels(), "depth/0.000000.png") << "the first";
  Write("labels.txt", "# labels\n0.000000 labels/0.000000.png\n");
  cv::Mat labels;
  seq.Load(0, &labels);
  EXPECT_TRUE(labels.empty()) << "all frames' labels or none";
  Write("labels.txt", "# labels\n0.000000 labels/0.000000.png\n1.000000 labels/0.000000.png\n");
  seq = TumSequence::Open(dir_.string());
  EXPECT_TRUE(seq.has_labels());
  EXPECT_EQ(seq.frame_without_labels(), "");
  seq.Load(1, &labels);
  EXPECT_EQ(labels.at<uint16_t>(0, 0), 7);
}

// camera.yaml: every number finite and the image sides whole pixels (an infinite cx or depth_scale
// was taken, and made every point invalid or every depth 0; a width of 4.5 was cut to 4).
TEST_F(TumReader, CameraFileNumbersMustBeFiniteAndSidesWholePixels) {
  const std::string base = "fx: 2\nfy: 2\ncy: 1\nheight: 3\n";
  for (const auto& [fields, message] : std::vector<std::pair<std::string, std::string>>{
           {"cx: .inf\nwidth: 4\n", "camera.yaml: 'cx' is not finite"},
           {"cx: 1.5\nwidth: 4.5\n", "camera.yaml: 'width' must be a whole number of pixels"},
           {"cx: 1.5\nwidth: 4\ndepth_scale: .inf\n", "camera.yaml: 'depth_scale' is not finite"}}) {
    Write("camera.yaml", base + fields);
    ExpectError({message});
  }
  Write("camera.yaml", base + "cx: 1.5\nwidth: 4\ndepth_scale: 1000\n");
  EXPECT_FLOAT_EQ(TumSequence::Open(dir_.string()).Load(0).depth_m.at<float>(0, 0), 5.f);
}

// camera.yaml: no key but its own (a misspelt depth_scale was ignored and 5000 taken), the principal
// point on the image, depth_scale in tum.depth_scale's range; and a config that names a
// depth_scale must agree with the folder's (the config's 1000 was overridden without a word).
TEST_F(TumReader, CameraFileKeysRangesAndTheConfigsDepthScale) {
  const std::string base = "fx: 2\nfy: 2\ncy: 1\nheight: 3\nwidth: 4\n";
  for (const auto& [fields, message] : std::vector<std::pair<std::string, std::string>>{
           {"cx: 1.5\ndepth_scal: 1000\n", "camera.yaml: unknown key 'depth_scal'"},
           {"cx: 1.5\ndepth_scale: 1e-30\n", "camera.yaml: depth_scale 1e-30 is out of range [1e-06, 1e+09]"},
           {"cx: 5000\n", "camera.yaml: the principal point (cx, cy) = (5000.000000, 1.000000) lies off the 4x3 image"},
           {"cx: -0.5\n", "lies off the 4x3 image"}}) {
    Write("camera.yaml", base + fields);
    ExpectError({message});
  }
  Write("camera.yaml", base + "cx: 1.5\ndepth_scale: 1000\n");
  TumReaderConfig config;
  config.depth_scale = 2000;
  EXPECT_FLOAT_EQ(TumSequence::Open(dir_.string(), config).Load(0).depth_m.at<float>(0, 0), 5.f) << "not given";
  config.depth_scale_given = true;
  ExpectError({"tum.depth_scale 2000 disagrees with", "camera.yaml's depth_scale 1000"}, config);
  config.depth_scale = 1000;
  const auto seq = TumSequence::Open(dir_.string(), config);
  EXPECT_EQ(seq.depth_scale(), 1000);
  Write("camera.yaml", base + "cx: 1.5\n");
  config.depth_scale = 2000;
  EXPECT_FLOAT_EQ(TumSequence::Open(dir_.string(), config).Load(0).depth_m.at<float>(0, 0), 2.5f) << "the config's";
}

// Index files: blank lines (spaces, a CRLF file's \r) are skipped as TUM's associate.py skips them;
// a pose exactly max_time_difference_s away (3.02 - 3.0 is 0.0200000000000002 in binary) is
// within it; a quaternion must be a unit one (norm 0.6 was normalised and taken).
TEST_F(TumReader, BlankLinesToleranceAsWrittenAndUnitQuaternions) {
  Write("depth.txt", "# depth\r\n0.000000 depth/0.000000.png\r\n1.000000 depth/1.000000.png\r\n\r\n   \n");
  WritePoses("0.000000 1 2 3 0 0 0 1\n   \n1.000000 1 2 3 0 0 0 1\n\t\n");
  EXPECT_EQ(TumSequence::Open(dir_.string()).size(), 2u);
  Write("depth.txt", "# depth\n3.0 depth/0.000000.png\n");
  WritePoses("3.02 1 2 3 0 0 0 1\n");
  EXPECT_EQ(TumSequence::Open(dir_.string()).size(), 1u);
  WritePoses("3.0201 1 2 3 0 0 0 1\n");
  ExpectError({"no pose within"});
  WritePoses("3.0 1 2 3 0.3 0.3 0.3 0.3\n");
  ExpectError({"groundtruth.txt:3: qx qy qz qw is not a rotation (norm 0.600000, not 1"});
  WritePoses("3.0 1 2 3 0 0 0 1.0001\n");  // printed to 4 decimals
  EXPECT_EQ(TumSequence::Open(dir_.string()).size(), 1u);
}

TEST_F(TumReader, ArmBoxesArePlacedByEachFramesPose) {
  // Frame 0: two boxes (the second 1 m in front of the camera, turned 90 deg about the camera's
  // x); frame 1: one box, given 10 ms early (within the 20 ms tolerance). Comments after the
  // eleventh number are ignored.
  Write("arm_boxes.txt",
        "# timestamp tx ty tz qx qy qz qw hx hy hz name\n"
        "0.000000 0 0 0 0 0 0 1 0.1 0.2 0.3 upper\n"
        "0.000000 0 0 1 0.7071067811865476 0 0 0.7071067811865476 0.01 0.02 0.03 fore\n"
        "0.990000 0.5 0 0 0 0 0 1 0 0 0\n");
  const auto seq = TumSequence::Open(dir_.string());
  ASSERT_TRUE(seq.has_arm_boxes());
  ASSERT_EQ(seq.ArmBoxes(0).size(), 2u);
  ASSERT_EQ(seq.ArmBoxes(1).size(), 1u);
  const ArmBox& fore = seq.ArmBoxes(0)[1];
  // The camera's z (forward) is the world's z here: its pose turns x to y about z only.
  EXPECT_NEAR((fore.T_world_box.translation() - Eigen::Vector3d(1, 2, 4)).norm(), 0, 1e-12);
  EXPECT_NEAR((fore.half_extents_m - Eigen::Vector3d(0.01, 0.02, 0.03)).norm(), 0, 1e-15);
  // The box's y axis: the camera's z (its x turn), in the world z.
  EXPECT_NEAR((fore.T_world_box.linear() * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 0, 1e-12);
  // 0.5 m along the camera's x, which the pose turns to the world's y.
  EXPECT_NEAR((seq.ArmBoxes(1)[0].T_world_box.translation() - Eigen::Vector3d(1, 2.5, 3)).norm(), 0, 1e-12);
  EXPECT_NEAR((seq.ArmBoxes(0)[0].half_extents_m - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 0, 1e-15);
}

TEST_F(TumReader, MalformedArmBoxesNameTheFileLineAndField) {
  const std::string file = (dir_ / "arm_boxes.txt").string();
  const std::string good = "1.000000 0 0 0 0 0 0 1 0.1 0.1 0.1\n";
  Write("arm_boxes.txt", "0.000000 0 0 0 0 0 0 1 0.1 -0.2 0.3\n" + good);
  ExpectError({file + ":1:", "hx hy hz must be >= 0"});
  Write("arm_boxes.txt", "0.000000 0 0 0 0 0 0 1 0.1 0.2 inf\n" + good);
  ExpectError({file + ":1:", "hz", "not finite"});
  Write("arm_boxes.txt", "0.000000 0 0 0 0 0 0 1 0.1 0.2\n" + good);
  ExpectError({file + ":1:", "expected 11 fields"});
  Write("arm_boxes.txt", "0.000000 0 0 0 0 0 0 0 0.1 0.2 0.3\n" + good);
  ExpectError({file + ":1:", "not a rotation"});
  // A frame with no boxes near it: its stamp and the tolerance are named.
  Write("arm_boxes.txt", "0.000000 0 0 0 0 0 0 1 0.1 0.1 0.1\n0.950000 0 0 0 0 0 0 1 0.1 0.1 0.1\n");
  ExpectError({file, "no arm boxes within 0.020000 s of depth frame 1.000000"});
  Write("arm_boxes.txt", "# only a comment\n");
  ExpectError({file, "no boxes"});
  // A file named in the config must exist; the folder's arm_boxes.txt is then not read.
  TumReaderConfig config;
  config.arm_boxes_file = "kinematics/boxes.txt";
  ExpectError({"tum.arm_boxes_file", (dir_ / "kinematics" / "boxes.txt").string(), "not found"}, config);
  fs::create_directories(dir_ / "kinematics");
  Write("kinematics/boxes.txt", "0.000000 0 0 0 0 0 0 1 0.1 0.1 0.1\n" + good);
  EXPECT_EQ(TumSequence::Open(dir_.string(), config).ArmBoxes(0).size(), 1u);
}

}  // namespace
}  // namespace primscene::perception
