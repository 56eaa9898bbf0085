// primscene stages: every configurable stage with its parameters, units and defaults.
#include <cstdio>

#include "commands.h"
#include "perception_loop.h"
#include "primscene/perception/segment/registry.h"
#include "primscene/sim/simulator.h"

namespace primscene::cli {

int RunStages() {
  std::printf("%s\n", perception::FormatStages().c_str());
  // The remaining sections, as their defaults resolve (units are in the key names, ranges and
  // meanings in the headers named).
  ConfigReader reader(YAML::Load("{scene: {model: MODEL.xml}, trajectory: {keyframes: [{view: 0}]}}"), "built-in defaults");
  sim::SimConfig sim_config;
  Read(reader, &sim_config);
  PerceptionSettings settings;
  Read(reader, sim_config.seed, &settings);
  YAML::Node resolved = reader.Resolved();
  resolved.remove("perception");  // printed above with docs
  YAML::Emitter out;
  out << resolved;
  std::printf("Other sections with their defaults (sim/include/primscene/sim/*.h, perception/include/"
              "primscene/perception/{fusion,graph,eval}/*.h document each key):\n%s\n",
              out.c_str());
  return kExitOk;
}

}  // namespace primscene::cli
