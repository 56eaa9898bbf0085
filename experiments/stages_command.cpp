// primscene stages: every configurable stage with its parameters, units and defaults.
#include <cstdio>

#include "commands.h"
#include "perception_loop.h"
#include "primscene/perception/io/tum_reader.h"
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
  // The inputs' sections of extract and fuse (a TUM folder, a single PCD/PLY cloud), read the way
  // those commands read them.
  perception::TumReaderConfig tum_config;
  ConfigReader tum = reader.Child("tum");
  Read(tum, &tum_config);
  ConfigReader cloud = reader.Child("cloud");
  std::string cloud_arm_boxes;
  cloud.ReadPath("arm_boxes_file", &cloud_arm_boxes, "");
  YAML::Node resolved = reader.Resolved();
  resolved.remove("perception");  // printed above with docs
  YAML::Emitter out;
  out << resolved;
  std::printf("Other sections with their defaults (sim/include/primscene/sim/*.h, perception/include/"
              "primscene/perception/{fusion,graph,eval,io}/*.h document each key; tum and cloud are the inputs of "
              "extract and fuse):\n%s\n",
              out.c_str());
  return kExitOk;
}

}  // namespace primscene::cli
