#pragma once
// Internal to the rasterizer: the batched path. One triangle of a cluster per SIMD lane (kLanes:
// 16 with AVX-512, 8 with AVX2, 4 with SSE2) is set up for one face at once: vertices gathered from
// the cluster's transformed coordinates, projected, snapped, bounded and given 32-bit edge
// functions and a depth plane. Triangles that cover no pixel centre are dropped here, cheaply.
// Lanes that need clipping, lie far outside the face or are larger than kSmallExtent (96 pixels) go
// to the general path.

#include <type_traits>
#include <vector>

#include "core/check.h"
#include "raster/detail/scalar_triangle.h"
#include "raster/line_vector.h"

namespace hcrt::detail {

// The batched path keeps |u|, |v| below this (pixels) so snapping stays exact in float.
inline constexpr float kBatchRange = 8192.0f;
// Triangles with at most kFew x kFew candidate pixels are tested across lanes in setup.
inline constexpr int kFew = 5;

// The inputs of one batch: local vertex indices of up to kLanes triangles and which lanes are
// live.
struct Batch {
    vi a, b, c;
    uint32_t lanes = 0;       // bit l: lane l holds a triangle for this face
    uint32_t batchable = 0;   // bit l: no vertex of lane l has kNotBatchable in its code
    const uint32_t* ids = 0;  // stored IDs come from ids[first + l]
    uint32_t first = 0;
    // The cluster has at most 64 vertices: lookups, not gathers. The cluster builder sees to
    // that (kMaxClusterVertices), but the gather branch stays: without it GCC 12 schedules the
    // batch loop worse (docs/benchmarks.md has the figure).
    bool small_table = false;
};

inline vi min3(vi a, vi b, vi c) {
    const vi ab = a < b ? a : b;
    return ab < c ? ab : c;
}
inline vi max3(vi a, vi b, vi c) {
    const vi ab = a > b ? a : b;
    return ab > c ? ab : c;
}

// A cluster's vertices projected into one face, once for all the triangles that use them:
// snapped subpixel position (x, y) and depth 1/W. The arithmetic is that of snap() in
// scalar_triangle.h, so both paths put a shared vertex on the same subpixel.
// `code` holds the vertex's outcode against this face's frustum (bits kOutside: X < x0 W,
// X > x1 W, Y < y0 W, Y > y1 W, W < near, with [x0, x1] x [y0, y1] the scissor): a triangle
// whose three codes share one of those bits lies outside the face. Bit kNotBatchable is set
// where the batched path cannot take the vertex (W < near, or beyond kBatchRange of the face);
// its x and y are then 0. The numbers are the ones projection needs anyway.
inline constexpr int32_t kOutside = 31;
inline constexpr int32_t kNotBatchable = 32;
struct ProjectedVertices {
    LineVector<int32_t> x, y, code;
    LineVector<float> z;
};

// Faces of at most kPackedExtent pixels each way can also have a cluster's vertices packed as
// xy = (x + g) | (y + g) << 16, with g = fs.packed_guard subpixels: one lookup for both and a
// box test in 16-bit halves. That takes every vertex within g of the face (all of them for a
// cluster inside it, most of them for one that crosses its edges) and in front of the near
// plane; the guard band is set so that the face and its band span at most kSmallExtent, so
// every triangle of the cluster is small and the packed values lie in [0, kSmallExtent].
inline constexpr int kPackedExtent = 96;

// Sets a face's guard band: (kPackedExtent - its larger side) / 2 pixels each way.
inline void set_packed_guard(FaceState& fs) {
    HCRT_DCHECK(fs.face->width <= kPackedExtent && fs.face->height <= kPackedExtent);
    const int guard = (kPackedExtent - std::max(fs.face->width, fs.face->height)) / 2;
    fs.packed_guard = guard * kSubpixel;
    fs.packed_first = (fs.sx0 + guard) | (fs.sy0 + guard) << 16;
    fs.packed_past = (fs.sx1 + guard) | (fs.sy1 + guard) << 16;
}

// With kInside (a cluster the view sees whole inside this face, so every vertex has W >= near
// and lies within the face: see rasterize()) the codes are not needed and not written, and the
// range tests are known to pass; x, y and z come out the same. The vertices are scene-relative
// positions (px, py, pz), taken to the face by face_point().
template <bool kInside = false>
inline void project_vertices(const float* px, const float* py, const float* pz, uint32_t count,
                             const FaceRows& rows, const Vec3f& eye, const Vec3f& eye_lo,
                             const FaceState& fs, float near, ProjectedVertices& out) {
    // At least 64 entries: table lookups read that many.
    const size_t size = std::max<size_t>(count, 64);
    if (out.x.size() < size) {
        out.x.resize(size);
        out.y.resize(size);
        out.code.resize(size);
        out.z.resize(size);
    }
    const float sx0 = static_cast<float>(fs.sx0), sx1 = static_cast<float>(fs.sx1);
    const float sy0 = static_cast<float>(fs.sy0), sy1 = static_cast<float>(fs.sy1);
    const vf range = simd::splat(kBatchRange);
    for (uint32_t i = 0; i < count; i += kLanes) {
        vf pxv, pyv, pzv;
        std::memcpy(&pxv, px + i, sizeof pxv);
        std::memcpy(&pyv, py + i, sizeof pyv);
        std::memcpy(&pzv, pz + i, sizeof pzv);
        vf X, Y, W;
        face_point(rows, eye, eye_lo, pxv, pyv, pzv, X, Y, W);
        if constexpr (kInside) {
            HCRT_DCHECK(simd::bitmask(W >= near) == (1u << kLanes) - 1);
            const vf z = simd::splat(1.0f) / W;
            const vi x = simd::round_to_int((X * z) * static_cast<float>(kSubpixel));
            const vi y = simd::round_to_int((Y * z) * static_cast<float>(kSubpixel));
            std::memcpy(out.x.data() + i, &x, sizeof x);
            std::memcpy(out.y.data() + i, &y, sizeof y);
            std::memcpy(out.z.data() + i, &z, sizeof z);
            continue;
        }
        vi ok = W >= near;
        const vf safe_w = ok ? W : simd::splat(1.0f);
        const vf z = simd::splat(1.0f) / safe_w;
        const vf u = X * z, v = Y * z;
        ok &= (u > -range) & (u < range) & (v > -range) & (v < range);
        const vi x = simd::round_to_int((ok ? u : vf{}) * static_cast<float>(kSubpixel));
        const vi y = simd::round_to_int((ok ? v : vf{}) * static_cast<float>(kSubpixel));
        const vi code = ((X < sx0 * W) & 1) | ((X > sx1 * W) & 2) | ((Y < sy0 * W) & 4) |
                        ((Y > sy1 * W) & 8) | ((W < near) & 16) | (~ok & kNotBatchable);
        std::memcpy(out.code.data() + i, &code, sizeof code);
        std::memcpy(out.x.data() + i, &x, sizeof x);
        std::memcpy(out.y.data() + i, &y, sizeof y);
        std::memcpy(out.z.data() + i, &z, sizeof z);
    }
}

// A cluster's packed vertices, in registers: xy and z of vertex 16 k + l in lane l of t[k]
// (AVX-512; a table in memory otherwise). Projection and lookups never go through memory,
// whose 64-byte stores a lookup right after would wait for.
struct PackedTables {
    simd::Table64 xy, z;
};

// The packed projection of kLanes vertices at scene-relative positions (px, py, pz) into a
// face, with the arithmetic of project_vertices(), so that x, y and z come out the same as
// there. Returns the lanes whose vertex lies behind the near plane or outside the guard band:
// their xy is not to be used. With kInside (see project_vertices()) there are none.
template <bool kInside = false>
inline uint32_t project_packed(vf px, vf py, vf pz, const FaceRows& rows, const Vec3f& eye,
                               const Vec3f& eye_lo, const FaceState& fs, float near, vi& xy,
                               vf& z) {
    vf X, Y, W;
    face_point(rows, eye, eye_lo, px, py, pz, X, Y, W);
    const int32_t guard = fs.packed_guard;
    if constexpr (kInside) {
        HCRT_DCHECK(simd::bitmask(W >= near) == (1u << kLanes) - 1);
        z = simd::splat(1.0f) / W;
        const vi x = simd::round_to_int((X * z) * static_cast<float>(kSubpixel));
        const vi y = simd::round_to_int((Y * z) * static_cast<float>(kSubpixel));
        HCRT_DCHECK(simd::bitmask((x >= fs.sx0 * kSubpixel) & (x <= fs.sx1 * kSubpixel) &
                                  (y >= fs.sy0 * kSubpixel) & (y <= fs.sy1 * kSubpixel)) ==
                    (1u << kLanes) - 1);
        xy = (x + guard) | ((y + guard) << 16);
        return 0;
    } else {
        const float band = static_cast<float>(guard) / static_cast<float>(kSubpixel);
        vi ok = W >= near;
        const vf safe_w = ok ? W : simd::splat(1.0f);
        z = simd::splat(1.0f) / safe_w;
        const vf u = X * z, v = Y * z;
        ok &= (u >= -band) & (u <= static_cast<float>(fs.face->width) + band) & (v >= -band) &
              (v <= static_cast<float>(fs.face->height) + band);
        const vi x = simd::round_to_int((ok ? u : vf{}) * static_cast<float>(kSubpixel));
        const vi y = simd::round_to_int((ok ? v : vf{}) * static_cast<float>(kSubpixel));
        xy = (x + guard) | ((y + guard) << 16);
        return ~simd::bitmask(ok) & ((1u << kLanes) - 1);
    }
}

// Triangles that passed the cheap tests of cull_batch(), waiting in a face's queue until a
// full vector of them can be set up at once: with sub-pixel triangles most lanes fail those
// tests, and compacting the survivors keeps the costly setup on full vectors.
// A packed queue (of cull_batch<true>) holds its face's packed xy (see kPackedExtent) in x and
// nothing in y.
struct TriangleQueue {
    alignas(64) int32_t x[3][2 * kLanes];
    alignas(64) int32_t y[3][2 * kLanes];
    alignas(64) float z[3][2 * kLanes];
    alignas(64) int32_t id[2 * kLanes];  // polygon IDs
    int count = 0;
    bool packed = false;
};

inline void setup_queued(TriangleQueue& q, int n, const FaceState& fs, RasterTarget& target,
                         RasterStats& stats);

// Counters of cull_batch(), kept by the caller in registers and added to the stats once per
// view (a counter in memory makes each batch's update wait for the previous one's).
struct BatchCounts {
    uint64_t empty = 0, facing_culled = 0;
};

// Looks up a packed batch's vertices into xy and z (every lane batchable and small) and
// returns the lanes whose boxes hold a pixel centre, tested in both halves at once: the first
// candidate (xmin + 127) >> 8 and one past the last, (xmax + 128) >> 8
// (= ((xmax - 128) >> 8) + 1), both offset by the guard band and (kClamp) clamped to the
// scissor; some centre lies in the box where both halves of past - first are at least 1 (a
// difference below 1 wraps to the sign bit of its half).
template <bool kClamp>
[[gnu::always_inline]] inline uint32_t look_up_packed(const Batch& batch, const PackedTables& pv,
                                                      const FaceState& fs, vi (&xy)[3],
                                                      vf (&z)[3]) {
    const vi* index[3] = {&batch.a, &batch.b, &batch.c};
#pragma GCC unroll 3
    for (int k = 0; k < 3; ++k) {
        xy[k] = simd::lookup64(pv.xy, *index[k]);
        z[k] = simd::bits_as<vf>(simd::lookup64(pv.z, *index[k]));
    }
    using vh = simd::vh;
    const vh a = simd::bits_as<vh>(xy[0]), b = simd::bits_as<vh>(xy[1]),
             c = simd::bits_as<vh>(xy[2]);
    const vh ab_lo = a < b ? a : b, ab_hi = a > b ? a : b;
    const vh lo = ab_lo < c ? ab_lo : c, hi = ab_hi > c ? ab_hi : c;
    vh first = (lo + static_cast<uint16_t>(kSubpixel - 1 - kHalfPixel)) >> kSubpixelBits;
    vh past = (hi + static_cast<uint16_t>(kHalfPixel)) >> kSubpixelBits;
    if constexpr (kClamp) {  // (a cluster inside the face lies inside its scissor)
        const vh first_lo = simd::bits_as<vh>(simd::splat(fs.packed_first));
        const vh past_hi = simd::bits_as<vh>(simd::splat(fs.packed_past));
        first = first < first_lo ? first_lo : first;
        past = past > past_hi ? past_hi : past;
    }
    const vh span = (past - first) - static_cast<uint16_t>(1);
    return simd::bitmask((simd::bits_as<vi>(span) & static_cast<int32_t>(0x80008000)) == 0);
}

// Stage 1 for a batch in one face (kPacked: of a cluster whose vertices come packed from xy,
// within the face's guard band: every lane is batchable and small; without kClamp, of one
// inside the face, whose boxes need no clamping to the scissor): vertices looked up, the
// batched path's conditions checked, triangles covering no pixel centre inside the scissor (and
// culled faces) dropped; survivors join the queue. Returns the lanes for the general path.
template <bool kPacked = false, bool kClamp = true>
inline uint32_t cull_batch(const Batch& batch,
                           const std::conditional_t<kPacked, PackedTables, ProjectedVertices>& pv,
                           const FaceState& fs, CullMode cull, TriangleQueue& q,
                           RasterTarget& target, RasterStats& stats, BatchCounts& counts) {
    vi x[3], y[3];
    vf z[3];
    const vi* index[3] = {&batch.a, &batch.b, &batch.c};
    uint32_t live_bits, general, box_bits;
    vi xy[3];
    if constexpr (kPacked) {
        HCRT_DCHECK(q.packed);
        box_bits = look_up_packed<kClamp>(batch, pv, fs, xy, z);
        live_bits = batch.lanes;
        general = 0;
    } else {
        for (int k = 0; k < 3; ++k) {
            if (batch.small_table) {
                x[k] = simd::lookup64(pv.x.data(), *index[k]);
                y[k] = simd::lookup64(pv.y.data(), *index[k]);
                z[k] = simd::lookup64(pv.z.data(), *index[k]);
            } else {
                x[k] = simd::gather(reinterpret_cast<const uint32_t*>(pv.x.data()), *index[k]);
                y[k] = simd::gather(reinterpret_cast<const uint32_t*>(pv.y.data()), *index[k]);
                z[k] = simd::gather(pv.z.data(), *index[k]);
            }
        }
        // Every |x|, |y| is below 2^22 (kBatchRange), so differences and comparisons are
        // exact; products can wrap only in lanes wider than kSmallExtent, which go to the
        // general path.
        const vi xmin = min3(x[0], x[1], x[2]), xmax = max3(x[0], x[1], x[2]);
        const vi ymin = min3(y[0], y[1], y[2]), ymax = max3(y[0], y[1], y[2]);
        const vi small = (xmax - xmin <= kSmallExtent) & (ymax - ymin <= kSmallExtent);
        live_bits = simd::bitmask(small) & batch.batchable & batch.lanes;
        general = batch.lanes & ~live_bits;
        // Some pixel centre 256 i + 128 inside the box [min, max], inside the scissor.
        const vi i0 = (xmin + (kSubpixel - 1 - kHalfPixel)) >> kSubpixelBits;
        const vi i1 = (xmax - kHalfPixel) >> kSubpixelBits;
        const vi j0 = (ymin + (kSubpixel - 1 - kHalfPixel)) >> kSubpixelBits;
        const vi j1 = (ymax - kHalfPixel) >> kSubpixelBits;
        const vi i0c = i0 < fs.sx0 ? simd::splat(fs.sx0) : i0,
                 i1c = i1 > fs.sx1 - 1 ? simd::splat(fs.sx1 - 1) : i1;
        const vi j0c = j0 < fs.sy0 ? simd::splat(fs.sy0) : j0,
                 j1c = j1 > fs.sy1 - 1 ? simd::splat(fs.sy1 - 1) : j1;
        box_bits = simd::bitmask((i0c <= i1c) & (j0c <= j1c));
    }
    // Degenerate triangles cover no pixel centre (the fill rule owns at most two of three
    // collinear edges), so only culling needs the area: packed batches without it let them
    // through to setup, which draws nothing for them.
    vi area2 = simd::splat(0);
    uint32_t nonempty = box_bits;
    if (!kPacked || cull != CullMode::none) {
        if constexpr (kPacked) {
            // (Offset by the guard band, which leaves the area as it is.)
            for (int k = 0; k < 3; ++k) {
                x[k] = xy[k] & 0xffff;
                y[k] = simd::bits_as<vi>(simd::bits_as<vu>(xy[k]) >> 16);
            }
        }
        area2 = simd::bits_as<vi>(simd::bits_as<vu>(x[1] - x[0]) * simd::bits_as<vu>(y[2] - y[0]) -
                                  simd::bits_as<vu>(x[2] - x[0]) * simd::bits_as<vu>(y[1] - y[0]));
        nonempty &= simd::bitmask(area2 != 0);
    }
    // Beyond the face's far_cull: every depth below its reciprocal.
    const vf z01 = z[0] > z[1] ? z[0] : z[1];
    nonempty &= simd::bitmask((z01 > z[2] ? z01 : z[2]) >= simd::splat(fs.far_depth));
    uint32_t bits = live_bits & nonempty;
    counts.empty += static_cast<uint64_t>(std::popcount(live_bits & ~bits));
    // A front face has negative area in pixel space (raster/view.h).
    if (cull != CullMode::none) {
        const uint32_t back = simd::bitmask(area2 > 0);
        const uint32_t culled = bits & (cull == CullMode::back ? back : ~back);
        counts.facing_culled += static_cast<uint64_t>(std::popcount(culled));
        bits &= ~culled;
    }
    if (bits == 0) return general;
    // (The count in a local: stores through the queue's arrays could alias q.count.)
    const int count = q.count;
#pragma GCC unroll 3
    for (int k = 0; k < 3; ++k) {
        if constexpr (kPacked) {
            simd::compress_store(q.x[k] + count, bits, xy[k]);
        } else {
            simd::compress_store(q.x[k] + count, bits, x[k]);
            simd::compress_store(q.y[k] + count, bits, y[k]);
        }
        simd::compress_store(q.z[k] + count, bits, z[k]);
    }
    vi ids;
    std::memcpy(&ids, batch.ids + batch.first, sizeof ids);
    simd::compress_store(q.id + count, bits, ids);
    q.count = count + std::popcount(bits);
    if (q.count >= kLanes) {
        setup_queued(q, kLanes, fs, target, stats);
        // Fewer than kLanes remain: move one whole vector each (the queue holds two).
        q.count -= kLanes;
        for (int k = 0; k < 3; ++k) {
            std::memcpy(q.x[k], q.x[k] + kLanes, kLanes * sizeof(int32_t));
            if constexpr (!kPacked) std::memcpy(q.y[k], q.y[k] + kLanes, kLanes * sizeof(int32_t));
            std::memcpy(q.z[k], q.z[k] + kLanes, kLanes * sizeof(float));
        }
        std::memcpy(q.id, q.id + kLanes, kLanes * sizeof(int32_t));
    }
    return general;
}

// Rasterizes what is left in a queue.
inline void flush_queue(TriangleQueue& q, const FaceState& fs, RasterTarget& target,
                        RasterStats& stats) {
    if (q.count > 0) setup_queued(q, q.count, fs, target, stats);
    q.count = 0;
}

// A vector of queued triangles set up: their candidate pixels' box [i0, i1] x [j0, j1] (within
// the scissor), the tile-aligned reference pixel (ri, rj), edge functions at its centre and
// their steps per pixel (vertices in counter-clockwise order), the depth plane through the
// snapped vertices (zr at the reference, zx, zy per pixel, clamped below at zmin), and the
// stored IDs.
struct QueuedSetup {
    vi i0, i1, j0, j1, ri, rj;
    vi e[3], sx[3], sy[3];
    vf zr, zx, zy, zmin;
    vu stored_ids;
};

// Edge and depth setup for the first n (<= kLanes) triangles of the queue, in all lanes (lanes
// past n get a harmless triangle).
[[gnu::always_inline]] inline QueuedSetup set_up_queued(const TriangleQueue& q, int n,
                                                        const FaceState& fs) {
    vi x[3], y[3];
    vf z[3];
    for (int k = 0; k < 3; ++k) {
        std::memcpy(&x[k], q.x[k], sizeof x[k]);
        if (q.packed) {
            y[k] = simd::bits_as<vi>(simd::bits_as<vu>(x[k]) >> 16) - fs.packed_guard;
            x[k] = (x[k] & 0xffff) - fs.packed_guard;
        } else {
            std::memcpy(&y[k], q.y[k], sizeof y[k]);
        }
        std::memcpy(&z[k], q.z[k], sizeof z[k]);
    }
    // Lanes past n hold stale values: give them a harmless triangle.
    if (n < kLanes) {
        const vi dead = simd::lane_index() >= n;
        for (int k = 0; k < 3; ++k) {
            x[k] = dead ? simd::splat(0) : x[k];
            y[k] = dead ? simd::splat(k * kSubpixel) : y[k];
            z[k] = dead ? simd::splat(1.0f) : z[k];
        }
        x[1] = dead ? simd::splat(kSubpixel) : x[1];
    }
    QueuedSetup t;
    const vi xmin = min3(x[0], x[1], x[2]), xmax = max3(x[0], x[1], x[2]);
    const vi ymin = min3(y[0], y[1], y[2]), ymax = max3(y[0], y[1], y[2]);
    t.i0 = (xmin + (kSubpixel - 1 - kHalfPixel)) >> kSubpixelBits;
    t.i1 = (xmax - kHalfPixel) >> kSubpixelBits;
    t.j0 = (ymin + (kSubpixel - 1 - kHalfPixel)) >> kSubpixelBits;
    t.j1 = (ymax - kHalfPixel) >> kSubpixelBits;
    t.i0 = t.i0 < fs.sx0 ? simd::splat(fs.sx0) : t.i0;
    t.j0 = t.j0 < fs.sy0 ? simd::splat(fs.sy0) : t.j0;
    t.i1 = t.i1 > fs.sx1 - 1 ? simd::splat(fs.sx1 - 1) : t.i1;
    t.j1 = t.j1 > fs.sy1 - 1 ? simd::splat(fs.sy1 - 1) : t.j1;
    const vi area2 = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
    const vi back = area2 > 0;
    vi queued_ids;
    std::memcpy(&queued_ids, q.id, sizeof queued_ids);
    // encode_id() in all lanes.
    t.stored_ids = (simd::bits_as<vu>(queued_ids) << 1) | (simd::bits_as<vu>(back) & 1u);

    // Counter-clockwise order (positive area): swap vertices 1 and 2 where needed.
    const vi swap = area2 < 0;
    const vi x1 = swap ? x[2] : x[1], x2 = swap ? x[1] : x[2];
    const vi y1 = swap ? y[2] : y[1], y2 = swap ? y[1] : y[2];
    const vf z1 = swap ? z[2] : z[1], z2 = swap ? z[1] : z[2];
    const vi xs[3] = {x[0], x1, x2}, ys[3] = {y[0], y1, y2};
    t.ri = t.i0 & ~kTileMask;
    t.rj = t.j0 & ~kTileMask;
    for (int k = 0; k < 3; ++k) {
        const int k1 = (k + 1) % 3;
        const vi dx = xs[k1] - xs[k], dy = ys[k1] - ys[k];
        // Edge ownership as in edge_function(): dy > 0, or dy == 0 and dx < 0.
        const vi owns = (dy > 0) | ((dy == 0) & (dx < 0));
        const vi cx = (t.ri << kSubpixelBits) + kHalfPixel - xs[k];
        const vi cy = (t.rj << kSubpixelBits) + kHalfPixel - ys[k];
        t.e[k] = dx * cy - dy * cx + (owns ? simd::splat(0) : simd::splat(-1));
        t.sx[k] = -dy * kSubpixel;
        t.sy[k] = dx * kSubpixel;
    }
    // Depth plane through the snapped vertices, in pixel units.
    const vf inv = simd::splat(1.0f / kSubpixel);
    const vf ax = __builtin_convertvector(x1 - x[0], vf) * inv;
    const vf ay = __builtin_convertvector(y1 - y[0], vf) * inv;
    const vf bx = __builtin_convertvector(x2 - x[0], vf) * inv;
    const vf by = __builtin_convertvector(y2 - y[0], vf) * inv;
    const vf area = __builtin_convertvector(swap ? -area2 : area2, vf) * (inv * inv);
    const vf dz1 = z1 - z[0], dz2 = z2 - z[0];
    const vf safe_area = area != 0.0f ? area : simd::splat(1.0f);
    t.zx = (dz1 * by - dz2 * ay) / safe_area;
    t.zy = (dz2 * ax - dz1 * bx) / safe_area;
    const vf rx =
        __builtin_convertvector(t.ri, vf) + 0.5f - __builtin_convertvector(x[0], vf) * inv;
    const vf ry =
        __builtin_convertvector(t.rj, vf) + 0.5f - __builtin_convertvector(y[0], vf) * inv;
    t.zr = z[0] + t.zx * rx + t.zy * ry;
    const vf zmin01 = z[0] < z1 ? z[0] : z1;
    t.zmin = zmin01 < z2 ? zmin01 : z2;
    return t;
}

// Lanes `which` of at most K x K candidate pixels (most of them about a pixel in size), across
// lanes: each candidate is tested in all lanes at once, as raster_small() would test it alone,
// and the covered ones (pixel index, depth, stored ID) are listed and then written in one
// loop. Depth updates commute (the nearest wins, ties go to the smaller ID), so their order
// does not matter. Edge values at the first candidate; the others step from it (exact
// integers).
template <int K>
[[gnu::always_inline]] inline void raster_across_lanes(const QueuedSetup& t, uint32_t which,
                                                       RasterTarget& target, DrawCounts& counts) {
    vi e0[3];
    for (int k = 0; k < 3; ++k)
        e0[k] = t.e[k] + t.sx[k] * (t.i0 - t.ri) + t.sy[k] * (t.j0 - t.rj);
    constexpr int kMax = K * K * kLanes + kLanes;
    alignas(64) int32_t pixel[kMax];
    alignas(64) float depth[kMax];
    alignas(64) int32_t ids[kMax];
    int n = 0;
    uint32_t lanes_hit = 0;  // for the tiles counter (see raster/stats.h)
    // Per column and per row: whether the candidate is in the box, its part of the pixel
    // index (RasterTarget::index() in all lanes) and of the depth, whose arithmetic is
    // (zr + zx di) + zy dj in every candidate.
    uint32_t col_ok[K], row_ok[K];
    vi col_index[K], row_index[K];
    const int32_t origin = static_cast<int32_t>(target.tile_origin << kTilePixelsShift);
    vf col_z[K], row_z[K];
    for (int d = 0; d < K; ++d) {
        const vi pi = t.i0 + d, pj = t.j0 + d;
        col_ok[d] = simd::bitmask(pi <= t.i1);
        row_ok[d] = which & simd::bitmask(pj <= t.j1);
        col_index[d] = ((pi >> kTileShift) << kTilePixelsShift) + (pi & kTileMask);
        row_index[d] = (((pj >> kTileShift) * target.tiles_x) << kTilePixelsShift) +
                       ((pj & kTileMask) << kTileShift) - origin;
        col_z[d] = t.zr + t.zx * __builtin_convertvector(pi - t.ri, vf);
        row_z[d] = t.zy * __builtin_convertvector(pj - t.rj, vf);
    }
    vi row_e[3] = {e0[0], e0[1], e0[2]};
#pragma GCC unroll 25  // (kFew x kFew, whole)
    for (int c = 0; c < K * K; ++c) {
        const int ci = c % K, cj = c / K;
        const vi e_c[3] = {row_e[0] + t.sx[0] * ci, row_e[1] + t.sx[1] * ci,
                           row_e[2] + t.sx[2] * ci};
        const uint32_t inside = row_ok[cj] & col_ok[ci] & simd::ge_zero_bits(e_c[0]) &
                                simd::ge_zero_bits(e_c[1]) & simd::ge_zero_bits(e_c[2]);
        vf zp = col_z[ci] + row_z[cj];
        zp = zp < t.zmin ? t.zmin : zp;
        const vi index = row_index[cj] + col_index[ci];
        simd::compress_store_whole(pixel + n, inside, index);
        simd::compress_store_whole(depth + n, inside, zp);
        simd::compress_store_whole(ids + n, inside, simd::bits_as<vi>(t.stored_ids));
        n += std::popcount(inside);
        lanes_hit |= inside;
        if (ci == K - 1)
            for (int k = 0; k < 3; ++k)
                row_e[k] += t.sy[k];
    }
    float* const target_depth = target.depth.data();
    uint32_t* const target_id = target.id.data();
    for (int h = 0; h < n; ++h) {
        const size_t i = static_cast<uint32_t>(pixel[h]);
        const float z = depth[h];
        const uint32_t id = static_cast<uint32_t>(ids[h]);
        float& zb = target_depth[i];
        uint32_t& ib = target_id[i];
        if (z > zb || (z == zb && id < ib)) {
            zb = z;
            ib = id;
            ++counts.pixels;
        }
    }
    counts.tiles += static_cast<uint32_t>(std::popcount(lanes_hit));
}

// Lanes `bits` one triangle at a time: runs of triangles in one tile (neighbours in a mesh)
// keep that tile in registers; the others are rasterized by raster_small(). Returns how many.
[[gnu::always_inline]] inline int raster_per_triangle(const QueuedSetup& s, uint32_t bits,
                                                      const FaceState& fs, RasterTarget& target,
                                                      DrawCounts& counts) {
    SmallTriangle tri[kLanes];
    int count = 0;
    for (uint32_t m = bits; m != 0; m &= m - 1) {
        const int l = std::countr_zero(m);
        SmallTriangle& t = tri[count++];
        for (int k = 0; k < 3; ++k) {
            t.e[k] = s.e[k][l];
            t.sx[k] = s.sx[k][l];
            t.sy[k] = s.sy[k][l];
        }
        t.z = s.zr[l];
        t.zx = s.zx[l];
        t.zy = s.zy[l];
        t.z_min = s.zmin[l];
        t.i0 = s.i0[l];
        t.i1 = s.i1[l];
        t.j0 = s.j0[l];
        t.j1 = s.j1[l];
        t.ri = s.ri[l];
        t.rj = s.rj[l];
        t.stored_id = s.stored_ids[l];
    }
    TileCache cache;
    for (int k = 0; k < count; ++k) {
        const SmallTriangle& t = tri[k];
        const int tx = t.i0 >> kTileShift, ty = t.j0 >> kTileShift;
        if (tx == (t.i1 >> kTileShift) && ty == (t.j1 >> kTileShift) &&
            tile_inside_scissor(fs, tx * kTileSize, ty * kTileSize)) {
            raster_in_tile(t, ty * target.tiles_x + tx - static_cast<int>(target.tile_origin),
                           cache, target, counts);
        } else {
            flush_tile(cache, target);
            raster_small(t, fs, target, counts);
        }
    }
    flush_tile(cache, target);
    return count;
}

// Stage 2: sets up and rasterizes the first n (<= kLanes) triangles of the queue, whose boxes
// all hold some pixel centre (a degenerate one among them covers none: see cull_batch()).
// Triangles with at most kFew x kFew candidate pixels are rasterized across lanes: those with
// at most 2 x 2 (most) in a pass of 4 candidates, unless the batch needs the larger pass
// anyway, which tests a tiny triangle's 4 candidates with the same arithmetic (the others lie
// outside its box). The rest one at a time.
inline void setup_queued(TriangleQueue& q, int n, const FaceState& fs, RasterTarget& target,
                         RasterStats& stats) {
    const QueuedSetup t = set_up_queued(q, n, fs);
    const uint32_t lanes = n >= kLanes ? (1u << kLanes) - 1 : (1u << n) - 1;
    DrawCounts counts;
    const uint32_t few_bits =
        lanes & simd::bitmask((t.i1 - t.i0 <= kFew - 1) & (t.j1 - t.j0 <= kFew - 1));
    if (few_bits != 0) {
        const uint32_t tiny = few_bits & simd::bitmask((t.i1 - t.i0 <= 1) & (t.j1 - t.j0 <= 1));
        if (few_bits & ~tiny)
            raster_across_lanes<kFew>(t, few_bits, target, counts);
        else
            raster_across_lanes<2>(t, tiny, target, counts);
    }
    const int count = raster_per_triangle(t, lanes & ~few_bits, fs, target, counts);
    stats.triangles_setup += static_cast<uint64_t>(count + std::popcount(few_bits));
    stats.tiles_touched += counts.tiles;
    stats.pixels_written += counts.pixels;
}

}  // namespace hcrt::detail
