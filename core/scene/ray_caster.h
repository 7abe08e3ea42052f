#pragma once
// Exact ray casting against a scene's triangles, in double precision, over a BVH.
//
// It is the fallback for primary samples the item buffer cannot settle, the check that nothing
// nearer hides an item-buffer candidate, and the brute-force oracle of the tests. Ties at equal
// distance go to the smaller polygon index, the rasterizer's rule. Both faces of a triangle are
// hit.

#include <cstdint>
#include <optional>
#include <vector>

#include "core/bvh.h"
#include "core/scene/scene.h"

namespace hcrt {

struct RayHit {
    double t = kInfinity;
    uint32_t triangle = 0;
    uint32_t polygon = 0;
};

class RayCaster {
  public:
    explicit RayCaster(const Scene& scene);

    // The nearest hit with tmin < t < tmax.
    std::optional<RayHit> closest_hit(const Ray& ray, double tmin, double tmax) const;
    // Whether anything is hit with tmin < t < tmax.
    bool any_hit(const Ray& ray, double tmin, double tmax) const;

    // Intersects one triangle; returns t or nothing.
    std::optional<double> intersect_triangle(uint32_t triangle, const Ray& ray) const;

  private:
    struct TriangleData {
        Vec3 v0, e1, e2;
        uint32_t polygon;
    };
    template <bool kAnyHit>
    std::optional<RayHit> traverse(const Ray& ray, double tmin, double tmax) const;

    std::vector<TriangleData> m_triangles;   // in BVH order
    std::vector<uint32_t> m_triangle_index;  // BVH order -> scene triangle
    std::vector<uint32_t> m_slot;            // scene triangle -> BVH order
    Bvh m_bvh;
};

// Brute force over every triangle: the oracle for tests.
std::optional<RayHit> brute_force_closest_hit(const Scene& scene, const Ray& ray, double tmin,
                                              double tmax);

}  // namespace hcrt
