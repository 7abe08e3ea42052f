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
#include <stdexcept>
#include <unordered_map>

#include "core/cancelled.h"
#include "core/check.h"
#include "raster/simd.h"
#include "raster/view.h"

namespace hcrt {
namespace {

// A patch side whose hemi-cube sees back sides over at least this share of its form factor
// (of 1) is enclosed by a solid: it sees the inside of the solid's faces and nothing else.
constexpr double kEnclosedShare = 0.99;

double max_channel(const Rgb& c) {
    return std::max({std::abs(c.r), std::abs(c.g), std::abs(c.b)});
}

// Starts a gather (or a patch's row) from eye in frame: maps are remade as pixels first see
// their triangles.
void begin_gather(GatherMaps& maps, size_t triangles, const Vec3& eye, const Frame& frame) {
    if (maps.stamp.size() != triangles) {
        maps.stamp.assign(triangles, 0);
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
    return patch_grid_size(scene, patch_size);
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

Rgb Radiosity::reflected(int polygon, int side, const Vec3& x) const {
    std::array<uint32_t, 3> corners;
    std::array<double, 3> weights;
    m_grid.locate(*m_scene, polygon, x, corners, weights);
    Rgb sum(0.0);
    for (int c = 0; c < 3; ++c)
        sum += weights[c] * m_corner_value[2 * corners[c] + side];
    return sum;
}

namespace {

// Triangle `triangle`'s map in the current gather, made on first use.
void map_triangle(const std::vector<PatchGrid::BarycentricMap>& barycentric, uint32_t triangle,
                  GatherMaps& maps) {
    if (maps.stamp[triangle] == maps.gather) return;
    const PatchGrid::BarycentricMap& b = barycentric[triangle];
    const Vec3 e = maps.eye - b.origin;
    const Frame& f = maps.frame;
    const double values[GatherMaps::kFloatMap] = {
        glm::dot(e, b.u),   glm::dot(e, b.v),   glm::dot(f.t, b.u), glm::dot(f.b, b.u),
        glm::dot(f.n, b.u), glm::dot(f.t, b.v), glm::dot(f.b, b.v), glm::dot(f.n, b.v)};
    float* fm = maps.float_map.data() + size_t{triangle} * GatherMaps::kFloatMap;
    for (int i = 0; i < GatherMaps::kFloatMap; ++i)
        fm[i] = static_cast<float>(values[i]);
    maps.stamp[triangle] = maps.gather;
}

// Per scene triangle: all ones where it has area.
std::vector<uint32_t> make_area_mask(const PatchGrid& grid) {
    std::vector<uint32_t> mask(grid.barycentric.size());
    for (size_t t = 0; t < mask.size(); ++t)
        mask[t] = grid.barycentric[t].valid ? ~0u : 0u;
    return mask;
}

// What a SIMD vector of hemi-cube pixels sees: the triangle, side and patch cell of each
// lane, and its weights at the cell's three corners with their offsets into a solution's
// float corner values (Radiosity::m_grid_float).
struct SeenLanes {
    simd::vi seen, tri, side, i, j, upper;
    simd::vf w0, w1, w2;
    simd::vi c0, c1, c2;
};

// For each SIMD vector of pixels of `faces` that sees something: sink(f, k, lanes), for lanes
// k .. k + kLanes of face f. `area_mask` is all ones for each triangle of the grid with area.
template <typename Sink>
void for_each_seen_lanes(const PatchGrid& grid, const std::vector<uint32_t>& area_mask,
                         const std::array<RasterTarget, kHemicubeFaces>& faces,
                         const HemicubePoints& points, GatherMaps& maps, Sink&& sink) {
    // reflected() with float barycentric coordinates and corner values, on the triangle the
    // pixel sees: the same cell and corners but where a coordinate lies within rounding of a
    // cell's or the triangle's edge (the corners are shared, so the value is continuous there).
    // kLanes pixels at a time, in tile-major order (a target's size is a multiple of it):
    using simd::kLanes;
    using simd::vf;
    using simd::vi;
    using simd::vu;
    static_assert(kTilePixels % kLanes == 0);
    constexpr uint32_t kAllLanes = kLanes == 32 ? ~0u : (1u << kLanes) - 1;
    const vi grid_row = simd::splat(static_cast<int32_t>(grid.grid_corner.size()));
    const uint32_t* k_of = reinterpret_cast<const uint32_t*>(grid.k.data());
    const float* fm = maps.float_map.data();
    const vf zero = simd::splat(0.0f), one = simd::splat(1.0f);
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
            // Where every lane sees the same triangle (most of a hemi-cube, most of the time),
            // its values are read once and spread over the lanes: the same values the gathers
            // would give.
            const bool one_triangle =
                seen_bits == kAllLanes && simd::bitmask(tri == simd::splat(tri[0])) == kAllLanes;
            if (one_triangle) {
                if (maps.stamp[tri[0]] != maps.gather)
                    map_triangle(grid.barycentric, static_cast<uint32_t>(tri[0]), maps);
            } else {
                // The maps of triangles first seen in this gather.
                const vi stamp = simd::gather(maps.stamp.data(), tri);
                for (uint32_t fresh =
                         simd::bitmask(stamp != simd::splat(static_cast<int32_t>(maps.gather))) &
                         seen_bits;
                     fresh != 0; fresh &= fresh - 1)
                    map_triangle(grid.barycentric,
                                 static_cast<uint32_t>(tri[std::countr_zero(fresh)]), maps);
            }
            auto per_triangle = [&](const uint32_t* base, const vi& index) {
                return one_triangle ? simd::splat(static_cast<int32_t>(base[index[0]]))
                                    : simd::gather(base, index);
            };
            auto per_triangle_f = [&](const float* base, const vi& index) {
                return one_triangle ? simd::splat(base[index[0]]) : simd::gather(base, index);
            };
            vf dx, dy, dz, depth;
            std::memcpy(&dx, points.unit_float[f][0].data() + k, sizeof dx);
            std::memcpy(&dy, points.unit_float[f][1].data() + k, sizeof dy);
            std::memcpy(&dz, points.unit_float[f][2].data() + k, sizeof dz);
            std::memcpy(&depth, target.depth.data() + k, sizeof depth);
            const vf w = seen ? one / depth : zero;
            const vi at = tri * GatherMaps::kFloatMap;
            auto map = [&](int i) { return per_triangle_f(fm + i, at); };
            const vi area = per_triangle(area_mask.data(), tri);
            vf b1 = map(0) + w * (dx * map(2) + dy * map(3) + dz * map(4));
            vf b2 = map(1) + w * (dx * map(5) + dy * map(6) + dz * map(7));
            // (A triangle of no area takes its first corner, as locate() does; a NaN counts
            // as 0.)
            b1 = (area != 0) & (b1 > zero) ? (b1 < one ? b1 : one) : zero;
            const vf rest = one - b1;
            b2 = (area != 0) & (b2 > zero) ? (b2 < rest ? b2 : rest) : zero;
            // cell_index() and Radiosity::cell(), lane by lane.
            const vi kk = per_triangle(k_of, tri);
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
            const vi row = side * grid_row + per_triangle(grid.first_grid.data(), tri);
            const vi c0 = 3 * (row + (upper ? ij1 + 1 : ij));
            const vi c1 = 3 * (row + (upper ? ij1 : ij + 1));
            const vi c2 = 3 * (row + (upper ? ij + 1 : ij1));
            const vf w0 = upper ? fsum - one : one - fs - ft;
            const vf w1 = upper ? one - fs : fs;
            const vf w2 = upper ? one - ft : ft;
            sink(f, k, SeenLanes{seen, tri, side, i, j, upper, w0, w1, w2, c0, c1, c2});
        }
    }
}

}  // namespace

Rgb Radiosity::gathered(const std::array<RasterTarget, kHemicubeFaces>& faces,
                        const DeltaFormFactors& dff, const HemicubePoints& points,
                        GatherMaps& maps) const {
    // Each lane sums its own pixels, in float, and the lanes are added in double at the end.
    using simd::kLanes;
    using simd::vf;
    using simd::vi;
    using vd = double __attribute__((vector_size(8 * kLanes)));
    const float* gv = m_grid_float.data();
    const vf zero = simd::splat(0.0f);
    vf sum_r = zero, sum_g = zero, sum_b = zero;
    for_each_seen_lanes(
        m_grid, m_area_mask, faces, points, maps, [&](int f, size_t k, const SeenLanes& l) {
            vd weight_d;
            std::memcpy(&weight_d, dff.face[f].data() + k, sizeof weight_d);
            const vf weight = l.seen ? __builtin_convertvector(weight_d, vf) : zero;
            auto channel = [&](int c) {
                return weight *
                       (l.w0 * simd::gather(gv + c, l.c0) + l.w1 * simd::gather(gv + c, l.c1) +
                        l.w2 * simd::gather(gv + c, l.c2));
            };
            sum_r += channel(0);
            sum_g += channel(1);
            sum_b += channel(2);
        });
    Rgb sum(0.0);
    for (int l = 0; l < kLanes; ++l)
        sum += Rgb(sum_r[l], sum_g[l], sum_b[l]);
    return sum;
}

void Radiosity::seen_values(const std::array<RasterTarget, kHemicubeFaces>& faces,
                            const HemicubePoints& points, GatherMaps& maps,
                            SeenRadiosity& out) const {
    using simd::vf;
    using simd::vi;
    const float* gv = m_grid_float.data();
    const vf zero = simd::splat(0.0f);
    // (Only the pixels that see something are written: the others are left as they were.)
    for (int f = 0; f < kHemicubeFaces; ++f) {
        for (auto& channel : out.value[f])
            channel.resize(faces[f].id.size());
    }
    for_each_seen_lanes(m_grid, m_area_mask, faces, points, maps,
                        [&](int f, size_t k, const SeenLanes& l) {
                            for (int c = 0; c < 3; ++c) {
                                const vf v = l.seen ? l.w0 * simd::gather(gv + c, l.c0) +
                                                          l.w1 * simd::gather(gv + c, l.c1) +
                                                          l.w2 * simd::gather(gv + c, l.c2)
                                                    : zero;
                                std::memcpy(out.value[f][c].data() + k, &v, sizeof v);
                            }
                        });
}

const FormFactorRows& Radiosity::rows() const {
    if (m_rows.rows.empty() && m_grid.patch_count() > 0)
        throw std::logic_error("a radiosity solution restored from a checkpoint has no rows");
    return m_rows;
}

double Radiosity::form_factor(size_t patch, int side, const std::vector<uint32_t>& patches) const {
    const size_t row = 2 * patch + side;
    double sum = 0.0;
    for (const FormFactorEntry& e : rows().rows[row]) {
        if (std::find(patches.begin(), patches.end(), e.col) != patches.end()) sum += e.value;
    }
    return sum;
}

Rgb Radiosity::incident(size_t patch, int side) const {
    const size_t row = 2 * patch + side;
    Rgb sum(0.0);
    for (const FormFactorEntry& e : rows().rows[row])
        sum += double(e.value) * (m_sides.b[e.col] - m_sides.e[e.col]);
    return rows().direct[row] + sum;
}

double Radiosity::form_factor_total(size_t patch, int side) const {
    const size_t row = 2 * patch + side;
    double sum = 0.0;
    for (const FormFactorEntry& e : rows().rows[row])
        sum += e.value;
    return sum;
}

Radiosity::Radiosity(const Scene& scene, PatchGrid grid, PatchSides sides, FormFactorRows rows,
                     std::vector<Rgb> corner_value, RadiosityStats stats)
    : m_scene(&scene),
      m_grid(std::move(grid)),
      m_sides(std::move(sides)),
      m_rows(std::move(rows)),
      m_corner_value(std::move(corner_value)),
      m_stats(stats) {
    // The corners' values in float, per triangle grid corner, for gathered().
    const size_t grid_corners = m_grid.grid_corner.size();
    m_grid_float.resize(2 * grid_corners * 3);
    for (int side = 0; side < 2; ++side) {
        for (size_t g = 0; g < grid_corners; ++g) {
            const Rgb& value = m_corner_value[2 * size_t{m_grid.grid_corner[g]} + side];
            for (int a = 0; a < 3; ++a)
                m_grid_float[3 * (side * grid_corners + g) + a] = static_cast<float>(value[a]);
        }
    }
    m_area_mask = make_area_mask(m_grid);
}

namespace {

// The pre-pass's progress: the rows are most of the work; the iterations follow. What is
// reported never falls: rows finish on any thread, and the residual need not fall every
// iteration.
class PrepassProgress {
  public:
    explicit PrepassProgress(const RadiosityParams& params) : m_params(params) {}
    bool stopped() const {
        return m_params.cancel && m_params.cancel->load(std::memory_order_relaxed);
    }
    // `rows` more of `total` rows are built.
    void rows_built(size_t rows, size_t total) {
        if (!m_params.progress) return;
        std::lock_guard<std::mutex> lock(m_mutex);
        m_rows_done += rows;
        report(0.9 * double(m_rows_done) / double(std::max<size_t>(total, 1)));
    }
    // An iteration ended with `residual`. (It falls about geometrically: its progress towards
    // the tolerance is reported.)
    void iterated(double residual) {
        if (!m_params.progress || !(residual > 0.0)) return;
        const double to_go = std::log(residual / m_params.tolerance);
        report(0.9 + 0.1 * std::clamp(1.0 - to_go / 10.0, 0.0, 0.99));
    }
    void finished() {
        if (m_params.progress) report(1.0);
    }

