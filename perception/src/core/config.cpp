#include "primscene/perception/core/config.h"
#include "primscene/perception/core/staging_dir.h"

#include <cctype>
#include <cstdlib>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

namespace primscene {
namespace {

std::string Join(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

std::string Show(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

// A key given twice in one mapping is an error naming both lines: yaml-cpp keeps both entries and
// a lookup takes the first, so the second (often the value meant, in a config edited for a sweep)
// would be dropped without a word. So is a key holding '.', '[' or ']', which the dotted paths
// ("a.b[2].c") give their meaning: "neck_yaw[x]" crashed the path walk, "a.b" read as a under b.
// `where` names the file (or the --set value) for the message.
void CheckKeys(const YAML::Node& node, const std::string& where, const std::string& prefix) {
  if (node.IsSequence()) {
    for (size_t i = 0; i < node.size(); ++i)
      CheckKeys(node[i], where, prefix + "[" + std::to_string(i) + "]");
    return;
  }
  if (!node.IsMap()) return;
  std::map<std::string, int> first_line;
  for (const auto& entry : node) {
    const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : Show(entry.first);
    const int line = entry.first.Mark().line + 1;
    if (key.find_first_of(".[]") != std::string::npos)
      throw ConfigError(where + ": line " + std::to_string(line) + ": key '" + Join(prefix, key) +
                        "' holds '.', '[' or ']', which config paths reserve");
    const auto [it, added] = first_line.emplace(key, line);
    if (!added)
      throw ConfigError(where + ": line " + std::to_string(line) + ": key '" + Join(prefix, key) +
                        "' is given twice (first at line " + std::to_string(it->second) + ")");
    CheckKeys(entry.second, where, Join(prefix, key));
  }
}

}  // namespace

YAML::Node LoadYamlFile(const std::string& path) {
  if (!std::filesystem::exists(path)) throw ConfigError("config file not found: " + path);
  // A folder given for a file read as "basic_filebuf::underflow error reading the file: Is a
  // directory", naming no file.
  if (std::filesystem::is_directory(path)) throw ConfigError(path + ": a folder, not a YAML file");
  try {
    YAML::Node node = YAML::LoadFile(path);
    if (node.IsNull()) return YAML::Node(YAML::NodeType::Map);
    if (!node.IsMap()) throw ConfigError(path + ": the top level must be a mapping of keys to values");
    CheckKeys(node, path, "");
    return node;
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": malformed YAML at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  } catch (const std::ios_base::failure& e) {
    throw ConfigError(path + ": cannot be read: " + e.what());
  }
}

void ApplyOverride(YAML::Node& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set '" + assignment + "': expected KEY=VALUE with a dotted KEY");
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError("--set " + key + ": malformed value '" + text + "': " + e.msg);
  }
  CheckKeys(value, "--set " + key, key);
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string part; std::getline(ss, part, '.');) {
    if (part.empty()) throw ConfigError("--set '" + assignment + "': empty component in key");
    // `a[0].b` made a mapping key "a[0]" beside the list a, which nothing read and nothing
    // reported: the override was dropped without a word.
    if (part.find_first_of("[]") != std::string::npos)
      throw ConfigError("--set " + key +
                        ": a list's item cannot be set with --set (set the whole list, or edit the file)");
    parts.push_back(part);
  }
  // yaml-cpp nodes are handles; walk down creating mappings as needed.
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (next && !next.IsMap())
      throw ConfigError("--set " + key + ": '" + parts[i] + "' is not a mapping");
    if (!next) chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
    chain.push_back(chain.back()[parts[i]]);
  }
  chain.back()[parts.back()] = value;
}

ConfigReader::ConfigReader(YAML::Node root, std::string file, std::vector<std::string> overrides)
    : state_(std::make_shared<State>()) {
  state_->input = root.IsNull() ? YAML::Node(YAML::NodeType::Map) : root;
  state_->resolved = YAML::Node(YAML::NodeType::Map);
  state_->file = std::move(file);
  for (std::string& o : overrides) {
    std::string key = o.substr(0, o.find('='));
    state_->overrides.emplace_back(std::move(key), std::move(o));
  }
  if (!state_->input.IsMap()) throw ConfigError(state_->file + ": the top level must be a mapping");
}

