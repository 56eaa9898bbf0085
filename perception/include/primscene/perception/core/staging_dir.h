// An output folder that appears whole or not at all: everything is written into a hidden staging
// folder beside the target, which Commit() renames into place (replacing an older result). If the
// run fails before Commit(), the destructor removes the staging folder. A target that is not an
// older result or an empty folder (a file, a link, a folder of other files, the working folder) is
// refused when the staging folder is made, never replaced.
#pragma once

#include <fstream>
#include <string>

namespace primscene {

// Throws std::runtime_error when `target` exists and is not a folder (a file, a link), or is a
// folder a result may not replace: a StagingDir's Commit() replaces its target whole, so only an
// older result (a `.primscene` marker, which every StagingDir writes, or a config.yaml that
// primscene wrote) or an empty folder, never the working folder or one that holds it, nor the
// root; or when the folder that holds it cannot be made (a path under a file) or written in.
// Makes that folder (as the staging folder would). StagingDir and Commit() check it; commands
// call it with their setup, so that such a target is a setup error.
void RequireOutputFolder(const std::string& target);

// True when `path` is `folder` or lies inside it (both made absolute and resolved as far as they
// exist). A command refuses an --out folder that holds one of its inputs: the result would replace it.
bool FolderHolds(const std::string& folder, const std::string& path);

// Writes `text` to `path` whole, or throws std::runtime_error naming the file (a full disk, a
// folder gone): an unchecked stream left a truncated file there, which Commit() then published.
void WriteTextFile(const std::string& path, const std::string& text);
// The same for a file written piece by piece: closes `stream` and throws when it could not be
// opened or any write to it failed.
void FinishFile(std::ofstream& stream, const std::string& path);

class StagingDir {
 public:
  // Creates <parent>/.<name>.partial-<pid>/. Throws std::runtime_error if it cannot.
  explicit StagingDir(const std::string& target);
  ~StagingDir();
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;

  const std::string& path() const { return staging_; }    // where to write now
  const std::string& target() const { return target_; }   // where the result ends up
  std::string File(const std::string& relative) const;    // path() + "/" + relative
  void Commit();  // throws std::runtime_error if the rename fails

 private:
  std::string target_, staging_;
  bool committed_ = false;
};

}  // namespace primscene
