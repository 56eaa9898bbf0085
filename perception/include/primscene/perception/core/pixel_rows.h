// The row of a pixel in a row-major image without an integer division: the flood fills look up
// every pixel they reach, and a division cost more than the rest of such a step.
#pragma once

#include <cstdint>

namespace primscene::perception {

// Row(i) == i / width for every pixel index 0 <= i of an image of width >= 1: the quotient by a
// multiplication with the reciprocal, corrected by one where it rounds across a row's end.
class PixelRows {
 public:
  explicit PixelRows(int width) : width_(width), inverse_(1.0 / width) {}
  int Row(int i) const {
    int64_t v = static_cast<int64_t>(i * inverse_);  // the checks in 64 bits: (v + 1) w may pass INT_MAX
    if (v * width_ > i) --v;
    else if ((v + 1) * width_ <= i) ++v;
    return static_cast<int>(v);
  }

 private:
  int64_t width_;
  double inverse_;
};

}  // namespace primscene::perception
