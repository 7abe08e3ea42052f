#pragma once
// The rasterizer's tiles: kTileSize x kTileSize pixels, stored row by row, and a target's
// tiles row by row (raster/target.h). Everything that walks or indexes tiles uses these names,
// so the tile size is set here alone.

namespace hcrt {

inline constexpr int kTileShift = 3;
inline constexpr int kTileSize = 1 << kTileShift;  // pixels along a tile's side
inline constexpr int kTileMask = kTileSize - 1;    // a pixel's position within its tile
inline constexpr int kTilePixelsShift = 2 * kTileShift;
inline constexpr int kTilePixels = 1 << kTilePixelsShift;

}  // namespace hcrt
