#pragma once
// Internal to the rasterizer: the kernel for triangles up to kSmallExtent pixels across, with
// 32-bit edge functions, one pixel per SIMD lane (a group of kLanes pixels at a time). Both the
// batched path and the general path (for the pieces of clipped triangles) end here.

#include "core/check.h"
#include "raster/detail/face_state.h"

namespace hcrt::detail {

// Triangles up to this many pixels wide and high use 32-bit edge functions: every value
// evaluated (pixel centres of the tiles the bounding box touches, and one tile step beyond)
// lies within 112 pixels of the vertices, so |E| <= 2 (96 * 256) (112 * 256) < 1.5 * 2^30.
inline constexpr int32_t kSmallExtent = 96 * kSubpixel;
struct SmallTriangle {
    int32_t e[3];   // edge functions at the centre of the reference pixel (ri, rj), bias included
    int32_t sx[3];  // change per pixel to the right
    int32_t sy[3];  // change per pixel down
    float z, zx, zy, z_min;  // depth at the reference centre, its gradients, and its floor
    int32_t i0, j0, i1, j1;  // candidate pixels, inclusive, inside the scissor
    int32_t ri, rj;          // reference pixel: the first candidate tile's origin
    uint32_t stored_id;
};

// Counts of one rasterization, kept in registers and added to the stats once per batch (a
// shared counter in memory would chain every triangle to the one before).
struct DrawCounts {
    uint64_t tiles = 0;
    uint64_t pixels = 0;
};

// Steps a group's edge values and depths from group g of a tile to group g + 1.
inline void next_group(const SmallTriangle& t, int g, vi (&e)[3], vf& z) {
    if constexpr (kLanes >= kTileSize) {
        constexpr int rows = kLanes / kTileSize;
        for (int k = 0; k < 3; ++k)
            e[k] += t.sy[k] * rows;
        z += t.zy * static_cast<float>(rows);
    } else {
        // A group is part of a row: step kLanes columns on, or back to the row's start and down.
        constexpr int back = kTileSize - kLanes;
        const bool next_row = simd::group_column(g + 1) == 0;
        for (int k = 0; k < 3; ++k)
            e[k] += next_row ? t.sy[k] - back * t.sx[k] : kLanes * t.sx[k];
        z += next_row ? t.zy - float(back) * t.zx : float(kLanes) * t.zx;
    }
}

// Rasterizes a set-up triangle over the tiles of its candidate pixels (triangles of the
// batched path with at most kFew x kFew candidates are tested in setup_queued() instead, and
// runs of one-tile triangles go to raster_in_tile()). Tiles are visited in order, their edge
// values stepped, not recomputed.
inline void raster_small(const SmallTriangle& t, const FaceState& fs, RasterTarget& target,
                         DrawCounts& counts) {
    // Edge and depth values of a group's lanes, relative to the group's first pixel.
    vi lane_offset[3];
    for (int k = 0; k < 3; ++k)
        lane_offset[k] = simd::lane_column() * t.sx[k] + simd::lane_row() * t.sy[k];
    const vf z_lanes = simd::splat(t.zx) * __builtin_convertvector(simd::lane_column(), vf) +
                       simd::splat(t.zy) * __builtin_convertvector(simd::lane_row(), vf);
    const vu idv = vu{} + t.stored_id;
    const int tx0 = t.i0 >> kTileShift, tx1 = t.i1 >> kTileShift, ty0 = t.j0 >> kTileShift,
              ty1 = t.j1 >> kTileShift;
    const bool single_tile = tx0 == tx1 && ty0 == ty1;
    // A tile is empty for edge k when even its best corner has E < 0.
    int32_t best_corner[3];
    for (int k = 0; k < 3; ++k)
        best_corner[k] = kTileMask * std::max(t.sx[k], 0) + kTileMask * std::max(t.sy[k], 0);
    // The reference pixel is the first candidate tile's origin.
    HCRT_DCHECK(t.ri == tx0 * kTileSize && t.rj == ty0 * kTileSize);
    int32_t e_row[3] = {t.e[0], t.e[1], t.e[2]};
    float z_row = t.z;
    for (int ty = ty0; ty <= ty1; ++ty) {
        const int y0 = ty * kTileSize;
        // Only the groups that hold candidate rows.
        const int row_lo = std::max(t.j0 - y0, 0), row_hi = std::min(t.j1 - y0, int{kTileMask});
        const int g_lo = row_lo * kTileSize / kLanes,
                  g_hi = (row_hi * kTileSize + kTileMask) / kLanes;
        const int gx0 = simd::group_column(g_lo), gy0 = simd::group_row(g_lo);
        int32_t group_start[3];
        for (int k = 0; k < 3; ++k)
            group_start[k] = t.sx[k] * gx0 + t.sy[k] * gy0;
        const float z_group_start = t.zx * static_cast<float>(gx0) + t.zy * static_cast<float>(gy0);
        int32_t e_tile[3] = {e_row[0], e_row[1], e_row[2]};
        float z_tile = z_row;
        for (int tx = tx0; tx <= tx1; ++tx, z_tile += float(kTileSize) * t.zx) {
            const int x0 = tx * kTileSize;
            const bool empty =
                !single_tile && (e_tile[0] + best_corner[0] < 0 || e_tile[1] + best_corner[1] < 0 ||
                                 e_tile[2] + best_corner[2] < 0);
            if (!empty) {
                const bool clip = !tile_inside_scissor(fs, x0, y0);
                const size_t base = target.tile_base(tx, ty);
                float* zp = target.depth.data() + base;
                uint32_t* ip = target.id.data() + base;
                vi e[3];
                for (int k = 0; k < 3; ++k)
                    e[k] = simd::splat(e_tile[k] + group_start[k]) + lane_offset[k];
                vf z = simd::splat(z_tile + z_group_start) + z_lanes;
                uint32_t written = 0;
                for (int g = g_lo; g <= g_hi; ++g) {
                    uint32_t m = simd::ge_zero_bits(e[0]) & simd::ge_zero_bits(e[1]) &
                                 simd::ge_zero_bits(e[2]);
                    if (clip)
                        m &= simd::bitmask(
                            scissor_lanes(fs, x0 + simd::group_column(g), y0 + simd::group_row(g)));
                    const vf zc = z < t.z_min ? simd::splat(t.z_min) : z;
                    const uint32_t bits =
                        simd::depth_update(m, zc, idv, zp + g * kLanes, ip + g * kLanes);
                    counts.pixels += static_cast<uint32_t>(std::popcount(bits));
                    written |= bits;
                    next_group(t, g, e, z);
                }
                counts.tiles += written != 0;
            }
            for (int k = 0; k < 3; ++k)
                e_tile[k] += kTileSize * t.sx[k];
        }
        for (int k = 0; k < 3; ++k)
            e_row[k] += kTileSize * t.sy[k];
        z_row += float(kTileSize) * t.zy;
    }
}

// A tile's depth and IDs held in registers while a run of triangles that each lie in that one
// tile is rasterized into it. Updating a group in memory makes the next triangle's update of
// the same group wait for the store to be forwarded, and neighbouring triangles of
// a mesh mostly share groups; in registers the chain is a compare and a blend. The updates and
// their order are those of raster_small(), so the buffers come out the same.
struct TileCache {
    int tile = -1;  // cached tile (index into the target's tiles), or -1
    vf z[kGroups];
    vu id[kGroups];
};

inline void flush_tile(TileCache& cache, RasterTarget& target) {
    if (cache.tile < 0) return;
    const size_t base = static_cast<size_t>(cache.tile) * kTilePixels;
    for (int g = 0; g < kGroups; ++g) {
        std::memcpy(target.depth.data() + base + g * kLanes, &cache.z[g], sizeof cache.z[g]);
        std::memcpy(target.id.data() + base + g * kLanes, &cache.id[g], sizeof cache.id[g]);
    }
    cache.tile = -1;
}

// Rasterizes a set-up triangle whose candidate pixels lie in one tile, inside the scissor.
inline void raster_in_tile(const SmallTriangle& t, int tile, TileCache& cache, RasterTarget& target,
                           DrawCounts& counts) {
    if (cache.tile != tile) {
        flush_tile(cache, target);
        const size_t base = static_cast<size_t>(tile) * kTilePixels;
        for (int g = 0; g < kGroups; ++g) {
            std::memcpy(&cache.z[g], target.depth.data() + base + g * kLanes, sizeof cache.z[g]);
            std::memcpy(&cache.id[g], target.id.data() + base + g * kLanes, sizeof cache.id[g]);
        }
        cache.tile = tile;
    }
    // Edge and depth values stepped group by group from the first candidate group, with
    // raster_small()'s arithmetic (depths must round the same).
    const int di = (t.i0 & ~kTileMask) - t.ri, dj = (t.j0 & ~kTileMask) - t.rj;
    const int g_lo = (t.j0 & kTileMask) * kTileSize / kLanes,
              g_hi = ((t.j1 & kTileMask) * kTileSize + kTileMask) / kLanes;
    const int gx0 = simd::group_column(g_lo), gy0 = simd::group_row(g_lo);
    vi e[3];
    for (int k = 0; k < 3; ++k)
        e[k] = simd::splat(t.e[k] + t.sx[k] * di + t.sy[k] * dj + (t.sx[k] * gx0 + t.sy[k] * gy0)) +
               (simd::lane_column() * t.sx[k] + simd::lane_row() * t.sy[k]);
    const float z_tile = t.z + t.zx * static_cast<float>(di) + t.zy * static_cast<float>(dj);
    const float z_group_start = t.zx * static_cast<float>(gx0) + t.zy * static_cast<float>(gy0);
    const vf z_lanes = simd::splat(t.zx) * __builtin_convertvector(simd::lane_column(), vf) +
                       simd::splat(t.zy) * __builtin_convertvector(simd::lane_row(), vf);
    vf z = simd::splat(z_tile + z_group_start) + z_lanes;
    const vu idv = vu{} + t.stored_id;
    uint32_t written = 0;
    // Every group index is a constant, so the tile stays in registers; only the groups that
    // hold candidate rows are touched.
    for (int g = 0; g < kGroups; ++g) {
        if (g < g_lo || g > g_hi) continue;
        const uint32_t m =
            simd::ge_zero_bits(e[0]) & simd::ge_zero_bits(e[1]) & simd::ge_zero_bits(e[2]);
        const vf zc = z < t.z_min ? simd::splat(t.z_min) : z;
        const uint32_t bits = simd::depth_update_reg(m, zc, idv, cache.z[g], cache.id[g]);
        counts.pixels += static_cast<uint32_t>(std::popcount(bits));
        written |= bits;
        next_group(t, g, e, z);
    }
    counts.tiles += written != 0;
}

}  // namespace hcrt::detail
