#pragma once
// The tile rasterizer: hcrt's visible-surface processor.
//
// For every face of a view it writes, per pixel, the stored ID (see raster/target.h) and depth
// of the nearest triangle whose interior covers the pixel's centre. Coverage is exact: vertices
// are snapped to 1/256 pixel, edge functions are evaluated in integers, and a top-left style
// rule gives a pixel centre on an edge shared by two triangles to exactly one of them, so
// meshes are watertight. Triangles crossing the near plane or leaving a +-16384-pixel guard
// band are clipped in homogeneous space (double precision). Depth ties go to the smaller
// stored ID.
//
// Pipeline per view: cull cluster-BVH nodes against all faces with one set of plane tests (a
// node seen whole inside one face hands over all its clusters untested; a subtree of at most
// 32 clusters has its clusters tested flat, a vector of them at a time); per face a visible
// cluster may touch, project its vertices (with a 5-bit outcode each) and reject triangles
// whose three codes share a bit (clusters inside the face skip this); set up the rest (clip,
// snap, edges, depth plane) and rasterize them over 8 x 8 tiles, SIMD over pixels, a run of
// triangles in one tile with that tile in registers. A cluster in a face of at most 96 x 96
// pixels whose vertices all project within a guard band around that face (most, in a large
// scene) keeps its projected vertices packed (x | y << 16) for one lookup and a 16-bit box
// test per triangle, with no outcodes. The transform into the view's local
// frame is composed into each face's rows once per view, so a vertex goes from the scene to a
// face in one 3 x 3 product and has no transform of its own. (Views of more than 16 distinct
// planes transform each vertex into the local frame once, for one shared outcode per vertex
// that classifies a triangle against every face.)

#include <memory>
#include <span>
#include <vector>

#include "raster/raster_scene.h"
#include "raster/stats.h"
#include "raster/target.h"
#include "raster/view.h"

namespace hcrt {

namespace detail {
struct ProjectedVertices;
struct TriangleQueue;
}  // namespace detail

// Reusable per-thread memory, so that a view allocates nothing once warm.
struct RasterScratch {
    RasterScratch();
    ~RasterScratch();
    RasterScratch(RasterScratch&&) noexcept;
    RasterScratch& operator=(RasterScratch&&) noexcept;
    std::vector<float> lx, ly, lz;  // local coordinates of a cluster's vertices (unbatched)
    std::vector<uint64_t> outcode;  // per vertex
    std::vector<uint32_t> visible_clusters;
    std::unique_ptr<detail::ProjectedVertices[]> projected;  // per face
    std::unique_ptr<detail::TriangleQueue[]> queues;         // per face; then packed ones
};

inline constexpr int kSubpixelBits = 8;

// Rasterizes `scene` into targets[0 .. view.face_count), which are resized and cleared.
void rasterize(const RasterScene& scene, const MultiView& view, std::span<RasterTarget> targets,
               RasterScratch& scratch, RasterStats& stats);

// Rasterizes triangles given directly in one face's homogeneous coordinates (X, Y, W) into an
// already sized target, without clearing it: the rasterizer's core, for tests and benchmarks.
struct HomogeneousTriangle {
    Vec3f v[3];  // (X, Y, W) each
    uint32_t id = 0;
};
void rasterize_triangles(std::span<const HomogeneousTriangle> triangles, const FaceView& face,
                         float near, CullMode cull, RasterTarget& target, RasterStats& stats);

}  // namespace hcrt
