#pragma once
// Item-buffer boxes (Meyer 1990, section 3.1): primary visibility.
//
// A box's item buffer holds the ID of the polygon seen at each lattice point
// (x0 + i step, y0 + j step) of the image plane, from one rasterization of the scene with the
// camera; a sample's surface is the polygon named there, intersected exactly with the
// sample's ray. A jittered sample lies between lattice points: the polygons of its four
// neighbours are tried first, and the nearest one the ray hits is kept if an exact any-hit
// query finds nothing nearer; otherwise (or when no neighbour is hit) an exact ray cast
// decides. So jittered samples get their true nearest surface.

#include <optional>

#include "render/shading.h"

namespace hcrt {

struct ItemBufferBox {
    double x0 = 0, y0 = 0,
           step = 1;  // lattice point (i, j) is image position (x0 + i step, y0 + j step)
    int width = 0, height = 0;
    const RasterTarget* target = nullptr;
};

// Rasterizes the box's item buffer into `target`.
ItemBufferBox make_item_buffer_box(const RenderContext& ctx, double x0, double y0, double step,
                                   int width, int height, RasterTarget& target, ThreadState& ts);

// The surface the primary ray through image position (x, y) sees, or nothing. (i, j) is the
// lattice point when the position is exactly one, else (-1, -1).
std::optional<SurfaceHit> primary_hit(const RenderContext& ctx, const ItemBufferBox& box, double x,
                                      double y, int i, int j, RenderStats& stats);

}  // namespace hcrt
