#include "primscene/perception/io/cloud_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "primscene/perception/core/config.h"

namespace primscene::perception {
namespace {

std::string Extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool HasField(const pcl::PCLPointCloud2& blob, const std::string& name) {
  for (const auto& f : blob.fields)
    if (f.name == name) return true;
  return false;
}

// What the file's fields hold (`organized` is set from the cloud).
CloudFileInfo FieldsOf(const pcl::PCLPointCloud2& blob) {
  CloudFileInfo fi;
  fi.has_color = HasField(blob, "rgb") || HasField(blob, "rgba");
  fi.has_label = HasField(blob, "label");
  fi.has_normals = HasField(blob, "normal_x") && HasField(blob, "normal_y") && HasField(blob, "normal_z");
  return fi;
}

[[noreturn]] void Malformed(const std::string& path, const std::string& why) {
  throw std::runtime_error("cannot read point cloud file " + path + ": " + why);
}

std::vector<std::string> Tokens(const std::string& line) {
  std::istringstream is(line);
  std::vector<std::string> t;
  for (std::string w; is >> w;) t.push_back(w);
  return t;
}

bool ParseU64(const std::string& s, uint64_t* v) {
  if (s.empty() || s.size() > 19 || !std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }))
    return false;
  *v = std::stoull(s);
  return true;
}

// The PCD VIEWPOINT (the sensor pose the cloud was taken from: tx ty tz qw qx qy qz) must be seven
// finite numbers with a rotation: PCL's reader turns a word that is not a number into 0 and keeps a
// NaN, and either would place the sensor, and orient every normal, wrongly without a word.
void CheckViewpoint(const std::string& path, const std::vector<std::string>& values) {
  if (values.size() != 7) Malformed(path, "VIEWPOINT needs 7 numbers (tx ty tz qw qx qy qz), not " + std::to_string(values.size()));
  static const char* const kNames[7] = {"tx", "ty", "tz", "qw", "qx", "qy", "qz"};
  double q2 = 0;
  for (size_t i = 0; i < 7; ++i) {
    const std::string& word = values[i];
    double v = 0;
    if (!ParseNumber(word, &v)) Malformed(path, std::string("VIEWPOINT ") + kNames[i] + " '" + word + "' is not a number");
    if (!std::isfinite(v)) Malformed(path, std::string("VIEWPOINT ") + kNames[i] + " '" + word + "' is not finite");
    if (i >= 3) q2 += v * v;
  }
  if (!(q2 > 1e-12)) Malformed(path, "VIEWPOINT qw qx qy qz is not a rotation (all zero)");
}

// Reads the first `rows` non-empty lines of an ASCII body from `is` and checks each value: PCL's
// readers turn a word where a number belongs into 0 (PCD) or drop the point (PLY) without a word.
// `row_values(r)` gives the number of values row r must hold (0: any number, for PLY lists),
// `value_name(r, k)` the field a value belongs to, for the message, and `value_type(r, k)` its
// type's kind: 'F' any number, 'I' a whole number, 'U' a whole number >= 0 (PCL's readers cut
// "3.7" in an unsigned field to 3, and took -1 there as 4294967295). Throws naming the file, the
// line (of the file: `header_lines` precede the body) and the field; a body with fewer rows than
// `rows` is reported as `short_body`.
template <typename RowValues, typename ValueName, typename ValueType>
void CheckAsciiBody(const std::string& path, std::istream& is, uint64_t header_lines, uint64_t rows,
                    RowValues&& row_values, ValueName&& value_name, ValueType&& value_type,
                    const std::string& short_body) {
  // Each line is scanned in place with strtod (no words copied out): PCL's reader parses the body
  // again, and on a 640 x 480 ASCII cloud the check took as long again as tokenising every line.
  uint64_t row = 0, line_no = header_lines;
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  for (std::string line; row < rows && std::getline(is, line);) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    size_t values = 0;
    for (const char* p = line.c_str();;) {
      while (blank(*p)) ++p;
      if (*p == '\0') break;
      char* end = nullptr;
      const double v = std::strtod(p, &end);
      auto refuse = [&](const char* why) {
        const char* stop = p;
        while (*stop != '\0' && !blank(*stop)) ++stop;
        Malformed(path, "line " + std::to_string(line_no) + ": " + value_name(row, values) + " '" +
                            std::string(p, stop) + "' " + why);
      };
      if (end == p || (*end != '\0' && !blank(*end))) refuse("is not a number");
      const char kind = value_type(row, values);
      if (kind != 'F' && std::isfinite(v) && v != std::floor(v)) refuse("is not a whole number (an integer field)");
      if (kind != 'F' && !std::isfinite(v)) refuse("is not a whole number (an integer field)");
      if (kind == 'U' && v < 0) refuse("is negative (an unsigned field)");
      p = end;
      ++values;
    }
    const size_t expected = row_values(row);
    if (expected > 0 && values != expected)
      Malformed(path, "line " + std::to_string(line_no) + " holds " + std::to_string(values) +
                          " values, the header's fields " + std::to_string(expected));
    ++row;
  }
  if (row < rows) Malformed(path, short_body);
}

