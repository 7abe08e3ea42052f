#pragma once
// Procedural geometry: tessellated rooms and random triangle soups for tests and benchmarks,
// and the Sierpinski pyramid of Haines' Standard Procedural Databases ("tetra").

#include <array>
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "core/random.h"

namespace hcrt {

struct TriangleSoup {
    std::vector<Vec3> positions;
    std::vector<std::array<uint32_t, 3>> triangles;
    std::vector<uint32_t> ids;

    void add_triangle(const Vec3& a, const Vec3& b, const Vec3& c, uint32_t id);
    void add_quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, uint32_t id);
    // The parallelogram origin + [0,1] u + [0,1] v as an m x m grid of quads (2 m^2 triangles).
    void add_grid(const Vec3& origin, const Vec3& u, const Vec3& v, int m, uint32_t id);
};

// A closed box room [0, s]^3, each wall an m x m grid (12 m^2 triangles), faces wound inward;
// wall w (floor y = 0, ceiling, z = 0, z = s, x = 0, x = s) gets ID w.
TriangleSoup closed_room(double s, int m);

// `count` random triangles with centres in [lo, hi] and vertices within +-size of the centre;
// IDs first_id, first_id + 1, ...
void add_random_triangles(TriangleSoup& soup, int count, const Vec3& lo, const Vec3& hi,
                          double size, uint32_t first_id, Rng& rng);

// The level-k Sierpinski pyramid: 4^k tetrahedra, each given by its four corners, inside the
// cube of half-size 1 at the origin. A leaf is the tetrahedron on the cube corners with
// x*y*z = +1; the recursion goes into the four sub-cubes at those corners.
std::vector<std::array<Vec3, 4>> sierpinski_tetrahedra(int level);

}  // namespace hcrt
