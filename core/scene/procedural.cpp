#include "core/scene/procedural.h"

namespace hcrt {

void TriangleSoup::add_triangle(const Vec3& a, const Vec3& b, const Vec3& c, uint32_t id) {
    const uint32_t base = static_cast<uint32_t>(positions.size());
    positions.insert(positions.end(), {a, b, c});
    triangles.push_back({base, base + 1, base + 2});
    ids.push_back(id);
}

void TriangleSoup::add_quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d,
                            uint32_t id) {
    const uint32_t base = static_cast<uint32_t>(positions.size());
    positions.insert(positions.end(), {a, b, c, d});
    triangles.push_back({base, base + 1, base + 2});
    triangles.push_back({base, base + 2, base + 3});
    ids.push_back(id);
    ids.push_back(id);
}

void TriangleSoup::add_grid(const Vec3& origin, const Vec3& u, const Vec3& v, int m, uint32_t id) {
    for (int j = 0; j < m; ++j) {
        for (int i = 0; i < m; ++i) {
            const Vec3 p = origin + (double(i) / m) * u + (double(j) / m) * v;
            add_quad(p, p + u / double(m), p + u / double(m) + v / double(m), p + v / double(m),
                     id);
        }
    }
}

TriangleSoup closed_room(double s, int m) {
    TriangleSoup soup;
    const Vec3 o(0.0);
    soup.add_grid(o, Vec3(s, 0, 0), Vec3(0, 0, s), m, 0);              // floor y = 0
    soup.add_grid(Vec3(0, s, 0), Vec3(0, 0, s), Vec3(s, 0, 0), m, 1);  // ceiling y = s
    soup.add_grid(o, Vec3(0, s, 0), Vec3(s, 0, 0), m, 2);              // z = 0
    soup.add_grid(Vec3(0, 0, s), Vec3(s, 0, 0), Vec3(0, s, 0), m, 3);  // z = s
    soup.add_grid(o, Vec3(0, 0, s), Vec3(0, s, 0), m, 4);              // x = 0
    soup.add_grid(Vec3(s, 0, 0), Vec3(0, s, 0), Vec3(0, 0, s), m, 5);  // x = s
    return soup;
}

void add_random_triangles(TriangleSoup& soup, int count, const Vec3& lo, const Vec3& hi,
                          double size, uint32_t first_id, Rng& rng) {
    // Draws are sequenced explicitly (argument evaluation order is unspecified in C++), so a
    // seed gives the same soup with every compiler.
    auto draw = [&rng](const Vec3& a, const Vec3& b) {
        Vec3 p;
        for (int k = 0; k < 3; ++k)
            p[k] = rng.uniform(a[k], b[k]);
        return p;
    };
    for (int t = 0; t < count; ++t) {
        const Vec3 c = draw(lo, hi);
        Vec3 v[3];
        for (Vec3& p : v)
            p = c + size * draw(Vec3(-1.0), Vec3(1.0));
        soup.add_triangle(v[0], v[1], v[2], first_id + static_cast<uint32_t>(t));
    }
}

namespace {

void sierpinski(const Vec3& centre, double half, int level, std::vector<std::array<Vec3, 4>>& out) {
    // The four cube corners with x*y*z = +1.
    const Vec3 corners[4] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
    if (level == 0) {
        std::array<Vec3, 4> t;
        for (int k = 0; k < 4; ++k)
            t[k] = centre + half * corners[k];
        out.push_back(t);
        return;
    }
    for (const Vec3& c : corners)
        sierpinski(centre + 0.5 * half * c, 0.5 * half, level - 1, out);
}

}  // namespace

std::vector<std::array<Vec3, 4>> sierpinski_tetrahedra(int level) {
    std::vector<std::array<Vec3, 4>> out;
    sierpinski(Vec3(0.0), 1.0, level, out);
    return out;
}

}  // namespace hcrt
