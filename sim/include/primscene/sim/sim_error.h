#pragma once

#include <stdexcept>

namespace primscene::sim {

// A setup problem of the simulator (missing or malformed model, unknown camera/body/joint, no EGL).
// Thrown before the first frame; the CLI prints it and exits non-zero.
class SimError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace primscene::sim
