#pragma once
// Per-stage counters of the rasterizer. Each thread keeps its own and they are summed once at
// the end (never a shared atomic in the hot loop).

#include <cstdint>

namespace hcrt {

struct RasterStats {
    uint64_t views = 0;  // calls (a hemi-cube is one view of five faces)
    uint64_t faces = 0;
    uint64_t nodes_visited = 0;    // cluster-BVH nodes tested against the view
    uint64_t clusters_culled = 0;  // whole clusters (or subtrees' clusters) rejected
    uint64_t clusters_drawn = 0;
    uint64_t clusters_inside = 0;       // drawn ones seen whole inside one face: no outcode tests
    uint64_t cluster_faces_packed = 0;  // (cluster, face) pairs drawn with packed vertices
    uint64_t vertices_transformed = 0;  // into the local frame: views of over 16 planes only
    uint64_t vertices_projected = 0;    // (vertex, face) pairs of the batched path
    uint64_t triangles_submitted = 0;   // triangles of drawn clusters
    // Rejected by outcodes for every face (counted for clusters drawn unpacked in all their
    // faces: a packed face has no outcodes, and its triangles outside it count as empty).
    uint64_t triangles_culled = 0;
    uint64_t triangle_faces = 0;     // (triangle, face) pairs that passed the outcodes, or packed
    uint64_t triangles_clipped = 0;  // needed near-plane or guard-band clipping
    uint64_t triangles_facing_culled = 0;
    // Covering no pixel centre, or degenerate (except that with CullMode::none, degenerate
    // triangles of clusters inside a small face are set up, and draw nothing).
    uint64_t triangles_empty = 0;
    uint64_t triangles_setup = 0;  // set up and rasterized
    // (triangle, 8 x 8 tile) pairs that wrote a pixel; a triangle of at most 5 x 5 candidate
    // pixels (rasterized across lanes, not by tiles) counts once if it covers a pixel centre,
    // whether or not the depth test let it write.
    uint64_t tiles_touched = 0;
    uint64_t pixels_written = 0;

    RasterStats& operator+=(const RasterStats& o) {
        views += o.views;
        faces += o.faces;
        nodes_visited += o.nodes_visited;
        clusters_culled += o.clusters_culled;
        clusters_drawn += o.clusters_drawn;
        clusters_inside += o.clusters_inside;
        cluster_faces_packed += o.cluster_faces_packed;
        vertices_transformed += o.vertices_transformed;
        vertices_projected += o.vertices_projected;
        triangles_submitted += o.triangles_submitted;
        triangles_culled += o.triangles_culled;
        triangle_faces += o.triangle_faces;
        triangles_clipped += o.triangles_clipped;
        triangles_facing_culled += o.triangles_facing_culled;
        triangles_empty += o.triangles_empty;
        triangles_setup += o.triangles_setup;
        tiles_touched += o.tiles_touched;
        pixels_written += o.pixels_written;
        return *this;
    }
};

}  // namespace hcrt