  private:
    void report(double fraction) {
        if (fraction < m_reported) return;
        m_reported = fraction;
        m_params.progress(fraction);
    }
    const RadiosityParams& m_params;
    std::mutex m_mutex;
    size_t m_rows_done = 0;  // under m_mutex
    double m_reported = 0.0;
};

// E and rho of every patch side; B is left empty.
PatchSides make_patch_sides(const Scene& scene, const PatchGrid& grid,
                            const EmitterTable& emitters) {
    const size_t sides = 2 * grid.patch_count();
    PatchSides ps;
    ps.e.assign(sides, Rgb(0.0));
    ps.rho.assign(sides, Rgb(0.0));
    for (size_t i = 0; i < grid.patch_count(); ++i) {
        const int p = grid.polygon[i];
        const Rgb rho = scene.material_of(p).diffuse;
        const uint32_t id = emitters.raster_id[p];
        for (int side = 0; side < 2; ++side) {
            ps.rho[2 * i + side] = rho;
            if (id < emitters.count()) ps.e[2 * i + side] = emitters.intensity[2 * id + side];
        }
    }
    return ps;
}

// Per polygon side (2 polygon + side): whether some of the scene may lie in front of it, by
// more than half the hemi-cube's offset (a corner of the scene's bounds does). A side with
// nothing in front, such as the outside of a room's walls or the underside of a floor at the
// scene's edge, sees nothing: its row is empty and no light reaches it, so its hemi-cube need
// not be rasterized.
std::vector<char> sides_facing_scene(const Scene& scene, double offset) {
    std::vector<char> facing(2 * scene.polygons.size(), 0);
    const Aabb& b = scene.bounds;
    for (size_t p = 0; p < scene.polygons.size(); ++p) {
        const Vec3& n = scene.polygons[p].normal;
        const double d = glm::dot(n, scene.polygon_vertex(static_cast<int>(p), 0));
        double lo = kInfinity, hi = -kInfinity;
        for (int c = 0; c < 8; ++c) {
            const Vec3 corner((c & 1) ? b.hi.x : b.lo.x, (c & 2) ? b.hi.y : b.lo.y,
                              (c & 4) ? b.hi.z : b.lo.z);
            const double h = glm::dot(n, corner) - d;
            lo = std::min(lo, h);
            hi = std::max(hi, h);
        }
        facing[2 * p] = hi > 0.5 * offset;
        facing[2 * p + 1] = -lo > 0.5 * offset;
    }
    return facing;
}

// One thread's rows of F: a full hemi-cube at each patch side's centre, each pixel's delta
// form factor summed into the patch side it sees.
class RowBuilder {
  public:
    RowBuilder(const Scene& scene, const VisibleSurfaceProcessor& vsp, const PatchGrid& grid,
               const RadiosityParams& params, const DeltaFormFactors& dff,
               const HemicubePoints& points, const std::vector<char>& facing,
               const std::vector<uint32_t>& area_mask)
        : m_scene(scene),
          m_vsp(vsp),
          m_grid(grid),
          m_params(params),
          m_dff(dff),
          m_points(points),
          m_facing(facing),
          m_area_mask(area_mask) {}

