#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>
#include <vector>

#include "core/bvh.h"
#include "core/random.h"
#include "core/scene/ray_caster.h"
#include "core/scene/scene.h"

using namespace hcrt;

namespace {

Scene random_triangle_soup(int count, uint64_t seed) {
    Scene scene;
    scene.materials.push_back(Material{.name = "m", .diffuse = Rgb(0.5)});
    scene.objects.push_back(Object{});
    Rng rng(seed);
    for (int i = 0; i < count; ++i) {
        const Vec3 c(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
        std::vector<Vec3> tri;
        for (int k = 0; k < 3; ++k)
            tri.push_back(c + Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
        add_polygon(scene, 0, 0, SurfacePart::plane, tri);
    }
    finish_scene(scene);
    return scene;
}

// `count` cubes of side `side` at random places in the unit cube.
std::vector<Aabb> random_boxes(int count, double side, uint64_t seed) {
    Rng rng(seed);
    std::vector<Aabb> boxes(static_cast<size_t>(count));
    for (auto& b : boxes) {
        const Vec3 c(rng.uniform(), rng.uniform(), rng.uniform());
        b.extend(c);
        b.extend(c + Vec3(side));
    }
    return boxes;
}

}  // namespace

TEST_CASE("BVH leaves hold every primitive once and respect the leaf size") {
    const std::vector<Aabb> boxes = random_boxes(1000, 0.01, 3);
    const Bvh bvh = build_bvh(boxes, BvhBuildParams{.max_leaf_size = 8});
    std::multiset<uint32_t> seen;
    for (const BvhNode& n : bvh.nodes) {
        if (!n.is_leaf()) continue;
        CHECK(n.count <= 8u);
        for (uint32_t i = n.first; i < n.first + n.count; ++i) {
            seen.insert(bvh.order[i]);
            const Aabb& b = boxes[bvh.order[i]];
            for (int a = 0; a < 3; ++a) {
                CHECK(n.bounds.lo[a] <= b.lo[a]);
                CHECK(n.bounds.hi[a] >= b.hi[a]);
            }
        }
    }
    CHECK(seen.size() == boxes.size());
    CHECK(std::set<uint32_t>(seen.begin(), seen.end()).size() == boxes.size());
}

TEST_CASE("BVH leaves stay bounded when all centroids coincide") {
    std::vector<Aabb> boxes(100);
    for (auto& b : boxes) {
        b.extend(Vec3(0));
        b.extend(Vec3(1));
    }
    const Bvh bvh = build_bvh(boxes, BvhBuildParams{.max_leaf_size = 4});
    size_t total = 0;
    for (const BvhNode& n : bvh.nodes) {
        if (n.is_leaf()) {
            CHECK(n.count <= 4u);
            total += n.count;
        }
    }
    CHECK(total == 100);
}

TEST_CASE("ray caster agrees with brute force on a random soup") {
    const Scene scene = random_triangle_soup(500, 11);
    const RayCaster caster(scene);
    Rng rng(5);
    int hits = 0;
    for (int i = 0; i < 2000; ++i) {
        Ray ray{Vec3(rng.uniform(-8, 8), rng.uniform(-8, 8), -12.0),
                glm::normalize(Vec3(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), 1.0))};
        const auto a = caster.closest_hit(ray, 0.0, kInfinity);
        const auto b = brute_force_closest_hit(scene, ray, 0.0, kInfinity);
        REQUIRE(a.has_value() == b.has_value());
        if (a) {
            ++hits;
            CHECK(a->t == b->t);
            CHECK(a->polygon == b->polygon);
            CHECK(caster.any_hit(ray, 0.0, a->t * 1.000001));
            CHECK_FALSE(caster.any_hit(ray, 0.0, a->t * 0.999999));
        }
    }
    CHECK(hits > 200);
}

TEST_CASE("no BVH is deeper than kMaxBvhDepth, so traversal stacks cannot overflow") {
    // Boxes at x = 2^-k crowd towards 0: the SAH's bins split off a few at a time and,
    // unbounded, build a tree about a quarter as deep as it is wide (250 levels here).
    std::vector<Aabb> boxes;
    for (int k = 0; k < 1000; ++k) {
        const double x = std::ldexp(1.0, -k);
        Aabb b;
        b.extend(Vec3(x, 0, 0));
        b.extend(Vec3(x * 1.0001, 1e-3, 1e-3));
        boxes.push_back(b);
    }
    const Bvh bvh = build_bvh(boxes, BvhBuildParams{});
    int deepest = 0;
    std::vector<std::pair<uint32_t, int>> todo{{0, 0}};
    std::vector<int> seen(boxes.size(), 0);
    while (!todo.empty()) {
        const auto [n, depth] = todo.back();
        todo.pop_back();
        deepest = std::max(deepest, depth);
        const BvhNode& node = bvh.nodes[n];
        if (node.is_leaf()) {
            for (uint32_t i = node.first; i < node.first + node.count; ++i)
                ++seen[bvh.order[i]];
        } else {
            todo.push_back({node.first, depth + 1});
            todo.push_back({node.first + 1, depth + 1});
        }
    }
    CHECK_MESSAGE(deepest < kMaxBvhDepth, deepest);
    CHECK(std::count(seen.begin(), seen.end(), 1) == static_cast<long>(boxes.size()));
}

TEST_CASE("walk_bvh visits every leaf once, in the order asked, and stops when told") {
    const std::vector<Aabb> boxes = random_boxes(500, 0.02, 11);
    const Bvh bvh = build_bvh(boxes, BvhBuildParams{.max_leaf_size = 4});
    // Every node once, each leaf's primitives once.
    std::vector<int> node_visits(bvh.nodes.size(), 0), seen(boxes.size(), 0);
    walk_bvh(bvh, [&](const BvhNode& node) {
        ++node_visits[&node - bvh.nodes.data()];
        if (node.is_leaf()) {
            for (uint32_t i = node.first; i < node.first + node.count; ++i)
                ++seen[bvh.order[i]];
        }
        return BvhDescend::both();
    });
    CHECK(std::count(node_visits.begin(), node_visits.end(), 1) ==
          static_cast<long>(bvh.nodes.size()));
    CHECK(std::count(seen.begin(), seen.end(), 1) == static_cast<long>(boxes.size()));
    // The leaves' order: first child first gives `order` front to back (the builder lays
    // leaves out depth first, first child first); second child first gives it back to front.
    for (const bool second_first : {false, true}) {
        std::vector<uint32_t> starts;
        walk_bvh(bvh, [&](const BvhNode& node) {
            if (node.is_leaf()) starts.push_back(node.first);
            return BvhDescend::both(second_first);
        });
        CHECK(std::is_sorted(starts.begin(), starts.end()) == !second_first);
        CHECK(std::is_sorted(starts.rbegin(), starts.rend()) == second_first);
    }
    // Only the first child of the root: exactly its subtree's primitives.
    std::vector<int> first_half(boxes.size(), 0);
    walk_bvh(bvh, [&](const BvhNode& node) {
        if (node.is_leaf()) {
            for (uint32_t i = node.first; i < node.first + node.count; ++i)
                ++first_half[bvh.order[i]];
        }
        if (&node == bvh.nodes.data()) return BvhDescend{.first = true};
        return BvhDescend::both();
    });
    const long in_first = std::count(first_half.begin(), first_half.end(), 1);
    CHECK(in_first > 0);
    CHECK(in_first < static_cast<long>(boxes.size()));
    // Stop after the third leaf.
    int leaves = 0;
    walk_bvh(bvh, [&](const BvhNode& node) {
        if (!node.is_leaf()) return BvhDescend::both();
        return ++leaves == 3 ? BvhDescend::halt() : BvhDescend::none();
    });
    CHECK(leaves == 3);
}
