#pragma once
// Exact surface hits: the point where a ray meets the surface a polygon stands for.
//
// Visibility (item buffers, hemi-cubes, ray casts) is decided on facets; the hit point and the
// normal come from the exact geometry: the polygon's plane, or the sphere or cylinder the
// facet approximates (Meyer 1990, section 5).

#include "core/scene/scene.h"

namespace hcrt {

struct SurfaceHit {
    double t = 0.0;
    Vec3 position{0.0};
    Vec3 normal{0.0, 0.0, 1.0};  // exact outward (front) unit normal
    int polygon = -1;
    bool front = true;  // the ray meets the front (normal) side
};

// The ray's hit on `polygon`'s exact surface, near where it meets the facet's plane. Returns
// false when the ray runs parallel to the facet.
bool intersect_surface(const Scene& scene, int polygon, const Ray& ray, SurfaceHit* hit);

}  // namespace hcrt
