#include "raster/target.h"

#include <algorithm>

namespace hcrt {

void resize_target(RasterTarget& target, int width, int height) {
    target.width = width;
    target.height = height;
    target.tiles_x = (width + kTileSize - 1) / kTileSize;
    target.tiles_y = (height + kTileSize - 1) / kTileSize;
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
