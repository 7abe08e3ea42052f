#include "raster/rasterizer.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "core/check.h"
#include "raster/simd.h"

namespace hcrt {
namespace {

using simd::f32x16;
using simd::i32x16;
using simd::i64x8;
using u32x16 = uint32_t __attribute__((vector_size(64)));
using i32x8 = int32_t __attribute__((vector_size(32)));

constexpr int32_t kSubpixel = 1 << kSubpixelBits;
constexpr int32_t kHalfPixel = kSubpixel / 2;
// Triangles whose snapped bounding box is at most this many pixels on each side use 32-bit
// edge functions; the rest use 64-bit ones. See the bound in setup_triangle().
constexpr int32_t kSmallTriangleExtent = 64 * kSubpixel;

int32_t floor_div(int64_t a, int32_t b) {
    const int64_t q = a / b;
    return static_cast<int32_t>((a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q);
}

// A face's scissor clamped to the face, and the bits of the view's outcodes that mean
// "outside this face".
struct FaceState {
    const FaceView* face = nullptr;
    int sx0 = 0, sy0 = 0, sx1 = 0, sy1 = 0;
    uint64_t outside = 0;
};

// The depth 1/W at pixel position (u, v) of a triangle's plane: with the triangle's
// homogeneous vertices H_k = (X, Y, W), the plane n . H = d through them (n = (H1 - H0) x
// (H2 - H0), d = n . H0) meets the pixel's ray H = W (u, v, 1) where 1/W = n . (u, v, 1) / d.
// It is computed once from the unclipped triangle, so clipping and snapping never disturb it.
struct DepthPlane {
    double a = 0, b = 0, c = 0;  // 1/W = a u + b v + c
};

DepthPlane make_depth_plane(const Vec3f h[3]) {
    const Vec3 h0(h[0]), h1(h[1]), h2(h[2]);
    const Vec3 n = glm::cross(h1 - h0, h2 - h0);
    const double d = glm::dot(n, h0);
    if (d == 0.0) return DepthPlane{0, 0, 0};  // the plane holds the eye: seen edge-on
    return DepthPlane{n.x / d, n.y / d, n.z / d};
}

// Everything the tile loop needs for one triangle.
struct TriangleSetup {
    int64_t e_origin[3];  // edge function at the centre of pixel (0, 0), bias included
    int64_t step_x[3];    // change per pixel to the right
    int64_t step_y[3];    // change per pixel down
    double z_origin;      // depth plane at pixel (0, 0)'s centre
    double z_dx, z_dy;
    float z_min;
    int i0, j0, i1, j1;  // candidate pixels, inclusive, inside the scissor
    uint32_t stored_id;
    bool small;
};

inline i32x16 scissor_lanes(const FaceState& fs, int x0, int y0) {
    const i32x16 col = simd::kLaneColumn + x0;
    const i32x16 row = simd::kLaneRow + y0;
    return (col >= fs.sx0) & (col < fs.sx1) & (row >= fs.sy0) & (row < fs.sy1);
}

// Depth-tests and writes one tile's four 16-pixel groups whose coverage is `cov`.
inline void shade_tile(const TriangleSetup& t, const i32x16 cov[4], int tx, int ty,
                       RasterTarget& target, RasterStats& stats) {
    const size_t base = (static_cast<size_t>(ty) * target.tiles_x + tx) * 64;
    float* zp = target.depth.data() + base;
    uint32_t* ip = target.id.data() + base;
    const double z_tile = t.z_origin + t.z_dx * (tx * 8) + t.z_dy * (ty * 8);
    const f32x16 z_lanes =
        simd::splat(static_cast<float>(t.z_dx)) *
            __builtin_convertvector(simd::kLaneColumn, f32x16) +
        simd::splat(static_cast<float>(t.z_dy)) * __builtin_convertvector(simd::kLaneRow, f32x16);
    const u32x16 idv = u32x16{} + t.stored_id;
    for (int p = 0; p < 4; ++p) {
        if (simd::bitmask(cov[p]) == 0) continue;
        f32x16 z = simd::splat(static_cast<float>(z_tile + t.z_dy * (2 * p))) + z_lanes;
        z = z < t.z_min ? simd::splat(t.z_min) : z;
        f32x16 zb;
        u32x16 ib;
        std::memcpy(&zb, zp + 16 * p, sizeof zb);
        std::memcpy(&ib, ip + 16 * p, sizeof ib);
        const i32x16 closer = (z > zb) | ((z == zb) & (idv < ib));
        const i32x16 m = cov[p] & closer;
        const uint32_t bits = simd::bitmask(m);
        if (bits == 0) continue;
        zb = m ? z : zb;
        ib = m ? idv : ib;
        std::memcpy(zp + 16 * p, &zb, sizeof zb);
        std::memcpy(ip + 16 * p, &ib, sizeof ib);
        stats.pixels_written += static_cast<uint64_t>(std::popcount(bits));
    }
}

// Rasterizes a set-up triangle over the tiles its candidate pixels touch.
void raster_triangle(const TriangleSetup& t, const FaceState& fs, RasterTarget& target,
                     RasterStats& stats) {
    const int tx0 = t.i0 >> 3, tx1 = t.i1 >> 3, ty0 = t.j0 >> 3, ty1 = t.j1 >> 3;
    const bool single_tile = tx0 == tx1 && ty0 == ty1;
    // 32-bit lane offsets of the small path: step_x * column + step_y * row.
    i32x16 lane_offset[3];
    if (t.small) {
        for (int k = 0; k < 3; ++k) {
            lane_offset[k] = simd::kLaneColumn * static_cast<int32_t>(t.step_x[k]) +
                             simd::kLaneRow * static_cast<int32_t>(t.step_y[k]);
        }
    }
    for (int ty = ty0; ty <= ty1; ++ty) {
        for (int tx = tx0; tx <= tx1; ++tx) {
            const int x0 = tx * 8, y0 = ty * 8;
            int64_t e_tile[3];
            bool full = true;
            bool empty = false;
            for (int k = 0; k < 3; ++k) {
                e_tile[k] = t.e_origin[k] + t.step_x[k] * x0 + t.step_y[k] * y0;
                if (!single_tile) {
                    const int64_t emax = e_tile[k] + 7 * std::max<int64_t>(t.step_x[k], 0) +
                                         7 * std::max<int64_t>(t.step_y[k], 0);
                    const int64_t emin = e_tile[k] + 7 * std::min<int64_t>(t.step_x[k], 0) +
                                         7 * std::min<int64_t>(t.step_y[k], 0);
                    empty |= emax < 0;
                    full &= emin >= 0;
                } else {
                    full = false;
                }
            }
            if (empty) continue;
            ++stats.tiles_touched;
            i32x16 cov[4];
            if (full) {
                for (int p = 0; p < 4; ++p)
                    cov[p] = simd::splat(-1);
            } else if (t.small) {
                for (int p = 0; p < 4; ++p) {
                    i32x16 m = simd::splat(-1);
                    for (int k = 0; k < 3; ++k) {
                        const int32_t e = static_cast<int32_t>(e_tile[k] + t.step_y[k] * (2 * p));
                        m &= (simd::splat(e) + lane_offset[k]) >= 0;
                    }
                    cov[p] = m;
                }
            } else {
                for (int p = 0; p < 4; ++p) {
                    i64x8 rows[2];
                    for (int r = 0; r < 2; ++r) {
                        i64x8 m = simd::splat(int64_t{-1});
                        for (int k = 0; k < 3; ++k) {
                            const int64_t e = e_tile[k] + t.step_y[k] * (2 * p + r);
                            m &= (simd::splat(e) + simd::kLaneColumn64 * t.step_x[k]) >= 0;
                        }
                        rows[r] = m;
                    }
                    const i32x8 lo = __builtin_convertvector(rows[0], i32x8);
                    const i32x8 hi = __builtin_convertvector(rows[1], i32x8);
                    cov[p] = __builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11,
                                                     12, 13, 14, 15);
                }
            }
            // Pixels outside the scissor (or the face's padding) are never written.
            if (x0 < fs.sx0 || y0 < fs.sy0 || x0 + 8 > fs.sx1 || y0 + 8 > fs.sy1) {
                for (int p = 0; p < 4; ++p)
                    cov[p] &= scissor_lanes(fs, x0, y0 + 2 * p);
            }
            shade_tile(t, cov, tx, ty, target, stats);
        }
    }
}

// Snaps a triangle whose vertices all have W >= near and lie inside the guard band, sets it
// up and rasterizes it.
void setup_triangle(const Vec3f v[3], const DepthPlane& plane, uint32_t id, CullMode cull,
                    const FaceState& fs, RasterTarget& target, RasterStats& stats) {
    int32_t x[3], y[3];
    double z[3];
    for (int k = 0; k < 3; ++k) {
        const float u = v[k].x / v[k].z;
        const float w = v[k].y / v[k].z;
        x[k] = static_cast<int32_t>(std::lrint(u * static_cast<float>(kSubpixel)));
        y[k] = static_cast<int32_t>(std::lrint(w * static_cast<float>(kSubpixel)));
        z[k] = 1.0 / static_cast<double>(v[k].z);
    }
    int64_t area2 = static_cast<int64_t>(x[1] - x[0]) * (y[2] - y[0]) -
                    static_cast<int64_t>(x[2] - x[0]) * (y[1] - y[0]);
    if (area2 == 0 || (plane.a == 0 && plane.b == 0 && plane.c == 0)) {
        ++stats.triangles_empty;
        return;
    }
    // A front face (towards the eye) has negative area in pixel space; see raster/view.h.
    const bool back = area2 > 0;
    if ((cull == CullMode::back && back) || (cull == CullMode::front && !back)) {
        ++stats.triangles_facing_culled;
        return;
    }
    if (area2 < 0) {
        std::swap(x[1], x[2]);
        std::swap(y[1], y[2]);
        std::swap(z[1], z[2]);
        area2 = -area2;
    }
    const int32_t xmin = std::min({x[0], x[1], x[2]}), xmax = std::max({x[0], x[1], x[2]});
    const int32_t ymin = std::min({y[0], y[1], y[2]}), ymax = std::max({y[0], y[1], y[2]});
    TriangleSetup t;
    // Pixel i is a candidate when its centre 256 i + 128 lies in [xmin, xmax].
    t.i0 = std::max(fs.sx0,
                    floor_div(static_cast<int64_t>(xmin) - kHalfPixel + kSubpixel - 1, kSubpixel));
    t.i1 = std::min(fs.sx1 - 1, floor_div(static_cast<int64_t>(xmax) - kHalfPixel, kSubpixel));
    t.j0 = std::max(fs.sy0,
                    floor_div(static_cast<int64_t>(ymin) - kHalfPixel + kSubpixel - 1, kSubpixel));
    t.j1 = std::min(fs.sy1 - 1, floor_div(static_cast<int64_t>(ymax) - kHalfPixel, kSubpixel));
    if (t.i0 > t.i1 || t.j0 > t.j1) {
        ++stats.triangles_empty;
        return;
    }
    // Edge k runs from vertex k to vertex k+1; inside is E >= 0 with
    // E(p) = dx (p.y - y_k) - dy (p.x - x_k) - bias. A centre exactly on an edge belongs to the
    // triangle that owns the edge (dy > 0, or dy == 0 and dx < 0): of two triangles sharing an
    // edge, which run it in opposite directions, exactly one owns it.
    //
    // Small triangles: |dx|, |dy| <= 64 px and every evaluated centre lies within 72 px of the
    // vertices, so |E| <= 2 * (64 * 256) * (72 * 256) < 2^30 fits in 32 bits.
    t.small = (xmax - xmin) <= kSmallTriangleExtent && (ymax - ymin) <= kSmallTriangleExtent;
    for (int k = 0; k < 3; ++k) {
        const int k1 = (k + 1) % 3;
        const int64_t dx = x[k1] - x[k], dy = y[k1] - y[k];
        const bool owns = dy > 0 || (dy == 0 && dx < 0);
        t.e_origin[k] = dx * (kHalfPixel - y[k]) - dy * (kHalfPixel - x[k]) - (owns ? 0 : 1);
        t.step_x[k] = -dy * kSubpixel;
        t.step_y[k] = dx * kSubpixel;
    }
    t.z_dx = plane.a;
    t.z_dy = plane.b;
    t.z_origin = plane.a * 0.5 + plane.b * 0.5 + plane.c;
    // Rounding must never push a depth to 0 (nothing) or below.
    t.z_min = static_cast<float>(std::min({z[0], z[1], z[2]}));
    t.stored_id = encode_id(id, back);
    ++stats.triangles_setup;
    raster_triangle(t, fs, target, stats);
}

// Clips a triangle against W >= near and the guard band in homogeneous space (Sutherland-
// Hodgman) and rasterizes the pieces. An intersection is always computed from the inside end
// of the edge, so two triangles sharing a clipped edge get bit-identical new vertices.
void clip_and_setup(const Vec3f in[3], const DepthPlane& depth, uint32_t id, CullMode cull,
                    float near, const FaceState& fs, RasterTarget& target, RasterStats& stats) {
    const float cx = 0.5f * static_cast<float>(fs.face->width);
    const float cy = 0.5f * static_cast<float>(fs.face->height);
    auto distance = [&](const Vec3f& p, int plane) {
        switch (plane) {
            case 0:
                return p.z - near;
            case 1:
                return p.x - (cx - kGuardBand) * p.z;
            case 2:
                return (cx + kGuardBand) * p.z - p.x;
            case 3:
                return p.y - (cy - kGuardBand) * p.z;
            default:
                return (cy + kGuardBand) * p.z - p.y;
        }
    };
    Vec3f poly[16], next[16];
    int count = 3;
    for (int k = 0; k < 3; ++k)
        poly[k] = in[k];
    for (int plane = 0; plane < 5 && count > 0; ++plane) {
        int out = 0;
        for (int k = 0; k < count; ++k) {
            const Vec3f& a = poly[k];
            const Vec3f& b = poly[(k + 1) % count];
            const float da = distance(a, plane), db = distance(b, plane);
            const bool a_in = da >= 0.0f, b_in = db >= 0.0f;
            if (a_in) next[out++] = a;
            if (a_in != b_in) {
                const Vec3f& pin = a_in ? a : b;
                const Vec3f& pout = a_in ? b : a;
                const float din = a_in ? da : db, dout = a_in ? db : da;
                const float t = din / (din - dout);
                Vec3f p = pin + t * (pout - pin);
                if (plane == 0) p.z = std::max(p.z, near);
                next[out++] = p;
            }
        }
        count = out;
        std::copy(next, next + count, poly);
    }
    for (int k = 1; k + 1 < count; ++k) {
        const Vec3f tri[3] = {poly[0], poly[k], poly[k + 1]};
        setup_triangle(tri, depth, id, cull, fs, target, stats);
    }
}

inline bool inside_guard_band(const Vec3f& p, const FaceState& fs) {
    const float cx = 0.5f * static_cast<float>(fs.face->width);
    const float cy = 0.5f * static_cast<float>(fs.face->height);
    return std::abs(p.x - cx * p.z) <= kGuardBand * p.z &&
           std::abs(p.y - cy * p.z) <= kGuardBand * p.z;
}

void draw_triangle(const Vec3f v[3], uint32_t id, CullMode cull, float near, const FaceState& fs,
                   RasterTarget& target, RasterStats& stats) {
    if (v[0].z < near && v[1].z < near && v[2].z < near) {
        ++stats.triangles_empty;
        return;
    }
    bool clip = false;
    for (int k = 0; k < 3; ++k)
        clip |= !(v[k].z >= near) || !inside_guard_band(v[k], fs);
    const DepthPlane depth = make_depth_plane(v);
    if (clip) {
        ++stats.triangles_clipped;
        clip_and_setup(v, depth, id, cull, near, fs, target, stats);
    } else {
        setup_triangle(v, depth, id, cull, fs, target, stats);
    }
}

FaceState make_face_state(const FaceView& face) {
    FaceState fs;
    fs.face = &face;
    fs.sx0 = std::clamp(face.scissor.x0, 0, face.width);
    fs.sy0 = std::clamp(face.scissor.y0, 0, face.height);
    fs.sx1 = std::clamp(face.scissor.x1, fs.sx0, face.width);
    fs.sy1 = std::clamp(face.scissor.y1, fs.sy0, face.height);
    return fs;
}

// The planes that bound a view's faces, shared between faces where they coincide (a hemi-cube
// has 9 distinct planes for its 25 face constraints), so one outcode per vertex serves every
// face: bit 2i is set when the vertex is strictly on the negative side of plane i, bit 2i + 1
// when strictly on the positive side.
struct ViewPlanes {
    int count = 0;
    Vec3f normal[32];
};

uint64_t add_constraint(ViewPlanes& planes, Vec3f n) {
    const float scale = std::max({std::abs(n.x), std::abs(n.y), std::abs(n.z)});
    if (!(scale > 0.0f)) return 0;  // an empty scissor edge: every point is on it
    n /= scale;
    for (int i = 0; i < planes.count; ++i) {
        if (planes.normal[i] == n) return uint64_t{1} << (2 * i);       // outside: negative
        if (planes.normal[i] == -n) return uint64_t{1} << (2 * i + 1);  // outside: positive
    }
    HCRT_CHECK_LT(planes.count, 32);
    planes.normal[planes.count] = n;
    return uint64_t{1} << (2 * planes.count++);
}

}  // namespace

void rasterize_triangles(std::span<const HomogeneousTriangle> triangles, const FaceView& face,
                         float near, CullMode cull, RasterTarget& target, RasterStats& stats) {
    const FaceState fs = make_face_state(face);
    for (const HomogeneousTriangle& t : triangles) {
        ++stats.triangle_faces;
        draw_triangle(t.v, t.id, cull, near, fs, target, stats);
    }
}

void rasterize(const RasterScene& scene, const MultiView& view, std::span<RasterTarget> targets,
               RasterScratch& scratch, RasterStats& stats) {
    HCRT_CHECK_GE(static_cast<int>(targets.size()), view.face_count);
    ++stats.views;
    stats.faces += static_cast<uint64_t>(view.face_count);

    FaceState faces[kMaxFaces];
    ViewPlanes planes;
    for (int f = 0; f < view.face_count; ++f) {
        const FaceView& face = view.faces[f];
        resize_target(targets[f], face.width, face.height);
        faces[f] = make_face_state(face);
        const FaceState& fs = faces[f];
        uint64_t outside = 0;
        outside |= add_constraint(planes, face.mx - static_cast<float>(fs.sx0) * face.mw);
        outside |= add_constraint(planes, static_cast<float>(fs.sx1) * face.mw - face.mx);
        outside |= add_constraint(planes, face.my - static_cast<float>(fs.sy0) * face.mw);
        outside |= add_constraint(planes, static_cast<float>(fs.sy1) * face.mw - face.my);
        outside |= add_constraint(planes, face.mw);
        faces[f].outside = outside;
    }
    if (scene.nodes.empty()) return;

    // Local frame rows and the eye, relative to the scene centre.
    const Vec3f r0(view.frame.t), r1(view.frame.b), r2(view.frame.n);
    const Vec3f eye(view.origin - scene.centre);
    auto outcode = [&](float x, float y, float z) {
        uint64_t code = 0;
        for (int i = 0; i < planes.count; ++i) {
            const Vec3f& n = planes.normal[i];
            const float d = n.x * x + n.y * y + n.z * z;
            code |= (d < 0.0f ? uint64_t{1} : 0) << (2 * i);
            code |= (d > 0.0f ? uint64_t{1} : 0) << (2 * i + 1);
        }
        return code;
    };
    auto outside_every_face = [&](uint64_t code) {
        for (int f = 0; f < view.face_count; ++f) {
            if ((code & faces[f].outside) == 0) return false;
        }
        return true;
    };

    // Hierarchical culling: a node whose box lies outside every face is skipped whole.
    scratch.visible_clusters.clear();
    scratch.node_stack.clear();
    scratch.node_stack.push_back(0);
    while (!scratch.node_stack.empty()) {
        const RasterNode& node = scene.nodes[scratch.node_stack.back()];
        scratch.node_stack.pop_back();
        ++stats.nodes_visited;
        uint64_t all = ~uint64_t{0};
        for (int c = 0; c < 8; ++c) {
            const Vec3f corner((c & 1) ? node.hi.x : node.lo.x, (c & 2) ? node.hi.y : node.lo.y,
                               (c & 4) ? node.hi.z : node.lo.z);
            const Vec3f d = corner - eye;
            all &= outcode(glm::dot(r0, d), glm::dot(r1, d), glm::dot(r2, d));
        }
        if (outside_every_face(all)) {
            ++stats.clusters_culled;
            continue;
        }
        if (node.leaf) {
            scratch.visible_clusters.push_back(node.first);
        } else {
            scratch.node_stack.push_back(node.first + 1);
            scratch.node_stack.push_back(node.first);
        }
    }

    for (uint32_t c : scratch.visible_clusters) {
        const RasterCluster& cl = scene.clusters[c];
        ++stats.clusters_drawn;
        const uint32_t nv = (cl.vertex_count + 15) & ~15u;
        scratch.lx.resize(nv);
        scratch.ly.resize(nv);
        scratch.lz.resize(nv);
        scratch.outcode.resize(nv);
        // Each vertex is transformed into the local frame once for all faces.
        const float* px = scene.vx.data() + cl.first_vertex;
        const float* py = scene.vy.data() + cl.first_vertex;
        const float* pz = scene.vz.data() + cl.first_vertex;
        float* lx = scratch.lx.data();
        float* ly = scratch.ly.data();
        float* lz = scratch.lz.data();
        for (uint32_t i = 0; i < nv; ++i) {
            const float dx = px[i] - eye.x, dy = py[i] - eye.y, dz = pz[i] - eye.z;
            lx[i] = r0.x * dx + r0.y * dy + r0.z * dz;
            ly[i] = r1.x * dx + r1.y * dy + r1.z * dz;
            lz[i] = r2.x * dx + r2.y * dy + r2.z * dz;
        }
        for (uint32_t i = 0; i < nv; ++i)
            scratch.outcode[i] = outcode(lx[i], ly[i], lz[i]);
        stats.vertices_transformed += cl.vertex_count;

        for (uint32_t k = 0; k < cl.triangle_count; ++k) {
            const uint32_t t = cl.first_triangle + k;
            const uint32_t a = scene.i0[t], b = scene.i1[t], e = scene.i2[t];
            const uint64_t code = scratch.outcode[a] & scratch.outcode[b] & scratch.outcode[e];
            ++stats.triangles_submitted;
            bool any = false;
            for (int f = 0; f < view.face_count; ++f) {
                if (code & faces[f].outside) continue;
                any = true;
                ++stats.triangle_faces;
                const FaceView& face = view.faces[f];
                Vec3f v[3];
                for (int j = 0; j < 3; ++j) {
                    const uint32_t i = j == 0 ? a : (j == 1 ? b : e);
                    const Vec3f l(lx[i], ly[i], lz[i]);
                    v[j] = Vec3f(glm::dot(face.mx, l), glm::dot(face.my, l), glm::dot(face.mw, l));
                }
                draw_triangle(v, scene.id[t], view.cull, view.near, faces[f], targets[f], stats);
            }
            if (!any) ++stats.triangles_culled;
        }
    }
}

}  // namespace hcrt