    // Row `row` (patch side) into `rows`, with its direct light and whether it is enclosed.
    void build(size_t row, FormFactorRows& rows);
    RasterStats stats;

  private:
    // The light arriving straight from the emitters at side `side` of patch i: at its centre,
    // or a group's mean over its samples.
    Rgb direct_light(size_t i, int side) const;
    // Sums the pixels' form factors into m_sum by the patch side each sees; returns the share
    // of the hemi-cube that sees back sides.
    double sum_pixels(const Vec3& eye, const Frame& frame);
    // The touched patch sides in column order, into the row, clearing the sums.
    void take_row(std::vector<FormFactorEntry>& row);

    const Scene& m_scene;
    const VisibleSurfaceProcessor& m_vsp;
    const PatchGrid& m_grid;
    const RadiosityParams& m_params;
    const DeltaFormFactors& m_dff;
    const HemicubePoints& m_points;
    const std::vector<char>& m_facing;  // sides_facing_scene()
    const std::vector<uint32_t>& m_area_mask;
    HemicubeState m_hemicube;
    std::vector<double> m_sum;
    std::vector<uint32_t> m_touched;
    std::vector<uint64_t> m_touched_bits;  // per side: a bit set while it is in m_touched
    GatherMaps m_maps;
};

void RowBuilder::build(size_t row, FormFactorRows& rows) {
    const size_t sides = 2 * m_grid.patch_count();
    if (m_sum.size() != sides) {
        m_sum.assign(sides, 0.0);
        m_touched_bits.assign((sides + 63) / 64, 0);
    }
    const size_t i = row / 2;
    if (!m_facing[2 * size_t(m_grid.polygon[i]) + row % 2]) return;  // it sees nothing
    const Vec3 normal = m_scene.polygons[m_grid.polygon[i]].normal * (row % 2 ? -1.0 : 1.0);
    const Vec3 eye = m_grid.centre[i] + m_params.offsets.offset * normal;
    const Frame frame = make_frame(normal);
    const double back_share = sum_pixels(eye, frame);
    if (m_params.direct) rows.direct[row] = direct_light(i, row % 2);
    rows.enclosed[row] = back_share >= kEnclosedShare;
    take_row(rows.rows[row]);
}

Rgb RowBuilder::direct_light(size_t i, int side) const {
    const double sign = side ? -1.0 : 1.0;
    const uint32_t first = m_grid.sample_first[i], end = m_grid.sample_first[i + 1];
    if (first == end)
        return m_params.direct(m_grid.centre[i], sign * m_scene.polygons[m_grid.polygon[i]].normal);
    Rgb sum(0.0);
    double weight = 0.0;
    for (uint32_t s = first; s < end; ++s) {
        const PatchGrid::Sample& sample = m_grid.samples[s];
        sum += sample.weight *
               m_params.direct(sample.point, sign * m_scene.polygons[sample.polygon].normal);
        weight += sample.weight;
    }
    return weight > 0.0 ? sum / weight : Rgb(0.0);
}

double RowBuilder::sum_pixels(const Vec3& eye, const Frame& frame) {
    const MultiView view = make_hemicube_view(eye, frame, m_params.hemicube, m_params.offsets.near);
    m_vsp.render(view, m_hemicube.faces, m_hemicube.scratch, stats);
    m_touched.clear();
    double back_share = 0.0;
    // Each pixel's patch: the cell its point falls in on the triangle it sees, found as the
    // final gather finds it, a SIMD vector of pixels at a time; the form factors are summed
    // pixel by pixel in order, in double.
    begin_gather(m_maps, m_grid.barycentric.size(), eye, frame);
    for_each_seen_lanes(
        m_grid, m_area_mask, m_hemicube.faces, m_points, m_maps,
        [&](int f, size_t k, const SeenLanes& l) {
            const double* dff = m_dff.face[f].data() + k;
            for (uint32_t bits = simd::bitmask(l.seen); bits != 0; bits &= bits - 1) {
                const int lane = std::countr_zero(bits);
                const uint32_t t = static_cast<uint32_t>(l.tri[lane]);
                const size_t j = m_grid.first_patch[t] +
                                 patch_index(m_grid.k[t], l.i[lane], l.j[lane], l.upper[lane] != 0);
                const bool back = l.side[lane] != 0;
                if (back) back_share += dff[lane];
                const uint32_t col = static_cast<uint32_t>(2 * j + (back ? 1 : 0));
                if (m_sum[col] == 0.0) {
                    m_touched.push_back(col);
                    m_touched_bits[col / 64] |= uint64_t{1} << (col % 64);
                }
                m_sum[col] += dff[lane];
            }
        });
    return back_share;
}

void RowBuilder::take_row(std::vector<FormFactorEntry>& row) {
    // Where the row holds many of the sides, reading the bits in order is cheaper than
    // sorting; both give the same order.
    std::vector<uint64_t>& bits = m_touched_bits;
    if (m_touched.size() * 8 >= bits.size()) {
        m_touched.clear();
        for (size_t w = 0; w < bits.size(); ++w) {
            for (uint64_t b = bits[w]; b != 0; b &= b - 1)
                m_touched.push_back(static_cast<uint32_t>(64 * w + std::countr_zero(b)));
            bits[w] = 0;
        }
    } else {
        std::sort(m_touched.begin(), m_touched.end());
        for (const uint32_t col : m_touched)
            bits[col / 64] = 0;
    }
    row.reserve(m_touched.size());
    for (const uint32_t col : m_touched) {
        row.push_back({col, static_cast<float>(m_sum[col])});
        m_sum[col] = 0.0;
    }
}

// This part's rows of F, one hemi-cube per patch side, with their direct light; every part's
// `enclosed` flags and entry count.
FormFactorRows build_form_factor_rows(const Scene& scene, const VisibleSurfaceProcessor& vsp,
                                      const PatchGrid& grid, const PatchSides& ps,
                                      const RadiosityParams& params, const RowPartition& partition,
                                      PrepassProgress& progress) {
    const size_t sides = 2 * grid.patch_count();
    const DeltaFormFactors& dff = shared_delta_form_factors(params.hemicube, params.rule);
    const HemicubePoints points = make_hemicube_points(params.hemicube);
    FormFactorRows rows;
    rows.rows.resize(sides);
    rows.direct.assign(sides, Rgb(0.0));
    rows.enclosed.assign(sides, 0);
    const std::vector<char> facing = sides_facing_scene(scene, params.offsets.offset);
    const std::vector<uint32_t> area_mask = make_area_mask(grid);
    tbb::enumerable_thread_specific<RowBuilder> builders(
        [&] { return RowBuilder(scene, vsp, grid, params, dff, points, facing, area_mask); });
    const std::span<const uint32_t> own = partition.own();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, own.size(), 16), [&](const auto& range) {
        if (progress.stopped()) return;
        RowBuilder& builder = builders.local();
        for (size_t at = range.begin(); at != range.end(); ++at)
            builder.build(own[at], rows);
        progress.rows_built(range.size(), own.size());
    });
    if (progress.stopped()) throw RenderCancelled();
    size_t entries = 0;
    for (const auto& row : rows.rows)
        entries += row.size();
    rows.entries = partition.sum(entries);
    partition.share(
        1, [&](size_t row, double* v) { v[0] = rows.enclosed[row]; },
        [&](size_t row, const double* v) { rows.enclosed[row] = v[0] != 0.0; });
    // Without the render's direct term: the row's pixels that see an emitter.
    if (!params.direct) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, sides, 256), [&](const auto& range) {
            for (size_t row = range.begin(); row != range.end(); ++row) {
                for (const FormFactorEntry& e : rows.rows[row])
                    rows.direct[row] += double(e.value) * ps.e[e.col];
            }
        });
    }
    return rows;
}

