#pragma once

namespace hcrt {

// A rectangle of image pixels, [x0, x1) x [y0, y1), in the frame's coordinates.
struct PixelRect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

}  // namespace hcrt
