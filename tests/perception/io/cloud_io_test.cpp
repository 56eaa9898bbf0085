#include <gtest/gtest.h>

#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstdio>
#include <tuple>
#include <vector>
#include <filesystem>
#include <fstream>

#include "primscene/perception/io/cloud_io.h"

namespace primscene::perception {
namespace {

std::string Temp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("primscene_cloud_io_" + name)).string();
}

// Writes `text` to the temporary file Temp(name), reads it with ReadCloud and removes it: the
// exception's message, or "" when the file was read.
std::string ReadError(const std::string& name, const std::string& text) {
  const std::string path = Temp(name);
  { std::ofstream(path, std::ios::binary) << text; }
  std::string message;
  try {
    ReadCloud(path);
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  std::filesystem::remove(path);
  return message;
}

LabelledCloud Organized() {
  LabelledCloud c;
  c.width = 4;
  c.height = 3;
  c.resize(12);
  for (int i = 0; i < 12; ++i) {
    auto& p = c[i];
    p.x = 0.1f * i;
    p.y = -0.2f * i;
    p.z = 1.0f + 0.01f * i;
    p.r = static_cast<std::uint8_t>(10 * i);
    p.g = 3;
    p.b = static_cast<std::uint8_t>(200 - i);
    p.label = static_cast<std::uint32_t>(i % 5);
  }
  return c;
}

void ExpectSame(const LabelledCloud& a, const LabelledCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_FLOAT_EQ(a[i].x, b[i].x);
    EXPECT_FLOAT_EQ(a[i].y, b[i].y);
    EXPECT_FLOAT_EQ(a[i].z, b[i].z);
    EXPECT_EQ(a[i].r, b[i].r);
    EXPECT_EQ(a[i].g, b[i].g);
    EXPECT_EQ(a[i].b, b[i].b);
    EXPECT_EQ(a[i].label, b[i].label);
  }
}

// extract takes a .PCD or .Ply as ReadCloud does ("expected a .pcd/.ply file" for UP.PCD).
TEST(CloudIo, CloudFileNamesInAnyCase) {
  for (const char* name : {"a.pcd", "dir/UP.PCD", "b.Ply", "c.ply"}) EXPECT_TRUE(IsCloudFileName(name)) << name;
  for (const char* name : {"a.pcd.gz", "b.yaml", "pcd", "dir.pcd/x", "x.pc"}) EXPECT_FALSE(IsCloudFileName(name)) << name;
}

TEST(CloudIo, PcdRoundTrip) {
  const auto c = Organized();
  for (bool binary : {true, false}) {
    const std::string path = Temp(binary ? "b.pcd" : "a.pcd");
    WritePcd(path, c, binary);
    CloudFileInfo info;
    const auto back = ReadCloud(path, nullptr, &info);
    EXPECT_TRUE(info.has_color && info.has_label && info.organized);
    ExpectSame(c, *back);
    std::filesystem::remove(path);
  }
}

TEST(CloudIo, PlyRoundTrip) {
  const auto c = Organized();
  for (bool binary : {true, false}) {
    const std::string path = Temp(binary ? "b.ply" : "a.ply");
    WritePly(path, c, binary);
    CloudFileInfo info;
    const auto back = ReadCloud(path, nullptr, &info);
    EXPECT_TRUE(info.has_color);
    EXPECT_TRUE(info.has_label);
    EXPECT_TRUE(info.organized) << "PCL writes width/height into the PLY header";
    ExpectSame(c, *back);
    std::filesystem::remove(path);
  }
}

