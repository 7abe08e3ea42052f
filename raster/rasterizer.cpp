#include "raster/rasterizer.h"

#include "core/bvh.h"
#include "core/check.h"
#include "raster/detail/triangle_batch.h"

namespace hcrt {
namespace {

using namespace detail;

// Subtrees of at most this many clusters have them tested flat (see rasterize()).
constexpr uint32_t kFlatClusters = 32;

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

uint64_t outcode(const ViewPlanes& planes, float x, float y, float z) {
    uint64_t code = 0;
    for (int i = 0; i < planes.count; ++i) {
        const Vec3f& n = planes.normal[i];
        const float d = n.x * x + n.y * y + n.z * z;
        code |= (d < 0.0f ? uint64_t{1} : 0) << (2 * i);
        code |= (d > 0.0f ? uint64_t{1} : 0) << (2 * i + 1);
    }
    return code;
}

// Bit f set for each face the code does not put outside.
uint32_t faces_touched(uint64_t code, const FaceState* faces, int face_count) {
    uint32_t mask = 0;
    for (int f = 0; f < face_count; ++f) {
        if ((code & faces[f].outside) == 0) mask |= 1u << f;
    }
    return mask;
}

// Triangles t0 .. t0 + kLanes of a cluster as a batch: their vertex indices, and in `lanes`
// those that exist (a cluster's last batch may be partial).
Batch cluster_batch(const RasterScene& scene, const RasterCluster& cl, uint32_t t0) {
    Batch batch;
    batch.first = cl.first_triangle + t0;
    batch.a = simd::load_u8(&scene.i0[batch.first]);
    batch.b = simd::load_u8(&scene.i1[batch.first]);
    batch.c = simd::load_u8(&scene.i2[batch.first]);
    batch.ids = scene.id.data();
    batch.small_table = cl.vertex_count <= kMaxClusterVertices;
    const uint32_t remaining = cl.triangle_count - t0;
    batch.lanes = remaining >= uint32_t(kLanes) ? (1u << kLanes) - 1 : ((1u << remaining) - 1);
    return batch;
}

// A cluster of at most kMaxClusterVertices in one face of at most kPackedExtent pixels each
// way (most clusters of a large scene in a hemi-cube): its vertices projected packed, into
// registers, and its batches culled with cull_batch<true>; no lane needs the general path.
// kInside: the view sees the cluster whole inside this face, so its boxes need no clamping to
// the scissor. A vertex behind the near plane or outside the face's guard band (never with
// kInside) makes this draw nothing and return false: the caller then takes the face the
// unpacked way. Out of line, so that it does not change how the general batch loop is compiled.
template <bool kInside>
[[gnu::noinline]] bool draw_packed_cluster(const RasterScene& scene, const RasterCluster& cl,
                                           const FaceRows& rows, const Vec3f& eye,
                                           const Vec3f& eye_lo, const FaceState& fs,
                                           const MultiView& view, TriangleQueue& queue,
                                           RasterTarget& target, RasterStats& stats,
                                           BatchCounts& counts) {
    static_assert(kMaxClusterVertices == 64);  // four blocks of 16 (or eight of 8, ...)
    PackedTables tables;
    uint32_t outside = 0;
    // (Unrolled, so that the tables stay in registers.)
#pragma GCC unroll 16
    for (int b = 0; b < static_cast<int>(kMaxClusterVertices) / kLanes; ++b) {
        const uint32_t first = static_cast<uint32_t>(b * kLanes);
        if (first >= cl.vertex_count) {  // (lookups never read these)
            tables.xy.t[b] = tables.z.t[b] = simd::splat(0);
            continue;
        }
        vf px, py, pz, z;
        std::memcpy(&px, scene.vx.data() + cl.first_vertex + first, sizeof px);
        std::memcpy(&py, scene.vy.data() + cl.first_vertex + first, sizeof py);
        std::memcpy(&pz, scene.vz.data() + cl.first_vertex + first, sizeof pz);
        outside |= project_packed<kInside>(px, py, pz, rows, eye, eye_lo, fs, view.near,
                                           tables.xy.t[b], z);
        tables.z.t[b] = simd::bits_as<vi>(z);
    }
    if (outside != 0) return false;
    stats.vertices_projected += cl.vertex_count;
    for (uint32_t t0 = 0; t0 < cl.triangle_count; t0 += kLanes) {
        Batch batch = cluster_batch(scene, cl, t0);
        batch.batchable = batch.lanes;
        const uint32_t general =
            cull_batch<true, !kInside>(batch, tables, fs, view.cull, queue, target, stats, counts);
        HCRT_DCHECK(general == 0);
        (void)general;
    }
    return true;
}

// Everything the stages of one view's rasterization share: its faces, the planes that bound
// them, the local frame composed into each face's rows, and the planes' parts that cluster
// culling tests (see rasterize()).
struct ViewSetup {
    static constexpr int kChunks = (16 + kLanes - 1) / kLanes;

