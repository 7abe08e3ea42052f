#include "render/indirect/radiosity.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <unordered_map>

#include "core/cancelled.h"
#include "core/check.h"
#include "raster/simd.h"
#include "raster/view.h"

namespace hcrt {
namespace {

// The most patches along a triangle's edge: k x k patches a triangle.
constexpr int kMaxSubdivision = 64;
// A patch side whose hemi-cube sees back sides over at least this share of its form factor
// (of 1) is enclosed by a solid: it sees the inside of the solid's faces and nothing else.
constexpr double kEnclosedShare = 0.99;
// A split pre-pass deals its rows to the parts in runs of this many.
constexpr size_t kPartRun = 64;

// Corners of a triangle's k x k grid: (s, t), s + t <= k, row by row in t.
uint32_t grid_index(int k, int s, int t) {
    return static_cast<uint32_t>(t * (k + 1) - t * (t - 1) / 2 + s);
}
uint32_t grid_size(int k) {
    return static_cast<uint32_t>((k + 1) * (k + 2) / 2);
}

// Patches of a triangle's grid: row t = j holds 2 (k - j) - 1 of them, the lower ones of
// cells (i, j) at 2 i and the upper ones at 2 i + 1.
uint32_t patch_index(int k, int i, int j, bool upper) {
    return static_cast<uint32_t>(j * (2 * k - j) + 2 * i + (upper ? 1 : 0));
}

// The grid corners of patch (i, j, upper), as (s, t).
std::array<std::array<int, 2>, 3> patch_corners(int i, int j, bool upper) {
    if (upper) return {{{i + 1, j + 1}, {i, j + 1}, {i + 1, j}}};
    return {{{i, j}, {i + 1, j}, {i, j + 1}}};
}

// The cell of a triangle's k x k grid that holds barycentric (b1, b2), which half of it, and
// the coordinates within the cell. (Radiosity::gathered() does the same in float, a SIMD
// vector of pixels at a time.)
struct CellIndex {
    int i = 0, j = 0;
    bool upper = false;
    double fs = 0.0, ft = 0.0;
};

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

// k for polygon p: its longest triangle edge over the patch size, rounded up.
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

double max_channel(const Rgb& c) {
    return std::max({std::abs(c.r), std::abs(c.g), std::abs(c.b)});
}

// Starts a gather (or a patch's row) from eye in frame: maps are remade as pixels first see
// their triangles.
void begin_gather(GatherMaps& maps, size_t triangles, const Vec3& eye, const Frame& frame) {
    if (maps.stamp.size() != triangles) {
        maps.stamp.assign(triangles, 0);
        maps.map.resize(triangles);
        maps.float_map.resize(triangles * GatherMaps::kFloatMap);
    }
    // (From 1: a stamp of 0 is no gather's. When the count wraps, every stamp is cleared.)
    if (++maps.gather == 0) {
        std::fill(maps.stamp.begin(), maps.stamp.end(), 0);
        maps.gather = 1;
    }
    maps.eye = eye;
    maps.frame = frame;
}

}  // namespace

double radiosity_patch_size(const Scene& scene) {
    return scene.render.patch_size > 0.0 ? scene.render.patch_size
                                         : std::max(scene.bounds.diagonal(), 1e-300) / 20.0;
}

size_t radiosity_patch_count(const Scene& scene, double patch_size) {
    size_t patches = 0;
    for (int p = 0; p < static_cast<int>(scene.polygons.size()); ++p) {
        const size_t k = static_cast<size_t>(polygon_subdivision(scene, p, patch_size));
        patches += k * k * static_cast<size_t>(scene.polygons[p].triangle_count);
    }
    return patches;
}

double radiosity_bytes_bound(size_t patches, int hemicube) {
    const double sides = 2.0 * double(patches);
    const double pixels = 3.0 * double(hemicube) * hemicube;
    // An entry is a column and a value (8 bytes); a row's array costs about 32 more.
    return sides * (std::min(pixels, sides) * 8.0 + 32.0);
}

double radiosity_bytes_estimate(size_t patches, int hemicube) {
    const double sides = 2.0 * double(patches);
    const double pixels = 3.0 * double(hemicube) * hemicube;
    // (A row sees one side of each patch it sees: at most half the sides.)
    return sides * (std::min(0.2 * pixels, 0.5 * sides) * 8.0 + 32.0) + double(patches) * 200.0;
}

HemicubePoints make_hemicube_points(int n) {
    HemicubePoints p;
    p.n = n;
    for (int f = 0; f < kHemicubeFaces; ++f) {
        const int width = n, height = f == 0 ? n : n / 2;
        RasterTarget layout;
        resize_target(layout, width, height);
        p.unit_point[f].assign(layout.id.size(), Vec3(0.0));
        for (auto& a : p.unit_float[f])
            a.assign(layout.id.size(), 0.0f);
        for (int y = 0; y < height; ++y) {
            for (int x = 0; x < width; ++x) {
                const Vec3 d = hemicube_pixel_direction(f, n, x, y);
                // W is the distance along the face's axis, d's largest component.
                const double axis = std::max({std::abs(d.x), std::abs(d.y), std::abs(d.z)});
                p.unit_point[f][layout.index(x, y)] = d / axis;
            }
        }
    }
    for (int f = 0; f < kHemicubeFaces; ++f) {
        for (size_t k = 0; k < p.unit_point[f].size(); ++k) {
            for (int a = 0; a < 3; ++a)
                p.unit_float[f][a][k] = static_cast<float>(p.unit_point[f][k][a]);
        }
    }
    return p;
}

size_t Radiosity::locate(int polygon, const Vec3& x, std::array<uint32_t, 3>& corners,
                         std::array<double, 3>& weights) const {
    const Polygon& pg = m_scene->polygons[polygon];
    // The polygon's triangle that holds x (the one it lies deepest inside).
    int best = pg.first_triangle;
    double best_score = -kInfinity, b1 = 0.0, b2 = 0.0;
    for (int t = pg.first_triangle; t < pg.first_triangle + pg.triangle_count; ++t) {
        const BarycentricMap& m = m_barycentric[t];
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

size_t Radiosity::cell(int triangle, double b1, double b2, std::array<uint32_t, 3>& corners,
                       std::array<double, 3>& weights) const {
    const int k = m_k[triangle];
    const CellIndex c = cell_index(k, b1, b2);
    const double fs = c.fs, ft = c.ft;
    // The patch's corners as grid indices, in patch_corners() order, and their weights.
    const uint32_t ij = grid_index(k, c.i, c.j), ij1 = ij + static_cast<uint32_t>(k + 1 - c.j);
    const std::array<uint32_t, 3> grid = c.upper ? std::array<uint32_t, 3>{ij1 + 1, ij1, ij + 1}
                                                 : std::array<uint32_t, 3>{ij, ij + 1, ij1};
    weights = c.upper ? std::array<double, 3>{fs + ft - 1.0, 1.0 - fs, 1.0 - ft}
                      : std::array<double, 3>{1.0 - fs - ft, fs, ft};
    for (int n = 0; n < 3; ++n)
        corners[n] = m_grid_corner[m_first_grid[triangle] + grid[n]];
    return m_first_patch[triangle] + patch_index(k, c.i, c.j, c.upper);
}

Rgb Radiosity::reflected(int polygon, int side, const Vec3& x) const {
    std::array<uint32_t, 3> corners;
    std::array<double, 3> weights;
    locate(polygon, x, corners, weights);
    Rgb sum(0.0);
    for (int c = 0; c < 3; ++c)
        sum += weights[c] * m_corner_value[2 * corners[c] + side];
    return sum;
}

const GatherMaps::Map& Radiosity::mapped(uint32_t triangle, GatherMaps& maps) const {
    GatherMaps::Map& m = maps.map[triangle];
    if (maps.stamp[triangle] != maps.gather) {
        const BarycentricMap& b = m_barycentric[triangle];
        const Vec3 e = maps.eye - b.origin;
        m.a_u = glm::dot(e, b.u);
        m.a_v = glm::dot(e, b.v);
        m.b_u = Vec3(glm::dot(maps.frame.t, b.u), glm::dot(maps.frame.b, b.u),
                     glm::dot(maps.frame.n, b.u));
        m.b_v = Vec3(glm::dot(maps.frame.t, b.v), glm::dot(maps.frame.b, b.v),
                     glm::dot(maps.frame.n, b.v));
        float* fm = maps.float_map.data() + size_t{triangle} * GatherMaps::kFloatMap;
        const double values[GatherMaps::kFloatMap] = {m.a_u,   m.a_v,   m.b_u.x, m.b_u.y,
                                                      m.b_u.z, m.b_v.x, m.b_v.y, m.b_v.z};
        for (int i = 0; i < GatherMaps::kFloatMap; ++i)
            fm[i] = static_cast<float>(values[i]);
        maps.stamp[triangle] = maps.gather;
    }
    return m;
}

Rgb Radiosity::gathered(const std::array<RasterTarget, kHemicubeFaces>& faces,
                        const DeltaFormFactors& dff, const HemicubePoints& points,
                        GatherMaps& maps) const {
    // reflected() with float barycentric coordinates and corner values, on the triangle the
    // pixel sees: the same cell and corners but where a coordinate lies within rounding of a
    // cell's or the triangle's edge (the corners are shared, so the value is continuous there).
    // kLanes pixels at a time, in tile-major order (a target's size is a multiple of it); each
    // lane sums its own pixels, in float, and the lanes are added in double at the end.
    using simd::kLanes;
    using simd::vf;
    using simd::vi;
    using simd::vu;
    using vd = double __attribute__((vector_size(8 * kLanes)));
    static_assert(kTilePixels % kLanes == 0);
    const vi grid_row = simd::splat(static_cast<int32_t>(m_grid_corner.size()));
    const uint32_t* k_of = reinterpret_cast<const uint32_t*>(m_k.data());
    const float* fm = maps.float_map.data();
    const float* gv = m_grid_float.data();
    const vf zero = simd::splat(0.0f), one = simd::splat(1.0f);
    vf sum_r = zero, sum_g = zero, sum_b = zero;
    for (int f = 0; f < kHemicubeFaces; ++f) {
        const RasterTarget& target = faces[f];
        const size_t n = target.id.size();
        for (size_t k = 0; k < n; k += kLanes) {
            vi id;
            std::memcpy(&id, target.id.data() + k, sizeof id);
            const vi seen = id != simd::splat(static_cast<int32_t>(kNoId));
            const uint32_t seen_bits = simd::bitmask(seen);
            if (seen_bits == 0) continue;
            const vi tri = seen ? simd::bits_as<vi>(simd::bits_as<vu>(id) >> 1) : simd::splat(0);
            const vi side = id & 1;
            // The maps of triangles first seen in this gather.
            const vi stamp = simd::gather(maps.stamp.data(), tri);
            for (uint32_t fresh =
                     simd::bitmask(stamp != simd::splat(static_cast<int32_t>(maps.gather))) &
                     seen_bits;
                 fresh != 0; fresh &= fresh - 1)
                mapped(static_cast<uint32_t>(tri[std::countr_zero(fresh)]), maps);
            vf dx, dy, dz, depth;
            std::memcpy(&dx, points.unit_float[f][0].data() + k, sizeof dx);
            std::memcpy(&dy, points.unit_float[f][1].data() + k, sizeof dy);
            std::memcpy(&dz, points.unit_float[f][2].data() + k, sizeof dz);
            std::memcpy(&depth, target.depth.data() + k, sizeof depth);
            const vf w = seen ? one / depth : zero;
            const vi at = tri * GatherMaps::kFloatMap;
            auto map = [&](int i) { return simd::gather(fm + i, at); };
            const vi area = simd::gather(m_area_mask.data(), tri);
            vf b1 = map(0) + w * (dx * map(2) + dy * map(3) + dz * map(4));
            vf b2 = map(1) + w * (dx * map(5) + dy * map(6) + dz * map(7));
            // (A triangle of no area takes its first corner, as locate() does; a NaN counts
            // as 0.)
            b1 = (area != 0) & (b1 > zero) ? (b1 < one ? b1 : one) : zero;
            const vf rest = one - b1;
            b2 = (area != 0) & (b2 > zero) ? (b2 < rest ? b2 : rest) : zero;
            // cell_index() and Radiosity::cell(), lane by lane.
            const vi kk = simd::gather(k_of, tri);
            const vf kf = __builtin_convertvector(kk, vf);
            const vf s = b1 * kf, t = b2 * kf;
            vi i = __builtin_convertvector(s, vi);
            i = i < kk - 1 ? i : kk - 1;
            vi j = __builtin_convertvector(t, vi);
            j = j < kk - 1 - i ? j : kk - 1 - i;
            vf fs = s - __builtin_convertvector(i, vf);
            vf ft = t - __builtin_convertvector(j, vf);
            fs = fs > zero ? (fs < one ? fs : one) : zero;
            ft = ft > zero ? (ft < one ? ft : one) : zero;
            const vf fsum = fs + ft;
            const vi above = fsum > one;
            const vi folded = above & (i + j > kk - 2);
            const vi upper = above & ~folded;
            fs = folded ? fs / fsum : fs;
            ft = folded ? ft / fsum : ft;
            const vi ij = j * (kk + 1) - ((j * (j - 1)) >> 1) + i;
            const vi ij1 = ij + (kk + 1 - j);
            const vi row = side * grid_row + simd::gather(m_first_grid.data(), tri);
            const vi c0 = 3 * (row + (upper ? ij1 + 1 : ij));
            const vi c1 = 3 * (row + (upper ? ij1 : ij + 1));
            const vi c2 = 3 * (row + (upper ? ij + 1 : ij1));
            const vf w0 = upper ? fsum - one : one - fs - ft;
            const vf w1 = upper ? one - fs : fs;
            const vf w2 = upper ? one - ft : ft;
            vd weight_d;
            std::memcpy(&weight_d, dff.face[f].data() + k, sizeof weight_d);
            const vf weight = seen ? __builtin_convertvector(weight_d, vf) : zero;
            auto channel = [&](int c) {
                return weight * (w0 * simd::gather(gv + c, c0) + w1 * simd::gather(gv + c, c1) +
                                 w2 * simd::gather(gv + c, c2));
            };
            sum_r += channel(0);
            sum_g += channel(1);
            sum_b += channel(2);
        }
    }
    Rgb sum(0.0);
    for (int l = 0; l < kLanes; ++l)
        sum += Rgb(sum_r[l], sum_g[l], sum_b[l]);
    return sum;
}

double Radiosity::form_factor(size_t patch, int side, const std::vector<uint32_t>& patches) const {
    const size_t row = 2 * patch + side;
    double sum = 0.0;
    for (const Entry& e : m_rows[row]) {
        if (std::find(patches.begin(), patches.end(), e.col) != patches.end()) sum += e.value;
    }
    return sum;
}

Rgb Radiosity::incident(size_t patch, int side) const {
    const size_t row = 2 * patch + side;
    Rgb sum(0.0);
    for (const Entry& e : m_rows[row])
        sum += double(e.value) * (m_b[e.col] - m_e[e.col]);
    return m_direct[row] + sum;
}

double Radiosity::form_factor_total(size_t patch, int side) const {
    const size_t row = 2 * patch + side;
    double sum = 0.0;
    for (const Entry& e : m_rows[row])
        sum += e.value;
    return sum;
}

Radiosity solve_radiosity(const Scene& scene, const VisibleSurfaceProcessor& vsp,
                          const EmitterTable& emitters, const RadiosityParams& params) {
    HCRT_CHECK(params.patch_size > 0.0);
    const auto start = std::chrono::steady_clock::now();
    Radiosity r;
    r.m_scene = &scene;
    const size_t triangles = scene.triangles.size();
    r.m_k.assign(triangles, 1);
    r.m_first_patch.assign(triangles, 0);
    r.m_first_grid.assign(triangles, 0);
    // A point's barycentric coordinates u = (d11 (d.e1) - d01 (d.e2)) / D and
    // v = (d00 (d.e2) - d01 (d.e1)) / D (d = x - v0, D = d00 d11 - d01^2), folded into two
    // vectors: locate() then takes two dot products per triangle it tries.
    r.m_barycentric.resize(triangles);
    for (size_t t = 0; t < triangles; ++t) {
        const Triangle& tri = scene.triangles[t];
        const Vec3& v0 = scene.positions[tri.v[0]];
        const Vec3 e1 = scene.positions[tri.v[1]] - v0, e2 = scene.positions[tri.v[2]] - v0;
        const double d00 = glm::dot(e1, e1), d01 = glm::dot(e1, e2), d11 = glm::dot(e2, e2);
        const double denom = d00 * d11 - d01 * d01;
        Radiosity::BarycentricMap& m = r.m_barycentric[t];
        m.origin = v0;
        m.valid = denom > 0.0;
        if (m.valid) {
            m.u = (d11 * e1 - d01 * e2) / denom;
            m.v = (d00 * e2 - d01 * e1) / denom;
        }
    }
    // Patches: k per polygon, from its longest triangle edge.
    const double quantum = 1e-9 * std::max(scene.bounds.diagonal(), 1e-300);
    std::unordered_map<CornerKey, uint32_t, CornerHash> welded;
    uint32_t corner_count = 0;
    for (int p = 0; p < static_cast<int>(scene.polygons.size()); ++p) {
        const Polygon& pg = scene.polygons[p];
        const int k = polygon_subdivision(scene, p, params.patch_size);
        for (int t = pg.first_triangle; t < pg.first_triangle + pg.triangle_count; ++t) {
            const Triangle& tri = scene.triangles[t];
            const Vec3& v0 = scene.positions[tri.v[0]];
            const Vec3 e1 = scene.positions[tri.v[1]] - v0, e2 = scene.positions[tri.v[2]] - v0;
            auto at = [&](int s, int u) {
                return v0 + (double(s) / k) * e1 + (double(u) / k) * e2;
            };
            r.m_k[t] = k;
            r.m_first_patch[t] = static_cast<uint32_t>(r.m_polygon.size());
            r.m_first_grid[t] = static_cast<uint32_t>(r.m_grid_corner.size());
            for (int u = 0; u <= k; ++u) {
                for (int s = 0; s + u <= k; ++s) {
                    const Vec3 x = at(s, u);
                    const CornerKey key{p, std::llround(x.x / quantum), std::llround(x.y / quantum),
                                        std::llround(x.z / quantum)};
                    auto [it, inserted] = welded.try_emplace(key, corner_count);
                    if (inserted) ++corner_count;
                    r.m_grid_corner.push_back(it->second);
                }
            }
            HCRT_CHECK_EQ(r.m_grid_corner.size() - r.m_first_grid[t], size_t{grid_size(k)});
            const double area = 0.5 * glm::length(glm::cross(e1, e2)) / (double(k) * k);
            for (int j = 0; j < k; ++j) {
                for (int i = 0; i < k - j; ++i) {
                    for (const bool upper : {false, true}) {
                        if (upper && i + j > k - 2) continue;
                        HCRT_DCHECK(r.m_polygon.size() - r.m_first_patch[t] ==
                                    size_t{patch_index(k, i, j, upper)});
                        const auto c = patch_corners(i, j, upper);
                        r.m_polygon.push_back(p);
                        r.m_centre.push_back(
                            (at(c[0][0], c[0][1]) + at(c[1][0], c[1][1]) + at(c[2][0], c[2][1])) /
                            3.0);
                        r.m_area.push_back(area);
                    }
                }
            }
        }
    }
    const size_t patches = r.m_polygon.size();
    const size_t sides = 2 * patches;
    r.m_e.assign(sides, Rgb(0.0));
    r.m_rho.assign(sides, Rgb(0.0));
    for (size_t i = 0; i < patches; ++i) {
        const int p = r.m_polygon[i];
        const Rgb rho = scene.material_of(p).diffuse;
        const uint32_t id = emitters.raster_id[p];
        for (int side = 0; side < 2; ++side) {
            r.m_rho[2 * i + side] = rho;
            if (id < emitters.count()) r.m_e[2 * i + side] = emitters.intensity[2 * id + side];
        }
    }

    // Rows of F, one hemi-cube per patch side.
    const DeltaFormFactors& dff = shared_delta_form_factors(params.hemicube, params.rule);
    const HemicubePoints points = make_hemicube_points(params.hemicube);
    struct Local {
        HemicubeState hemicube;
        RasterStats stats;
        std::vector<double> sum;
        std::vector<uint32_t> touched;
        std::vector<uint64_t> touched_bits;  // per side: a bit set while it is in `touched`
        GatherMaps maps;
    };
    tbb::enumerable_thread_specific<Local> locals;
    std::vector<std::vector<Radiosity::Entry>> rows(sides);
    std::vector<char> enclosed(sides, 0);  // (char: written from several threads)
    r.m_direct.assign(sides, Rgb(0.0));
    // Progress: the rows are most of the work; the iterations follow. What is reported never
    // falls: rows finish on any thread, and the residual need not fall every iteration.
    std::mutex progress_mutex;
    size_t rows_done = 0;  // under progress_mutex
    double reported = 0.0;
    auto report = [&](double fraction) {
        if (fraction < reported) return;
        reported = fraction;
        params.progress(fraction);
    };
    auto stopped = [&] { return params.cancel && params.cancel->load(std::memory_order_relaxed); };
    // The parts' rows: runs of kPartRun rows dealt round robin, so that each part has rows
    // from all over the scene. `order` lists them part by part, each part's ascending: the
    // layout in which a split pre-pass gives each part's values of its rows to every part.
    const int parts = std::max(params.parts, 1);
    const bool split = parts > 1;
    HCRT_CHECK(!split || (params.share && params.part >= 0 && params.part < parts));
    HCRT_CHECK_LT(sides, size_t{std::numeric_limits<uint32_t>::max()});
    std::vector<uint32_t> order;
    order.reserve(sides);
    std::vector<size_t> part_first(parts + 1, 0);
    for (int p = 0; p < parts; ++p) {
        part_first[p] = order.size();
        for (size_t run = size_t(p) * kPartRun; run < sides; run += size_t(parts) * kPartRun) {
            for (size_t row = run; row < std::min(run + kPartRun, sides); ++row)
                order.push_back(static_cast<uint32_t>(row));
        }
    }
    part_first[parts] = order.size();
    const size_t own_begin = part_first[split ? params.part : 0];
    const size_t own_end = part_first[(split ? params.part : 0) + 1];
    auto share_rows = [&](int width, auto&& own, auto&& all) {
        HCRT_CHECK_LT(sides * size_t(width), size_t{std::numeric_limits<int>::max()});
        std::vector<double> values(sides * width, 0.0);
        for (size_t i = own_begin; i < own_end; ++i)
            own(order[i], &values[i * width]);
        std::vector<int> counts(parts);
        for (int p = 0; p < parts; ++p)
            counts[p] = static_cast<int>((part_first[p + 1] - part_first[p]) * width);
        params.share(values, counts);
        for (size_t i = 0; i < sides; ++i)
            all(order[i], &values[i * width]);
    };
    tbb::parallel_for(tbb::blocked_range<size_t>(own_begin, own_end, 16), [&](const auto& range) {
        if (stopped()) return;
        Local& local = locals.local();
        if (local.sum.size() != sides) {
            local.sum.assign(sides, 0.0);
            local.touched_bits.assign((sides + 63) / 64, 0);
        }
        for (size_t at = range.begin(); at != range.end(); ++at) {
            const size_t row = order[at];
            const size_t i = row / 2;
            const Vec3 normal = scene.polygons[r.m_polygon[i]].normal * (row % 2 ? -1.0 : 1.0);
            const Vec3 eye = r.m_centre[i] + params.offsets.offset * normal;
            const Frame frame = make_frame(normal);
            const MultiView view =
                make_hemicube_view(eye, frame, params.hemicube, params.offsets.near);
            vsp.render(view, local.hemicube.faces, local.hemicube.scratch, local.stats);
            local.touched.clear();
            double back_share = 0.0;
            // Each pixel's patch: the cell its point falls in on the triangle it sees, found as
            // the final gather finds it (in double).
            begin_gather(local.maps, triangles, eye, frame);
            uint32_t run_stored = kNoId;
            const GatherMaps::Map* map = nullptr;
            bool area = false;
            int k_run = 1;
            uint32_t first_patch = 0;
            for (int f = 0; f < kHemicubeFaces; ++f) {
                const RasterTarget& target = local.hemicube.faces[f];
                for (size_t k = 0; k < target.id.size(); ++k) {
                    const uint32_t stored = target.id[k];
                    if (stored == kNoId) continue;
                    if (seen_from_back(stored)) back_share += dff.face[f][k];
                    if (stored != run_stored) {
                        run_stored = stored;
                        const uint32_t t = decoded_id(stored);
                        map = &r.mapped(t, local.maps);
                        area = r.m_barycentric[t].valid;
                        k_run = r.m_k[t];
                        first_patch = r.m_first_patch[t];
                    }
                    double b1 = 0.0, b2 = 0.0;
                    if (area) {
                        const Vec3& d = points.unit_point[f][k];
                        const double w = 1.0 / double(target.depth[k]);
                        b1 = map->a_u + w * glm::dot(d, map->b_u);
                        b2 = map->a_v + w * glm::dot(d, map->b_v);
                    }
                    const CellIndex c = cell_index(k_run, b1, b2);
                    const size_t j = first_patch + patch_index(k_run, c.i, c.j, c.upper);
                    const uint32_t col =
                        static_cast<uint32_t>(2 * j + (seen_from_back(stored) ? 1 : 0));
                    if (local.sum[col] == 0.0) {
                        local.touched.push_back(col);
                        local.touched_bits[col / 64] |= uint64_t{1} << (col % 64);
                    }
                    local.sum[col] += dff.face[f][k];
                }
            }
            if (params.direct) r.m_direct[row] = params.direct(r.m_centre[i], normal);
            enclosed[row] = back_share >= kEnclosedShare;
            // The row in column order. Where the row holds many of the sides, reading the bits
            // in order is cheaper than sorting; both give the same order.
            std::vector<uint64_t>& bits = local.touched_bits;
            if (local.touched.size() * 8 >= bits.size()) {
                local.touched.clear();
                for (size_t w = 0; w < bits.size(); ++w) {
                    for (uint64_t b = bits[w]; b != 0; b &= b - 1)
                        local.touched.push_back(
                            static_cast<uint32_t>(64 * w + std::countr_zero(b)));
                    bits[w] = 0;
                }
            } else {
                std::sort(local.touched.begin(), local.touched.end());
                for (const uint32_t col : local.touched)
                    bits[col / 64] = 0;
            }
            rows[row].reserve(local.touched.size());
            for (const uint32_t col : local.touched) {
                rows[row].push_back({col, static_cast<float>(local.sum[col])});
                local.sum[col] = 0.0;
            }
        }
        if (params.progress) {
            std::lock_guard<std::mutex> lock(progress_mutex);
            rows_done += range.size();
            report(0.9 * double(rows_done) / double(std::max<size_t>(own_end - own_begin, 1)));
        }
    });
    if (stopped()) throw RenderCancelled();
    r.m_rows = std::move(rows);
    size_t entries = 0;
    for (const auto& row : r.m_rows)
        entries += row.size();
    if (split) {
        std::vector<double> part_entries(parts, 0.0);
        part_entries[params.part] = double(entries);
        params.share(part_entries, std::vector<int>(parts, 1));
        entries = 0;
        for (const double e : part_entries)
            entries += static_cast<size_t>(e);
        share_rows(
            1, [&](size_t row, double* v) { v[0] = enclosed[row]; },
            [&](size_t row, const double* v) { enclosed[row] = v[0] != 0.0; });
    }

    // The light straight from the emitters: the render's own direct term where it is given
    // (exact, or light-directed with the emitter resolved however small it looks), else the
    // row's pixels that see an emitter.
    if (!params.direct) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, sides, 256), [&](const auto& range) {
            for (size_t row = range.begin(); row != range.end(); ++row) {
                for (const Radiosity::Entry& e : r.m_rows[row])
                    r.m_direct[row] += double(e.value) * r.m_e[e.col];
            }
        });
    }
    // Jacobi iterations of B = E + rho (D + F (B - E)): the reflected radiosity B - E is what
    // the hemi-cubes carry, so emitted light arrives by D alone.
    r.m_b = r.m_e;
    std::vector<Rgb> next(sides), reflected(sides, Rgb(0.0));
    std::vector<double> change(sides);
    for (int iteration = 1; iteration <= params.max_iterations; ++iteration) {
        tbb::parallel_for(
            tbb::blocked_range<size_t>(own_begin, own_end, 256), [&](const auto& range) {
                for (size_t at = range.begin(); at != range.end(); ++at) {
                    const size_t row = order[at];
                    Rgb gathered(0.0);
                    for (const Radiosity::Entry& e : r.m_rows[row])
                        gathered += double(e.value) * reflected[e.col];
                    next[row] = r.m_e[row] + r.m_rho[row] * (r.m_direct[row] + gathered);
                    change[row] = max_channel(next[row] - r.m_b[row]);
                }
            });
        if (split) {
            share_rows(
                4,
                [&](size_t row, double* v) {
                    for (int c = 0; c < 3; ++c)
                        v[c] = next[row][c];
                    v[3] = change[row];
                },
                [&](size_t row, const double* v) {
                    next[row] = Rgb(v[0], v[1], v[2]);
                    change[row] = v[3];
                });
        }
        r.m_b.swap(next);
        for (size_t row = 0; row < sides; ++row)
            reflected[row] = r.m_b[row] - r.m_e[row];
        // Measured against the largest reflected radiosity: emitters' own light, often far
        // brighter, would hide an unconverged bounce.
        double largest = 0.0, largest_change = 0.0;
        for (size_t row = 0; row < sides; ++row) {
            largest = std::max(largest, max_channel(r.m_b[row] - r.m_e[row]));
            largest_change = std::max(largest_change, change[row]);
        }
        r.m_stats.iterations = iteration;
        r.m_stats.residual = largest > 0.0 ? largest_change / largest : 0.0;
        if (r.m_stats.residual <= params.tolerance) break;
        if (stopped()) throw RenderCancelled();
        // (The residual falls about geometrically: report its progress towards the tolerance.)
        if (params.progress && r.m_stats.residual > 0.0) {
            const double to_go = std::log(r.m_stats.residual / params.tolerance);
            report(0.9 + 0.1 * std::clamp(1.0 - to_go / 10.0, 0.0, 0.99));
        }
    }
    if (params.progress) report(1.0);

