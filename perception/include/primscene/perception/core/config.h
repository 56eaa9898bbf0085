// YAML configuration with strict checking: every key a stage reads is recorded, so a key that no
// stage read ("set but not used", e.g. a misspelling) is an error naming the key and the file; and
// every value read (defaults included) is written into a resolved tree that goes next to results.
#pragma once

#include <yaml-cpp/yaml.h>

#include <limits>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace primscene {

// A setup problem in a configuration: the message names the dotted key and the file.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads a YAML file; throws ConfigError naming the file when it is missing or malformed.
YAML::Node LoadYamlFile(const std::string& path);

// Applies "--set a.b.c=VALUE" style overrides in place. VALUE is parsed as YAML (so "[1, 2]" is a
// list and "true" a bool). Throws ConfigError for an override without '=' or with an empty key.
void ApplyOverride(YAML::Node& root, const std::string& assignment);

class ConfigReader {
 public:
  // `root` is the whole document; `file` only appears in messages. `overrides`: the --set
  // assignments already applied to `root` (ApplyOverride), so that a message about a key one of
  // them set names that assignment rather than the file, where the key may not even appear.
  ConfigReader(YAML::Node root, std::string file, std::vector<std::string> overrides = {});

  // Reads an optional scalar: `*value` holds the default on entry and the resolved value on exit.
  // A value of the wrong type is an error naming the key and file.
  void Read(const std::string& key, bool* value);
  void Read(const std::string& key, std::string* value);
  void Read(const std::string& key, int* value, int min = std::numeric_limits<int>::min(),
            int max = std::numeric_limits<int>::max());
  void Read(const std::string& key, double* value,
            double min = -std::numeric_limits<double>::infinity(),
            double max = std::numeric_limits<double>::infinity());
  // A fixed-length list of numbers (e.g. a position). `expected_size` < 0 accepts any length.
  void Read(const std::string& key, std::vector<double>* value, int expected_size = -1);
  // Reads a file path. A relative one is taken relative to `base_dir` (the config file's folder;
  // "" = the working directory) and the resolved configuration records it as an absolute path, so
  // a run can be repeated from the config.yaml written next to its results wherever that lies. An
  // empty path stays empty; `*value` is the resolved path on exit.
  void ReadPath(const std::string& key, std::string* value, const std::string& base_dir);
  // Reads a string that must be one of `choices`.
  void ReadChoice(const std::string& key, std::string* value, const std::vector<std::string>& choices);

  // The keys of the mapping at `key` (empty when absent), in file order.
  std::vector<std::string> Keys(const std::string& key) const;

  // True when the key is present in the input (useful for optional sections).
  bool Has(const std::string& key) const;
  // Leaves `key` out of the resolved configuration unless the input gives it: a default derived
  // from another key (perception.seed from seed), which a written config must keep deriving.
  void OmitFromResolved(const std::string& key);

  // A reader for the sub-mapping at `key` (an empty mapping when absent). Keys are dotted paths.
  ConfigReader Child(const std::string& key);
  // Number of items in the sequence at `key` (0 when absent); an error if it is not a sequence.
  size_t SequenceSize(const std::string& key);
  // A reader for item `index` of the sequence at `key`; the item must be a mapping.
  ConfigReader Item(const std::string& key, size_t index);
  // The raw node at `key` of a sequence of scalars or lists; marks the whole subtree as read.
  YAML::Node Raw(const std::string& key);

  // Throws ConfigError listing every key of the input that nothing read. Call once on the root.
  void Finish() const;

  // The resolved configuration: the input with every default that was read filled in.
  YAML::Node Resolved() const { return state_->resolved; }
  const std::string& file() const { return state_->file; }
  // Dotted path of this reader's mapping ("" for the root).
  const std::string& prefix() const { return prefix_; }

  // Formats "<key>: <what> (<source>)" for errors found after reading (cross-field checks); the
  // source is Source(key).
  std::string Where(const std::string& key, const std::string& what) const;
  // Where the value at the dotted `full_key` comes from: "--set KEY=VALUE" when the last --set that
  // reaches it set it (that key, a mapping or list holding it, or a key inside it: a section's
  // check, or an unknown section that a --set made, `--set experiment.x=1` where nothing reads
  // `experiment`), else the file.
  std::string Source(const std::string& full_key) const;
  // Where the configuration as a whole comes from, for a check over several keys: the file, and
  // the --set assignments over it when there are any ("c.yaml with --set a=1 --set b=2").
  std::string Origin() const;

 private:
  struct State {
    YAML::Node input;
    YAML::Node resolved;
    std::string file;
    std::vector<std::pair<std::string, std::string>> overrides;  // (dotted key, whole assignment), in order
    std::set<std::string> used;  // dotted paths read (a path also covers its subtree when whole)
  };
  ConfigReader(std::shared_ptr<State> state, std::string prefix);
  std::string Full(const std::string& key) const;
  YAML::Node Lookup(const std::string& key) const;  // null node when absent
  void Store(const std::string& key, const YAML::Node& value);
  void MarkUsed(const std::string& key);

  std::shared_ptr<State> state_;
  std::string prefix_;
};

// The usual entry point of a command: loads `file` (an empty name gives an empty document, named
// "built-in defaults" in messages), applies the --set overrides, returns the reader. Throws ConfigError.
ConfigReader OpenConfig(const std::string& file, const std::vector<std::string>& overrides);

// Writes `node` to `path` atomically (temp file + rename).
void WriteYamlFile(const YAML::Node& node, const std::string& path);

// True when the whole of `text` is one number as strtod reads it (decimal or exponent form, "nan",
// "inf"), then stored in `*value`; false for anything else ("", "abc", "1.5x"). For the fields of
// data files (pose lists, PCD headers), where a reader that stops at the first bad character would
// take a word as 0.
bool ParseNumber(const std::string& text, double* value);

}  // namespace primscene
