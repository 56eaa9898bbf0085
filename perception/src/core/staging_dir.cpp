#include "primscene/perception/core/staging_dir.h"

#include <unistd.h>

#include <filesystem>
#include <stdexcept>

namespace fs = std::filesystem;

namespace primscene {

StagingDir::StagingDir(const std::string& target) {
  fs::path out(target);
  if (out.filename().empty()) out = out.parent_path();
  if (out.empty()) throw std::runtime_error("empty output folder name");
  target_ = out.string();
  // An older result (a folder) is replaced at Commit(); anything else by that name is not ours.
  std::error_code exists_ec;
  if (fs::exists(fs::symlink_status(out, exists_ec)) && !fs::is_directory(fs::symlink_status(out, exists_ec)))
    throw std::runtime_error("output folder " + target_ + " exists and is not a folder");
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
