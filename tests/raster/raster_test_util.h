#pragma once
// Helpers for rasterizer tests: soups as raster scenes, and an exact (double precision)
// point-in-triangle oracle in pixel space.

#include <vector>

#include "core/random.h"
#include "core/scene/procedural.h"
#include "raster/raster_scene.h"
#include "raster/rasterizer.h"

namespace hcrt::test {

using hcrt::TriangleSoup;

inline RasterScene raster_scene(const TriangleSoup& soup) {
    return make_raster_scene(soup.positions, soup.triangles, soup.ids);
}

// Signed distance-like edge test in double: > 0 strictly inside (either winding).
inline double inside_margin(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& p) {
    auto edge = [](const Vec2& s, const Vec2& e, const Vec2& q) {
        const Vec2 d = e - s;
        return (d.x * (q.y - s.y) - d.y * (q.x - s.x)) / std::max(1e-300, glm::length(d));
    };
    double e0 = edge(a, b, p), e1 = edge(b, c, p), e2 = edge(c, a, p);
    const double area = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
    if (area < 0) {
        e0 = -e0;
        e1 = -e1;
        e2 = -e2;
    }
    return std::min({e0, e1, e2});
}

}  // namespace hcrt::test
