#pragma once
// A bounding-volume hierarchy over primitives given by their bounds (binned SAH build).
//
// Node layout: nodes[0] is the root; an inner node's children are nodes[first] and
// nodes[first + 1]; a leaf holds order[first .. first + count). The builder never makes a
// leaf larger than `max_leaf_size`; the rasterizer uses leaves of up to 64 triangles as its
// clusters, the ray caster leaves of a few.

#include <cstdint>
#include <span>
#include <vector>

#include "core/check.h"
#include "core/math.h"

namespace hcrt {

// No tree build_bvh makes is deeper than this (see bvh.cpp): a depth-first traversal's stack
// of kMaxBvhDepth entries cannot overflow.
inline constexpr int kMaxBvhDepth = 128;

struct BvhNode {
    Aabb bounds;
    uint32_t first = 0;
    uint32_t count = 0;  // 0 for an inner node
    bool is_leaf() const { return count > 0; }
};

struct Bvh {
    std::vector<BvhNode> nodes;
    std::vector<uint32_t> order;  // primitive indices, leaf by leaf
};

struct BvhBuildParams {
    uint32_t max_leaf_size = 4;
    uint32_t min_leaf_size = 1;  // a node this small or smaller is always a leaf
    int bins = 16;
    double traversal_cost = 1.0;  // relative to one primitive test
};

Bvh build_bvh(std::span<const Aabb> primitive_bounds, const BvhBuildParams& params);

// What a depth-first walk does after visiting a node: which of an inner node's children it
// descends into, and which of them first (at a leaf only `stop` counts); or it stops.
struct BvhDescend {
    bool first = false, second = false;  // nodes[node.first], nodes[node.first + 1]
    bool second_first = false;
    bool stop = false;

    static BvhDescend none() { return {}; }
    static BvhDescend both(bool second_first = false) { return {true, true, second_first, false}; }
    static BvhDescend halt() { return {false, false, false, true}; }
};

// Walks a tree laid out as build_bvh's (nodes[0] the root, an inner node's children at
// node.first and node.first + 1; `is_leaf(node)` says which nodes are leaves) depth first:
// visit(node) for each node reached from `root`, returning a BvhDescend. The stack needs one entry
// per level and one more, so kMaxBvhDepth entries hold any tree build_bvh makes, or any top part of
// one; deeper trees stop the program (HCRT_CHECK) rather than overflow it.
template <typename Node, typename IsLeaf, typename Visit>
void walk_bvh(std::span<const Node> nodes, IsLeaf&& is_leaf, Visit&& visit, uint32_t root = 0) {
    if (root >= nodes.size()) return;
    uint32_t stack[kMaxBvhDepth];
    int top = 0;
    stack[top++] = root;
    while (top > 0) {
        const Node& node = nodes[stack[--top]];
        const BvhDescend d = visit(node);
        if (d.stop) return;
        if (is_leaf(node) || !(d.first || d.second)) continue;
        HCRT_CHECK_LE(top + 2, kMaxBvhDepth);
        const uint32_t visited_first = d.second_first ? node.first + 1 : node.first;
        const uint32_t visited_second = d.second_first ? node.first : node.first + 1;
        if (d.second_first ? d.first : d.second) stack[top++] = visited_second;
        if (d.second_first ? d.second : d.first) stack[top++] = visited_first;
    }
}

// The same over a Bvh.
template <typename Visit>
void walk_bvh(const Bvh& bvh, Visit&& visit) {
    walk_bvh(
        std::span<const BvhNode>(bvh.nodes), [](const BvhNode& n) { return n.is_leaf(); }, visit);
}

}  // namespace hcrt
