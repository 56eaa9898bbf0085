// The config of the benches that render the experiment's frames and perceive them (bench
// perception, bench supervoxels): the simulator's sections and the perception settings; the
// experiment runner's own section is allowed and ignored.
#pragma once

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "commands.h"
#include "perception_loop.h"
#include "primscene/sim/simulator.h"

namespace primscene::cli {

// False, with the reason printed after `command`, when the config cannot be read. `resolved`
// (optional): the config with every default filled in, as written next to results.
inline bool ReadBenchConfig(const char* command, const std::string& config, const std::vector<std::string>& overrides,
                            sim::SimConfig* sim_config, PerceptionSettings* settings, YAML::Node* resolved = nullptr) {
  try {
    ConfigReader reader = OpenConfig(config, overrides);
    Read(reader, sim_config);
    Read(reader, sim_config->seed, settings);
    reader.Raw("experiment");
    reader.Finish();
    RequireComputedNormals(*settings, reader.Source("perception.preprocess.normals.method"));
    if (resolved) *resolved = reader.Resolved();
    return true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", command, e.what());
    return false;
  }
}

}  // namespace primscene::cli