// Jacobi iterations of B = E + rho (D + F (B - E)) into ps.b: the reflected radiosity B - E
// is what the hemi-cubes carry, so emitted light arrives by D alone. Each part iterates its
// own rows and the parts share the new values after every iteration.
void solve_jacobi(const FormFactorRows& rows, PatchSides& ps, const RadiosityParams& params,
                  const RowPartition& partition, PrepassProgress& progress, RadiosityStats& stats) {
    const size_t sides = ps.e.size();
    ps.b = ps.e;
    std::vector<Rgb> next(sides), reflected(sides, Rgb(0.0));
    std::vector<double> change(sides);
    const std::span<const uint32_t> own = partition.own();
    for (int iteration = 1; iteration <= params.max_iterations; ++iteration) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, own.size(), 256), [&](const auto& range) {
            for (size_t at = range.begin(); at != range.end(); ++at) {
                const size_t row = own[at];
                Rgb gathered(0.0);
                for (const FormFactorEntry& e : rows.rows[row])
                    gathered += double(e.value) * reflected[e.col];
                next[row] = ps.e[row] + ps.rho[row] * (rows.direct[row] + gathered);
                change[row] = max_channel(next[row] - ps.b[row]);
            }
        });
        partition.share(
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
        ps.b.swap(next);
        for (size_t row = 0; row < sides; ++row)
            reflected[row] = ps.b[row] - ps.e[row];
        // Measured against the largest reflected radiosity: emitters' own light, often far
        // brighter, would hide an unconverged bounce.
        double largest = 0.0, largest_change = 0.0;
        for (size_t row = 0; row < sides; ++row) {
            largest = std::max(largest, max_channel(ps.b[row] - ps.e[row]));
            largest_change = std::max(largest_change, change[row]);
        }
        stats.iterations = iteration;
        stats.residual = largest > 0.0 ? largest_change / largest : 0.0;
        if (stats.residual <= params.tolerance) break;
        if (progress.stopped()) throw RenderCancelled();
        progress.iterated(stats.residual);
    }
    progress.finished();
}

