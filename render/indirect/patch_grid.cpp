#include "render/indirect/patch_grid.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/check.h"

namespace hcrt {
namespace {

struct CornerKey {
    int polygon;
    int64_t x, y, z;
    bool operator==(const CornerKey& o) const {
        return polygon == o.polygon && x == o.x && y == o.y && z == o.z;
    }
};
struct CornerHash {
    size_t operator()(const CornerKey& k) const {
        uint64_t h = static_cast<uint64_t>(k.polygon) * 0x9E3779B97F4A7C15ull;
        for (int64_t v : {k.x, k.y, k.z})
            h = (h ^ static_cast<uint64_t>(v)) * 0xBF58476D1CE4E5B9ull;
        return static_cast<size_t>(h ^ (h >> 31));
    }
};

// A point's barycentric coordinates u = (d11 (d.e1) - d01 (d.e2)) / D and
// v = (d00 (d.e2) - d01 (d.e1)) / D (d = x - v0, D = d00 d11 - d01^2), folded into two
// vectors: locate() then takes two dot products per triangle it tries.
std::vector<PatchGrid::BarycentricMap> make_barycentric_maps(const Scene& scene) {
    std::vector<PatchGrid::BarycentricMap> maps(scene.triangles.size());
    for (size_t t = 0; t < maps.size(); ++t) {
        const Triangle& tri = scene.triangles[t];
        const Vec3& v0 = scene.positions[tri.v[0]];
        const Vec3 e1 = scene.positions[tri.v[1]] - v0, e2 = scene.positions[tri.v[2]] - v0;
        const double d00 = glm::dot(e1, e1), d01 = glm::dot(e1, e2), d11 = glm::dot(e2, e2);
        const double denom = d00 * d11 - d01 * d01;
        PatchGrid::BarycentricMap& m = maps[t];
        m.origin = v0;
        m.valid = denom > 0.0;
        if (m.valid) {
            m.u = (d11 * e1 - d01 * e2) / denom;
            m.v = (d00 * e2 - d01 * e1) / denom;
        }
    }
    return maps;
}

// Triangle t's grid corners, welded to the corners already made at the same place on the
// same polygon, and its patches' centres and areas.
void add_triangle_patches(const Scene& scene, int p, int t, int k, double quantum,
                          std::unordered_map<CornerKey, uint32_t, CornerHash>& welded,
                          PatchGrid& g) {
    const Triangle& tri = scene.triangles[t];
    const Vec3& v0 = scene.positions[tri.v[0]];
    const Vec3 e1 = scene.positions[tri.v[1]] - v0, e2 = scene.positions[tri.v[2]] - v0;
    auto at = [&](int s, int u) { return v0 + (double(s) / k) * e1 + (double(u) / k) * e2; };
    g.k[t] = k;
    g.first_patch[t] = static_cast<uint32_t>(g.polygon.size());
    g.first_grid[t] = static_cast<uint32_t>(g.grid_corner.size());
    for (int u = 0; u <= k; ++u) {
        for (int s = 0; s + u <= k; ++s) {
            const Vec3 x = at(s, u);
            const CornerKey key{p, std::llround(x.x / quantum), std::llround(x.y / quantum),
                                std::llround(x.z / quantum)};
            auto [it, inserted] = welded.try_emplace(key, g.corner_count);
            if (inserted) ++g.corner_count;
            g.grid_corner.push_back(it->second);
        }
    }
    HCRT_CHECK_EQ(g.grid_corner.size() - g.first_grid[t], size_t{grid_size(k)});
    const double area = 0.5 * glm::length(glm::cross(e1, e2)) / (double(k) * k);
    for (int j = 0; j < k; ++j) {
        for (int i = 0; i < k - j; ++i) {
            for (const bool upper : {false, true}) {
                if (upper && i + j > k - 2) continue;
                HCRT_DCHECK(g.polygon.size() - g.first_patch[t] ==
                            size_t{patch_index(k, i, j, upper)});
                const auto c = patch_corners(i, j, upper);
                g.polygon.push_back(p);
                g.centre.push_back(
                    (at(c[0][0], c[0][1]) + at(c[1][0], c[1][1]) + at(c[2][0], c[2][1])) / 3.0);
                g.area.push_back(area);
            }
        }
    }
}

}  // namespace

CellIndex cell_index(int k, double b1, double b2) {
    // (Written so that a NaN coordinate counts as 0.)
    b1 = b1 > 0.0 ? std::min(b1, 1.0) : 0.0;
    b2 = b2 > 0.0 ? std::min(b2, 1.0 - b1) : 0.0;
    const double s = b1 * k, t = b2 * k;
    CellIndex c;
    // s, t >= 0: truncation is the floor.
    c.i = std::min(static_cast<int>(s), k - 1);
    c.j = std::min(static_cast<int>(t), k - 1 - c.i);
    c.fs = std::clamp(s - c.i, 0.0, 1.0);
    c.ft = std::clamp(t - c.j, 0.0, 1.0);
    // Which half is a coin toss to the branch predictor (the pre-pass finds it for every
    // pixel), so it is found without a branch; the grid's last cell on its diagonal has no
    // upper half, which is rare, and branched on.
    const bool above = c.fs + c.ft > 1.0;
    const bool folded = above & (c.i + c.j > k - 2);
    c.upper = above & !folded;
    if (folded) {
        const double sum = c.fs + c.ft;
        c.fs /= sum;
        c.ft /= sum;
    }
    return c;
}

int polygon_subdivision(const Scene& scene, int p, double patch_size) {
    const Polygon& pg = scene.polygons[p];
    double longest = 0.0;
    for (int t = pg.first_triangle; t < pg.first_triangle + pg.triangle_count; ++t) {
        const Triangle& tri = scene.triangles[t];
        for (int e = 0; e < 3; ++e) {
            longest = std::max(longest, glm::length(scene.positions[tri.v[(e + 1) % 3]] -
                                                    scene.positions[tri.v[e]]));
        }
    }
    const double k = std::ceil(longest / patch_size);
    return std::clamp(static_cast<int>(std::min(k, double(kMaxSubdivision))), 1, kMaxSubdivision);
}

PatchGrid make_patch_grid(const Scene& scene, double patch_size) {
    HCRT_CHECK(patch_size > 0.0);
    PatchGrid g;
    const size_t triangles = scene.triangles.size();
    g.k.assign(triangles, 1);
    g.first_patch.assign(triangles, 0);
    g.first_grid.assign(triangles, 0);
    g.barycentric = make_barycentric_maps(scene);
    // Corners within a billionth of the scene's size of each other are one.
    const double quantum = 1e-9 * std::max(scene.bounds.diagonal(), 1e-300);
    std::unordered_map<CornerKey, uint32_t, CornerHash> welded;
    for (int p = 0; p < static_cast<int>(scene.polygons.size()); ++p) {
        const Polygon& pg = scene.polygons[p];
        const int k = polygon_subdivision(scene, p, patch_size);
        for (int t = pg.first_triangle; t < pg.first_triangle + pg.triangle_count; ++t)
            add_triangle_patches(scene, p, t, k, quantum, welded, g);
    }
    return g;
}

size_t PatchGrid::locate(const Scene& scene, int poly, const Vec3& x,
                         std::array<uint32_t, 3>& corners, std::array<double, 3>& weights) const {
    const Polygon& pg = scene.polygons[poly];
    // The polygon's triangle that holds x (the one it lies deepest inside).
    int best = pg.first_triangle;
    double best_score = -kInfinity, b1 = 0.0, b2 = 0.0;
    for (int t = pg.first_triangle; t < pg.first_triangle + pg.triangle_count; ++t) {
        const BarycentricMap& m = barycentric[t];
        const Vec3 d = x - m.origin;
        const double u = glm::dot(d, m.u), v = glm::dot(d, m.v);
        // A triangle of no area never wins. Selects, not branches: which of a quad's two
        // triangles a pixel sees is a coin toss to the branch predictor.
        const double score = m.valid ? std::min({1.0 - u - v, u, v}) : -kInfinity;
        const bool better = score > best_score;
        best_score = better ? score : best_score;
        best = better ? t : best;
        b1 = better ? u : b1;
        b2 = better ? v : b2;
    }
    return cell(best, b1, b2, corners, weights);
}

size_t PatchGrid::cell(int triangle, double b1, double b2, std::array<uint32_t, 3>& corners,
                       std::array<double, 3>& weights) const {
    const int kt = k[triangle];
    const CellIndex c = cell_index(kt, b1, b2);
    const double fs = c.fs, ft = c.ft;
    // The patch's corners as grid indices, in patch_corners() order, and their weights.
    const uint32_t ij = grid_index(kt, c.i, c.j), ij1 = ij + static_cast<uint32_t>(kt + 1 - c.j);
    const std::array<uint32_t, 3> grid = c.upper ? std::array<uint32_t, 3>{ij1 + 1, ij1, ij + 1}
                                                 : std::array<uint32_t, 3>{ij, ij + 1, ij1};
    weights = c.upper ? std::array<double, 3>{fs + ft - 1.0, 1.0 - fs, 1.0 - ft}
                      : std::array<double, 3>{1.0 - fs - ft, fs, ft};
    for (int n = 0; n < 3; ++n)
        corners[n] = grid_corner[first_grid[triangle] + grid[n]];
    return first_patch[triangle] + patch_index(kt, c.i, c.j, c.upper);
}

}  // namespace hcrt