    const MultiView* view = nullptr;
    FaceState faces[kMaxFaces];
    ViewPlanes planes;
    // Views of up to 16 planes (a hemi-cube has 9) classify kLanes triangles at a time with
    // 32-bit outcodes; others (many scissored faces) one at a time.
    bool batched = true;
    // Local frame rows and the eye, relative to the scene centre. The eye is a sum of two
    // floats so that the offsets of nearby vertices, (v - eye_hi) - eye_lo, keep the full
    // precision of the double-precision eye: a wall 1e-9 away must not slip behind it.
    Vec3f r0, r1, r2, eye, eye_lo;
    // Each face's rows composed with the frame (in double, then rounded), so that a vertex
    // goes from its offset to the eye straight to the face (face_point()).
    FaceRows rows[kMaxFaces];
    // Each face's `keep` normal in scene axes (zero: none).
    Vec3f keep[kMaxFaces];
    // Plane normals in scene coordinates (n_local = R n_scene), kLanes planes per vector, and
    // the same per plane, with their absolute values.
    vf pnx[kChunks] = {}, pny[kChunks] = {}, pnz[kChunks] = {};
    float plane_x[16], plane_y[16], plane_z[16], plane_ax[16], plane_ay[16], plane_az[16];
    // Per face: bit i set where lying strictly on the negative (positive) side of plane i puts
    // a box outside the face.
    uint32_t face_negative[kMaxFaces], face_positive[kMaxFaces];
    uint32_t all_faces = 0;
    // A face may take clusters whole inside it (faces small enough that kBatchRange holds),
    // and clusters with packed vertices (at most kPackedExtent pixels each way).
    bool inside_allowed[kMaxFaces], packable[kMaxFaces];
    // clearly_in_front()'s per-face parts: |w| and the sum of its components.
    Vec3f w_abs[kMaxFaces];
    float w_sum[kMaxFaces];
};

// The batched path's counters, added to the stats once per view.
struct DrawTotals {
    BatchCounts batch_counts;
    uint64_t batch_faces = 0;
    uint64_t batch_culled = 0;
};

// Sizes and clears each face's target, and collects the planes that bound the faces: the
// scissor's four sides, the view axis and the face's `keep` half-space.
void set_up_faces(const MultiView& view, std::span<RasterTarget> targets, ViewSetup& setup) {
    setup.view = &view;
    for (int f = 0; f < view.face_count; ++f) {
        const FaceView& face = view.faces[f];
        size_target_for(face, targets[f]);
        setup.faces[f] = make_face_state(face);
        const FaceState& fs = setup.faces[f];
        ViewPlanes& planes = setup.planes;
        uint64_t outside = 0;
        outside |= add_constraint(planes, face.mx - static_cast<float>(fs.sx0) * face.mw);
        outside |= add_constraint(planes, static_cast<float>(fs.sx1) * face.mw - face.mx);
        outside |= add_constraint(planes, face.my - static_cast<float>(fs.sy0) * face.mw);
        outside |= add_constraint(planes, static_cast<float>(fs.sy1) * face.mw - face.my);
        outside |= add_constraint(planes, face.mw);
        outside |= add_constraint(planes, face.keep);
        setup.faces[f].outside = outside;
    }
    setup.batched = setup.planes.count <= 16;
}

// The frame, the eye and each face's rows relative to the scene, and the planes' parts that
// cluster culling tests.
void set_up_culling(const RasterScene& scene, const MultiView& view, ViewSetup& setup) {
    setup.r0 = Vec3f(view.frame.t);
    setup.r1 = Vec3f(view.frame.b);
    setup.r2 = Vec3f(view.frame.n);
    const Vec3 eye_d = view.origin - scene.centre;
    setup.eye = Vec3f(eye_d);
    setup.eye_lo = Vec3f(eye_d.x - through_float(eye_d.x), eye_d.y - through_float(eye_d.y),
                         eye_d.z - through_float(eye_d.z));
    for (int f = 0; f < view.face_count; ++f) {
        const FaceView& face = view.faces[f];
        auto compose = [&](const Vec3f& m) {
            return Vec3f(Vec3(m.x) * view.frame.t + Vec3(m.y) * view.frame.b +
                         Vec3(m.z) * view.frame.n);
        };
        setup.rows[f] = FaceRows{compose(face.mx), compose(face.my), compose(face.mw)};
        setup.keep[f] = compose(face.keep);
    }
    const ViewPlanes& planes = setup.planes;
    for (int i = 0; i < planes.count && i < 16; ++i) {
        const Vec3f& n = planes.normal[i];
        const Vec3f w = n.x * setup.r0 + n.y * setup.r1 + n.z * setup.r2;
        setup.pnx[i / kLanes][i % kLanes] = w.x;
        setup.pny[i / kLanes][i % kLanes] = w.y;
        setup.pnz[i / kLanes][i % kLanes] = w.z;
        setup.plane_x[i] = w.x;
        setup.plane_y[i] = w.y;
        setup.plane_z[i] = w.z;
        setup.plane_ax[i] = std::abs(w.x);
        setup.plane_ay[i] = std::abs(w.y);
        setup.plane_az[i] = std::abs(w.z);
    }
    for (int f = 0; f < view.face_count; ++f) {
        const uint64_t outside = setup.faces[f].outside;
        setup.face_negative[f] = setup.face_positive[f] = 0;
        for (int i = 0; i < planes.count && i < 16; ++i) {
            setup.face_negative[f] |= static_cast<uint32_t>((outside >> (2 * i)) & 1u) << i;
            setup.face_positive[f] |= static_cast<uint32_t>((outside >> (2 * i + 1)) & 1u) << i;
        }
        // A node inside one face's frustum has all its clusters drawn into that face without
        // further tests, and their triangles skip the outcode test: every vertex is inside.
        // That also needs every vertex to pass the batched path's W >= near, which is checked
        // with a margin far above float rounding.
        setup.inside_allowed[f] = view.faces[f].width <= 4096 && view.faces[f].height <= 4096;
        setup.packable[f] =
            view.faces[f].width <= kPackedExtent && view.faces[f].height <= kPackedExtent;
        if (setup.packable[f]) set_packed_guard(setup.faces[f]);
        setup.w_abs[f] = glm::abs(setup.rows[f].w);
        setup.w_sum[f] = setup.w_abs[f].x + setup.w_abs[f].y + setup.w_abs[f].z;
    }
    setup.all_faces = (1u << view.face_count) - 1;
}

// Whether the box of centre c (relative to the eye) and half extent h lies wholly beyond the
// near plane of face f, by a margin far above float rounding.
bool clearly_in_front(const ViewSetup& setup, int f, Vec3f c, Vec3f h) {
    const Vec3f& w = setup.rows[f].w;
    const float centre = glm::dot(w, c);
    const float reach = std::abs(w.x) * h.x + std::abs(w.y) * h.y + std::abs(w.z) * h.z;
    const float scale = (std::abs(w.x) + std::abs(w.y) + std::abs(w.z)) *
                        (std::abs(c.x) + std::abs(c.y) + std::abs(c.z) + h.x + h.y + h.z);
    return centre - reach - 1e-5f * scale > setup.view->near;
}

// Clusters [begin, end) tested flat, kLanes at a time (SIMD over clusters, a loop over the
// planes), with the node test's arithmetic on each cluster's own box: one node test per
// cluster costs several times more. Appends the visible ones' entries (raster_scene.h).
void test_clusters(const RasterScene& scene, const ViewSetup& setup, uint32_t begin, uint32_t end,
                   uint32_t* visible, size_t& visible_count, RasterStats& stats) {
    const Vec3f& eye = setup.eye;
    const int plane_count = setup.planes.count;
    const int face_count = setup.view->face_count;
    for (uint32_t first = begin; first < end; first += kLanes) {
        vf cx, cy, cz, hx, hy, hz;
        std::memcpy(&cx, scene.cluster_cx.data() + first, sizeof cx);
        std::memcpy(&cy, scene.cluster_cy.data() + first, sizeof cy);
        std::memcpy(&cz, scene.cluster_cz.data() + first, sizeof cz);
        std::memcpy(&hx, scene.cluster_hx.data() + first, sizeof hx);
        std::memcpy(&hy, scene.cluster_hy.data() + first, sizeof hy);
        std::memcpy(&hz, scene.cluster_hz.data() + first, sizeof hz);
        cx -= eye.x;
        cy -= eye.y;
        cz -= eye.z;
        // Per lane, bit i of `negative` (`positive`): strictly on that side of plane i.
        vi negative = simd::splat(0), positive = simd::splat(0);
        for (int i = 0; i < plane_count; ++i) {
            const vf dc = (setup.plane_x[i] * cx + setup.plane_y[i] * cy) + setup.plane_z[i] * cz;
            const vf r =
                ((setup.plane_ax[i] * hx + setup.plane_ay[i] * hy) + setup.plane_az[i] * hz) *
                    1.0001f +
                1e-30f;
            negative |= (dc + r < 0.0f) & (1 << i);
            positive |= (dc - r > 0.0f) & (1 << i);
        }
        // clearly_in_front() in all lanes.
        const vf ax = cx < 0.0f ? -cx : cx, ay = cy < 0.0f ? -cy : cy, az = cz < 0.0f ? -cz : cz;
        const vf size = ((((ax + ay) + az) + hx) + hy) + hz;
        vi entry = simd::lane_index() + static_cast<int32_t>(first);
        vi once = simd::splat(0), twice = simd::splat(0), within = simd::splat(0);
        for (int f = 0; f < face_count; ++f) {
            const int32_t fn = static_cast<int32_t>(setup.face_negative[f]);
            const int32_t fp = static_cast<int32_t>(setup.face_positive[f]);
            const vi touched = ((negative & fn) | (positive & fp)) == 0;
            twice |= once & touched;
            once |= touched;
            entry |= touched & (1 << (kClusterFacesShift + f));
            if (!setup.inside_allowed[f]) continue;
            const Vec3f& w = setup.rows[f].w;
            const Vec3f& wa = setup.w_abs[f];
            const vf centre = (w.x * cx + w.y * cy) + w.z * cz;
            const vf reach = (wa.x * hx + wa.y * hy) + wa.z * hz;
            within |= touched & ((positive & fn) == fn) & ((negative & fp) == fp) &
                      ((centre - reach) - 1e-5f * (setup.w_sum[f] * size) > setup.view->near);
        }
        entry |= within & ~twice & static_cast<int32_t>(kClusterInsideBit);
        const uint32_t count = end - first;
        const uint32_t valid = count >= uint32_t(kLanes) ? (1u << kLanes) - 1 : (1u << count) - 1;
        const uint32_t drawn = valid & simd::bitmask(once);
        simd::compress_store(reinterpret_cast<int32_t*>(visible + visible_count), drawn, entry);
        visible_count += static_cast<size_t>(std::popcount(drawn));
        stats.clusters_culled += static_cast<uint64_t>(std::popcount(valid & ~drawn));
    }
}

// Hierarchical culling: a node whose box lies outside every face is skipped whole; a leaf
// keeps the faces its box may touch. Each plane is tested against the box once, by its
// centre and half extent, 16 planes at a time: bit i of `negative` is set when the box lies
// strictly on the negative side of plane i, of `positive` strictly on the positive. Leaves the
// visible clusters' entries in scratch.visible_clusters and returns their count.
size_t cull_clusters(const RasterScene& scene, const ViewSetup& setup, RasterScratch& scratch,
                     RasterStats& stats) {
    std::vector<uint32_t>& visible = scratch.visible_clusters;
    if (visible.size() < scene.clusters.size() + kLanes)
        visible.resize(scene.clusters.size() + kLanes);
    size_t visible_count = 0;
    const ViewPlanes& planes = setup.planes;
    const int face_count = setup.view->face_count;
    auto is_leaf = [](const RasterNode& node) { return node.leaf; };
    walk_bvh(std::span<const RasterNode>(scene.nodes), is_leaf, [&](const RasterNode& node) {
        ++stats.nodes_visited;
        uint32_t touched = setup.all_faces;
        bool inside = false;
        if (setup.batched) {
            const Vec3f c = 0.5f * (node.lo + node.hi) - setup.eye;
            const Vec3f h = 0.5f * (node.hi - node.lo);
            uint32_t negative = 0, positive = 0;
            for (int k = 0; k < ViewSetup::kChunks; ++k) {
                const vf& nx = setup.pnx[k];
                const vf& ny = setup.pny[k];
                const vf& nz = setup.pnz[k];
                const vf dc = (nx * c.x + ny * c.y) + nz * c.z;
                const vf ax = nx < 0.0f ? -nx : nx;
                const vf ay = ny < 0.0f ? -ny : ny;
                const vf az = nz < 0.0f ? -nz : nz;
                // Rounded up generously: the test only ever keeps too much.
                const vf r = ((ax * h.x + ay * h.y) + az * h.z) * 1.0001f + 1e-30f;
                negative |= simd::bitmask(dc + r < 0.0f) << (k * kLanes);
                positive |= simd::bitmask(dc - r > 0.0f) << (k * kLanes);
            }
            for (int f = 0; f < face_count; ++f) {
                const uint32_t out =
                    (negative & setup.face_negative[f]) | (positive & setup.face_positive[f]);
                touched &= ~(static_cast<uint32_t>(out != 0) << f);
            }
            if (std::has_single_bit(touched)) {
                const int f = std::countr_zero(touched) % kMaxFaces;  // (% for the compiler)
                inside = setup.inside_allowed[f] &&
                         (positive & setup.face_negative[f]) == setup.face_negative[f] &&
                         (negative & setup.face_positive[f]) == setup.face_positive[f] &&
                         clearly_in_front(setup, f, c, h);
            }
        } else {
            uint64_t all = ~uint64_t{0};
            for (int c = 0; c < 8; ++c) {
                const Vec3f corner((c & 1) ? node.hi.x : node.lo.x, (c & 2) ? node.hi.y : node.lo.y,
                                   (c & 4) ? node.hi.z : node.lo.z);
                const Vec3f d = corner - setup.eye;
                all &= outcode(planes, glm::dot(setup.r0, d), glm::dot(setup.r1, d),
                               glm::dot(setup.r2, d));
            }
            touched = faces_touched(all, setup.faces, face_count);
        }
        if (touched == 0) {
            ++stats.clusters_culled;
            return BvhDescend::none();
        }
        if (inside) {
            for (uint32_t c = node.clusters_begin; c < node.clusters_end; ++c)
                visible[visible_count++] = c | (touched << kClusterFacesShift) | kClusterInsideBit;
        } else if (setup.batched && node.clusters_end - node.clusters_begin <= kFlatClusters) {
            test_clusters(scene, setup, node.clusters_begin, node.clusters_end, visible.data(),
                          visible_count, stats);
        } else if (node.leaf) {
            visible[visible_count++] = node.first | (touched << kClusterFacesShift);
        } else {
            return BvhDescend::both();
        }
        return BvhDescend::none();
    });
    return visible_count;
}

// The general path for triangle t in face f.
void draw_general(const RasterScene& scene, const ViewSetup& setup, const RasterCluster& cl,
                  uint32_t t, int f, std::span<RasterTarget> targets, RasterStats& stats) {
    const float* px = scene.vx.data() + cl.first_vertex;
    const float* py = scene.vy.data() + cl.first_vertex;
    const float* pz = scene.vz.data() + cl.first_vertex;
    Vec3f v[3];
    const uint32_t vi[3] = {scene.i0[t], scene.i1[t], scene.i2[t]};
    // Wholly outside the face's keep half-space, tested on the offsets to the eye rather than
    // in the face's coordinates: a face that sees a plane at a grazing angle (a plane window)
    // shears them so much that their rounding can move a surface just below the eye (its own)
    // to above it, where its clipped image covers the face.
    const Vec3f& keep = setup.keep[f];
    if (keep != Vec3f(0.0f)) {
        bool outside = true;
        for (int j = 0; j < 3 && outside; ++j) {
            const Vec3f d = (Vec3f(px[vi[j]], py[vi[j]], pz[vi[j]]) - setup.eye) - setup.eye_lo;
            outside = glm::dot(keep, d) < 0.0f;
        }
        if (outside) {
            ++stats.triangles_empty;
            return;
        }
    }
    for (int j = 0; j < 3; ++j) {
        face_point(setup.rows[f], setup.eye, setup.eye_lo, px[vi[j]], py[vi[j]], pz[vi[j]], v[j].x,
                   v[j].y, v[j].z);
    }
    draw_triangle(v, scene.id[t], setup.view->cull, setup.view->near, setup.faces[f], targets[f],
                  stats);
}

// A cluster in a view of more than 16 planes: each vertex is transformed into the local frame
// once, for one outcode against every plane, and each triangle is drawn the general way into
// the faces its vertices' codes do not rule out.
void draw_cluster_by_outcodes(const RasterScene& scene, const ViewSetup& setup,
                              const RasterCluster& cl, uint32_t cluster_faces,
                              std::span<RasterTarget> targets, RasterScratch& scratch,
                              RasterStats& stats) {
    const uint32_t nv = (cl.vertex_count + 15) & ~15u;
    const float* px = scene.vx.data() + cl.first_vertex;
    const float* py = scene.vy.data() + cl.first_vertex;
    const float* pz = scene.vz.data() + cl.first_vertex;
    std::vector<float>& lx = scratch.lx;
    std::vector<float>& ly = scratch.ly;
    std::vector<float>& lz = scratch.lz;
    if (lx.size() < nv) {
        lx.resize(nv);
        ly.resize(nv);
        lz.resize(nv);
        scratch.outcode.resize(nv);
    }
    const Vec3f &eye = setup.eye, &eye_lo = setup.eye_lo;
    const Vec3f &r0 = setup.r0, &r1 = setup.r1, &r2 = setup.r2;
    for (uint32_t i = 0; i < nv; ++i) {
        const float dx = (px[i] - eye.x) - eye_lo.x, dy = (py[i] - eye.y) - eye_lo.y,
                    dz = (pz[i] - eye.z) - eye_lo.z;
        lx[i] = (r0.x * dx + r0.y * dy) + r0.z * dz;
        ly[i] = (r1.x * dx + r1.y * dy) + r1.z * dz;
        lz[i] = (r2.x * dx + r2.y * dy) + r2.z * dz;
    }
    stats.vertices_transformed += cl.vertex_count;
    for (uint32_t i = 0; i < nv; ++i)
        scratch.outcode[i] = outcode(setup.planes, lx[i], ly[i], lz[i]);
    for (uint32_t k = 0; k < cl.triangle_count; ++k) {
        const uint32_t t = cl.first_triangle + k;
        const uint64_t code = scratch.outcode[scene.i0[t]] & scratch.outcode[scene.i1[t]] &
                              scratch.outcode[scene.i2[t]];
        const uint32_t touched =
            faces_touched(code, setup.faces, setup.view->face_count) & cluster_faces;
        if (touched == 0) ++stats.triangles_culled;
        for (uint32_t m = touched; m != 0; m &= m - 1) {
            ++stats.triangle_faces;
            draw_general(scene, setup, cl, t, std::countr_zero(m), targets, stats);
        }
    }
}

// Each face the cluster may touch gets its vertices projected once, straight from the scene's
// positions (face_point()): packed where the face allows it and every vertex lies in front of
// the near plane and within the face's guard band (draw_packed_cluster()), otherwise unpacked.
// A cluster not clearly in front of a face is not tried packed there. Returns the faces left
// for the unpacked way.
uint32_t draw_cluster_packed(const RasterScene& scene, const ViewSetup& setup,
                             const RasterCluster& cl, uint32_t cluster_faces, bool cluster_inside,
                             std::span<RasterTarget> targets, RasterScratch& scratch,
                             RasterStats& stats, DrawTotals& totals) {
    if (cl.vertex_count > kMaxClusterVertices) return cluster_faces;
    const MultiView& view = *setup.view;
    uint32_t unpacked_faces = cluster_faces;
    for (uint32_t fm = cluster_faces; fm != 0; fm &= fm - 1) {
        const int f = std::countr_zero(fm);
        if (!setup.packable[f]) continue;
        TriangleQueue& queue = scratch.queues[kMaxFaces + f];
        if (cluster_inside) {
            draw_packed_cluster<true>(scene, cl, setup.rows[f], setup.eye, setup.eye_lo,
                                      setup.faces[f], view, queue, targets[f], stats,
                                      totals.batch_counts);
        } else if (!clearly_in_front(setup, f, 0.5f * (cl.lo + cl.hi) - setup.eye,
                                     0.5f * (cl.hi - cl.lo)) ||
                   !draw_packed_cluster<false>(scene, cl, setup.rows[f], setup.eye, setup.eye_lo,
                                               setup.faces[f], view, queue, targets[f], stats,
                                               totals.batch_counts)) {
            continue;
        }
        totals.batch_faces += cl.triangle_count;
        ++stats.cluster_faces_packed;
        unpacked_faces &= ~(1u << f);
    }
    return unpacked_faces;
}

// The cluster in `unpacked_faces`: its vertices projected into each (with a 5-bit outcode
// each, unless the cluster lies inside its one face), then its triangles a batch of kLanes at
// a time, rejected where their three codes share a bit, culled and queued by cull_batch(),
// and those it hands back drawn the general way.
void draw_cluster_unpacked(const RasterScene& scene, const ViewSetup& setup,
                           const RasterCluster& cl, uint32_t cluster_faces, uint32_t unpacked_faces,
                           bool cluster_inside, std::span<RasterTarget> targets,
                           RasterScratch& scratch, RasterStats& stats, DrawTotals& totals) {
    const MultiView& view = *setup.view;
    const uint32_t nv = (cl.vertex_count + 15) & ~15u;
    const float* px = scene.vx.data() + cl.first_vertex;
    const float* py = scene.vy.data() + cl.first_vertex;
    const float* pz = scene.vz.data() + cl.first_vertex;
    for (uint32_t fm = unpacked_faces; fm != 0; fm &= fm - 1) {
        const int f = std::countr_zero(fm);
        if (cluster_inside) {
            project_vertices<true>(px, py, pz, nv, setup.rows[f], setup.eye, setup.eye_lo,
                                   setup.faces[f], view.near, scratch.projected[f]);
        } else {
            project_vertices(px, py, pz, nv, setup.rows[f], setup.eye, setup.eye_lo, setup.faces[f],
                             view.near, scratch.projected[f]);
        }
        stats.vertices_projected += cl.vertex_count;
    }
    // (Outcode-culled in every face, counted only where no face was drawn packed.)
    const uint32_t culled_lanes = unpacked_faces == cluster_faces ? ~0u : 0u;
    for (uint32_t t0 = 0; t0 < cl.triangle_count; t0 += kLanes) {
        Batch batch = cluster_batch(scene, cl, t0);
        const uint32_t first = batch.first;
        const uint32_t valid = batch.lanes;
        uint32_t any = 0;
        for (uint32_t fm = unpacked_faces; fm != 0; fm &= fm - 1) {
            const int f = std::countr_zero(fm);
            const int32_t* codes = scratch.projected[f].code.data();
            vi ca, cb, cc;
            if (cluster_inside) {
                ca = cb = cc = simd::splat(0);
            } else if (batch.small_table) {
                ca = simd::lookup64(codes, batch.a);
                cb = simd::lookup64(codes, batch.b);
                cc = simd::lookup64(codes, batch.c);
            } else {
                const uint32_t* table = reinterpret_cast<const uint32_t*>(codes);
                ca = simd::gather(table, batch.a);
                cb = simd::gather(table, batch.b);
                cc = simd::gather(table, batch.c);
            }
            batch.lanes = valid & simd::bitmask((ca & cb & cc & kOutside) == 0);
            batch.batchable = simd::bitmask(((ca | cb | cc) & kNotBatchable) == 0);
            if (batch.lanes == 0) continue;
            any |= batch.lanes;
            totals.batch_faces += static_cast<uint64_t>(std::popcount(batch.lanes));
            const uint32_t general =
                cull_batch(batch, scratch.projected[f], setup.faces[f], view.cull,
                           scratch.queues[f], targets[f], stats, totals.batch_counts);
            for (uint32_t m = general; m != 0; m &= m - 1)
                draw_general(scene, setup, cl, first + std::countr_zero(m), f, targets, stats);
        }
        totals.batch_culled += static_cast<uint64_t>(std::popcount(valid & ~any & culled_lanes));
    }
}

// Draws what each face's queues still hold, and adds the batched path's counters.
void flush_faces(const ViewSetup& setup, std::span<RasterTarget> targets, RasterScratch& scratch,
                 RasterStats& stats, const DrawTotals& totals) {
    for (int f = 0; f < setup.view->face_count; ++f) {
        flush_queue(scratch.queues[f], setup.faces[f], targets[f], stats);
        flush_queue(scratch.queues[kMaxFaces + f], setup.faces[f], targets[f], stats);
    }
    stats.triangle_faces += totals.batch_faces;
    stats.triangles_culled += totals.batch_culled;
    stats.triangles_empty += totals.batch_counts.empty;
    stats.triangles_facing_culled += totals.batch_counts.facing_culled;
}

}  // namespace

RasterScratch::RasterScratch()
    : projected(new ProjectedVertices[kMaxFaces]), queues(new TriangleQueue[2 * kMaxFaces]) {
    for (int f = 0; f < kMaxFaces; ++f)
        queues[kMaxFaces + f].packed = true;
}
RasterScratch::~RasterScratch() = default;
RasterScratch::RasterScratch(RasterScratch&&) noexcept = default;
RasterScratch& RasterScratch::operator=(RasterScratch&&) noexcept = default;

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
    ViewSetup setup;
    set_up_faces(view, targets, setup);
    if (scene.nodes.empty()) return;
    set_up_culling(scene, view, setup);
    const size_t visible_count = cull_clusters(scene, setup, scratch, stats);
    DrawTotals totals;
    for (size_t v = 0; v < visible_count; ++v) {
        const uint32_t entry = scratch.visible_clusters[v];
        const RasterCluster& cl = scene.clusters[entry & kClusterIndexMask];
        const uint32_t cluster_faces = (entry >> kClusterFacesShift) & kClusterFacesMask;
        const bool cluster_inside = (entry & kClusterInsideBit) != 0;
        stats.clusters_inside += cluster_inside;
        ++stats.clusters_drawn;
        stats.triangles_submitted += cl.triangle_count;
        if (!setup.batched) {
            draw_cluster_by_outcodes(scene, setup, cl, cluster_faces, targets, scratch, stats);
            continue;
        }
        const uint32_t unpacked_faces = draw_cluster_packed(
            scene, setup, cl, cluster_faces, cluster_inside, targets, scratch, stats, totals);
        if (unpacked_faces != 0) {
            draw_cluster_unpacked(scene, setup, cl, cluster_faces, unpacked_faces, cluster_inside,
                                  targets, scratch, stats, totals);
        }
    }
    flush_faces(setup, targets, scratch, stats, totals);
}

}  // namespace hcrt
