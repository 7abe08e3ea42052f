#pragma once
// Internal to the rasterizer: the general path for one triangle. It handles what the batched
// path leaves out: triangles that need clipping (near plane, guard band), large ones (64-bit
// edge functions) and those far outside the face.

#include <cmath>

#include "raster/detail/small_triangle.h"

namespace hcrt::detail {

// The depth 1/W at pixel position (u, v) of a triangle's plane: with the triangle's
// homogeneous vertices H_k = (X, Y, W), the plane n . H = d through them (n = (H1 - H0) x
// (H2 - H0), d = n . H0) meets the pixel's ray H = W (u, v, 1) where 1/W = n . (u, v, 1) / d.
// It is computed once from the unclipped triangle, so clipping never disturbs it.
struct DepthPlane {
    double a = 0, b = 0, c = 0;  // 1/W = a u + b v + c
};

inline DepthPlane make_depth_plane(const Vec3f h[3]) {
    const Vec3 h0(h[0]), h1(h[1]), h2(h[2]);
    const Vec3 n = glm::cross(h1 - h0, h2 - h0);
    const double d = glm::dot(n, h0);
    if (d == 0.0) return DepthPlane{0, 0, 0};  // the plane holds the eye: seen edge-on
    return DepthPlane{n.x / d, n.y / d, n.z / d};
}

// Edge functions over pixel centres in units of a pixel step: with E = 256 G + C at the
// centre of pixel (i, j) (G = dx j - dy i an integer, C the value at pixel (0, 0)), E >= 0
// exactly where F = G + floor(C / 256) >= 0, since 0 <= C - 256 floor(C / 256) < 256. F steps
// by -dy and dx, 256 times less than E: inside the guard band |dx|, |dy| <= 2^23 + 1, so F
// varies by less than 2^28 across a tile and every per-pixel value fits 32 bits.
struct WideTriangle {
    int64_t e_origin[3];  // F at pixel (0, 0), bias included
    int32_t step_x[3];    // change of F per pixel to the right
    int32_t step_y[3];    // change of F per pixel down
    DepthPlane depth;
    float z_min;
    int i0, j0, i1, j1;  // candidate pixels, inclusive, inside the scissor
    uint32_t stored_id;
};

// Rasterizes over the tiles its candidate pixels touch. Tiles are classified exactly with
// 64-bit edge values at their corners: empty, full, or crossed by some edges. Only the edges
// that cross a tile are evaluated per pixel, in 32 bits: their values there stay within
// 7 (|step_x| + |step_y|) < 2^28.
inline void raster_wide(const WideTriangle& t, const FaceState& fs, RasterTarget& target,
                        RasterStats& stats) {
    // Lane offsets from a group's first pixel, once per triangle: the loops below only add.
    vi lane_offset[3];
    for (int k = 0; k < 3; ++k) {
        HCRT_DCHECK(std::abs(t.step_x[k]) <= (1 << 24) && std::abs(t.step_y[k]) <= (1 << 24));
        lane_offset[k] = simd::lane_column() * t.step_x[k] + simd::lane_row() * t.step_y[k];
    }
    const vf z_lanes =
        simd::splat(static_cast<float>(t.depth.a)) *
            __builtin_convertvector(simd::lane_column(), vf) +
        simd::splat(static_cast<float>(t.depth.b)) * __builtin_convertvector(simd::lane_row(), vf);
    const vu idv = vu{} + t.stored_id;
    const uint32_t all_lanes = (1u << kLanes) - 1;
    uint64_t tiles = 0, pixels = 0;
    const int tx0 = t.i0 >> kTileShift, tx1 = t.i1 >> kTileShift, ty0 = t.j0 >> kTileShift,
              ty1 = t.j1 >> kTileShift;
    for (int ty = ty0; ty <= ty1; ++ty) {
        for (int tx = tx0; tx <= tx1; ++tx) {
            const int x0 = tx * kTileSize, y0 = ty * kTileSize;
            int32_t e_tile[3];
            int crossing[3];
            int crossings = 0;
            bool empty = false;
            for (int k = 0; k < 3; ++k) {
                const int64_t e =
                    t.e_origin[k] + int64_t{t.step_x[k]} * x0 + int64_t{t.step_y[k]} * y0;
                const int64_t emax =
                    e + kTileMask * int64_t{std::max(t.step_x[k], 0) + std::max(t.step_y[k], 0)};
                const int64_t emin =
                    e + kTileMask * int64_t{std::min(t.step_x[k], 0) + std::min(t.step_y[k], 0)};
                empty |= emax < 0;
                // A crossing edge's corner value lies within 7 (|step_x| + |step_y|) of 0.
                if (emin < 0) {
                    crossing[crossings++] = k;
                    e_tile[k] = static_cast<int32_t>(e);
                }
            }
            if (empty) continue;
            ++tiles;
            const bool clip = !tile_inside_scissor(fs, x0, y0);
            const size_t base = target.tile_base(tx, ty);
            const double z_tile = t.depth.a * (x0 + 0.5) + t.depth.b * (y0 + 0.5) + t.depth.c;
#pragma GCC unroll 4
            for (int g = 0; g < kGroups; ++g) {
                const int gx = simd::group_column(g), gy = simd::group_row(g);
                uint32_t cov = all_lanes;
                for (int c = 0; c < crossings; ++c) {
                    const int k = crossing[c];
                    const int32_t e = e_tile[k] + t.step_y[k] * gy + t.step_x[k] * gx;
                    cov &= simd::ge_zero_bits(simd::splat(e) + lane_offset[k]);
                }
                if (clip) cov &= simd::bitmask(scissor_lanes(fs, x0 + gx, y0 + gy));
                if (cov == 0) continue;
                const double zg = z_tile + t.depth.a * gx + t.depth.b * gy;
                vf z = simd::splat(static_cast<float>(zg)) + z_lanes;
                z = z < t.z_min ? simd::splat(t.z_min) : z;
                const int offset = g * kLanes;
                pixels += static_cast<uint64_t>(std::popcount(
                    simd::depth_update(cov, z, idv, target.depth.data() + base + offset,
                                       target.id.data() + base + offset)));
            }
        }
    }
    stats.tiles_touched += tiles;
    stats.pixels_written += pixels;
}

inline int32_t floor_div_subpixel(int64_t a) {
    return static_cast<int32_t>(a >> kSubpixelBits);
}

// A vertex snapped to the subpixel grid, with its depth 1/W.
struct SnappedVertex {
    int32_t x = 0, y = 0;
    float z = 0;
};

// Snapping of an original (float) vertex: the same arithmetic as the batched path, so a vertex
// shared by triangles on different paths lands on the same subpixel.
inline SnappedVertex snap(const Vec3f& v) {
    const float rw = 1.0f / v.z;
    return SnappedVertex{
        static_cast<int32_t>(std::lrint((v.x * rw) * static_cast<float>(kSubpixel))),
        static_cast<int32_t>(std::lrint((v.y * rw) * static_cast<float>(kSubpixel))), rw};
}

// What setup_wide() and setup_small() share: empty and culled triangles are dropped (and
// counted), the vertices put in counter-clockwise order, and the candidate pixels found.
struct Candidates {
    int32_t i0, i1, j0, j1;  // inclusive, inside the scissor
    bool back;
};
inline bool find_candidates(SnappedVertex v[3], const DepthPlane& plane, CullMode cull,
                            const FaceState& fs, RasterStats& stats, Candidates& c) {
    const int64_t area2 = static_cast<int64_t>(v[1].x - v[0].x) * (v[2].y - v[0].y) -
                          static_cast<int64_t>(v[2].x - v[0].x) * (v[1].y - v[0].y);
    if (area2 == 0 || (plane.a == 0 && plane.b == 0 && plane.c == 0)) {
        ++stats.triangles_empty;
        return false;
    }
    // A front face (towards the eye) has negative area in pixel space; see raster/view.h.
    c.back = area2 > 0;
    if ((cull == CullMode::back && c.back) || (cull == CullMode::front && !c.back)) {
        ++stats.triangles_facing_culled;
        return false;
    }
    if (area2 < 0) std::swap(v[1], v[2]);
    const int32_t xmin = std::min({v[0].x, v[1].x, v[2].x}),
                  xmax = std::max({v[0].x, v[1].x, v[2].x});
    const int32_t ymin = std::min({v[0].y, v[1].y, v[2].y}),
                  ymax = std::max({v[0].y, v[1].y, v[2].y});
    // Pixel i is a candidate when its centre 256 i + 128 lies in [xmin, xmax].
    c.i0 = std::max(fs.sx0, floor_div_subpixel(int64_t{xmin} - kHalfPixel + kSubpixel - 1));
    c.i1 = std::min(fs.sx1 - 1, floor_div_subpixel(int64_t{xmax} - kHalfPixel));
    c.j0 = std::max(fs.sy0, floor_div_subpixel(int64_t{ymin} - kHalfPixel + kSubpixel - 1));
    c.j1 = std::min(fs.sy1 - 1, floor_div_subpixel(int64_t{ymax} - kHalfPixel));
    if (c.i0 > c.i1 || c.j0 > c.j1) {
        ++stats.triangles_empty;
        return false;
    }
    return true;
}

// Edge k of a triangle of snapped vertices (counter-clockwise), from vertex k to vertex k+1;
// inside is E >= 0 with E(p) = dx (p.y - y_k) - dy (p.x - x_k) - bias. A centre exactly on an
// edge belongs to the triangle that owns the edge (dy > 0, or dy == 0 and dx < 0): of two
// triangles sharing an edge, which run it in opposite directions, exactly one owns it.
struct EdgeFunction {
    int64_t value;           // E at the subpixel point asked for, bias included
    int64_t step_x, step_y;  // change per pixel right and down
};

inline EdgeFunction edge_function(const SnappedVertex v[3], int k, int64_t px, int64_t py) {
    const int k1 = (k + 1) % 3;
    const int64_t dx = v[k1].x - v[k].x, dy = v[k1].y - v[k].y;
    const bool owns = dy > 0 || (dy == 0 && dx < 0);
    return {dx * (py - v[k].y) - dy * (px - v[k].x) - (owns ? 0 : 1), -dy * kSubpixel,
            dx * kSubpixel};
}

// Sets up and rasterizes a triangle of snapped vertices.
inline void setup_wide(SnappedVertex v[3], const DepthPlane& plane, uint32_t id, CullMode cull,
                       const FaceState& fs, RasterTarget& target, RasterStats& stats) {
    Candidates c;
    if (!find_candidates(v, plane, cull, fs, stats, c)) return;
    const bool back = c.back;
    WideTriangle t;
    t.i0 = c.i0;
    t.i1 = c.i1;
    t.j0 = c.j0;
    t.j1 = c.j1;
    for (int k = 0; k < 3; ++k) {  // at the centre of pixel (0, 0), in pixel steps
        const EdgeFunction e = edge_function(v, k, kHalfPixel, kHalfPixel);
        t.e_origin[k] = e.value >> kSubpixelBits;  // (floor)
        t.step_x[k] = static_cast<int32_t>(e.step_x / kSubpixel);
        t.step_y[k] = static_cast<int32_t>(e.step_y / kSubpixel);
    }
    t.depth = plane;
    // Rounding must never push a depth to 0 (nothing) or below.
    t.z_min = std::min({v[0].z, v[1].z, v[2].z});
    t.stored_id = encode_id(id, back);
    ++stats.triangles_setup;
    raster_wide(t, fs, target, stats);
}

// Triangles reaching beyond this many pixels from their face's centre are clipped (the guard
// band). It lies beyond kBatchRange, so every vertex the batched path keeps is inside it, and
// an edge shared with a batched triangle is never cut: meshes stay watertight across paths.
inline constexpr float kGuardBand = 16384.0f;

inline bool inside_guard_band(const Vec3f& p, const FaceState& fs) {
    const float cx = 0.5f * static_cast<float>(fs.face->width),
                cy = 0.5f * static_cast<float>(fs.face->height);
    return std::abs(p.x - cx * p.z) <= kGuardBand * p.z &&
           std::abs(p.y - cy * p.z) <= kGuardBand * p.z;
}

// Sets up a triangle of snapped vertices for the small kernel, with the exact depth plane.
inline void setup_small(SnappedVertex v[3], const DepthPlane& plane, uint32_t id, CullMode cull,
                        const FaceState& fs, RasterTarget& target, RasterStats& stats) {
    Candidates c;
    if (!find_candidates(v, plane, cull, fs, stats, c)) return;
    const bool back = c.back;
    SmallTriangle t;
    t.i0 = c.i0;
    t.i1 = c.i1;
    t.j0 = c.j0;
    t.j1 = c.j1;
    t.ri = t.i0 & ~kTileMask;
    t.rj = t.j0 & ~kTileMask;
    for (int k = 0; k < 3;
         ++k) {  // at the reference pixel's centre (32 bits suffice: kSmallExtent)
        const EdgeFunction e = edge_function(v, k, int64_t{t.ri} * kSubpixel + kHalfPixel,
                                             int64_t{t.rj} * kSubpixel + kHalfPixel);
        t.e[k] = static_cast<int32_t>(e.value);
        t.sx[k] = static_cast<int32_t>(e.step_x);
        t.sy[k] = static_cast<int32_t>(e.step_y);
    }
    t.z = static_cast<float>(plane.a * (t.ri + 0.5) + plane.b * (t.rj + 0.5) + plane.c);
    t.zx = static_cast<float>(plane.a);
    t.zy = static_cast<float>(plane.b);
    t.z_min = std::min({v[0].z, v[1].z, v[2].z});
    t.stored_id = encode_id(id, back);
    ++stats.triangles_setup;
    DrawCounts counts;
    raster_small(t, fs, target, counts);
    stats.tiles_touched += counts.tiles;
    stats.pixels_written += counts.pixels;
}

// The small kernel where the snapped triangle fits it, else the wide one.
inline void setup_snapped(SnappedVertex v[3], const DepthPlane& plane, uint32_t id, CullMode cull,
                          const FaceState& fs, RasterTarget& target, RasterStats& stats) {
    const int32_t w = std::max({v[0].x, v[1].x, v[2].x}) - std::min({v[0].x, v[1].x, v[2].x});
    const int32_t h = std::max({v[0].y, v[1].y, v[2].y}) - std::min({v[0].y, v[1].y, v[2].y});
    if (w <= kSmallExtent && h <= kSmallExtent) {
        setup_small(v, plane, id, cull, fs, target, stats);
    } else {
        setup_wide(v, plane, id, cull, fs, target, stats);
    }
}

// Whether the triangle's plane has the whole of the view on one side: the scissor's pyramid
// from near to the face's far_cull (its eight corners; or, with no far_cull, the four at near
// and the corner directions). A large triangle whose vertices straddle the pyramid's planes
// (a wall beside the view, reaching behind the eye) escapes the outcode tests and would
// otherwise be clipped for nothing. Only a clear margin culls, far above rounding.
inline bool misses_view(const Vec3f in[3], float near, const FaceState& fs) {
    const Vec3 a(in[0]), b(in[1]), c(in[2]);
    const Vec3 n = glm::cross(b - a, c - a);
    const double offset = glm::dot(n, a);
    const double n_size = std::abs(n.x) + std::abs(n.y) + std::abs(n.z);
    const double far = fs.face->far_cull;
    const bool finite = std::isfinite(far);
    int positive = 0, negative = 0;
    auto side = [&](double s, double tolerance) {
        positive += s > tolerance;
        negative += s < -tolerance;
    };
    for (const int x : {fs.sx0, fs.sx1}) {
        for (const int y : {fs.sy0, fs.sy1}) {
            const double along = n.x * x + n.y * y + n.z;
            const double size = 1e-9 * n_size * (std::abs(x) + std::abs(y) + 1.0);
            // The corner at W = near, and at far_cull (or, with none, its direction).
            side(near * along - offset, near * size + 1e-9 * std::abs(offset));
            if (finite) {
                side(far * along - offset, far * size + 1e-9 * std::abs(offset));
            } else {
                side(along, size);
            }
        }
    }
    return positive == 8 || negative == 8;
}

// Clips against W >= near and the guard band in homogeneous space (Sutherland-Hodgman), in
// double precision: a triangle can reach from far away to behind the eye, and float
// interpolation down to a near plane of 1e-12 would lose W entirely. Vertices that survive
// unclipped keep their float snapping (shared with neighbours on other paths); new vertices are
// computed from the edge's inside end, so two triangles sharing a clipped edge get identical
// ones.
// The caller has checked misses_view().
inline void clip_and_setup(const Vec3f in[3], const DepthPlane& depth, uint32_t id, CullMode cull,
                           float near, const FaceState& fs, RasterTarget& target,
                           RasterStats& stats) {
    struct ClipVertex {
        Vec3 h;
        int original;  // index into `in`, or -1 for a vertex made by clipping
    };
    const double cx = 0.5 * fs.face->width, cy = 0.5 * fs.face->height, g = kGuardBand,
                 w_min = near;
    auto distance = [&](const Vec3& p, int plane) {
        switch (plane) {
            case 0:
                return p.z - w_min;
            case 1:
                return p.x - (cx - g) * p.z;
            case 2:
                return (cx + g) * p.z - p.x;
            case 3:
                return p.y - (cy - g) * p.z;
            default:
                return (cy + g) * p.z - p.y;
        }
    };
    ClipVertex poly[16], next[16];
    int count = 3;
    for (int k = 0; k < 3; ++k)
        poly[k] = ClipVertex{Vec3(in[k]), k};
    for (int plane = 0; plane < 5 && count > 0; ++plane) {
        // A plane that every vertex is inside of would copy them all unchanged.
        bool all_in = true;
        for (int k = 0; k < count && all_in; ++k)
            all_in = distance(poly[k].h, plane) >= 0.0;
        if (all_in) continue;
        int out = 0;
        for (int k = 0; k < count; ++k) {
            const ClipVertex& a = poly[k];
            const ClipVertex& b = poly[(k + 1) % count];
            const double da = distance(a.h, plane), db = distance(b.h, plane);
            const bool a_in = da >= 0.0, b_in = db >= 0.0;
            if (a_in) next[out++] = a;
            if (a_in != b_in) {
                const ClipVertex& pin = a_in ? a : b;
                const ClipVertex& pout = a_in ? b : a;
                const double din = a_in ? da : db, dout = a_in ? db : da;
                Vec3 p = pin.h + (din / (din - dout)) * (pout.h - pin.h);
                p.z =
                    std::max(p.z, w_min);  // every clipped vertex lies at or beyond the near plane
                next[out++] = ClipVertex{p, -1};
            }
        }
        count = out;
        std::copy(next, next + count, poly);
    }
    if (count < 3) {
        ++stats.triangles_empty;
        return;
    }
    // What is left in front of the eye may lie wholly beyond an edge of the scissor (a large
    // triangle whose vertices straddle the eye escapes the outcode tests).
    bool beyond[4] = {true, true, true, true};
    for (int k = 0; k < count; ++k) {
        const Vec3& p = poly[k].h;
        beyond[0] &= p.x < fs.sx0 * p.z;
        beyond[1] &= p.x > fs.sx1 * p.z;
        beyond[2] &= p.y < fs.sy0 * p.z;
        beyond[3] &= p.y > fs.sy1 * p.z;
    }
    if (beyond[0] || beyond[1] || beyond[2] || beyond[3]) {
        ++stats.triangles_empty;
        return;
    }
    // Or beyond one of its own edges, in pixel space: a sliver seen nearly edge-on passing by
    // the scissor's corner would otherwise have every tile of its box walked for nothing.
    double px[16], py[16], area2 = 0.0;
    for (int k = 0; k < count; ++k) {
        px[k] = poly[k].h.x / poly[k].h.z;
        py[k] = poly[k].h.y / poly[k].h.z;
    }
    for (int k = 0; k < count; ++k) {
        const int n = (k + 1) % count;
        area2 += px[k] * py[n] - px[n] * py[k];
    }
    const double sign = area2 < 0.0 ? -1.0 : 1.0;
    const double corner_x[4] = {double(fs.sx0), double(fs.sx1), double(fs.sx0), double(fs.sx1)};
    const double corner_y[4] = {double(fs.sy0), double(fs.sy0), double(fs.sy1), double(fs.sy1)};
    for (int k = 0; k < count; ++k) {
        const int n = (k + 1) % count;
        const double ex = px[n] - px[k], ey = py[n] - py[k];
        bool outside = true;
        for (int c = 0; c < 4 && outside; ++c)
            outside = sign * (ex * (corner_y[c] - py[k]) - ey * (corner_x[c] - px[k])) < 0.0;
        if (outside) {
            ++stats.triangles_empty;
            return;
        }
    }
    SnappedVertex snapped[16];
    for (int k = 0; k < count; ++k) {
        if (poly[k].original >= 0) {
            snapped[k] = snap(in[poly[k].original]);
        } else {
            const Vec3& p = poly[k].h;
            snapped[k] = SnappedVertex{static_cast<int32_t>(std::llrint(p.x / p.z * kSubpixel)),
                                       static_cast<int32_t>(std::llrint(p.y / p.z * kSubpixel)),
                                       static_cast<float>(1.0 / p.z)};
        }
    }
    for (int k = 1; k + 1 < count; ++k) {
        SnappedVertex tri[3] = {snapped[0], snapped[k], snapped[k + 1]};
        setup_snapped(tri, depth, id, cull, fs, target, stats);
    }
}

// The general path for one triangle in a face's homogeneous coordinates.
inline void draw_triangle(const Vec3f v[3], uint32_t id, CullMode cull, float near,
                          const FaceState& fs, RasterTarget& target, RasterStats& stats) {
    if ((v[0].z < near && v[1].z < near && v[2].z < near) ||
        (v[0].z > fs.face->far_cull && v[1].z > fs.face->far_cull && v[2].z > fs.face->far_cull)) {
        ++stats.triangles_empty;
        return;
    }
    bool clip = false;
    for (int k = 0; k < 3; ++k)
        clip |= !(v[k].z >= near) || !inside_guard_band(v[k], fs);
    if (clip) {
        ++stats.triangles_clipped;
        if (misses_view(v, near, fs)) {
            ++stats.triangles_empty;
            return;
        }
        clip_and_setup(v, make_depth_plane(v), id, cull, near, fs, target, stats);
    } else {
        SnappedVertex s[3] = {snap(v[0]), snap(v[1]), snap(v[2])};
        setup_snapped(s, make_depth_plane(v), id, cull, fs, target, stats);
    }
}

}  // namespace hcrt::detail
