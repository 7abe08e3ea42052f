#pragma once
// The rasterizer's copy of the scene: triangles in clusters, float, structure of arrays.
//
// Triangles are grouped into clusters of at most 64 that sit close together (the leaves of a
// SAH BVH); each cluster has its own de-duplicated vertex run, so a hemi-cube transforms each
// vertex once and reads a cluster's data contiguously. The BVH over the clusters lets a view
// cull whole clusters (hierarchical culling).
//
// Coordinates are float, relative to `centre` (the scene's bounding-box centre) so that float
// precision follows the scene's size, not its distance from the world origin. Each triangle
// carries the ID an item buffer stores for it (the polygon index).

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/math.h"
#include "core/scene/scene.h"
#include "raster/line_vector.h"

namespace hcrt {

inline constexpr uint32_t kMaxClusterTriangles = 64;
// A cluster's vertices fit one 64-entry table (vector lookups by permutes, not gathers).
inline constexpr uint32_t kMaxClusterVertices = 64;
// Per-triangle arrays run this far past the last triangle, so 16-wide loads never leave them.
inline constexpr int kTrianglePadding = 16;

// A visible-cluster entry, one uint32_t as the rasterizer's culling writes it: the cluster's
// index in the low kClusterFacesShift bits, the hemi-cube faces it may touch above them (one
// bit per face), and in the top bit whether it lies wholly inside one face. The scene builder
// keeps the cluster count within kMaxClusters so that every index fits.
inline constexpr int kClusterFacesShift = 26;
inline constexpr uint32_t kClusterIndexMask = (1u << kClusterFacesShift) - 1;
inline constexpr uint32_t kClusterFacesMask = 31;  // five faces
inline constexpr uint32_t kClusterInsideBit = 1u << 31;
inline constexpr size_t kMaxClusters = size_t{1} << kClusterFacesShift;
static_assert(kClusterFacesShift + 5 == 31, "the faces' bits sit between the index and bit 31");

struct RasterCluster {
    Vec3f lo{0.0f}, hi{0.0f};   // bounds, relative to the scene centre
    uint32_t first_vertex = 0;  // into vx/vy/vz; runs are padded to a multiple of 16
    uint32_t vertex_count = 0;
    uint32_t first_triangle = 0;  // into i0/i1/i2/id
    uint32_t triangle_count = 0;
};

struct RasterNode {
    Vec3f lo{0.0f}, hi{0.0f};
    uint32_t first = 0;  // inner: children first, first + 1; leaf: the cluster index
    // The clusters of the subtree, which are numbered contiguously: a view that sees the whole
    // node inside one face takes them without visiting the subtree.
    uint32_t clusters_begin = 0, clusters_end = 0;
    bool leaf = false;
};

struct RasterScene {
    Vec3 centre{0.0};
    LineVector<float> vx, vy, vz;     // (cluster runs start on cache lines: 16 floats each)
    std::vector<uint8_t> i0, i1, i2;  // cluster-local vertex indices, padded
    std::vector<uint32_t> id;         // per triangle, padded
    size_t triangles = 0;
    std::vector<RasterCluster> clusters;
    // Each cluster's box as centre and half extent, 0.5 (lo + hi) and 0.5 (hi - lo) in float,
    // one array per coordinate (SIMD over clusters), padded by kTrianglePadding entries.
    std::vector<float> cluster_cx, cluster_cy, cluster_cz, cluster_hx, cluster_hy, cluster_hz;
    std::vector<RasterNode> nodes;  // BVH over clusters, nodes[0] the root
    size_t triangle_count() const { return triangles; }
    size_t vertex_count() const { return vx.size(); }
};

// From a loaded scene: every triangle, with its polygon index as ID, or with id_of_polygon[p]
// for polygon p when given.
RasterScene make_raster_scene(const Scene& scene, std::span<const uint32_t> id_of_polygon = {});
// The same, with each triangle's own index in scene.triangles as its ID.
RasterScene make_triangle_raster_scene(const Scene& scene);

// `scene` with every triangle's ID replaced by id_of[its ID]: the same triangles, clusters and
// float vertices, so that each triangle rasterizes exactly as it does in `scene`.
RasterScene remap_raster_ids(const RasterScene& scene, std::span<const uint32_t> id_of);

// The triangles `triangles` (indices into `parent`'s per-triangle arrays, ascending) as a scene
// of their own: the parent's centre and float vertices, bit for bit, so that each triangle
// rasterizes exactly as it does in the parent; clusters are runs of the parent's, at most
// kMaxClusterTriangles triangles and kMaxClusterVertices vertices each, under a balanced
// hierarchy.
RasterScene make_raster_subscene(const RasterScene& parent, std::span<const uint32_t> triangles);

// From raw triangles (tests, benchmarks).
RasterScene make_raster_scene(std::span<const Vec3> positions,
                              std::span<const std::array<uint32_t, 3>> triangles,
                              std::span<const uint32_t> ids);

}  // namespace hcrt