// PCL's PCD reader trusts the header (a binary body shorter than WIDTH x HEIGHT points is read past
// the end of its mapping, inconsistent SIZE / TYPE / COUNT lists index out of range): check the
// whole header and the body's length ourselves before PCL sees the file.
void CheckPcd(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  if (!is) Malformed(path, "cannot open");
  const uint64_t file_size = std::filesystem::file_size(path);
  std::vector<std::string> fields, sizes, types, counts;
  uint64_t width = 0, height = 1, points = 0;
  bool have_width = false, have_points = false;
  std::string data;
  uint64_t header_lines = 0;
  for (std::string line; data.empty() && std::getline(is, line);) {
    ++header_lines;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto t = Tokens(line);
    if (t.empty() || t[0][0] == '#') continue;
    const std::string& key = t[0];
    const std::vector<std::string> rest(t.begin() + 1, t.end());
    auto one = [&](uint64_t* v) {
      if (rest.size() != 1 || !ParseU64(rest[0], v)) Malformed(path, "bad " + key + " line in the PCD header");
    };
    if (key == "VERSION") continue;
    if (key == "VIEWPOINT") {
      CheckViewpoint(path, rest);
      continue;
    }
    else if (key == "FIELDS" || key == "COLUMNS") fields = rest;
    else if (key == "SIZE") sizes = rest;
    else if (key == "TYPE") types = rest;
    else if (key == "COUNT") counts = rest;
    else if (key == "WIDTH") one(&width), have_width = true;
    else if (key == "HEIGHT") one(&height);
    else if (key == "POINTS") one(&points), have_points = true;
    else if (key == "DATA") {
      if (rest.size() != 1) Malformed(path, "bad DATA line in the PCD header");
      data = rest[0];
    } else Malformed(path, "malformed PCD header (unknown line '" + key + "')");
  }
  if (data.empty()) Malformed(path, "malformed PCD header (no DATA line)");
  if (data != "ascii" && data != "binary" && data != "binary_compressed")
    Malformed(path, "malformed PCD header (DATA must be ascii, binary or binary_compressed)");
  if (fields.empty() || !have_width) Malformed(path, "malformed PCD header (no FIELDS or WIDTH)");
  if (counts.empty()) counts.assign(fields.size(), "1");
  if (sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size())
    Malformed(path, "malformed PCD header (FIELDS, SIZE, TYPE and COUNT differ in length)");
  uint64_t point_bytes = 0;
  for (size_t k = 0; k < fields.size(); ++k) {
    uint64_t sz = 0, n = 0;
    if (!ParseU64(sizes[k], &sz) || (sz != 1 && sz != 2 && sz != 4 && sz != 8))
      Malformed(path, "malformed PCD header (SIZE of '" + fields[k] + "' must be 1, 2, 4 or 8)");
    if (types[k] != "I" && types[k] != "U" && types[k] != "F")
      Malformed(path, "malformed PCD header (TYPE of '" + fields[k] + "' must be I, U or F)");
    if (types[k] == "F" && sz != 4 && sz != 8) Malformed(path, "malformed PCD header (float field of size " + sizes[k] + ")");
    if (!ParseU64(counts[k], &n) || n < 1 || n > 1u << 20)
      Malformed(path, "malformed PCD header (COUNT of '" + fields[k] + "')");
    point_bytes += sz * n;
  }
  for (const char* f : {"x", "y", "z"})
    if (std::find(fields.begin(), fields.end(), f) == fields.end()) Malformed(path, "no x, y, z fields");
  const uint64_t kMaxPoints = 1ull << 32;
  if (width > kMaxPoints || height > kMaxPoints || width * height > kMaxPoints)
    Malformed(path, "malformed PCD header (WIDTH x HEIGHT too large)");
  if (!have_points) points = width * height;
  if (points != width * height) Malformed(path, "malformed PCD header (POINTS != WIDTH x HEIGHT)");
  const std::streamoff pos = is.tellg();
  const uint64_t body = pos < 0 ? 0 : file_size - static_cast<uint64_t>(pos);
  if (data == "binary") {
    if (body < points * point_bytes) Malformed(path, "binary body shorter than the header's " + std::to_string(points) + " points");
  } else if (data == "binary_compressed") {
    if (points == 0) return;
    uint32_t sizes_u32[2] = {0, 0};
    if (body < 8 || !is.read(reinterpret_cast<char*>(sizes_u32), 8)) Malformed(path, "compressed body without its sizes");
    if (sizes_u32[0] > body - 8) Malformed(path, "compressed body shorter than it claims");
    if (sizes_u32[1] != points * point_bytes) Malformed(path, "compressed body does not hold the header's points");
  } else {
    // One value per field and COUNT entry on every line.
    std::vector<std::string> names;
    for (size_t k = 0; k < fields.size(); ++k)
      for (uint64_t c = 0, n = std::stoull(counts[k]); c < n; ++c) names.push_back(fields[k]);
    std::vector<char> kinds;  // per value of a line: its field's TYPE
    for (size_t k = 0; k < fields.size(); ++k)
      for (uint64_t c = 0, n = std::stoull(counts[k]); c < n; ++c) kinds.push_back(types[k][0]);
    CheckAsciiBody(
        path, is, header_lines, points, [&](uint64_t) { return names.size(); },
        [&](uint64_t, size_t k) { return k < names.size() ? "field '" + names[k] + "'" : std::string("value"); },
        [&](uint64_t, size_t k) { return k < kinds.size() ? kinds[k] : 'F'; },
        "ASCII body has fewer lines than the header's " + std::to_string(points) + " points");
  }
}

