// The one list of every perception front-end stage and its parameters, for `primscene stages` and
// for reading configs. In YAML a stage key "a.b" lives at perception.a.b, e.g.
//   perception:
//     seed: 7
//     segmenter: segment.lccp
//     preprocess: {crop_sphere: {enabled: true, radius_m: 2.5}}
//     segment: {lccp: {seed_resolution_m: 0.04}}
//     fit: {ransac: {min_inliers: 80}}
#pragma once

#include <string>
#include <vector>

namespace primscene::perception {

struct ParamInfo {
  std::string name;           // key inside the stage's mapping
  std::string type;           // bool | int | double | string
  std::string unit;           // "m", "deg", "px", "" for dimensionless
  std::string default_value;  // as YAML would spell it
  std::string min, max;       // "" when unbounded / not numeric
  std::string doc;            // one line
};

struct StageInfo {
  std::string key;  // e.g. "segment.lccp"
  std::string doc;  // one line
  std::vector<ParamInfo> params;
};

// Every stage: preprocess.*, segment.*, fit.* (plus "perception" for the top-level keys).
std::vector<StageInfo> AllStages();
// Human-readable table of AllStages() (what `primscene stages` prints).
std::string FormatStages();

}  // namespace primscene::perception