ConfigReader::ConfigReader(std::shared_ptr<State> state, std::string prefix)
    : state_(std::move(state)), prefix_(std::move(prefix)) {}

std::string ConfigReader::Full(const std::string& key) const { return Join(prefix_, key); }

std::string ConfigReader::Where(const std::string& key, const std::string& what) const {
  const std::string full = key.empty() ? prefix_ : Full(key);
  return full + ": " + what + " (" + Source(full) + ")";
}

namespace {
// True when the dotted path `inner` lies inside `outer` (a key of its mapping or an item of its list).
bool Inside(const std::string& inner, const std::string& outer) {
  return inner.size() > outer.size() && inner.compare(0, outer.size(), outer) == 0 &&
         (inner[outer.size()] == '.' || inner[outer.size()] == '[');
}
}  // namespace

std::string ConfigReader::Source(const std::string& full_key) const {
  for (auto o = state_->overrides.rbegin(); o != state_->overrides.rend(); ++o)
    if (full_key == o->first || Inside(full_key, o->first) || Inside(o->first, full_key)) return "--set " + o->second;
  return state_->file;
}

std::string ConfigReader::Origin() const {
  std::string origin = state_->file;
  for (size_t i = 0; i < state_->overrides.size(); ++i)
    origin += (i == 0 ? " with --set " : " --set ") + state_->overrides[i].second;
  return origin;
}

// Paths use '.' between mapping keys and "[i]" for sequence items, e.g. "trajectory.keyframes[3].base".
static YAML::Node Walk(YAML::Node node, const std::string& path) {
  if (path.empty()) return node;
  size_t pos = 0;
  while (pos < path.size()) {
    if (!node) return YAML::Node(YAML::NodeType::Undefined);
    if (path[pos] == '[') {  // "[i]": keys hold no brackets (CheckKeys), so the reader's own paths
      const size_t close = path.find(']', pos);
      const size_t index = std::stoul(path.substr(pos + 1, close - pos - 1));
      if (!node.IsSequence() || index >= node.size()) return YAML::Node(YAML::NodeType::Undefined);
      { YAML::Node child = node[index]; node.reset(child); }
      pos = close + 1;
      if (pos < path.size() && path[pos] == '.') ++pos;
      continue;
    }
    size_t end = path.find_first_of(".[", pos);
    if (end == std::string::npos) end = path.size();
    const std::string part = path.substr(pos, end - pos);
    if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& const_node = node;  // const access never inserts
    YAML::Node child = const_node[part];
    if (!child) return YAML::Node(YAML::NodeType::Undefined);
    node.reset(child);  // rebind the handle; operator= would overwrite the tree
    pos = end;
    if (pos < path.size() && path[pos] == '.') ++pos;
  }
  return node;
}

static YAML::Node WalkCreate(YAML::Node node, const std::string& path) {
  size_t pos = 0;
  while (pos < path.size()) {
    if (path[pos] == '[') {
      const size_t close = path.find(']', pos);
      const size_t index = std::stoul(path.substr(pos + 1, close - pos - 1));
      while (node.size() <= index) node.push_back(YAML::Node(YAML::NodeType::Map));
      YAML::Node child = node[index];
      node.reset(child);
      pos = close + 1;
      if (pos < path.size() && path[pos] == '.') ++pos;
      continue;
    }
    size_t end = path.find_first_of(".[", pos);
    if (end == std::string::npos) end = path.size();
    const std::string part = path.substr(pos, end - pos);
    const bool next_is_seq = end < path.size() && path[end] == '[';
    if (!node[part]) node[part] = YAML::Node(next_is_seq ? YAML::NodeType::Sequence : YAML::NodeType::Map);
    YAML::Node child = node[part];
    node.reset(child);
    pos = end;
    if (pos < path.size() && path[pos] == '.') ++pos;
  }
  return node;
}

YAML::Node ConfigReader::Lookup(const std::string& key) const { return Walk(state_->input, Full(key)); }

void ConfigReader::Store(const std::string& key, const YAML::Node& value) {
  const std::string full = Full(key);
  const auto split = full.find_last_of('.');
  const std::string parent = split == std::string::npos ? "" : full.substr(0, split);
  const std::string leaf = split == std::string::npos ? full : full.substr(split + 1);
  YAML::Node node = WalkCreate(state_->resolved, parent);
  node[leaf] = value;
}