// Corners: the area-weighted mean of the reflected radiosity of the patch sides around them.
// A patch side enclosed by a solid (a floor patch whose centre lies under a box standing on
// it) is dark, but the part of it outside the solid is not: it counts only at corners that no
// open patch side reaches, and the corners that none reaches but an open corner of one of
// their patches does take the mean of those open corners. So the box's shadow does not spread
// a patch's width out across the floor, where every other point's gather would see it.
std::vector<Rgb> average_corners(const PatchGrid& grid, const PatchSides& ps,
                                 const std::vector<char>& enclosed) {
    const size_t corner_sides = 2 * size_t{grid.corner_count};
    std::vector<double> open_weight(corner_sides, 0.0), enclosed_weight(corner_sides, 0.0);
    std::vector<Rgb> enclosed_value(corner_sides, Rgb(0.0));
    std::vector<Rgb> value_of(corner_sides, Rgb(0.0));
    grid.for_each_patch([&](size_t patch, const std::array<uint32_t, 3>& corners, double area) {
        for (int side = 0; side < 2; ++side) {
            const size_t row = 2 * patch + side;
            const Rgb value = area * (ps.b[row] - ps.e[row]);
            for (const uint32_t c : corners) {
                if (enclosed[row]) {
                    enclosed_weight[2 * c + side] += area;
                    enclosed_value[2 * c + side] += value;
                } else {
                    open_weight[2 * c + side] += area;
                    value_of[2 * c + side] += value;
                }
            }
        }
    });
    for (size_t cs = 0; cs < corner_sides; ++cs) {
        if (open_weight[cs] > 0.0) value_of[cs] /= open_weight[cs];
    }
    std::vector<Rgb> borrowed(corner_sides, Rgb(0.0));
    std::vector<int> lenders(corner_sides, 0);
    grid.for_each_patch([&](size_t, const std::array<uint32_t, 3>& corners, double) {
        for (int side = 0; side < 2; ++side) {
            for (const uint32_t c : corners) {
                if (open_weight[2 * c + side] > 0.0) continue;
                for (const uint32_t o : corners) {
                    if (open_weight[2 * o + side] == 0.0) continue;
                    borrowed[2 * c + side] += value_of[2 * o + side];
                    ++lenders[2 * c + side];
                }
            }
        }
    });
    for (size_t cs = 0; cs < corner_sides; ++cs) {
        if (open_weight[cs] > 0.0) continue;
        if (lenders[cs] > 0) {
            value_of[cs] = borrowed[cs] / double(lenders[cs]);
        } else if (enclosed_weight[cs] > 0.0) {
            value_of[cs] = enclosed_value[cs] / enclosed_weight[cs];
        }
    }
    return value_of;
}

}  // namespace

