#include "render/indirect/irradiance_cache.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <stdexcept>

#include "core/cancelled.h"
#include "core/check.h"
#include "core/scene/surface.h"
#include "raster/simd.h"

namespace hcrt {
namespace {

// A record's reach a R_i is clamped to between these multiples of the lattice's finest and
// coarsest spacing (in image pixels at its depth): the finest lattice's records then cover
// the points between them, and a record on a large flat wall does not reach across the image.
constexpr double kMinReach = 1.5;
constexpr double kMaxReach = 2.0;
// A record is not used at a point farther from its tangent plane than this share of their
// distance along it (about 8.5 degrees): a step or a contact lies between them.
constexpr double kPlaneSlope = 0.15;
// Values a record carries for an MPI job's exchange: a flag, p, n, E, the six gradient
// vectors and R.
constexpr int kRecordWidth = 1 + 3 + 3 + 3 + 18 + 1;

// Point (u, v) of hemi-cube face f in the local frame (raster/view.h's faces: u across in
// [-1, 1], v in [-1, 1] on the top face and the height in [0, 1] on a side).
Vec3 face_point(int f, double u, double v) {
    switch (f) {
        case 0:
            return {u, v, 1.0};
        case 1:
            return {1.0, u, v};
        case 2:
            return {-1.0, -u, v};
        case 3:
            return {-u, 1.0, v};
        default:
            return {u, -1.0, v};
    }
}

struct FacePixel {
    int face, i, j;
};

// The pixel of a hemi-cube of resolution n that looks along d, if d is above the horizon.
std::optional<FacePixel> pixel_along(const Vec3& d, int n) {
    const double ax = std::abs(d.x), ay = std::abs(d.y);
    if (!(d.z > 0.0)) return std::nullopt;
    auto index = [n](double t, double lo, int count) {
        return std::clamp(static_cast<int>(std::floor((t - lo) * n / 2.0)), 0, count - 1);
    };
    if (d.z >= ax && d.z >= ay)
        return FacePixel{0, index(d.x / d.z, -1.0, n), index(d.y / d.z, -1.0, n)};
    int face;
    double u, axis;
    if (ax >= ay) {
        face = d.x > 0.0 ? 1 : 2;
        axis = ax;
        u = d.x > 0.0 ? d.y / ax : -d.y / ax;
    } else {
        face = d.y > 0.0 ? 3 : 4;
        axis = ay;
        u = d.y > 0.0 ? -d.x / ay : d.x / ay;
    }
    return FacePixel{face, index(u, -1.0, n), index(d.z / axis, 0.0, n / 2)};
}

double max_channel(const Rgb& c) {
    return std::max({std::abs(c.r), std::abs(c.g), std::abs(c.b)});
}

}  // namespace

GradientTable make_gradient_table(int n, FormFactorRule rule) {
    HCRT_CHECK(n >= 2 && n % 2 == 0);
    GradientTable g;
    g.n = n;
    const DeltaFormFactors& dff = shared_delta_form_factors(n, rule);
    std::array<RasterTarget, kHemicubeFaces> layout;
    for (int f = 0; f < kHemicubeFaces; ++f) {
        const int height = f == 0 ? n : n / 2;
        resize_target(layout[f], n, height);
        g.offset[f + 1] = g.offset[f] + size_t(n) * height;
    }
    const size_t pixels = g.offset[kHemicubeFaces];
    g.padded = pixels + n + 2 * simd::kLanes;
    g.target_index.assign(pixels, 0);
    g.form_factor.assign(g.padded, 0.0f);
    g.distance.assign(g.padded, 1.0f);
    for (auto& t : g.turn)
        t.assign(g.padded, 0.0f);
    for (int c = 0; c < 3; ++c) {
        g.along_u[c].assign(g.padded, 0.0f);
        g.along_v[c].assign(g.padded, 0.0f);
    }
    const double step = 2.0 / n, area = step * step;
    auto flat = [&](int f, int i, int j) {
        return static_cast<uint32_t>(g.offset[f] + size_t(j) * n + i);
    };
    auto point = [&](int f, double i, double j) {
        return face_point(f, -1.0 + i * step, f == 0 ? -1.0 + j * step : j * step);
    };
    std::vector<Vec3> direction(pixels);
    for (int f = 0; f < kHemicubeFaces; ++f) {
        const int height = f == 0 ? n : n / 2;
        for (int j = 0; j < height; ++j) {
            for (int i = 0; i < n; ++i) {
                const uint32_t k = flat(f, i, j);
                const Vec3 c = point(f, i + 0.5, j + 0.5);
                const double r = glm::length(c);
                const Vec3 w = c / r;
                direction[k] = w;
                const double solid_angle = area / (r * r * r) / kPi;
                g.turn[0][k] = static_cast<float>(-solid_angle * w.y);
                g.turn[1][k] = static_cast<float>(solid_angle * w.x);
                g.distance[k] = static_cast<float>(r);
                g.target_index[k] = static_cast<uint32_t>(layout[f].index(i, j));
                g.form_factor[k] = static_cast<float>(dff.face[f][layout[f].index(i, j)]);
            }
        }
    }
    // Edges: each pixel's edge towards +u and towards +v, once each. The top face's border
    // edges are the sides' top edges (which step +v onto it), so the top face keeps to itself;
    // a side's +u edge at its right border is the next side's left border. The sides' bottom
    // edges lie on the horizon, where cos(theta) = 0.
    for (int f = 0; f < kHemicubeFaces; ++f) {
        const int height = f == 0 ? n : n / 2;
        for (int j = 0; j < height; ++j) {
            for (int i = 0; i < n; ++i) {
                for (const bool along_u : {true, false}) {
                    const bool inside = along_u ? i + 1 < n : j + 1 < height;
                    if (f == 0 && !inside) continue;
                    const auto b = pixel_along(
                        point(f, i + 0.5 + (along_u ? 1.0 : 0.0), j + 0.5 + (along_u ? 0.0 : 1.0)),
                        n);
                    if (!b) continue;
                    // The edge's ends on this pixel's face.
                    const Vec3 e0 =
                        glm::normalize(along_u ? point(f, i + 1, j) : point(f, i, j + 1));
                    const Vec3 e1 = glm::normalize(point(f, i + 1, j + 1));
                    const Vec3 mid = glm::normalize(e0 + e1);
                    const double length =
                        2.0 * std::asin(std::min(1.0, 0.5 * glm::length(e1 - e0)));
                    const uint32_t ka = flat(f, i, j), kb = flat(b->face, b->i, b->j);
                    // The edge's normal on the sphere, towards b: across the edge, not along
                    // the step between the pixels' centres, which leans along it off axis.
                    Vec3 m = glm::normalize(glm::cross(mid, e1 - e0));
                    if (glm::dot(m, direction[kb] - direction[ka]) < 0.0) m = -m;
                    const Vec3 weight = (mid.z * length / kPi) * m;
                    if (inside) {
                        HCRT_CHECK_EQ(kb, along_u ? ka + 1 : ka + uint32_t(n));
                        for (int c = 0; c < 3; ++c)
                            (along_u ? g.along_u : g.along_v)[c][ka] =
                                static_cast<float>(weight[c]);
                    } else {
                        g.seams.push_back({ka, kb, weight});
                    }
                }
            }
        }
    }
    return g;
}

GatherGradients gather_gradients(const GradientTable& table,
                                 const std::array<std::vector<float>, 3>& value,
                                 const std::vector<float>& inverse_distance) {
    using simd::kLanes;
    using simd::vf;
    HCRT_CHECK(value[0].size() >= table.padded && inverse_distance.size() >= table.padded);
    // In float, kLanes pixels at a time, each lane summing its own; the lanes are added in
    // double at the end.
    const vf zero = simd::splat(0.0f);
    vf sum[3] = {zero, zero, zero}, inverse = zero;
    vf rotation[3][2] = {{zero, zero}, {zero, zero}, {zero, zero}};
    vf translation[3][3] = {{zero, zero, zero}, {zero, zero, zero}, {zero, zero, zero}};
    auto load = [](const std::vector<float>& v, size_t k) {
        vf x;
        std::memcpy(&x, v.data() + k, sizeof x);
        return x;
    };
    const size_t pixels = table.offset[kHemicubeFaces], n = size_t(table.n);
    for (size_t k = 0; k < pixels; k += kLanes) {
        const vf dff = load(table.form_factor, k), inv = load(inverse_distance, k);
        const vf tu = load(table.turn[0], k), tv = load(table.turn[1], k);
        inverse += dff * inv;
        // 1 / min(r_a, r_b) for the edges to the next pixel along the row and the column.
        const vf inv_u = load(inverse_distance, k + 1), inv_v = load(inverse_distance, k + n);
        const vf near_u = inv > inv_u ? inv : inv_u, near_v = inv > inv_v ? inv : inv_v;
        for (int c = 0; c < 3; ++c) {
            const vf v = load(value[c], k);
            sum[c] += dff * v;
            rotation[c][0] += v * tu;
            rotation[c][1] += v * tv;
            const vf du = (v - load(value[c], k + 1)) * near_u;
            const vf dv = (v - load(value[c], k + n)) * near_v;
            for (int a = 0; a < 3; ++a)
                translation[c][a] -=
                    du * load(table.along_u[a], k) + dv * load(table.along_v[a], k);
        }
    }
    GatherGradients g;
    double inverse_sum = 0.0;
    for (int l = 0; l < kLanes; ++l) {
        inverse_sum += inverse[l];
        for (int c = 0; c < 3; ++c) {
            g.sum[c] += sum[c][l];
            g.rotation[c] += Vec3(rotation[c][0][l], rotation[c][1][l], 0.0);
            g.translation[c] +=
                Vec3(translation[c][0][l], translation[c][1][l], translation[c][2][l]);
        }
    }
    for (const GradientTable::Edge& e : table.seams) {
        const double near = std::max(inverse_distance[e.a], inverse_distance[e.b]);
        for (int c = 0; c < 3; ++c)
            g.translation[c] -= (double(value[c][e.a] - value[c][e.b]) * near) * e.weight;
    }
    g.harmonic_distance = inverse_sum > 0.0 ? 1.0 / inverse_sum : kInfinity;
    return g;
}

IrradianceCache::IrradianceCache(double accuracy, std::vector<IrradianceRecord> records)
    : m_accuracy(accuracy), m_records(std::move(records)) {
    std::vector<Aabb> bounds(m_records.size());
    for (size_t i = 0; i < m_records.size(); ++i) {
        const double reach = m_accuracy * m_records[i].radius;
        bounds[i].extend(m_records[i].p - Vec3(reach));
        bounds[i].extend(m_records[i].p + Vec3(reach));
    }
    BvhBuildParams params;
    params.max_leaf_size = 4;
    if (!bounds.empty()) m_bvh = build_bvh(bounds, params);
}

template <typename Visit>
void IrradianceCache::for_each_valid(const Vec3& p, const Vec3& n, Visit&& visit) const {
    // A record reaches p only where p lies in the box of its reach.
    const double a = m_accuracy;
    for_each_near(p, 0.0, [&](const IrradianceRecord& r) {
        const Vec3 d = p - r.p;
        const double distance = glm::length(d);
        const double eps = distance / r.radius + std::sqrt(std::max(0.0, 1.0 - glm::dot(n, r.n)));
        if (!(eps < a)) return;
        if (std::abs(glm::dot(d, r.n)) > kPlaneSlope * distance) return;
        visit(r, 1.0 - eps / a);
    });
}

template <typename Visit>
void IrradianceCache::for_each_near(const Vec3& p, double radius, Visit&& visit) const {
    if (m_records.empty()) return;
    const Vec3 lo = p - Vec3(radius), hi = p + Vec3(radius);
    walk_bvh(m_bvh, [&](const BvhNode& node) {
        const Aabb& b = node.bounds;
        if (hi.x < b.lo.x || hi.y < b.lo.y || hi.z < b.lo.z || lo.x > b.hi.x || lo.y > b.hi.y ||
            lo.z > b.hi.z)
            return BvhDescend::none();
        if (!node.is_leaf()) return BvhDescend::both();
        for (uint32_t o = node.first; o < node.first + node.count; ++o)
            visit(m_records[m_bvh.order[o]]);
        return BvhDescend::none();
    });
}

void IrradianceCache::clamp_to_neighbours(size_t first) {
    std::vector<double> radius(m_records.size());
    for (size_t i = first; i < m_records.size(); ++i) {
        const IrradianceRecord& r = m_records[i];
        double bound = r.radius;
        for_each_near(r.p, m_accuracy * r.radius, [&](const IrradianceRecord& o) {
            const double d = glm::length(r.p - o.p);
            if (d < m_accuracy * r.radius && glm::dot(o.n, r.n) > 0.0)
                bound = std::min(bound, o.radius + d);
        });
        radius[i] = bound;
    }
    for (size_t i = first; i < m_records.size(); ++i)
        m_records[i].radius = radius[i];
    // (The reach shrank: the tree's boxes are rebuilt.)
    *this = IrradianceCache(m_accuracy, std::move(m_records));
}

namespace {

Rgb extrapolated(const IrradianceRecord& r, const Vec3& p, const Vec3& n) {
    const Vec3 turn = glm::cross(r.n, n), move = p - r.p;
    Rgb e;
    for (int c = 0; c < 3; ++c)
        e[c] = std::max(0.0,
                        r.e[c] + glm::dot(turn, r.rotation[c]) + glm::dot(move, r.translation[c]));
    return e;
}

}  // namespace

bool IrradianceCache::interpolate(const Vec3& p, const Vec3& n, Rgb& value) const {
    double total = 0.0;
    Rgb sum(0.0);
    for_each_valid(p, n, [&](const IrradianceRecord& r, double w) {
        total += w;
        sum += w * extrapolated(r, p, n);
    });
    if (total < kMinCoverage) return false;
    value = sum / total;
    return true;
}

double IrradianceCache::coverage(const Vec3& p, const Vec3& n, double* spread) const {
    double total = 0.0;
    Rgb lo(kInfinity), hi(-kInfinity), sum(0.0);
    for_each_valid(p, n, [&](const IrradianceRecord& r, double w) {
        total += w;
        const Rgb e = extrapolated(r, p, n);
        lo = glm::min(lo, e);
        hi = glm::max(hi, e);
        sum += w * e;
    });
    if (spread) {
        const double mean = total > 0.0 ? max_channel(sum / total) : 0.0;
        *spread = total > 0.0 && mean > 0.0 ? max_channel(hi - lo) / mean : 0.0;
    }
    return total;
}

IrradianceRecord make_irradiance_record(const Radiosity& radiosity,
                                        const VisibleSurfaceProcessor& vsp,
                                        const HemicubePoints& points, const GradientTable& table,
                                        const IrradianceCacheParams& params, const Vec3& p,
                                        const Vec3& n, double pixel, RecordScratch& scratch,
                                        RasterStats& stats) {
    HemicubeParams hemicube = params.offsets;
    hemicube.n = params.hemicube;
    const Frame frame = make_frame(n);
    seen_reflected_radiosity(radiosity, vsp, points, hemicube, p, n, 0.0, scratch.hemicube,
                             scratch.maps, stats, scratch.seen);
    // The pixels in the table's index, and their inverse distances.
    for (auto& v : scratch.value)
        v.assign(table.padded, 0.0f);
    scratch.inverse_distance.assign(table.padded, 0.0f);
    for (int f = 0; f < kHemicubeFaces; ++f) {
        const RasterTarget& target = scratch.hemicube.faces[f];
        for (size_t k = table.offset[f]; k < table.offset[f + 1]; ++k) {
            const uint32_t t = table.target_index[k];
            if (target.id[t] == kNoId) continue;
            for (int c = 0; c < 3; ++c)
                scratch.value[c][k] = scratch.seen.value[f][c][t];
            scratch.inverse_distance[k] = target.depth[t] / table.distance[k];
        }
    }
    const GatherGradients g = gather_gradients(table, scratch.value, scratch.inverse_distance);
    IrradianceRecord r;
    r.p = p;
    r.n = n;
    r.e = g.sum;
    for (int c = 0; c < 3; ++c) {
        r.rotation[c] = frame.to_world(g.rotation[c]);
        r.translation[c] = frame.to_world(g.translation[c]);
    }
    // R: the harmonic mean distance, no more than the translation gradient allows, with its
    // reach clamped in image pixels.
    double radius = g.harmonic_distance;
    const double steep = glm::length(g.translation[0]) + glm::length(g.translation[1]) +
                         glm::length(g.translation[2]);
    const double level = r.e.r + r.e.g + r.e.b;
    if (steep > 0.0) radius = std::min(radius, level / steep);
    const double a = params.accuracy;
    r.radius = std::clamp(radius, kMinReach * params.min_spacing * pixel / a,
                          kMaxReach * params.max_spacing * pixel / a);
    // Where the clamp raised R past what the gradient allows (a contact, a corner), the
    // gradient is scaled down to it, so that no point the record reaches is extrapolated by
    // more than a E.
    if (steep * r.radius > level) {
        const double scale = level / (steep * r.radius);
        for (Vec3& t : r.translation)
            t *= scale;
    }
    return r;
}

namespace {

// The candidates of one level: lattice points of `spacing` not on the coarser lattice (every
// point at level 0), row by row.
std::vector<std::array<int, 2>> level_candidates(int width, int height, int spacing, bool first) {
    std::vector<std::array<int, 2>> c;
    for (int y = 0; y < height; y += spacing) {
        for (int x = 0; x < width; x += spacing) {
            const bool coarse = (x % (2 * spacing)) == 0 && (y % (2 * spacing)) == 0;
            if (first || !coarse) c.push_back({x, y});
        }
    }
    return c;
}

void pack_record(const IrradianceRecord& r, bool made, double* v) {
    v[0] = made ? 1.0 : 0.0;
    int at = 1;
    for (const Vec3& x : {r.p, r.n, Vec3(r.e.r, r.e.g, r.e.b), r.rotation[0], r.rotation[1],
                          r.rotation[2], r.translation[0], r.translation[1], r.translation[2]}) {
        for (int c = 0; c < 3; ++c)
            v[at++] = x[c];
    }
    v[at] = r.radius;
}

bool unpack_record(const double* v, IrradianceRecord& r) {
    if (v[0] == 0.0) return false;
    auto vec = [&](int at) { return Vec3(v[at], v[at + 1], v[at + 2]); };
    r.p = vec(1);
    r.n = vec(4);
    const Vec3 e = vec(7);
    r.e = Rgb(e.x, e.y, e.z);
    for (int c = 0; c < 3; ++c) {
        r.rotation[c] = vec(10 + 3 * c);
        r.translation[c] = vec(19 + 3 * c);
    }
    r.radius = v[28];
    return true;
}

}  // namespace

IrradianceCache place_irradiance_records(const Scene& scene, const CameraFrame& camera,
                                         const RayCaster& caster, const Radiosity& radiosity,
                                         const VisibleSurfaceProcessor& vsp,
                                         const IrradianceCacheParams& params) {
    HCRT_CHECK(params.min_spacing >= 1 && params.max_spacing >= params.min_spacing);
    const auto start = std::chrono::steady_clock::now();
    const GradientTable table = make_gradient_table(params.hemicube, params.rule);
    const HemicubePoints points = make_hemicube_points(params.hemicube);
    struct Local {
        RecordScratch scratch;
        RasterStats stats;
    };
    tbb::enumerable_thread_specific<Local> locals;
    std::vector<IrradianceRecord> records;
    IrradianceCacheStats stats;
    int levels = 0;
    for (int s = params.max_spacing; s >= params.min_spacing; s /= 2)
        ++levels;
    int level = 0;
    for (int spacing = params.max_spacing; spacing >= params.min_spacing; spacing /= 2, ++level) {
        if (params.cancel && params.cancel->load()) throw RenderCancelled();
        const IrradianceCache placed(params.accuracy, records);
        const auto candidates = level_candidates(camera.width, camera.height, spacing, level == 0);
        std::vector<IrradianceRecord> made(candidates.size());
        std::vector<char> needed(candidates.size(), 0);
        const RowPartition partition(candidates.size(), params.split);
        const std::span<const uint32_t> own = partition.own();
        tbb::parallel_for(tbb::blocked_range<size_t>(0, own.size(), 8), [&](const auto& range) {
            Local& local = locals.local();
            for (size_t at = range.begin(); at != range.end(); ++at) {
                if (params.cancel && params.cancel->load(std::memory_order_relaxed)) return;
                const size_t c = own[at];
                const double x = candidates[c][0] + 0.5, y = candidates[c][1] + 0.5;
                const Ray ray = camera.ray(x, y);
                const auto hit = caster.closest_hit(ray, 0.0, kInfinity);
                SurfaceHit s;
                if (!hit || !intersect_surface(scene, static_cast<int>(hit->polygon), ray, &s) ||
                    !(s.t > 0.0))
                    continue;
                if (scene.material_of(s.polygon).diffuse == Rgb(0.0)) continue;
                const Vec3 n = glm::dot(s.normal, ray.dir) > 0.0 ? -s.normal : s.normal;
                if (level > 0) {
                    double spread = 0.0;
                    const double cover = placed.coverage(s.position, n, &spread);
                    if (cover >= IrradianceCache::kPlaceCoverage && spread <= params.accuracy)
                        continue;
                }
                const double pixel = s.t / camera.pixels_per_unit;
                made[c] = make_irradiance_record(radiosity, vsp, points, table, params, s.position,
                                                 n, pixel, local.scratch, local.stats);
                needed[c] = 1;
            }
        });
        if (params.cancel && params.cancel->load()) throw RenderCancelled();
        partition.share(
            kRecordWidth, [&](size_t c, double* v) { pack_record(made[c], needed[c], v); },
            [&](size_t c, const double* v) { needed[c] = unpack_record(v, made[c]); });
        const size_t first = records.size();
        for (size_t c = 0; c < candidates.size(); ++c) {
            if (needed[c]) records.push_back(made[c]);
        }
        IrradianceCache clamped(params.accuracy, std::move(records));
        clamped.clamp_to_neighbours(first);
        records = clamped.records();
        stats.candidates += candidates.size();
        if (params.progress) params.progress(double(level + 1) / levels);
    }
    IrradianceCache cache(params.accuracy, std::move(records));
    stats.records = cache.records().size();
    stats.levels = levels;
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    cache.stats = stats;
    return cache;
}

namespace {

// pack_irradiance_cache()'s layout: a tag, the accuracy, the statistics, the record count,
// then each record as pack_record() writes it.
constexpr double kPackTag = 2.0;
constexpr size_t kPackHead = 7;

}  // namespace

std::vector<double> pack_irradiance_cache(const IrradianceCache& cache) {
    const IrradianceCacheStats& s = cache.stats;
    std::vector<double> v{kPackTag,
                          cache.accuracy(),
                          double(s.records),
                          double(s.candidates),
                          double(s.levels),
                          s.seconds,
                          double(cache.records().size())};
    v.resize(kPackHead + kRecordWidth * cache.records().size());
    for (size_t i = 0; i < cache.records().size(); ++i)
        pack_record(cache.records()[i], true, v.data() + kPackHead + kRecordWidth * i);
    return v;
}

IrradianceCache restore_irradiance_cache(std::span<const double> packed) {
    const size_t count = (packed.size() - std::min(packed.size(), kPackHead)) / kRecordWidth;
    if (packed.size() != kPackHead + kRecordWidth * count || packed[0] != kPackTag ||
        packed[6] != double(count))
        throw std::runtime_error("the irradiance records are damaged");
    std::vector<IrradianceRecord> records(count);
    for (size_t i = 0; i < records.size(); ++i) {
        if (!unpack_record(packed.data() + kPackHead + kRecordWidth * i, records[i]))
            throw std::runtime_error("the irradiance records are damaged");
    }
    IrradianceCache cache(packed[1], std::move(records));
    cache.stats.records = static_cast<size_t>(packed[2]);
    cache.stats.candidates = static_cast<size_t>(packed[3]);
    cache.stats.levels = static_cast<int>(packed[4]);
    cache.stats.seconds = packed[5];
    return cache;
}

}  // namespace hcrt
