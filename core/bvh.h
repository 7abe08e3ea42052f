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

}  // namespace hcrt
