#include "raster/raster_scene.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "core/bvh.h"
#include "core/check.h"

namespace hcrt {
namespace {

// Rounds a bound outward so that the float box contains the double one.
Vec3f round_down(const Vec3& v) {
    Vec3f f(v);
    for (int a = 0; a < 3; ++a) {
        if (through_float(v[a]) > v[a]) f[a] = std::nextafter(f[a], -INFINITY);
    }
    return f;
}
Vec3f round_up(const Vec3& v) {
    Vec3f f(v);
    for (int a = 0; a < 3; ++a) {
        if (through_float(v[a]) < v[a]) f[a] = std::nextafter(f[a], INFINITY);
    }
    return f;
}

// Vertices are shared by position: the scene model keeps a copy per polygon.
struct PositionHash {
    size_t operator()(const Vec3& p) const {
        return std::hash<double>()(p.x) ^ (std::hash<double>()(p.y) * 31) ^
               (std::hash<double>()(p.z) * 1000003);
    }
};

// Stage 1: the cluster hierarchy. A fine SAH hierarchy over the triangles (bounds relative to
// `centre`), cut where subtrees first hold at most kMaxClusterTriangles triangles and
// kMaxClusterVertices distinct positions: the cut's subtrees are the clusters (leaves of the
// result; mostly 32 to 64 triangles, all close together), the part above it their hierarchy.
Bvh cluster_hierarchy(std::span<const Vec3> positions,
                      std::span<const std::array<uint32_t, 3>> triangles, const Vec3& centre) {
    std::vector<Aabb> bounds(triangles.size());
    for (size_t t = 0; t < triangles.size(); ++t) {
        for (uint32_t v : triangles[t])
            bounds[t].extend(positions[v] - centre);
    }
    const Bvh fine = build_bvh(bounds, BvhBuildParams{.max_leaf_size = 4});
    std::vector<uint32_t> subtree_count(fine.nodes.size(), 0);
    for (size_t n = fine.nodes.size(); n-- > 0;) {
        const BvhNode& node = fine.nodes[n];
        subtree_count[n] =
            node.is_leaf() ? node.count : subtree_count[node.first] + subtree_count[node.first + 1];
    }
    Bvh bvh;
    bvh.order = fine.order;
    // Children are always stored after their parent, so one pass in order rebuilds the top.
    std::vector<std::pair<uint32_t, uint32_t>> stack{{0u, 0u}};  // (fine node, new node)
    bvh.nodes.push_back(BvhNode{});
    std::unordered_set<Vec3, PositionHash> seen;
    auto distinct_positions = [&](const std::vector<uint32_t>& order, uint32_t lo, uint32_t hi) {
        seen.clear();
        for (uint32_t k = lo; k < hi; ++k)
            for (uint32_t v : triangles[order[k]])
                seen.insert(positions[v]);
        return seen.size();
    };
    while (!stack.empty()) {
        const auto [fn, nn] = stack.back();
        stack.pop_back();
        const BvhNode& node = fine.nodes[fn];
        bvh.nodes[nn].bounds = node.bounds;
        if (subtree_count[fn] <= kMaxClusterTriangles || node.is_leaf()) {
            // The subtree's triangles are contiguous in `order`: find the run.
            uint32_t lo = UINT32_MAX, hi = 0;
            walk_bvh(
                std::span<const BvhNode>(fine.nodes), [](const BvhNode& w) { return w.is_leaf(); },
                [&](const BvhNode& w) {
                    if (w.is_leaf()) {
                        lo = std::min(lo, w.first);
                        hi = std::max(hi, w.first + w.count);
                    }
                    return BvhDescend::both();
                },
                fn);
            // A cluster keeps its vertices in one 64-entry table (vector lookups, not
            // gathers): a subtree with more distinct positions is cut further.
            if (node.is_leaf() || distinct_positions(fine.order, lo, hi) <= kMaxClusterVertices) {
                bvh.nodes[nn].first = lo;
                bvh.nodes[nn].count = hi - lo;
                continue;
            }
        }
        const uint32_t left = static_cast<uint32_t>(bvh.nodes.size());
        bvh.nodes.push_back(BvhNode{});
        bvh.nodes.push_back(BvhNode{});
        bvh.nodes[nn].first = left;
        bvh.nodes[nn].count = 0;
        stack.push_back({node.first + 1, left + 1});
        stack.push_back({node.first, left});
    }
    return bvh;
}

// Stage 2: each leaf of the hierarchy becomes a cluster, in hierarchy order: its triangles'
// vertices shared by position in a table of its own (padded to 16), its triangles as indices
// into that table, its rounded-out bounds. Returns each node's cluster (-1 for inner nodes).
std::vector<int> make_clusters(const Bvh& bvh, std::span<const Vec3> positions,
                               std::span<const std::array<uint32_t, 3>> triangles,
                               std::span<const uint32_t> ids, RasterScene& rs) {
    std::vector<int> cluster_of_node(bvh.nodes.size(), -1);
    std::unordered_map<Vec3, uint8_t, PositionHash> local;
    for (size_t n = 0; n < bvh.nodes.size(); ++n) {
        const BvhNode& node = bvh.nodes[n];
        if (!node.is_leaf()) continue;
        RasterCluster c;
        c.first_vertex = static_cast<uint32_t>(rs.vx.size());
        c.first_triangle = static_cast<uint32_t>(rs.id.size());
        local.clear();
        Aabb box;
        for (uint32_t k = node.first; k < node.first + node.count; ++k) {
            const uint32_t t = bvh.order[k];
            uint8_t idx[3];
            for (int j = 0; j < 3; ++j) {
                const Vec3& world = positions[triangles[t][j]];
                auto it = local.find(world);
                if (it == local.end()) {
                    HCRT_CHECK_LT(local.size(), kMaxClusterVertices);  // (the cut above sees to it)
                    it = local.emplace(world, static_cast<uint8_t>(local.size())).first;
                    const Vec3 p = world - rs.centre;
                    rs.vx.push_back(static_cast<float>(p.x));
                    rs.vy.push_back(static_cast<float>(p.y));
                    rs.vz.push_back(static_cast<float>(p.z));
                    box.extend(Vec3(through_float(p.x), through_float(p.y), through_float(p.z)));
                }
                idx[j] = it->second;
            }
            rs.i0.push_back(idx[0]);
            rs.i1.push_back(idx[1]);
            rs.i2.push_back(idx[2]);
            rs.id.push_back(ids[t]);
        }
        c.vertex_count = static_cast<uint32_t>(rs.vx.size()) - c.first_vertex;
        c.triangle_count = node.count;
        // Pad the vertex run to a multiple of 16 so vertex loops need no tail.
        while ((rs.vx.size() - c.first_vertex) % 16 != 0) {
            rs.vx.push_back(rs.vx.back());
            rs.vy.push_back(rs.vy.back());
            rs.vz.push_back(rs.vz.back());
        }
        c.lo = round_down(box.lo);
        c.hi = round_up(box.hi);
        cluster_of_node[n] = static_cast<int>(rs.clusters.size());
        rs.clusters.push_back(c);
    }
    return cluster_of_node;
}

// Stage 3: the clusters' centres and half sizes as arrays for the flat SIMD cluster tests, and
// the padding that lets batched loads read kLanes entries past the last cluster or triangle.
void pad_for_batches(RasterScene& rs) {
    for (std::vector<float>* a : {&rs.cluster_cx, &rs.cluster_cy, &rs.cluster_cz, &rs.cluster_hx,
                                  &rs.cluster_hy, &rs.cluster_hz})
        a->reserve(rs.clusters.size() + kTrianglePadding);
    for (std::vector<uint8_t>* a : {&rs.i0, &rs.i1, &rs.i2})
        a->reserve(a->size() + kTrianglePadding);
    rs.id.reserve(rs.id.size() + kTrianglePadding);
    for (const RasterCluster& c : rs.clusters) {
        const Vec3f centre = 0.5f * (c.lo + c.hi), half = 0.5f * (c.hi - c.lo);
        rs.cluster_cx.push_back(centre.x);
        rs.cluster_cy.push_back(centre.y);
        rs.cluster_cz.push_back(centre.z);
        rs.cluster_hx.push_back(half.x);
        rs.cluster_hy.push_back(half.y);
        rs.cluster_hz.push_back(half.z);
    }
    for (int k = 0; k < kTrianglePadding; ++k) {
        for (std::vector<float>* a : {&rs.cluster_cx, &rs.cluster_cy, &rs.cluster_cz,
                                      &rs.cluster_hx, &rs.cluster_hy, &rs.cluster_hz})
            a->push_back(0.0f);
    }
    // Batched loads read a vector of triangles' indices and IDs at a time (kLanes, at most
    // kTrianglePadding): pad past the last cluster.
    rs.triangles = rs.id.size();
    for (int k = 0; k < kTrianglePadding; ++k) {
        rs.i0.push_back(0);
        rs.i1.push_back(0);
        rs.i2.push_back(0);
        rs.id.push_back(0);
    }
}

// Stage 4: the hierarchy's nodes (rounded-out bounds; a leaf names its cluster) and the run of
// clusters under each node.
void make_nodes(const Bvh& bvh, const std::vector<int>& cluster_of_node, RasterScene& rs) {
    rs.nodes.resize(bvh.nodes.size());
    for (size_t n = 0; n < bvh.nodes.size(); ++n) {
        const BvhNode& node = bvh.nodes[n];
        RasterNode& out = rs.nodes[n];
        if (node.bounds.empty()) {
            out.lo = out.hi = Vec3f(0.0f);
        } else {
            out.lo = round_down(node.bounds.lo);
            out.hi = round_up(node.bounds.hi);
        }
        out.leaf = node.is_leaf();
        out.first = out.leaf ? static_cast<uint32_t>(cluster_of_node[n]) : node.first;
    }
    HCRT_CHECK_LT(rs.clusters.size(), kMaxClusters);  // the rasterizer's cluster entries
    // Children come after their parent, so one backward pass gives every subtree's clusters.
    for (size_t n = rs.nodes.size(); n-- > 0;) {
        RasterNode& node = rs.nodes[n];
        if (node.leaf) {
            node.clusters_begin = node.first;
            node.clusters_end = node.first + 1;
        } else {
            const RasterNode& a = rs.nodes[node.first];
            const RasterNode& b = rs.nodes[node.first + 1];
            node.clusters_begin = std::min(a.clusters_begin, b.clusters_begin);
            node.clusters_end = std::max(a.clusters_end, b.clusters_end);
            HCRT_CHECK_EQ(
                node.clusters_end - node.clusters_begin,
                (a.clusters_end - a.clusters_begin) + (b.clusters_end - b.clusters_begin));
        }
    }
}

}  // namespace

RasterScene make_raster_scene(std::span<const Vec3> positions,
                              std::span<const std::array<uint32_t, 3>> triangles,
                              std::span<const uint32_t> ids) {
    HCRT_CHECK_EQ(triangles.size(), ids.size());
    RasterScene rs;
    Aabb all;
    for (const Vec3& p : positions)
        all.extend(p);
    rs.centre = all.empty() ? Vec3(0.0) : all.centre();
    const Bvh bvh = cluster_hierarchy(positions, triangles, rs.centre);
    const std::vector<int> cluster_of_node = make_clusters(bvh, positions, triangles, ids, rs);
    pad_for_batches(rs);
    make_nodes(bvh, cluster_of_node, rs);
    if (triangles.empty()) rs.nodes.clear();
    return rs;
}

RasterScene make_raster_subscene(const RasterScene& parent, std::span<const uint32_t> triangles) {
    RasterScene rs;
    rs.centre = parent.centre;
    // The parent cluster of each triangle (clusters hold ascending runs of triangles).
    auto cluster_of = [&](uint32_t t) {
        const auto it = std::upper_bound(
            parent.clusters.begin(), parent.clusters.end(), t,
            [](uint32_t v, const RasterCluster& c) { return v < c.first_triangle; });
        return static_cast<uint32_t>(it - parent.clusters.begin()) - 1;
    };
    // (Room for one cluster's padding; more clusters grow the arrays.)
    for (LineVector<float>* a : {&rs.vx, &rs.vy, &rs.vz})
        a->reserve(3 * triangles.size() + 16);
    for (std::vector<uint8_t>* a : {&rs.i0, &rs.i1, &rs.i2})
        a->reserve(triangles.size() + kTrianglePadding);
    rs.id.reserve(triangles.size() + kTrianglePadding);
    std::array<int, kMaxClusterVertices> local;  // parent cluster-local vertex -> new index
    uint32_t current = UINT32_MAX;               // the parent cluster `local` maps
    auto close_cluster = [&] {
        if (rs.clusters.empty()) return;
        RasterCluster& c = rs.clusters.back();
        c.vertex_count = static_cast<uint32_t>(rs.vx.size()) - c.first_vertex;
        c.triangle_count = static_cast<uint32_t>(rs.id.size()) - c.first_triangle;
        c.lo = Vec3f(INFINITY);
        c.hi = Vec3f(-INFINITY);
        for (uint32_t v = c.first_vertex; v < c.first_vertex + c.vertex_count; ++v) {
            const Vec3f p(rs.vx[v], rs.vy[v], rs.vz[v]);
            c.lo = glm::min(c.lo, p);
            c.hi = glm::max(c.hi, p);
        }
        while ((rs.vx.size() - c.first_vertex) % 16 != 0) {
            rs.vx.push_back(rs.vx.back());
            rs.vy.push_back(rs.vy.back());
            rs.vz.push_back(rs.vz.back());
        }
    };
    for (size_t k = 0; k < triangles.size(); ++k) {
        const uint32_t t = triangles[k];
        HCRT_CHECK_LT(t, parent.triangle_count());
        HCRT_CHECK(k == 0 || triangles[k - 1] < t);
        const uint32_t pc = cluster_of(t);
        const RasterCluster& from = parent.clusters[pc];
        const uint8_t corners[3] = {parent.i0[t], parent.i1[t], parent.i2[t]};
        int fresh = 0;  // vertices this triangle adds to the open cluster
        if (pc == current) {
            for (uint8_t v : corners)
                fresh += local[v] < 0;
        }
        const bool full =
            rs.clusters.empty() ||
            rs.id.size() - rs.clusters.back().first_triangle >= kMaxClusterTriangles ||
            rs.vx.size() - rs.clusters.back().first_vertex + (pc == current ? fresh : 3) >
                kMaxClusterVertices;
        if (full) {
            close_cluster();
            RasterCluster c;
            c.first_vertex = static_cast<uint32_t>(rs.vx.size());
            c.first_triangle = static_cast<uint32_t>(rs.id.size());
            rs.clusters.push_back(c);
            current = UINT32_MAX;
        }
        if (pc != current) {
            local.fill(-1);
            current = pc;
        }
        uint8_t idx[3];
        for (int j = 0; j < 3; ++j) {
            int& l = local[corners[j]];
            if (l < 0) {
                l = static_cast<int>(rs.vx.size() - rs.clusters.back().first_vertex);
                const uint32_t v = from.first_vertex + corners[j];
                rs.vx.push_back(parent.vx[v]);
                rs.vy.push_back(parent.vy[v]);
                rs.vz.push_back(parent.vz[v]);
            }
            idx[j] = static_cast<uint8_t>(l);
        }
        rs.i0.push_back(idx[0]);
        rs.i1.push_back(idx[1]);
        rs.i2.push_back(idx[2]);
        rs.id.push_back(parent.id[t]);
    }
    close_cluster();
    pad_for_batches(rs);
    if (rs.clusters.empty()) return rs;
    // A balanced hierarchy over the clusters in order: node [b, e) splits at its middle; a
    // node's children are stored together, after it.
    struct Range {
        uint32_t node, b, e;
    };
    rs.nodes.resize(1);
    std::vector<Range> stack{{0, 0, static_cast<uint32_t>(rs.clusters.size())}};
    while (!stack.empty()) {
        const Range r = stack.back();
        stack.pop_back();
        RasterNode& node = rs.nodes[r.node];
        node.lo = Vec3f(INFINITY);
        node.hi = Vec3f(-INFINITY);
        for (uint32_t c = r.b; c < r.e; ++c) {
            node.lo = glm::min(node.lo, rs.clusters[c].lo);
            node.hi = glm::max(node.hi, rs.clusters[c].hi);
        }
        node.clusters_begin = r.b;
        node.clusters_end = r.e;
        node.leaf = r.e - r.b == 1;
        if (node.leaf) {
            node.first = r.b;
            continue;
        }
        const uint32_t left = static_cast<uint32_t>(rs.nodes.size());
        node.first = left;
        const uint32_t mid = r.b + (r.e - r.b) / 2;
        rs.nodes.resize(rs.nodes.size() + 2);
        stack.push_back({left, r.b, mid});
        stack.push_back({left + 1, mid, r.e});
    }
    return rs;
}

RasterScene make_raster_scene(const Scene& scene, std::span<const uint32_t> id_of_polygon) {
    std::vector<std::array<uint32_t, 3>> tris(scene.triangles.size());
    std::vector<uint32_t> ids(scene.triangles.size());
    for (size_t t = 0; t < scene.triangles.size(); ++t) {
        tris[t] = scene.triangles[t].v;
        const uint32_t p = scene.triangles[t].polygon;
        ids[t] = id_of_polygon.empty() ? p : id_of_polygon[p];
    }
    return make_raster_scene(scene.positions, tris, ids);
}

RasterScene make_triangle_raster_scene(const Scene& scene) {
    HCRT_CHECK_LT(scene.triangles.size(), size_t{1} << 31);  // (IDs are stored shifted by 1)
    std::vector<std::array<uint32_t, 3>> tris(scene.triangles.size());
    std::vector<uint32_t> ids(scene.triangles.size());
    for (size_t t = 0; t < scene.triangles.size(); ++t) {
        tris[t] = scene.triangles[t].v;
        ids[t] = static_cast<uint32_t>(t);
    }
    return make_raster_scene(scene.positions, tris, ids);
}

RasterScene remap_raster_ids(const RasterScene& scene, std::span<const uint32_t> id_of) {
    RasterScene out = scene;
    for (size_t t = 0; t < scene.triangles; ++t) {
        HCRT_CHECK_LT(scene.id[t], id_of.size());
        out.id[t] = id_of[scene.id[t]];
    }
    return out;
}

}  // namespace hcrt
