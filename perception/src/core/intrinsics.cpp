#include "primscene/perception/core/intrinsics.h"

#include <cmath>

namespace primscene::perception {

Intrinsics Intrinsics::FromFovy(double fovy_rad, int width_px, int height_px) {
  Intrinsics K;
  K.fy_px = 0.5 * height_px / std::tan(0.5 * fovy_rad);
  K.fx_px = K.fy_px;
  K.cx_px = 0.5 * (width_px - 1);
  K.cy_px = 0.5 * (height_px - 1);
  K.width_px = width_px;
  K.height_px = height_px;
  return K;
}

}  // namespace primscene::perception