TEST(CloudIo, XyzOnlyAndNormals) {
  pcl::PointCloud<pcl::PointNormal> pn;
  for (int i = 0; i < 5; ++i) {
    pcl::PointNormal p;
    p.x = static_cast<float>(i);
    p.y = p.z = 0;
    p.normal_x = p.normal_y = 0;
    p.normal_z = 1;
    p.curvature = 0;
    pn.push_back(p);
  }
  const std::string path = Temp("n.pcd");
  pcl::io::savePCDFileBinary(path, pn);
  pcl::PointCloud<pcl::Normal> normals;
  CloudFileInfo info;
  const auto back = ReadCloud(path, &normals, &info);
  EXPECT_FALSE(info.has_color);
  EXPECT_FALSE(info.has_label);
  EXPECT_TRUE(info.has_normals);
  ASSERT_EQ(back->size(), 5u);
  ASSERT_EQ(normals.size(), 5u);
  EXPECT_FLOAT_EQ(normals[3].normal_z, 1.f);
  EXPECT_EQ((*back)[2].label, 0u);
  EXPECT_FLOAT_EQ((*back)[4].x, 4.f);
  std::filesystem::remove(path);
}

TEST(CloudIo, MissingOrBadFileNamesIt) {
  const std::string missing = Temp("does_not_exist.pcd");
  try {
    ReadCloud(missing);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string bad = Temp("bad.pcd");
  { std::ofstream(bad) << "this is not a pcd file\n"; }
  try {
    ReadCloud(bad);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
  std::filesystem::remove(bad);
  EXPECT_THROW(ReadCloud(Temp("x.xyz")), std::runtime_error);
  // A folder is named as one (it was "no such file").
  const std::string folder = Temp("folder.pcd");
  std::filesystem::create_directories(folder);
  try {
    ReadCloud(folder);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot read point cloud file " + folder + ": a folder, not a file");
  }
  std::filesystem::remove_all(folder);
}

// Malformed files of every kind give an exception naming the file, never a crash (PCL's readers
// trust the header: a binary body shorter than it claims is read past the end of the mapping).
TEST(CloudIo, MalformedFilesThrowNotCrash) {
  static const char kJunk[] = "\x01\x02\xff\x00 binary junk";  // 16 bytes, a NUL among them
  const std::string head = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"empty.pcd", ""},
      {"garbage.pcd", std::string(kJunk, sizeof kJunk - 1)},
      {"no_data.pcd", head + "WIDTH 10\nHEIGHT 1\nPOINTS 10\n"},
      {"short_binary.pcd", head + "WIDTH 100000\nHEIGHT 1\nPOINTS 100000\nDATA binary\n" + std::string(12, '\0')},
      {"short_compressed.pcd", head + "WIDTH 100000\nHEIGHT 1\nPOINTS 100000\nDATA binary_compressed\n" +
                                   std::string("\x10\x00\x00\x00\x00\x00\x10\x00", 8)},
      {"field_mismatch.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                             "POINTS 1\nDATA ascii\n1 2 3\n"},
      {"bad_size.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                       "POINTS 1\nDATA binary\n" + std::string(11, '\0')},
      {"points_mismatch.pcd", head + "WIDTH 4\nHEIGHT 3\nPOINTS 5\nDATA ascii\n1 2 3\n"},
      {"huge.pcd", head + "WIDTH 4294967295\nHEIGHT 4294967295\nPOINTS 1\nDATA binary\n" + std::string(12, '\0')},
      {"no_xyz.pcd", "VERSION 0.7\nFIELDS a\nSIZE 4\nTYPE F\nCOUNT 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1\n"},
      {"empty.ply", ""},
      {"garbage.ply", "this is not a ply file\n"},
      {"no_end.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"},
      {"short_binary.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 100000\nproperty float x\n"
                           "property float y\nproperty float z\nend_header\n" + std::string(12, '\0')},
      {"short_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
                          "property float z\nend_header\n1 2 3\n"},
  };
  for (const auto& [name, text] : cases) {
    const std::string error = ReadError("malformed_" + name, text);
    EXPECT_NE(error.find(Temp("malformed_" + name)), std::string::npos) << name << ": " << error;
    std::printf("[figure] %s: %s\n", name.c_str(), error.c_str());
  }
}

// PCL's PLY reader packs uchar red, green, blue into one field, written where red was and moved past
// at blue: any other arrangement put later values in the wrong places (blue, green, red aborted the
// process on an assertion; green, blue without red overwrote x; a z between red and green read as
// 0) and is refused, naming the file. Red, green, blue in a row anywhere among the properties,
// their diffuse_ names, an alpha after them, and float channels (plain fields to PCL) are read.
TEST(CloudIo, PlyColourOutsidePclsLayoutIsRefused) {
  auto ply = [](const std::vector<std::string>& properties, const std::string& row) {
    std::string text = "ply\nformat ascii 1.0\nelement vertex 2\n";
    for (const auto& p : properties) text += "property " + p + "\n";
    return text + "end_header\n" + row + "\n" + row + "\n";
  };
  const std::vector<std::pair<std::string, std::string>> refused = {
      {"bgr.ply", ply({"float x", "float y", "float z", "uchar blue", "uchar green", "uchar red"}, "1 2 3 50 100 200")},
      {"no_red.ply", ply({"float x", "float y", "float z", "uchar green", "uchar blue"}, "1 2 3 100 50")},
      {"no_blue.ply", ply({"float x", "float y", "float z", "uchar red", "uchar green", "int label"}, "1 2 3 200 100 4")},
      {"split.ply", ply({"float x", "float y", "uchar red", "float z", "uchar green", "uchar blue"}, "1 2 200 3 100 50")},
  };
  for (const auto& [name, text] : refused) {
    const std::string error = ReadError(name, text);
    EXPECT_NE(error.find(Temp(name) + ": PLY vertex colour: the uchar properties red, green and blue must come one "
                                      "after another in that order"),
              std::string::npos)
        << name << ": " << error;
  }
  const std::vector<std::tuple<std::string, std::string, bool>> read = {
      {"rgb_first.ply", ply({"uchar red", "uchar green", "uchar blue", "float x", "float y", "float z"}, "200 100 50 1 2 3"),
       true},
      {"diffuse.ply", ply({"float x", "float y", "float z", "uchar diffuse_red", "uchar diffuse_green",
                           "uchar diffuse_blue"}, "1 2 3 200 100 50"),
       true},
      {"rgba.ply", ply({"float x", "float y", "float z", "uchar red", "uchar green", "uchar blue", "uchar alpha"},
                       "1 2 3 200 100 50 255"),
       true},
      {"float_channels.ply", ply({"float x", "float red", "float y", "float green", "float z", "float blue"},
                                 "1 0.8 2 0.4 3 0.2"),
       false},
  };
  for (const auto& [name, text, colour] : read) {
    const std::string path = Temp(name);
    { std::ofstream(path) << text; }
    CloudFileInfo info;
    const auto cloud = ReadCloud(path, nullptr, &info);
    ASSERT_EQ(cloud->size(), 2u) << name;
    EXPECT_FLOAT_EQ((*cloud)[1].x, 1.f) << name;
    EXPECT_FLOAT_EQ((*cloud)[1].y, 2.f) << name;
    EXPECT_FLOAT_EQ((*cloud)[1].z, 3.f) << name;
    EXPECT_EQ(info.has_color, colour) << name;
    if (colour) {
      EXPECT_EQ(std::vector<int>({(*cloud)[1].r, (*cloud)[1].g, (*cloud)[1].b}), std::vector<int>({200, 100, 50}))
          << name;
    }
    std::filesystem::remove(path);
  }
}

// A word where an ASCII body needs a number (PCL's PCD reader made it 0, its PLY reader dropped the
// point), a line with too few values, and a PLY whose obj_info grid is not its vertex count are
// refused, naming the file's line and the field; NaN values (invalid points) are read as they are.
TEST(CloudIo, AsciiBodiesHoldNumbersOnly) {
  const std::string pcd_head = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
                               "POINTS 3\nDATA ascii\n";
  const std::string ply_head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                               "property float z\nend_header\n";
  const std::vector<std::tuple<std::string, std::string, std::string>> bad = {
      {"word.pcd", pcd_head + "0 0 1\n0.1 abc 1\n0 0 2\n", "line 11: field 'y' 'abc' is not a number"},
      {"short_line.pcd", pcd_head + "0 0 1\n0.1 1\n0 0 2\n", "line 11 holds 2 values, the header's fields 3"},
      {"word.ply", ply_head + "0 0 1\n0 0 2\n1 2 x3\n", "line 10: vertex property 'z' 'x3' is not a number"},
      {"grid.ply", "ply\nformat ascii 1.0\nobj_info num_cols 5\nobj_info num_rows 5\n" + ply_head.substr(21) +
                       "0 0 1\n0 0 2\n0 0 3\n",
       "malformed PLY header (obj_info num_cols x num_rows 5 x 5 is not the vertex count 3)"},
  };
  for (const auto& [name, text, message] : bad) {
    const std::string error = ReadError(name, text);
    EXPECT_NE(error.find(Temp(name) + ": " + message), std::string::npos) << name << ": " << error;
  }
  const std::string path = Temp("nan.pcd");
  { std::ofstream(path) << pcd_head << "0 0 1\nnan nan nan\n0 0 2\n"; }
  const auto cloud = ReadCloud(path);
  ASSERT_EQ(cloud->size(), 3u);
  EXPECT_TRUE(std::isnan((*cloud)[1].x));
  EXPECT_FLOAT_EQ((*cloud)[2].z, 2.f);
  std::filesystem::remove(path);
}

// An integer field's ASCII values must be whole numbers, an unsigned one's >= 0: PCL's readers cut
// a uint label of 3.7 to 3 (merging a plane into the wall labelled 3) and took -1 as 4294967295.
// 64-bit integer fields (SIZE 8, TYPE I or U) are read as such (their coordinates came back NaN).
TEST(CloudIo, IntegerFieldsHoldWholeNumbers) {
  const std::string pcd_head = "VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
                               "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n";
  const std::string ply_head = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                               "property float z\nproperty uint label\nend_header\n";
  const std::vector<std::tuple<std::string, std::string, std::string>> bad = {
      {"fraction.pcd", pcd_head + "0 0 1 3\n0 0 2 3.7\n", "line 11: field 'label' '3.7' is not a whole number"},
      {"negative.pcd", pcd_head + "0 0 1 -1\n0 0 2 3\n", "line 10: field 'label' '-1' is negative"},
      {"fraction.ply", ply_head + "0 0 1 3.7\n0 0 2 3\n", "line 9: vertex property 'label' '3.7' is not a whole number"},
      {"negative.ply", ply_head + "0 0 1 3\n0 0 2 -1\n", "line 10: vertex property 'label' '-1' is negative"},
  };
  for (const auto& [name, text, message] : bad) {
    const std::string error = ReadError(name, text);
    EXPECT_NE(error.find(Temp(name) + ": " + message), std::string::npos) << name << ": " << error;
  }
  const std::string path = Temp("int64.pcd");
  {
    std::ofstream(path) << "VERSION 0.7\nFIELDS x y z label\nSIZE 8 8 8 8\nTYPE I I I U\nCOUNT 1 1 1 1\n"
                           "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 -2 3 4\n5 6 7 8\n";
  }
  CloudFileInfo info;
  const auto cloud = ReadCloud(path, nullptr, &info);
  ASSERT_EQ(cloud->size(), 2u);
  EXPECT_TRUE(info.has_label);
  EXPECT_EQ((*cloud)[0].y, -2.f);
  EXPECT_EQ((*cloud)[1].z, 7.f);
  EXPECT_EQ((*cloud)[1].label, 8u);
  std::filesystem::remove(path);
}

// Fields of other types than PCL's points have (double coordinates and normals, int or uint16
// labels, as other tools write them) are converted: PCL's conversion skipped them, and such a
// cloud came back as all zeros (label 0) without a word. A label that is not a whole number >= 0
// is refused with the point named.
TEST(CloudIo, FieldsOfOtherTypesAreConverted) {
  const std::string head = "VERSION 0.7\nFIELDS x y z normal_x normal_y normal_z label\nSIZE 8 8 8 8 8 8 2\n"
                           "TYPE F F F F F F U\nCOUNT 1 1 1 1 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n";
  const std::string path = Temp("double.pcd");
  { std::ofstream(path) << head << "0.5 -0.25 1.125 0 0 1 7\n1e-3 2 3 0 1 0 0\nnan nan nan nan nan nan 65535\n"; }
  pcl::PointCloud<pcl::Normal> normals;
  CloudFileInfo info;
  const auto cloud = ReadCloud(path, &normals, &info);
  ASSERT_EQ(cloud->size(), 3u);
  EXPECT_TRUE(info.has_label && info.has_normals);
  EXPECT_EQ((*cloud)[0].x, 0.5f);
  EXPECT_EQ((*cloud)[0].y, -0.25f);
  EXPECT_EQ((*cloud)[0].z, 1.125f);
  EXPECT_EQ((*cloud)[1].x, 1e-3f);
  EXPECT_TRUE(std::isnan((*cloud)[2].z));
  EXPECT_EQ((*cloud)[0].label, 7u);
  EXPECT_EQ((*cloud)[2].label, 65535u);
  ASSERT_EQ(normals.size(), 3u);
  EXPECT_EQ(normals[0].normal_z, 1.f);
  EXPECT_EQ(normals[1].normal_y, 1.f);

  // Signed and floating-point labels: whole numbers >= 0 are taken, others refused.
  const std::string signed_head = "VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F I\nCOUNT 1 1 1 1\n"
                                  "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n";
  { std::ofstream(path) << signed_head << "0 0 1 3\n0 0 2 4\n"; }
  const auto labelled = ReadCloud(path);
  EXPECT_EQ((*labelled)[1].label, 4u);
  for (const auto& [text, value] : std::vector<std::pair<std::string, std::string>>{
           {signed_head + "0 0 1 3\n0 0 2 -1\n", "-1 at point 1"},
           {std::string(signed_head).replace(signed_head.find("F F F I"), 7, "F F F F") + "0 0 1 2.5\n0 0 2 1\n",
            "2.5 at point 0"}}) {
    { std::ofstream(path) << text; }
    try {
      ReadCloud(path);
      ADD_FAILURE() << value << ": no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path + ": field 'label' holds " + value), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove(path);
}

// A PCD's VIEWPOINT is the sensor pose: every field must be a finite number and the quaternion a
// rotation, or the file is refused with the field named (PCL's reader reads a word as 0 and keeps a
// NaN). A good one is kept as the cloud's sensor pose.
TEST(CloudIo, ViewpointMustBeAFinitePose) {
  const std::string body = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n";
  const std::string tail = "POINTS 1\nDATA ascii\n1 2 3\n";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"VIEWPOINT 0 0 0 nan 0 0 0", "VIEWPOINT qw 'nan' is not finite"},
      {"VIEWPOINT 0 0 inf 1 0 0 0", "VIEWPOINT tz 'inf' is not finite"},
      {"VIEWPOINT 0 abc 0 1 0 0 0", "VIEWPOINT ty 'abc' is not a number"},
      {"VIEWPOINT 0 0 0 1 0 0", "VIEWPOINT needs 7 numbers (tx ty tz qw qx qy qz), not 6"},
      {"VIEWPOINT 0 0 0 0 0 0 0", "VIEWPOINT qw qx qy qz is not a rotation"},
  };
  const std::string path = Temp("viewpoint.pcd");
  for (const auto& [line, message] : bad) {
    { std::ofstream(path) << body << line << "\n" << tail; }
    try {
      ReadCloud(path);
      ADD_FAILURE() << line << ": no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path + ": " + message), std::string::npos) << line << ": " << e.what();
    }
  }
  { std::ofstream(path) << body << "VIEWPOINT 0.5 -1 2e-1 0 0 0 1\n" << tail; }
  const auto cloud = ReadCloud(path);
  EXPECT_FLOAT_EQ(cloud->sensor_origin_.x(), 0.5f);
  EXPECT_FLOAT_EQ(cloud->sensor_origin_.z(), 0.2f);
  EXPECT_FLOAT_EQ(cloud->sensor_orientation_.z(), 1.0f);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace primscene::perception
