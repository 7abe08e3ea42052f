#pragma once
// The rasterizer's benchmark workloads, shared by bench_raster and raster_probe so that the
// probe profiles exactly what the benchmark measures.

#include <cmath>
#include <string>
#include <vector>

#include "core/scene/procedural.h"
#include "raster/view.h"

namespace hcrt {

// Rooms of about 1k, 10k and 100k triangles (12 m^2): m = 9, 29, 91.
inline int room_grid(int64_t triangles) {
    return triangles <= 1000 ? 9 : (triangles <= 10000 ? 29 : 91);
}

// "room": a closed tessellated 10 m room of about `triangles` triangles; "soup": the 1k room
// filled with random triangles up to that count.
inline TriangleSoup bench_soup(const std::string& kind, int64_t triangles) {
    if (kind == "room") return closed_room(10.0, room_grid(triangles));
    TriangleSoup soup = closed_room(10.0, 9);
    Rng rng(77);
    const double size = 2.0 / std::sqrt(double(triangles) / 1000.0);
    add_random_triangles(soup, static_cast<int>(triangles) - 972, Vec3(0.5), Vec3(9.5), size, 100,
                         rng);
    return soup;
}

// Hemi-cubes at random points inside the room, random normals and rotations.
inline std::vector<MultiView> random_placements(int count, int n, uint64_t seed) {
    Rng rng(seed);
    std::vector<MultiView> views;
    for (int i = 0; i < count; ++i) {
        Vec3 p;
        for (int k = 0; k < 3; ++k)
            p[k] = rng.uniform(0.05, 9.95);
        Vec3 dir;
        do {
            for (int k = 0; k < 3; ++k)
                dir[k] = rng.uniform(-1, 1);
        } while (glm::length(dir) < 0.1 || glm::length(dir) > 1.0);
        const Frame f = rotate_about_normal(make_frame(glm::normalize(dir)), rng.uniform(0, 6.28));
        views.push_back(make_hemicube_view(p, f, n, 1e-6));
    }
    return views;
}

}  // namespace hcrt
