#include "raster/target.h"

#include <algorithm>

namespace hcrt {

void resize_target(RasterTarget& target, int width, int height) {
    resize_target_window(target, width, height, 0, 0, width, height);
}

void resize_target_window(RasterTarget& target, int width, int height, int x0, int y0, int x1,
                          int y1) {
    x0 = std::clamp(x0, 0, width);
    y0 = std::clamp(y0, 0, height);
    x1 = std::clamp(x1, x0, width);
    y1 = std::clamp(y1, y0, height);
    target.width = width;
    target.height = height;
    target.tile_x0 = x0 >> kTileShift;
    target.tile_y0 = y0 >> kTileShift;
    target.tiles_x = x1 > x0 ? ((x1 - 1) >> kTileShift) - target.tile_x0 + 1 : 0;
    target.tiles_y = y1 > y0 ? ((y1 - 1) >> kTileShift) - target.tile_y0 + 1 : 0;
    target.tile_origin = static_cast<size_t>(target.tile_y0) * target.tiles_x + target.tile_x0;
    const size_t n = static_cast<size_t>(target.tiles_x) * target.tiles_y * kTilePixels;
    target.depth.resize(n);
    target.id.resize(n);
    clear_target(target);
}

void clear_target(RasterTarget& target) {
    std::fill(target.depth.begin(), target.depth.end(), 0.0f);
    std::fill(target.id.begin(), target.id.end(), kNoId);
}

}  // namespace hcrt
