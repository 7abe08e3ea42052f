#pragma once
// Internal to the rasterizer: per-face state shared by the scalar and the batched paths, and
// the tile's depth test.

#include <algorithm>
#include <bit>
#include <cstring>

#include "raster/rasterizer.h"
#include "raster/simd.h"

namespace hcrt::detail {

using simd::kGroups;
using simd::kLanes;
using simd::vf;
using simd::vi;
using simd::vu;

inline constexpr int32_t kSubpixel = 1 << kSubpixelBits;
inline constexpr int32_t kHalfPixel = kSubpixel / 2;

// A face's scissor clamped to the face, and the bits of the view's outcodes that mean
// "outside this face".
struct FaceState {
    const FaceView* face = nullptr;
    int sx0 = 0, sy0 = 0, sx1 = 0, sy1 = 0;
    uint64_t outside = 0;
    float far_depth = 0.0f;  // 1 / face.far_cull: triangles whose depths are all below are culled
    // Faces with packed vertices (see kPackedExtent, triangle_batch.h): the guard band in
    // subpixels, a whole number of pixels, and the scissor's first and one-past-last pixel column
    // and row, offset by it, packed as column | row << 16.
    int32_t packed_guard = 0;
    int32_t packed_first = 0, packed_past = 0;
};

inline FaceState make_face_state(const FaceView& face) {
    FaceState fs;
    fs.face = &face;
    fs.sx0 = std::clamp(face.scissor.x0, 0, face.width);
    fs.sy0 = std::clamp(face.scissor.y0, 0, face.height);
    fs.sx1 = std::clamp(face.scissor.x1, fs.sx0, face.width);
    fs.sy1 = std::clamp(face.scissor.y1, fs.sy0, face.height);
    fs.far_depth = 1.0f / face.far_cull;
    return fs;
}

// Homogeneous face coordinate m . (x, y, z), written once for scalars and vectors so that
// both paths compute bit-identical values (the raster library is built without FP
// contraction).
template <typename T>
inline T face_coord(const Vec3f& m, T x, T y, T z) {
    return (m.x * x + m.y * y) + m.z * z;
}

// A face's rows composed with the view's local frame: (X, Y, W) of a scene point P come
// straight from its offset d = (P - eye) - eye_lo (the eye a sum of two floats, see
// rasterize()) as (x . d, y . d, w . d), without the local coordinates in between.
struct FaceRows {
    Vec3f x, y, w;
};

// (X, Y, W) of the point at scene-relative position (px, py, pz), written once for scalars and
// vectors so that the batched and the general path compute bit-identical values.
template <typename T>
inline void face_point(const FaceRows& rows, const Vec3f& eye, const Vec3f& eye_lo, T px, T py,
                       T pz, T& X, T& Y, T& W) {
    const T dx = (px - eye.x) - eye_lo.x, dy = (py - eye.y) - eye_lo.y,
            dz = (pz - eye.z) - eye_lo.z;
    X = face_coord(rows.x, dx, dy, dz);
    Y = face_coord(rows.y, dx, dy, dz);
    W = face_coord(rows.w, dx, dy, dz);
}

// Lanes of the group whose first pixel is (x, y) that lie inside the scissor.
inline vi scissor_lanes(const FaceState& fs, int x, int y) {
    const vi col = simd::lane_column() + x;
    const vi row = simd::lane_row() + y;
    return (col >= fs.sx0) & (col < fs.sx1) & (row >= fs.sy0) & (row < fs.sy1);
}

inline bool tile_inside_scissor(const FaceState& fs, int x0, int y0) {
    return x0 >= fs.sx0 && y0 >= fs.sy0 && x0 + kTileSize <= fs.sx1 && y0 + kTileSize <= fs.sy1;
}

}  // namespace hcrt::detail
