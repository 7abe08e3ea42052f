#include "render/indirect/patch_grid.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <unordered_map>

#include "core/check.h"

namespace hcrt {
namespace {

// Corners are welded within a domain: a polygon (p >= 0), or a group's object and normal
// axis (-1 - (6 object + axis)).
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

// The group a small polygon joins: its object, material, grid cell and nearest normal axis.
struct GroupKey {
    int object, material;
    int64_t x, y, z;
    int axis;
    bool operator==(const GroupKey& o) const {
        return object == o.object && material == o.material && x == o.x && y == o.y && z == o.z &&
               axis == o.axis;
    }
};
struct GroupHash {
    size_t operator()(const GroupKey& k) const {
        uint64_t h = static_cast<uint64_t>(k.object) * 0x9E3779B97F4A7C15ull ^
                     static_cast<uint64_t>(k.material) << 20 ^ static_cast<uint64_t>(k.axis);
        for (int64_t v : {k.x, k.y, k.z})
            h = (h ^ static_cast<uint64_t>(v)) * 0xBF58476D1CE4E5B9ull;
        return static_cast<size_t>(h ^ (h >> 31));
    }
};

// The axis (0 to 5: +x, -x, +y, -y, +z, -z) nearest to unit vector n.
int nearest_axis(const Vec3& n) {
    const Vec3 a = glm::abs(n);
    const int i = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
    return 2 * i + (n[i] < 0.0 ? 1 : 0);
}

double polygon_area(const Scene& scene, int p) {
    const Polygon& pg = scene.polygons[p];
    double area = 0.0;
    for (int t = pg.first_triangle; t < pg.first_triangle + pg.triangle_count; ++t) {
        const Triangle& tri = scene.triangles[t];
        const Vec3& v0 = scene.positions[tri.v[0]];
        area += 0.5 * glm::length(glm::cross(scene.positions[tri.v[1]] - v0,
                                             scene.positions[tri.v[2]] - v0));
    }
    return area;
}

Vec3 polygon_centroid(const Scene& scene, int p) {
    const Polygon& pg = scene.polygons[p];
    Vec3 sum(0.0);
    for (int i = 0; i < pg.vertex_count; ++i)
        sum += scene.polygon_vertex(p, i);
    return sum / double(std::max(pg.vertex_count, 1));
}

// The group polygon p joins, if it is small enough to.
std::optional<GroupKey> group_of(const Scene& scene, int p, double patch_size) {
    if (polygon_subdivision(scene, p, patch_size) > 1) return std::nullopt;
    if (!(polygon_area(scene, p) < kGroupArea * patch_size * patch_size)) return std::nullopt;
    const Polygon& pg = scene.polygons[p];
    const Vec3 c = (polygon_centroid(scene, p) - scene.bounds.lo) / (kGroupCell * patch_size);
    return GroupKey{pg.object,
                    pg.material,
                    static_cast<int64_t>(std::floor(c.x)),
                    static_cast<int64_t>(std::floor(c.y)),
                    static_cast<int64_t>(std::floor(c.z)),
                    nearest_axis(pg.normal)};
}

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

// Triangle t's grid corners, welded to the corners already made at the same place in
// `domain` (CornerKey).
void add_grid_corners(const Scene& scene, int domain, int t, int k, double quantum,
                      std::unordered_map<CornerKey, uint32_t, CornerHash>& welded, PatchGrid& g) {
    const Triangle& tri = scene.triangles[t];
    const Vec3& v0 = scene.positions[tri.v[0]];
    const Vec3 e1 = scene.positions[tri.v[1]] - v0, e2 = scene.positions[tri.v[2]] - v0;
    g.k[t] = k;
    g.first_grid[t] = static_cast<uint32_t>(g.grid_corner.size());
    for (int u = 0; u <= k; ++u) {
        for (int s = 0; s + u <= k; ++s) {
            const Vec3 x = v0 + (double(s) / k) * e1 + (double(u) / k) * e2;
            const CornerKey key{domain, std::llround(x.x / quantum), std::llround(x.y / quantum),
                                std::llround(x.z / quantum)};
            auto [it, inserted] = welded.try_emplace(key, g.corner_count);
            if (inserted) ++g.corner_count;
            g.grid_corner.push_back(it->second);
        }
    }
    HCRT_CHECK_EQ(g.grid_corner.size() - g.first_grid[t], size_t{grid_size(k)});
    g.cell_area[t] = 0.5 * glm::length(glm::cross(e1, e2)) / (double(k) * k);
}

// Triangle t's own k x k patches: their centres and areas.
void add_triangle_patches(const Scene& scene, int p, int t, int k, PatchGrid& g) {
    const Triangle& tri = scene.triangles[t];
    const Vec3& v0 = scene.positions[tri.v[0]];
    const Vec3 e1 = scene.positions[tri.v[1]] - v0, e2 = scene.positions[tri.v[2]] - v0;
    auto at = [&](int s, int u) { return v0 + (double(s) / k) * e1 + (double(u) / k) * e2; };
    g.first_patch[t] = static_cast<uint32_t>(g.polygon.size());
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
                g.area.push_back(g.cell_area[t]);
            }
        }
    }
}

