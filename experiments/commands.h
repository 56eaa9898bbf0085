// Subcommands of the primscene CLI. Each returns the process exit code.
#pragma once

#include <string>
#include <vector>

namespace primscene::cli {

// Exit codes: 0 ok, 1 runtime failure, 2 setup error (bad config, missing model, no EGL).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitSetup = 2;

struct RenderOptions {
  std::string config;
  std::string out_dir;  // default results/<config stem>
  std::vector<std::string> overrides;
  bool quiet = false;
};
int RunRender(const RenderOptions& options);

struct BenchRenderOptions {
  std::string config;  // default: experiments/configs/kitchen58.yaml
  std::vector<std::string> overrides;
  int frames = 30;
  int warmup = 3;
};
int RunBenchRender(const BenchRenderOptions& options);

}  // namespace primscene::cli
