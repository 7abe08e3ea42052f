#pragma once
// ID and depth buffers, in 8 x 8 tiles.
//
// A target holds, per pixel, the ID of the nearest triangle and its depth. The stored ID is
// `(id << 1) | back`, where `back` is 1 when the triangle was seen from its back face;
// kNoId marks a pixel that sees nothing. Depth is 1/w, w the distance along the view axis
// (0 = nothing, larger = nearer), so a float keeps the same relative precision at every
// distance.
//
// Memory is tile-major: tile (tx, ty) is 64 consecutive pixels, row by row; a target is padded
// to whole tiles and the padding is never written. A target may hold only a rectangle of tiles
// of its face (a window of a large face, see FaceView::scissor_storage): tiles tile_x0 ..
// tile_x0 + tiles_x - 1 across, tile_y0 .. down, addressed in the face's own pixel coordinates.
//
// Depth ties: nearer wins; at exactly equal depth the smaller stored ID wins, so results never
// depend on the order in which triangles arrive.

#include <cstddef>
#include <cstdint>

#include "raster/line_vector.h"
#include "raster/tile.h"

namespace hcrt {

inline constexpr uint32_t kNoId = 0xFFFFFFFFu;

inline uint32_t encode_id(uint32_t id, bool back) {
    return (id << 1) | (back ? 1u : 0u);
}
inline uint32_t decoded_id(uint32_t stored) {
    return stored >> 1;
}
inline bool seen_from_back(uint32_t stored) {
    return (stored & 1u) != 0;
}

struct RasterTarget {
    int width = 0;
    int height = 0;
    int tiles_x = 0;
    int tiles_y = 0;
    int tile_x0 = 0;  // the first tile held, in the face's tiles
    int tile_y0 = 0;
    size_t tile_origin = 0;   // tile_y0 * tiles_x + tile_x0: subtracted from a tile's number
    LineVector<float> depth;  // (on cache lines: a tile's groups are whole lines)
    LineVector<uint32_t> id;

    static size_t index(int tiles_x, int x, int y) {
        return (static_cast<size_t>(y >> kTileShift) * tiles_x + (x >> kTileShift)) * kTilePixels +
               ((y & kTileMask) << kTileShift) + (x & kTileMask);
    }
    size_t index(int x, int y) const {
        return index(tiles_x, x - (tile_x0 << kTileShift), y - (tile_y0 << kTileShift));
    }
    // The first pixel of face tile (tx, ty), which the target must hold.
    size_t tile_base(int tx, int ty) const {
        return (static_cast<size_t>(ty) * tiles_x + tx - tile_origin) * kTilePixels;
    }
    uint32_t id_at(int x, int y) const { return id[index(x, y)]; }
    float depth_at(int x, int y) const { return depth[index(x, y)]; }
};

// Sizes the target (keeping its memory when it is large enough) and clears it.
void resize_target(RasterTarget& target, int width, int height);
// The same for a target of a width x height face that holds only the tiles touching pixels
// [x0, x1) x [y0, y1) (clamped to the face).
void resize_target_window(RasterTarget& target, int width, int height, int x0, int y0, int x1,
                          int y1);
void clear_target(RasterTarget& target);

}  // namespace hcrt
