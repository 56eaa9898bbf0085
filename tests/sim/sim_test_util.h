// Shared helpers of the simulator tests.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "primscene/sim/scene.h"

namespace primscene::sim::testing {

inline constexpr double kDeg = M_PI / 180.0;

inline SceneConfig ModelConfig(const std::string& name) {
  SceneConfig c;
  c.model_file = std::string(PRIMSCENE_MODELS_DIR) + "/" + name;
  return c;
}

// Runs the primscene CLI with `args`; returns its exit code and captures stdout+stderr.
inline int RunCli(const std::string& args, std::string* output, const std::string& env = "") {
  const std::string cmd = env + " " + std::string(PRIMSCENE_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  output->clear();
  while (size_t n = fread(buf, 1, sizeof buf, p)) output->append(buf, n);
  const int status = pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A fresh, empty temporary folder for one test.
inline std::filesystem::path TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("primscene_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string ReadFile(const std::filesystem::path& p) {
  FILE* f = std::fopen(p.c_str(), "rb");
  if (!f) return "";
  std::string s;
  char buf[65536];
  while (size_t n = fread(buf, 1, sizeof buf, f)) s.append(buf, n);
  std::fclose(f);
  return s;
}

}  // namespace primscene::sim::testing