// PCL's name for a vertex colour channel: 0 red, 1 green, 2 blue (each also as "diffuse_..."),
// -1 for any other property.
int ColourChannel(const std::string& name) {
  const std::string base = name.rfind("diffuse_", 0) == 0 ? name.substr(8) : name;
  return base == "red" ? 0 : base == "green" ? 1 : base == "blue" ? 2 : -1;
}

// Same for PLY: one header line per element and property, a body long enough for the elements.
void CheckPly(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  if (!is) Malformed(path, "cannot open");
  const uint64_t file_size = std::filesystem::file_size(path);
  static const std::map<std::string, int> kBytes = {
      {"char", 1},  {"uchar", 1},  {"int8", 1},   {"uint8", 1},   {"short", 2},  {"ushort", 2},
      {"int16", 2}, {"uint16", 2}, {"int", 4},    {"uint", 4},    {"int32", 4},  {"uint32", 4},
      {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  struct Element {
    std::string name;
    uint64_t count = 0;
    uint64_t min_row_bytes = 0;  // lists count with their length field only
    std::vector<std::string> properties;
    std::vector<bool> byte_colour;  // per property: a uchar / uint8 red, green or blue (PCL's colour)
    std::vector<char> kinds;        // per property: 'F' float, 'I' signed, 'U' unsigned integer
    bool has_list = false;  // rows of varying length
  };
  std::vector<Element> elements;
  uint64_t cols = 0, rows = 0;  // obj_info num_cols / num_rows, 0 when absent
  std::string format, line;
  bool first = true, end = false;
  uint64_t header_lines = 0;
  while (!end && std::getline(is, line)) {
    ++header_lines;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto t = Tokens(line);
    if (first) {
      if (t.size() != 1 || t[0] != "ply") Malformed(path, "not a PLY file (no 'ply' first line)");
      first = false;
      continue;
    }
    if (t.empty() || t[0] == "comment") continue;
    if (t[0] == "obj_info") {  // num_cols / num_rows: an organized cloud's width and height (PCL reads them)
      uint64_t v = 0;
      if (t.size() == 3 && (t[1] == "num_cols" || t[1] == "num_rows")) {
        if (!ParseU64(t[2], &v) || v == 0) Malformed(path, "malformed PLY header (obj_info " + t[1] + ")");
        (t[1] == "num_cols" ? cols : rows) = v;
      }
      continue;
    }
    if (t[0] == "format") {
      if (t.size() != 3 || (t[1] != "ascii" && t[1] != "binary_little_endian" && t[1] != "binary_big_endian"))
        Malformed(path, "malformed PLY header (format line)");
      format = t[1];
    } else if (t[0] == "element") {
      Element e;
      if (t.size() != 3 || !ParseU64(t[2], &e.count) || e.count > (1ull << 32)) Malformed(path, "malformed PLY header (element line)");
      e.name = t[1];
      elements.push_back(e);
    } else if (t[0] == "property") {
      if (elements.empty()) Malformed(path, "malformed PLY header (property before any element)");
      Element& e = elements.back();
      if (t.size() == 3 && kBytes.count(t[1])) {
        e.min_row_bytes += kBytes.at(t[1]);
        e.properties.push_back(t[2]);
        e.byte_colour.push_back((t[1] == "uchar" || t[1] == "uint8") && ColourChannel(t[2]) >= 0);
        e.kinds.push_back(t[1].rfind("float", 0) == 0 || t[1] == "double" ? 'F' : t[1][0] == 'u' ? 'U' : 'I');
      } else if (t.size() == 5 && t[1] == "list" && kBytes.count(t[2]) && kBytes.count(t[3])) {
        e.min_row_bytes += kBytes.at(t[2]);
        e.properties.push_back(t[4]);
        e.byte_colour.push_back(false);
        e.kinds.push_back('F');  // a list's values are not checked one by one
        e.has_list = true;
      } else {
        Malformed(path, "malformed PLY header (property line '" + line + "')");
      }
    } else if (t[0] == "end_header") {
      end = true;
    } else {
      Malformed(path, "malformed PLY header (unknown line '" + t[0] + "')");
    }
  }
  if (first) Malformed(path, "not a PLY file (empty)");
  if (!end) Malformed(path, "malformed PLY header (no end_header)");
  if (format.empty()) Malformed(path, "malformed PLY header (no format line)");
  const Element* vertex = nullptr;
  for (const auto& e : elements)
    if (e.name == "vertex") vertex = &e;
  if (!vertex) Malformed(path, "no vertex element");
  for (const char* f : {"x", "y", "z"})
    if (std::find(vertex->properties.begin(), vertex->properties.end(), f) == vertex->properties.end())
      Malformed(path, "no x, y, z fields");
  // PCL packs a vertex's uchar red, green and blue into one rgb field, writing it where red was
  // and moving on only at blue: in any other order, with one missing or with a property between
  // them, it writes the properties after them into the wrong places (green and blue without red
  // overwrote x) or aborts on an assertion (exit 134). So they come as red, green, blue in a row.
  {
    std::vector<size_t> at;
    for (size_t k = 0; k < vertex->properties.size(); ++k)
      if (vertex->byte_colour[k]) at.push_back(k);
    bool in_order = at.size() == 3 && at[1] == at[0] + 1 && at[2] == at[0] + 2;
    for (size_t c = 0; in_order && c < 3; ++c)
      in_order = ColourChannel(vertex->properties[at[c]]) == static_cast<int>(c);
    if (!at.empty() && !in_order) {
      std::string found;
      for (size_t k : at) found += (found.empty() ? "" : ", ") + vertex->properties[k];
      Malformed(path, "PLY vertex colour: the uchar properties red, green and blue must come one after another "
                      "in that order (found " + found + ")");
    }
  }
  if ((cols > 0) != (rows > 0) || (cols > 0 && cols * rows != vertex->count))
    Malformed(path, "malformed PLY header (obj_info num_cols x num_rows " + std::to_string(cols) + " x " +
                        std::to_string(rows) + " is not the vertex count " + std::to_string(vertex->count) + ")");
  const std::streamoff pos = is.tellg();
  const uint64_t body = pos < 0 ? 0 : file_size - static_cast<uint64_t>(pos);
  uint64_t need = 0;
  for (const auto& e : elements) need += format == "ascii" ? e.count : e.count * e.min_row_bytes;
  if (format != "ascii") {
    if (body < need) Malformed(path, "binary body shorter than the header's elements");
    return;
  }
  // The rows of each element in header order; a row of an element with a list may hold any number
  // of values.
  auto element_of = [&](uint64_t row) -> const Element& {
    size_t e = 0;
    while (e + 1 < elements.size() && row >= elements[e].count) row -= elements[e++].count;
    return elements[e];
  };
  CheckAsciiBody(
      path, is, header_lines, need,
      [&](uint64_t row) {
        const Element& e = element_of(row);
        return e.has_list ? size_t{0} : e.properties.size();
      },
      [&](uint64_t row, size_t k) {
        const Element& e = element_of(row);
        return e.name + (!e.has_list && k < e.properties.size() ? " property '" + e.properties[k] + "'" : " value");
      },
      [&](uint64_t row, size_t k) {
        const Element& e = element_of(row);
        return !e.has_list && k < e.kinds.size() ? e.kinds[k] : 'F';
      },
      "ASCII body has fewer lines than the header's elements");
}

// A field's value at `at` (one element of its type) as a double.
double ValueAt(const uint8_t* at, uint8_t datatype) {
  auto read = [at](auto v) {
    std::memcpy(&v, at, sizeof v);
    return static_cast<double>(v);
  };
  switch (datatype) {
    case pcl::PCLPointField::INT8: return read(int8_t{});
    case pcl::PCLPointField::UINT8: return read(uint8_t{});
    case pcl::PCLPointField::INT16: return read(int16_t{});
    case pcl::PCLPointField::UINT16: return read(uint16_t{});
    case pcl::PCLPointField::INT32: return read(int32_t{});
    case pcl::PCLPointField::UINT32: return read(uint32_t{});
    case pcl::PCLPointField::INT64: return read(int64_t{});  // PCD's SIZE 8 TYPE I / U (PCL 1.13 reads them)
    case pcl::PCLPointField::UINT64: return read(uint64_t{});
    case pcl::PCLPointField::FLOAT32: return read(float{});
    case pcl::PCLPointField::FLOAT64: return read(double{});
    default: return std::numeric_limits<double>::quiet_NaN();
  }
}

// PCL converts a field to a point type's only when its type is exactly the point type's (x, y, z
// and the normals float, label uint32): a cloud saved with double coordinates (as many tools write
// them) or with int or uint16 labels was read as all zeros, and then judged `too_few_points`,
// without a word. Such fields are converted here to the types PCL's points have, in a copy of the
// blob laid out afresh; a label must be a whole number >= 0 (a float or signed one is checked).
void ConvertFieldTypes(const std::string& path, pcl::PCLPointCloud2* blob) {
  using Field = pcl::PCLPointField;
  auto wanted = [](const std::string& name) -> int {
    for (const char* f : {"x", "y", "z", "normal_x", "normal_y", "normal_z", "curvature"})
      if (name == f) return Field::FLOAT32;
    return name == "label" ? Field::UINT32 : -1;
  };
  bool convert = false;
  for (const Field& f : blob->fields) {
    const int want = wanted(f.name);
    if (want < 0 || f.datatype == want) continue;
    if (f.count != 1) Malformed(path, "field '" + f.name + "' holds " + std::to_string(f.count) + " values a point, not 1");
    if (pcl::getFieldSize(f.datatype) == 0) Malformed(path, "field '" + f.name + "' has an unknown type");
    convert = true;
  }
  if (!convert) return;
  pcl::PCLPointCloud2 out;
  out.header = blob->header;
  out.height = blob->height;
  out.width = blob->width;
  out.is_bigendian = blob->is_bigendian;
  out.is_dense = blob->is_dense;
  uint32_t offset = 0;
  for (const Field& f : blob->fields) {
    Field g = f;
    const int want = wanted(f.name);
    if (want >= 0) g.datatype = static_cast<uint8_t>(want);
    g.offset = offset;
    offset += static_cast<uint32_t>(pcl::getFieldSize(g.datatype)) * std::max<uint32_t>(1, g.count);
    out.fields.push_back(g);
  }
  out.point_step = offset;
  const size_t n = static_cast<size_t>(blob->width) * blob->height;
  out.row_step = out.point_step * out.width;
  out.data.resize(n * out.point_step);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* from = &blob->data[i * blob->point_step];
    uint8_t* to = &out.data[i * out.point_step];
    for (size_t k = 0; k < blob->fields.size(); ++k) {
      const Field& f = blob->fields[k];
      const Field& g = out.fields[k];
      if (f.datatype == g.datatype) {
        std::memcpy(to + g.offset, from + f.offset, pcl::getFieldSize(f.datatype) * std::max<uint32_t>(1, f.count));
        continue;
      }
      const double v = ValueAt(from + f.offset, f.datatype);
      if (g.datatype == Field::FLOAT32) {
        const float x = static_cast<float>(v);
        std::memcpy(to + g.offset, &x, sizeof x);
      } else {  // the label
        if (!(v >= 0 && v <= std::numeric_limits<uint32_t>::max() && v == std::floor(v))) {
          std::ostringstream value;
          value << v;
          Malformed(path, "field 'label' holds " + value.str() + " at point " + std::to_string(i) +
                              " (a label is a whole number >= 0)");
        }
        const uint32_t label = static_cast<uint32_t>(v);
        std::memcpy(to + g.offset, &label, sizeof label);
      }
    }
  }
  *blob = std::move(out);
}

void Rename(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot write point cloud file " + path + ": " + ec.message());
}

}  // namespace

