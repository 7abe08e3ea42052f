#pragma once
// Helpers for rasterizer tests: scenes made of boxes, rooms and random soups, and an exact
// (double precision) point-in-triangle oracle in pixel space.

#include <vector>

#include "core/random.h"
#include "raster/raster_scene.h"
#include "raster/rasterizer.h"

namespace hcrt::test {

struct TriangleSoup {
    std::vector<Vec3> positions;
    std::vector<std::array<uint32_t, 3>> triangles;
    std::vector<uint32_t> ids;

    void add_quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, uint32_t id) {
        const uint32_t base = static_cast<uint32_t>(positions.size());
        positions.insert(positions.end(), {a, b, c, d});
        triangles.push_back({base, base + 1, base + 2});
        triangles.push_back({base, base + 2, base + 3});
        ids.push_back(id);
        ids.push_back(id);
    }
    // A quad split into an m x m grid of quads (2 m^2 triangles), all with one id.
    void add_grid(const Vec3& origin, const Vec3& u, const Vec3& v, int m, uint32_t id) {
        for (int j = 0; j < m; ++j) {
            for (int i = 0; i < m; ++i) {
                const Vec3 p = origin + (double(i) / m) * u + (double(j) / m) * v;
                add_quad(p, p + u / double(m), p + u / double(m) + v / double(m), p + v / double(m),
                         id);
            }
        }
    }
    RasterScene raster_scene() const { return make_raster_scene(positions, triangles, ids); }
};

// A closed box room [0, s]^3 with walls tessellated m x m, faces wound inward; wall w gets id w.
inline TriangleSoup closed_room(double s, int m) {
    TriangleSoup soup;
    const Vec3 o(0.0);
    soup.add_grid(o, Vec3(s, 0, 0), Vec3(0, 0, s), m, 0);              // floor y = 0
    soup.add_grid(Vec3(0, s, 0), Vec3(0, 0, s), Vec3(s, 0, 0), m, 1);  // ceiling
    soup.add_grid(o, Vec3(0, s, 0), Vec3(s, 0, 0), m, 2);              // z = 0
    soup.add_grid(Vec3(0, 0, s), Vec3(s, 0, 0), Vec3(0, s, 0), m, 3);  // z = s
    soup.add_grid(o, Vec3(0, 0, s), Vec3(0, s, 0), m, 4);              // x = 0
    soup.add_grid(Vec3(s, 0, 0), Vec3(0, s, 0), Vec3(0, 0, s), m, 5);  // x = s
    return soup;
}

inline void add_random_triangles(TriangleSoup& soup, int count, const Vec3& lo, const Vec3& hi,
                                 double size, uint32_t first_id, Rng& rng) {
    for (int t = 0; t < count; ++t) {
        const Vec3 c(rng.uniform(lo.x, hi.x), rng.uniform(lo.y, hi.y), rng.uniform(lo.z, hi.z));
        const uint32_t base = static_cast<uint32_t>(soup.positions.size());
        for (int k = 0; k < 3; ++k) {
            soup.positions.push_back(
                c + size * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
        }
        soup.triangles.push_back({base, base + 1, base + 2});
        soup.ids.push_back(first_id + static_cast<uint32_t>(t));
    }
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