Radiosity solve_radiosity(const Scene& scene, const VisibleSurfaceProcessor& vsp,
                          const EmitterTable& emitters, const RadiosityParams& params) {
    const auto start = std::chrono::steady_clock::now();
    PatchGrid grid = make_patch_grid(scene, params.patch_size);
    PatchSides sides = make_patch_sides(scene, grid, emitters);
    const RowPartition partition(sides.e.size(), params.split);
    PrepassProgress progress(params);
    FormFactorRows rows =
        build_form_factor_rows(scene, vsp, grid, sides, params, partition, progress);
    RadiosityStats stats;
    solve_jacobi(rows, sides, params, partition, progress, stats);
    std::vector<Rgb> corners = average_corners(grid, sides, rows.enclosed);
    stats.patches = grid.patch_count();
    stats.form_factors = rows.entries;
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return Radiosity(scene, std::move(grid), std::move(sides), std::move(rows), std::move(corners),
                     stats);
}

namespace {

// pack()'s layout: a tag, the statistics, the patch sides' B, the corners' values.
constexpr double kPackTag = 1.0;
constexpr size_t kPackHead = 6;

}  // namespace

std::vector<double> Radiosity::pack() const {
    std::vector<double> v{kPackTag,
                          double(m_stats.patches),
                          double(m_stats.form_factors),
                          double(m_stats.iterations),
                          m_stats.residual,
                          m_stats.seconds};
    v.reserve(kPackHead + 3 * (m_sides.b.size() + m_corner_value.size()));
    for (const std::vector<Rgb>* values : {&m_sides.b, &m_corner_value}) {
        for (const Rgb& c : *values)
            v.insert(v.end(), {c.r, c.g, c.b});
    }
    return v;
}