// The groups of small polygons: each group's polygons, in polygon order, groups in the order
// their first polygon comes.
std::vector<std::vector<int>> small_polygon_groups(const Scene& scene, double patch_size,
                                                   std::vector<int>& group_of_polygon) {
    std::unordered_map<GroupKey, int, GroupHash> index;
    std::vector<std::vector<int>> groups;
    group_of_polygon.assign(scene.polygons.size(), -1);
    for (int p = 0; p < static_cast<int>(scene.polygons.size()); ++p) {
        const auto key = group_of(scene, p, patch_size);
        if (!key) continue;
        auto [it, inserted] = index.try_emplace(*key, static_cast<int>(groups.size()));
        if (inserted) groups.emplace_back();
        groups[it->second].push_back(p);
        group_of_polygon[p] = it->second;
    }
    return groups;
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
    g.cell_area.assign(triangles, 0.0);
    g.barycentric = make_barycentric_maps(scene);
    g.sample_first.push_back(0);
    // Corners within a billionth of the scene's size of each other are one.
    const double quantum = 1e-9 * std::max(scene.bounds.diagonal(), 1e-300);
    std::unordered_map<CornerKey, uint32_t, CornerHash> welded;
    std::vector<int> group_of_polygon;
    const auto groups = small_polygon_groups(scene, patch_size, group_of_polygon);
    std::vector<char> group_done(groups.size(), 0);
    for (int p = 0; p < static_cast<int>(scene.polygons.size()); ++p) {
        const Polygon& pg = scene.polygons[p];
        const int group = group_of_polygon[p];
        if (group < 0) {
            const int k = polygon_subdivision(scene, p, patch_size);
            for (int t = pg.first_triangle; t < pg.first_triangle + pg.triangle_count; ++t) {
                add_grid_corners(scene, p, t, k, quantum, welded, g);
                add_triangle_patches(scene, p, t, k, g);
            }
            g.sample_first.resize(g.polygon.size() + 1, static_cast<uint32_t>(g.samples.size()));
            continue;
        }
        if (group_done[group]) continue;
        group_done[group] = 1;
        // The whole group, as one patch, when its first polygon comes.
        const std::vector<int>& members = groups[group];
        const int domain = -1 - (6 * pg.object + nearest_axis(pg.normal));
        const uint32_t patch = static_cast<uint32_t>(g.polygon.size());
        double area = 0.0;
        Vec3 centroid(0.0);
        for (const int m : members) {
            const Polygon& mp = scene.polygons[m];
            for (int t = mp.first_triangle; t < mp.first_triangle + mp.triangle_count; ++t) {
                add_grid_corners(scene, domain, t, 1, quantum, welded, g);
                g.first_patch[t] = patch;
                area += g.cell_area[t];
                const Triangle& tri = scene.triangles[t];
                centroid += g.cell_area[t] *
                            (scene.positions[tri.v[0]] + scene.positions[tri.v[1]] +
                             scene.positions[tri.v[2]]) /
                            3.0;
            }
        }
        centroid = area > 0.0 ? centroid / area : polygon_centroid(scene, members[0]);
        // The hemi-cube stands on the member nearest the centroid (a curved group's centroid
        // may lie inside its object), at that member's centroid.
        int nearest = members[0];
        double best = kInfinity;
        for (const int m : members) {
            const double d = glm::length(polygon_centroid(scene, m) - centroid);
            if (d < best) {
                best = d;
                nearest = m;
            }
        }
        g.polygon.push_back(nearest);
        g.centre.push_back(polygon_centroid(scene, nearest));
        g.area.push_back(area);
        // Direct light at up to kGroupSamples members, every stride-th, each standing for the
        // stride of members from it.
        const size_t stride = (members.size() + kGroupSamples - 1) / kGroupSamples;
        for (size_t m = 0; m < members.size(); m += stride) {
            double weight = 0.0;
            for (size_t o = m; o < std::min(m + stride, members.size()); ++o)
                weight += polygon_area(scene, members[o]);
            g.samples.push_back({members[m], polygon_centroid(scene, members[m]), weight});
        }
        g.sample_first.push_back(static_cast<uint32_t>(g.samples.size()));
    }
    return g;
}

size_t patch_grid_size(const Scene& scene, double patch_size) {
    std::vector<int> group_of_polygon;
    size_t patches = small_polygon_groups(scene, patch_size, group_of_polygon).size();
    for (int p = 0; p < static_cast<int>(scene.polygons.size()); ++p) {
        if (group_of_polygon[p] >= 0) continue;
        const size_t k = static_cast<size_t>(polygon_subdivision(scene, p, patch_size));
        patches += k * k * static_cast<size_t>(scene.polygons[p].triangle_count);
    }
    return patches;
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
