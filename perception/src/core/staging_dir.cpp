#include "primscene/perception/core/staging_dir.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace primscene {

namespace {

// In every result folder: what a later --out may replace.
constexpr const char* kMarker = ".primscene";

// A primscene result: its marker, or (a result made before the marker) the resolved config every
// command writes, with the first line WriteYamlFile gives it.
bool HoldsAResult(const fs::path& folder) {
  if (fs::exists(folder / kMarker)) return true;
  std::ifstream config(folder / "config.yaml");
  std::string first;
  return std::getline(config, first) && first.rfind("# resolved configuration written by primscene", 0) == 0;
}

// `target` as an absolute path without "." or ".." (links are not followed: a link is refused).
fs::path Normal(const std::string& target) {
  fs::path p = fs::absolute(target).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();  // a trailing '/'
  return p;
}

}  // namespace

bool FolderHolds(const std::string& folder, const std::string& path) {
  std::error_code ec;
  const fs::path outer = fs::weakly_canonical(Normal(folder), ec);
  if (ec) return false;
  const fs::path inner = fs::weakly_canonical(Normal(path), ec);
  if (ec) return false;
  return std::mismatch(outer.begin(), outer.end(), inner.begin(), inner.end()).first == outer.end();
}

void RequireOutputFolder(const std::string& target) {
  const fs::path out = Normal(target);
  if (out == out.root_path()) throw std::runtime_error(target + " is the file system's root");
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(out, ec);
  if (!ec && fs::exists(status) && !fs::is_directory(status))
    throw std::runtime_error(target + " exists and is not a folder");
  if (!ec && fs::is_directory(status)) {
    // A result replaces its folder whole: only an older result (its marker) or an empty folder,
    // never the working folder or one that holds it (`--out .` removed every file of the
    // working folder), nor a folder of anything else.
    if (FolderHolds(out.string(), fs::current_path().string()))
      throw std::runtime_error(target + " is the working folder or holds it; a result replaces its folder whole");
    if (!fs::is_empty(out, ec) && !HoldsAResult(out))
      throw std::runtime_error(target + " is a folder that holds no primscene result (no " + kMarker +
                               " file in it), and a result replaces its folder whole; choose another --out or "
                               "empty it");
  }
  // The folder it goes in is made now, as the staging folder would make it, so that a path that
  // cannot hold it (under a file, on a read-only or missing mount) is found with the setup.
  const fs::path parent = out.parent_path();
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
  const fs::path normal = Normal(target_);
  const std::string prefix = "." + normal.filename().string() + ".partial-";
  staging_ = (normal.parent_path() / (prefix + std::to_string(getpid()))).string();
  std::error_code ec;
  // Staging folders of this target that a process no longer running left (one killed, or
  // interrupted, before its destructor ran: a render stopped with Ctrl-C left 7.6 MB, another
  // 105 MB) are removed; a running process's is left to it.
  std::vector<fs::path> stale;
  for (fs::directory_iterator it(normal.parent_path(), ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code is_dir;
    if (name.rfind(prefix, 0) != 0 || !it->is_directory(is_dir)) continue;
    const std::string pid = name.substr(prefix.size());
    if (pid.empty() || pid.size() > 9 || !std::all_of(pid.begin(), pid.end(), [](unsigned char c) { return std::isdigit(c); }))
      continue;
    if (kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH) stale.push_back(it->path());  // no such process
  }
  for (const fs::path& p : stale) fs::remove_all(p, ec);
  ec.clear();
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) throw std::runtime_error("cannot create output folder " + staging_ + ": " + ec.message());
  std::ofstream(fs::path(staging_) / kMarker) << "a primscene result: a later --out naming this folder replaces it\n";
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
  RequireOutputFolder(target_);  // again: the target may have changed while the result was made
  if (fs::exists(target_)) {
    fs::remove_all(target_, ec);
    if (ec) throw std::runtime_error("cannot replace " + target_ + ": " + ec.message());
  }
  fs::rename(staging_, target_, ec);
  if (ec) throw std::runtime_error("cannot move " + staging_ + " to " + target_ + ": " + ec.message());
  committed_ = true;
}

void FinishFile(std::ofstream& stream, const std::string& path) {
  stream.close();
  if (!stream) throw std::runtime_error("cannot write " + path + " (write failed)");
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  FinishFile(f, path);
}

}  // namespace primscene
