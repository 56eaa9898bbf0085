#include "primscene/perception/core/staging_dir.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <filesystem>
#include <stdexcept>

namespace fs = std::filesystem;

namespace primscene {

void RequireOutputFolder(const std::string& target) {
  fs::path out(target);
  if (out.filename().empty()) out = out.parent_path();
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(out, ec);
  if (!ec && fs::exists(status) && !fs::is_directory(status))
    throw std::runtime_error(target + " exists and is not a folder");
  // The folder it goes in is made now, as the staging folder would make it, so that a path that
  // cannot hold it (under a file, on a read-only or missing mount) is found with the setup.
  const fs::path parent = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  ec.clear();
  fs::create_directories(parent, ec);
  if (ec) throw std::runtime_error(target + ": cannot make the folder " + parent.string() + ": " + ec.message());
  if (access(parent.c_str(), W_OK | X_OK) != 0)
    throw std::runtime_error(target + ": cannot write in " + parent.string() + ": " + std::strerror(errno));
}

StagingDir::StagingDir(const std::string& target) {
  fs::path out(target);
  if (out.filename().empty()) out = out.parent_path();
  if (out.empty()) throw std::runtime_error("empty output folder name");
  target_ = out.string();
  RequireOutputFolder(target_);
  const fs::path parent = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  staging_ = (parent / ("." + out.filename().string() + ".partial-" + std::to_string(getpid()))).string();
  std::error_code ec;
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) throw std::runtime_error("cannot create output folder " + staging_ + ": " + ec.message());
}

StagingDir::~StagingDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

std::string StagingDir::File(const std::string& relative) const { return (fs::path(staging_) / relative).string(); }

void StagingDir::Commit() {
  std::error_code ec;
  if (fs::exists(target_)) {
    fs::remove_all(target_, ec);
    if (ec) throw std::runtime_error("cannot replace " + target_ + ": " + ec.message());
  }
  fs::rename(staging_, target_, ec);
  if (ec) throw std::runtime_error("cannot move " + staging_ + " to " + target_ + ": " + ec.message());
  committed_ = true;
}

}  // namespace primscene