    // Corners: the area-weighted mean of the reflected radiosity of the patch sides around
    // them. A patch side enclosed by a solid (a floor patch whose centre lies under a box
    // standing on it) is dark, but the part of it outside the solid is not: it counts only
    // at corners that no open patch side reaches, and the corners that none reaches but an
    // open corner of one of their patches does take the mean of those open corners. So the
    // box's shadow does not spread a patch's width out across the floor, where every other
    // point's gather would see it.
    const size_t corner_sides = 2 * size_t{corner_count};
    std::vector<double> open_weight(corner_sides, 0.0), enclosed_weight(corner_sides, 0.0);
    std::vector<Rgb> enclosed_value(corner_sides, Rgb(0.0));
    r.m_corner_value.assign(corner_sides, Rgb(0.0));
    auto for_each_patch = [&](auto&& visit) {
        for (size_t t = 0; t < triangles; ++t) {
            const int k = r.m_k[t];
            for (int j = 0; j < k; ++j) {
                for (int i = 0; i < k - j; ++i) {
                    for (const bool upper : {false, true}) {
                        if (upper && i + j > k - 2) continue;
                        std::array<uint32_t, 3> corners;
                        int n = 0;
                        for (const auto& [s, u] : patch_corners(i, j, upper))
                            corners[n++] = r.m_grid_corner[r.m_first_grid[t] + grid_index(k, s, u)];
                        visit(r.m_first_patch[t] + patch_index(k, i, j, upper), corners);
                    }
                }
            }
        }
    };
    for_each_patch([&](size_t patch, const std::array<uint32_t, 3>& corners) {
        for (int side = 0; side < 2; ++side) {
            const size_t row = 2 * patch + side;
            const Rgb value = r.m_area[patch] * (r.m_b[row] - r.m_e[row]);
            for (const uint32_t c : corners) {
                if (enclosed[row]) {
                    enclosed_weight[2 * c + side] += r.m_area[patch];
                    enclosed_value[2 * c + side] += value;
                } else {
                    open_weight[2 * c + side] += r.m_area[patch];
                    r.m_corner_value[2 * c + side] += value;
                }
            }
        }
    });
    for (size_t cs = 0; cs < corner_sides; ++cs) {
        if (open_weight[cs] > 0.0) r.m_corner_value[cs] /= open_weight[cs];
    }
    std::vector<Rgb> borrowed(corner_sides, Rgb(0.0));
    std::vector<int> lenders(corner_sides, 0);
    for_each_patch([&](size_t, const std::array<uint32_t, 3>& corners) {
        for (int side = 0; side < 2; ++side) {
            for (const uint32_t c : corners) {
                if (open_weight[2 * c + side] > 0.0) continue;
                for (const uint32_t o : corners) {
                    if (open_weight[2 * o + side] == 0.0) continue;
                    borrowed[2 * c + side] += r.m_corner_value[2 * o + side];
                    ++lenders[2 * c + side];
                }
            }
        }
    });
    for (size_t cs = 0; cs < corner_sides; ++cs) {
        if (open_weight[cs] > 0.0) continue;
        if (lenders[cs] > 0) {
            r.m_corner_value[cs] = borrowed[cs] / double(lenders[cs]);
        } else if (enclosed_weight[cs] > 0.0) {
            r.m_corner_value[cs] = enclosed_value[cs] / enclosed_weight[cs];
        }
    }
    // The corners' values in float, per triangle grid corner, for gathered().
    const size_t grid = r.m_grid_corner.size();
    r.m_grid_float.resize(2 * grid * 3);
    for (int side = 0; side < 2; ++side) {
        for (size_t g = 0; g < grid; ++g) {
            const Rgb& value = r.m_corner_value[2 * size_t{r.m_grid_corner[g]} + side];
            for (int a = 0; a < 3; ++a)
                r.m_grid_float[3 * (side * grid + g) + a] = static_cast<float>(value[a]);
        }
    }
    r.m_area_mask.resize(triangles);
    for (size_t t = 0; t < triangles; ++t)
        r.m_area_mask[t] = r.m_barycentric[t].valid ? ~0u : 0u;
    r.m_stats.patches = patches;
    r.m_stats.form_factors = entries;
    r.m_stats.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

Rgb gather_reflected_radiosity(const Radiosity& radiosity, const VisibleSurfaceProcessor& vsp,
                               const DeltaFormFactors& dff, const HemicubePoints& points,
                               const HemicubeParams& params, const Vec3& p, const Vec3& n,
                               double angle, HemicubeState& state, GatherMaps& maps,
                               RasterStats& stats) {
    const Frame frame = rotate_about_normal(make_frame(n), angle);
    const Vec3 eye = p + params.offset * n;
    const MultiView view = make_hemicube_view(eye, frame, params.n, params.near);
    vsp.render(view, state.faces, state.scratch, stats);
    begin_gather(maps, radiosity.triangle_count(), eye, frame);
    return radiosity.gathered(state.faces, dff, points, maps);
}

}  // namespace hcrt