void ConfigReader::MarkUsed(const std::string& key) { state_->used.insert(Full(key)); }

void ConfigReader::OmitFromResolved(const std::string& key) {
  if (Lookup(key)) return;  // the input gave it: it stays
  const std::string full = Full(key);
  const auto split = full.find_last_of('.');
  YAML::Node parent = Walk(state_->resolved, split == std::string::npos ? "" : full.substr(0, split));
  if (parent && parent.IsMap()) parent.remove(split == std::string::npos ? full : full.substr(split + 1));
}

std::vector<std::string> ConfigReader::Keys(const std::string& key) const {
  std::vector<std::string> keys;
  const YAML::Node n = Lookup(key);
  if (n && n.IsMap())
    for (const auto& kv : n) keys.push_back(kv.first.Scalar());
  return keys;
}

bool ConfigReader::Has(const std::string& key) const { return static_cast<bool>(Lookup(key)); }

void ConfigReader::Read(const std::string& key, bool* value) {
  MarkUsed(key);
  if (YAML::Node n = Lookup(key)) {
    try {
      if (!n.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      *value = n.as<bool>();
    } catch (const YAML::Exception&) {
      throw ConfigError(Where(key, "expected true or false, got " + Show(n)));
    }
  }
  Store(key, YAML::Node(*value));
}

void ConfigReader::Read(const std::string& key, std::string* value) {
  MarkUsed(key);
  if (YAML::Node n = Lookup(key)) {
    if (!n.IsScalar()) throw ConfigError(Where(key, "expected a string, got " + Show(n)));
    *value = n.Scalar();
  }
  Store(key, YAML::Node(*value));
}

void ConfigReader::ReadPath(const std::string& key, std::string* value, const std::string& base_dir) {
  Read(key, value);
  if (value->empty()) return;
  std::filesystem::path p(*value);
  if (p.is_relative() && !base_dir.empty()) p = std::filesystem::path(base_dir) / p;
  *value = std::filesystem::absolute(p).lexically_normal().string();
  Store(key, YAML::Node(*value));
}

void ConfigReader::ReadChoice(const std::string& key, std::string* value,
                              const std::vector<std::string>& choices) {
  Read(key, value);
  for (const auto& c : choices)
    if (c == *value) return;
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  throw ConfigError(Where(key, "'" + *value + "' is not one of {" + list + "}"));
}

void ConfigReader::Read(const std::string& key, int* value, int min, int max) {
  MarkUsed(key);
  if (YAML::Node n = Lookup(key)) {
    try {
      if (!n.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      *value = n.as<int>();
    } catch (const YAML::Exception&) {
      throw ConfigError(Where(key, "expected an integer, got " + Show(n)));
    }
  }
  if (*value < min || *value > max)
    throw ConfigError(Where(key, std::to_string(*value) + " is out of range [" + std::to_string(min) + ", " +
                                     std::to_string(max) + "]"));
  Store(key, YAML::Node(*value));
}

// The shortest text that reads back as exactly v (std::to_chars): 0.7, not yaml-cpp's
// 0.69999999999999996, in the resolved config that is written next to every result.
static YAML::Node Exact(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return YAML::Node(std::string(buf, r.ptr));
}

static std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

void ConfigReader::Read(const std::string& key, double* value, double min, double max) {
  MarkUsed(key);
  if (YAML::Node n = Lookup(key)) {
    try {
      if (!n.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      *value = n.as<double>();
    } catch (const YAML::Exception&) {
      throw ConfigError(Where(key, "expected a number, got " + Show(n)));
    }
  }
  if (!std::isfinite(*value)) throw ConfigError(Where(key, "must be a finite number, got " + Num(*value)));
  if (*value < min || *value > max)
    throw ConfigError(Where(key, Num(*value) + " is out of range [" + Num(min) + ", " + Num(max) + "]"));
  Store(key, Exact(*value));
}

void ConfigReader::Read(const std::string& key, std::vector<double>* value, int expected_size) {
  MarkUsed(key);
  if (YAML::Node n = Lookup(key)) {
    if (!n.IsSequence()) throw ConfigError(Where(key, "expected a list of numbers, got " + Show(n)));
    std::vector<double> out;
    for (const auto& item : n) {
      try {
        out.push_back(item.as<double>());
      } catch (const YAML::Exception&) {
        throw ConfigError(Where(key, "expected a list of numbers, got " + Show(n)));
      }
      if (!std::isfinite(out.back())) throw ConfigError(Where(key, "contains a non-finite number"));
    }
    *value = out;
  }
  if (expected_size >= 0 && static_cast<int>(value->size()) != expected_size)
    throw ConfigError(Where(key, "expected " + std::to_string(expected_size) + " numbers, got " +
                                     std::to_string(value->size())));
  YAML::Node list(YAML::NodeType::Sequence);
  for (double v : *value) list.push_back(Exact(v));
  list.SetStyle(YAML::EmitterStyle::Flow);
  Store(key, list);
}

ConfigReader ConfigReader::Child(const std::string& key) {
  MarkUsed(key);
  YAML::Node n = Lookup(key);
  if (n && !n.IsMap() && !n.IsNull()) throw ConfigError(Where(key, "expected a mapping, got " + Show(n)));
  WalkCreate(state_->resolved, Full(key));
  return ConfigReader(state_, Full(key));
}

size_t ConfigReader::SequenceSize(const std::string& key) {
  MarkUsed(key);
  YAML::Node n = Lookup(key);
  if (!n) return 0;
  if (!n.IsSequence()) throw ConfigError(Where(key, "expected a list, got " + Show(n)));
  return n.size();
}

ConfigReader ConfigReader::Item(const std::string& key, size_t index) {
  const std::string item = key + "[" + std::to_string(index) + "]";
  YAML::Node n = Lookup(item);
  if (!n || !n.IsMap()) throw ConfigError(Where(item, "expected a mapping, got " + (n ? Show(n) : "nothing")));
  MarkUsed(item);
  WalkCreate(state_->resolved, Full(item));
  return ConfigReader(state_, Full(item));
}

YAML::Node ConfigReader::Raw(const std::string& key) {
  MarkUsed(key);
  YAML::Node n = Lookup(key);
  state_->used.insert(Full(key) + ".*");
  if (n) Store(key, YAML::Clone(n));
  return n;
}

void ConfigReader::Finish() const {
  std::vector<std::string> unknown;
  // Recursive walk over the input; a path read as a whole ("x.*") covers its subtree.
  std::function<void(const YAML::Node&, const std::string&)> walk = [&](const YAML::Node& n,
                                                                         const std::string& path) {
    if (!path.empty() && state_->used.count(path + ".*")) return;
    if (!path.empty() && !state_->used.count(path)) {
      unknown.push_back(path);
      return;
    }
    if (n.IsMap()) {
      for (const auto& kv : n) walk(kv.second, Join(path, kv.first.Scalar()));
    } else if (n.IsSequence()) {
      for (size_t i = 0; i < n.size(); ++i)
        if (n[i].IsMap()) walk(n[i], path + "[" + std::to_string(i) + "]");
    }
  };
  walk(state_->input, "");
  if (unknown.empty()) return;
  std::string msg;
  for (const auto& key : unknown)
    msg += (msg.empty() ? "" : "\n") + std::string("unknown key '") + key + "' (" + Source(key) + ")";
  throw ConfigError(msg);
}

ConfigReader OpenConfig(const std::string& file, const std::vector<std::string>& overrides) {
  YAML::Node doc = file.empty() ? YAML::Node(YAML::NodeType::Map) : LoadYamlFile(file);
  for (const auto& o : overrides) ApplyOverride(doc, o);
  return ConfigReader(doc, file.empty() ? "built-in defaults" : file, overrides);
}

void WriteYamlFile(const YAML::Node& node, const std::string& path) {
  YAML::Emitter out;
  out << node;
  const std::string tmp = path + ".tmp";
  WriteTextFile(tmp, std::string("# resolved configuration written by primscene (every default filled in)\n") +
                         out.c_str() + "\n");
  std::filesystem::rename(tmp, path);
}

bool ParseNumber(const std::string& text, double* value) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text[0]))) return false;  // strtod skips it
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0') return false;
  *value = v;
  return true;
}

}  // namespace primscene
