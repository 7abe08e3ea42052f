#include "core/bvh.h"

#include <algorithm>
#include <tuple>

#include "core/check.h"

namespace hcrt {
namespace {

struct BuildTask {
    uint32_t node;
    uint32_t begin;
    uint32_t end;
    int depth;
};

// Past this depth nodes are split at their median along their longest axis instead of by the
// SAH: each such split halves the count, so no tree is deeper than kSahDepthLimit + 32 levels,
// which keeps traversal stacks of kMaxBvhDepth entries sufficient for any 2^32 primitives.
constexpr int kSahDepthLimit = 64;
static_assert(kSahDepthLimit + 32 < kMaxBvhDepth);

struct Builder {
    std::span<const Aabb> bounds;
    std::vector<Vec3> centres;
    const BvhBuildParams& params;
    Bvh bvh;

    // Best SAH split of order[begin, end): (axis, bin boundary), or axis -1 for a leaf.
    std::pair<int, double> find_split(uint32_t begin, uint32_t end, const Aabb& node_bounds) {
        Aabb centroid_bounds;
        for (uint32_t i = begin; i < end; ++i)
            centroid_bounds.extend(centres[bvh.order[i]]);
        const uint32_t count = end - begin;
        double best_cost = kInfinity;
        int best_axis = -1;
        double best_split = 0.0;
        const int bins = params.bins;
        for (int axis = 0; axis < 3; ++axis) {
            const double lo = centroid_bounds.lo[axis], hi = centroid_bounds.hi[axis];
            if (!(hi > lo)) continue;
            std::vector<Aabb> bin_bounds(bins);
            std::vector<uint32_t> bin_count(bins, 0);
            const double scale = bins / (hi - lo);
            for (uint32_t i = begin; i < end; ++i) {
                const uint32_t p = bvh.order[i];
                const int b = std::min(bins - 1, static_cast<int>((centres[p][axis] - lo) * scale));
                bin_bounds[b].extend(bounds[p]);
                ++bin_count[b];
            }
            std::vector<double> right_area(bins, 0.0);
            std::vector<uint32_t> right_count(bins, 0);
            Aabb acc;
            uint32_t n = 0;
            for (int b = bins - 1; b > 0; --b) {
                acc.extend(bin_bounds[b]);
                n += bin_count[b];
                right_area[b] = acc.half_area();
                right_count[b] = n;
            }
            acc = Aabb{};
            n = 0;
            for (int b = 0; b < bins - 1; ++b) {
                acc.extend(bin_bounds[b]);
                n += bin_count[b];
                if (n == 0 || right_count[b + 1] == 0) continue;
                const double cost = acc.half_area() * n + right_area[b + 1] * right_count[b + 1];
                if (cost < best_cost) {
                    best_cost = cost;
                    best_axis = axis;
                    best_split = lo + (b + 1) / scale;
                }
            }
        }
        const double leaf_cost = static_cast<double>(count);
        const double area = node_bounds.half_area();
        if (best_axis >= 0 && area > 0.0) {
            const double split_cost = params.traversal_cost + best_cost / area;
            if (split_cost >= leaf_cost && count <= params.max_leaf_size) best_axis = -1;
        }
        return {best_axis, best_split};
    }

    void build() {
        const uint32_t n = static_cast<uint32_t>(bounds.size());
        bvh.order.resize(n);
        for (uint32_t i = 0; i < n; ++i)
            bvh.order[i] = i;
        centres.resize(n);
        for (uint32_t i = 0; i < n; ++i)
            centres[i] = bounds[i].centre();
        bvh.nodes.reserve(n > 0 ? 2 * n : 1);
        bvh.nodes.push_back(BvhNode{});
        if (n == 0) return;
        std::vector<BuildTask> stack{{0, 0, n, 0}};
        while (!stack.empty()) {
            const BuildTask task = stack.back();
            stack.pop_back();
            Aabb node_bounds;
            for (uint32_t i = task.begin; i < task.end; ++i)
                node_bounds.extend(bounds[bvh.order[i]]);
            bvh.nodes[task.node].bounds = node_bounds;
            const uint32_t count = task.end - task.begin;
            int axis = -1;
            double split = 0.0;
            if (count > params.min_leaf_size && task.depth < kSahDepthLimit)
                std::tie(axis, split) = find_split(task.begin, task.end, node_bounds);
            uint32_t mid = task.begin;
            if (task.depth >= kSahDepthLimit && count > params.max_leaf_size) {
                const Vec3 extent = node_bounds.hi - node_bounds.lo;
                const int longest = extent.x >= extent.y && extent.x >= extent.z ? 0
                                    : extent.y >= extent.z                       ? 1
                                                                                 : 2;
                mid = task.begin + count / 2;
                std::nth_element(bvh.order.begin() + task.begin, bvh.order.begin() + mid,
                                 bvh.order.begin() + task.end, [&](uint32_t a, uint32_t b) {
                                     return centres[a][longest] < centres[b][longest];
                                 });
            }
            if (axis >= 0) {
                auto it =
                    std::partition(bvh.order.begin() + task.begin, bvh.order.begin() + task.end,
                                   [&](uint32_t p) { return centres[p][axis] < split; });
                mid = static_cast<uint32_t>(it - bvh.order.begin());
            }
            if (axis < 0 && count > params.max_leaf_size && task.depth < kSahDepthLimit) {
                // All centroids coincide (or SAH found nothing): split the run in half.
                mid = task.begin + count / 2;
            }
            if (mid == task.begin || mid == task.end) {
                if (count > params.max_leaf_size) {
                    mid = task.begin + count / 2;
                } else {
                    bvh.nodes[task.node].first = task.begin;
                    bvh.nodes[task.node].count = count;
                    continue;
                }
            }
            const uint32_t left = static_cast<uint32_t>(bvh.nodes.size());
            bvh.nodes.push_back(BvhNode{});
            bvh.nodes.push_back(BvhNode{});
            bvh.nodes[task.node].first = left;
            bvh.nodes[task.node].count = 0;
            stack.push_back({left + 1, mid, task.end, task.depth + 1});
            stack.push_back({left, task.begin, mid, task.depth + 1});
        }
    }
};

}  // namespace

Bvh build_bvh(std::span<const Aabb> primitive_bounds, const BvhBuildParams& params) {
    HCRT_CHECK_GE(params.max_leaf_size, 1u);
    Builder builder{primitive_bounds, {}, params, {}};
    builder.build();
    return std::move(builder.bvh);
}

}  // namespace hcrt