bool IsCloudFileName(const std::string& path) {
  const std::string ext = Extension(path);
  return ext == ".pcd" || ext == ".ply";
}

LabelledCloud::Ptr ReadCloud(const std::string& path, pcl::PointCloud<pcl::Normal>* normals, CloudFileInfo* info) {
  if (!std::filesystem::is_regular_file(path))
    throw std::runtime_error("cannot read point cloud file " + path +
                             (std::filesystem::is_directory(path) ? ": a folder, not a file" : ": no such file"));
  const std::string ext = Extension(path);
  pcl::PCLPointCloud2 blob;
  int rc = -1;
  Eigen::Vector4f viewpoint_origin = Eigen::Vector4f::Zero();
  Eigen::Quaternionf viewpoint_orientation = Eigen::Quaternionf::Identity();
  if (ext == ".pcd") {
    CheckPcd(path);  // throws on anything PCL's reader could crash on
    pcl::PCDReader reader;
    Eigen::Vector4f origin;
    Eigen::Quaternionf orientation;
    int version = 0, data_type = 0;
    unsigned int data_idx = 0;
    if (reader.readHeader(path, blob, origin, orientation, version, data_type, data_idx) < 0 || blob.fields.empty())
      Malformed(path, "malformed PCD header");
    if (blob.width * blob.height == 0) {  // no points, but the header's fields say what it would hold
      if (info) *info = FieldsOf(blob);
      if (normals) normals->clear();
      return LabelledCloud::Ptr(new LabelledCloud);
    }
    // The PCD VIEWPOINT is the sensor pose in the cloud's frame; keep it for the caller.
    rc = pcl::io::loadPCDFile(path, blob, viewpoint_origin, viewpoint_orientation);
  } else if (ext == ".ply") {
    CheckPly(path);
    rc = pcl::io::loadPLYFile(path, blob);
  } else throw std::runtime_error("cannot read point cloud file " + path + ": unknown extension '" + ext + "' (.pcd or .ply)");
  if (rc < 0) throw std::runtime_error("cannot read point cloud file " + path + ": malformed or unreadable");
  if (!HasField(blob, "x") || !HasField(blob, "y") || !HasField(blob, "z"))
    throw std::runtime_error("cannot read point cloud file " + path + ": no x, y, z fields");
  ConvertFieldTypes(path, &blob);

  CloudFileInfo fi = FieldsOf(blob);

  // Convert only the fields that exist (PCL warns about every missing one otherwise).
  pcl::PointCloud<pcl::PointXYZ> xyz;
  pcl::fromPCLPointCloud2(blob, xyz);
  LabelledCloud::Ptr out(new LabelledCloud);
  out->resize(xyz.size());
  out->width = xyz.width;
  out->height = xyz.height;
  out->is_dense = xyz.is_dense;
  out->sensor_origin_ = viewpoint_origin;
  out->sensor_orientation_ = viewpoint_orientation;
  for (size_t i = 0; i < xyz.size(); ++i) {
    auto& p = (*out)[i];
    p.x = xyz[i].x;
    p.y = xyz[i].y;
    p.z = xyz[i].z;
    p.r = p.g = p.b = 0;
    p.a = 255;
    p.label = 0;
  }
  if (fi.has_color) {
    pcl::PointCloud<pcl::PointXYZRGB> rgb;
    pcl::fromPCLPointCloud2(blob, rgb);
    for (size_t i = 0; i < rgb.size(); ++i) {
      (*out)[i].r = rgb[i].r;
      (*out)[i].g = rgb[i].g;
      (*out)[i].b = rgb[i].b;
    }
  }
  if (fi.has_label) {
    pcl::PointCloud<pcl::PointXYZL> lab;
    pcl::fromPCLPointCloud2(blob, lab);
    for (size_t i = 0; i < lab.size(); ++i) (*out)[i].label = lab[i].label;
  }
  if (normals) {
    normals->clear();
    if (fi.has_normals) {
      // A file's normals seldom carry a curvature (PLY's nx ny nz never do): PCL then warns "Failed
      // to find match for field 'curvature'" on every read and leaves it 0, which is what is meant.
      const pcl::console::VERBOSITY_LEVEL level = pcl::console::getVerbosityLevel();
      if (!HasField(blob, "curvature")) pcl::console::setVerbosityLevel(pcl::console::L_ERROR);
      pcl::fromPCLPointCloud2(blob, *normals);
      pcl::console::setVerbosityLevel(level);
    }
  }
  fi.organized = out->height > 1;
  if (info) *info = fi;
  return out;
}

void WritePcd(const std::string& path, const LabelledCloud& cloud, bool binary) {
  const std::string tmp = path + ".tmp";
  pcl::PCDWriter writer;
  if (writer.write(tmp, cloud, binary) < 0) throw std::runtime_error("cannot write point cloud file " + path);
  Rename(tmp, path);
}

void WritePly(const std::string& path, const LabelledCloud& cloud, bool binary) {
  const std::string tmp = path + ".tmp";
  pcl::PLYWriter writer;
  if (writer.write(tmp, cloud, binary) < 0) throw std::runtime_error("cannot write point cloud file " + path);
  Rename(tmp, path);
}

}  // namespace primscene::perception