Radiosity restore_radiosity(const Scene& scene, const EmitterTable& emitters, double patch_size,
                            std::span<const double> packed) {
    PatchGrid grid = make_patch_grid(scene, patch_size);
    PatchSides sides = make_patch_sides(scene, grid, emitters);
    const size_t patch_sides = sides.e.size(), corner_sides = 2 * size_t{grid.corner_count};
    if (packed.size() != kPackHead + 3 * (patch_sides + corner_sides) || packed[0] != kPackTag ||
        packed[1] != double(grid.patch_count()))
        throw std::runtime_error("the radiosity solution does not fit this scene's patches");
    RadiosityStats stats;
    stats.patches = grid.patch_count();
    stats.form_factors = static_cast<size_t>(packed[2]);
    stats.iterations = static_cast<int>(packed[3]);
    stats.residual = packed[4];
    stats.seconds = packed[5];
    size_t at = kPackHead;
    auto take = [&](size_t count) {
        std::vector<Rgb> values(count);
        for (Rgb& c : values) {
            c = Rgb(packed[at], packed[at + 1], packed[at + 2]);
            at += 3;
        }
        return values;
    };
    sides.b = take(patch_sides);
    std::vector<Rgb> corners = take(corner_sides);
    return Radiosity(scene, std::move(grid), std::move(sides), FormFactorRows{}, std::move(corners),
                     stats);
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

void seen_reflected_radiosity(const Radiosity& radiosity, const VisibleSurfaceProcessor& vsp,
                              const HemicubePoints& points, const HemicubeParams& params,
                              const Vec3& p, const Vec3& n, double angle, HemicubeState& state,
                              GatherMaps& maps, RasterStats& stats, SeenRadiosity& out) {
    const Frame frame = rotate_about_normal(make_frame(n), angle);
    const Vec3 eye = p + params.offset * n;
    const MultiView view = make_hemicube_view(eye, frame, params.n, params.near);
    vsp.render(view, state.faces, state.scratch, stats);
    begin_gather(maps, radiosity.triangle_count(), eye, frame);
    radiosity.seen_values(state.faces, points, maps, out);
}

}  // namespace hcrt
