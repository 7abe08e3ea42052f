#include "render/shaft_cache.h"

#include <tbb/concurrent_unordered_map.h>

#include <bit>
#include <cmath>
#include <unordered_set>

#include "core/bvh.h"
#include "core/check.h"
#include "core/polygon.h"

namespace hcrt {
namespace {

// A half-space dot(n, x) <= c (coordinates relative to the raster scene's centre).
struct HalfSpace {
    Vec3 n;
    double c;
};

// At most: the points' box (6), the cube's faces (6), the emitter's plane (1), and the
// planes through an edge of one and a corner of the other (4 x 8 + 12 x 4).
struct Hull {
    std::array<HalfSpace, 96> planes;
    int count = 0;
    void push_back(const HalfSpace& h) { planes[count++] = h; }
    const HalfSpace* begin() const { return planes.data(); }
    const HalfSpace* end() const { return planes.data() + count; }
    HalfSpace* begin() { return planes.data(); }
    HalfSpace* end() { return planes.data() + count; }
};

// Adds the plane through `through` with the given normal to the hull of `points` if it
// supports it (every point on one side, within `tolerance`), oriented with the points inside.
// The hull is the intersection of such planes; one missed only makes it larger.
void add_if_supporting(const Vec3& normal, const Vec3& through, std::span<const Vec3> points,
                       double tolerance, Hull& out) {
    const double length = glm::length(normal);
    if (!(length > 0.0)) return;
    const Vec3 n = normal / length;
    bool below = true, above = true;
    for (const Vec3& p : points) {
        const double d = glm::dot(n, p - through);
        below = below && d <= tolerance;
        above = above && d >= -tolerance;
        if (!below && !above) return;
    }
    if (below) out.push_back({n, glm::dot(n, through)});
    if (above && !below) out.push_back({-n, -glm::dot(n, through)});
}

// A cube and an emitter, hashed (the SplitMix64 finalizer: every bit depends on every input bit).
uint64_t mix(uint64_t cube, uint32_t emitter) {
    uint64_t h = cube ^ (uint64_t{emitter} * 0x9E3779B97F4A7C15ull);
    h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
    h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
    return h ^ (h >> 31);
}

struct CubeKey {
    uint64_t cube;
    uint32_t emitter;
    bool operator==(const CubeKey&) const = default;
};
struct CubeKeyHash {
    size_t operator()(const CubeKey& k) const {
        return static_cast<size_t>(mix(k.cube, k.emitter));
    }
};

// A directed edge between two positions, by their bits.
struct EdgeKey {
    Vec3 a, b;
    bool operator==(const EdgeKey&) const = default;
};
struct EdgeKeyHash {
    size_t operator()(const EdgeKey& k) const {
        uint64_t h = 0;
        for (double x : {k.a.x, k.a.y, k.a.z, k.b.x, k.b.y, k.b.z})
            h = mix(h, static_cast<uint32_t>(std::bit_cast<uint64_t>(x) >> 32) ^
                           static_cast<uint32_t>(std::bit_cast<uint64_t>(x)));
        return static_cast<size_t>(h);
    }
};

}  // namespace

struct ShaftCache::Table {
    tbb::concurrent_unordered_map<CubeKey, std::unique_ptr<Shaft>, CubeKeyHash> map;
};

size_t Shaft::bytes() const {
    return sizeof(Shaft) + corners.capacity() * sizeof(Vec3) +
           (scene.vx.capacity() * 3 + scene.cluster_cx.capacity() * 6) * sizeof(float) +
           scene.i0.capacity() * 3 + scene.id.capacity() * sizeof(uint32_t) +
           scene.clusters.capacity() * sizeof(RasterCluster) +
           scene.nodes.capacity() * sizeof(RasterNode);
}

ShaftCache::ShaftCache(const Scene& scene, const RasterScene& raster, const EmitterTable& emitters,
                       const LightDirectedParams& params, size_t budget)
    : m_scene(scene),
      m_raster(raster),
      m_emitters(emitters),
      m_budget(budget),
      m_table(std::make_unique<Table>()) {
    const double diagonal = std::max(scene.bounds.diagonal(), 1e-300);
    m_cube = diagonal / kShaftGridPerDiagonal;
    m_object_of_id.assign(scene.polygons.size(), -1);
    for (size_t p = 0; p < scene.polygons.size(); ++p)
        m_object_of_id[emitters.raster_id[p]] = scene.polygons[p].object;
    m_solid_once = std::make_unique<std::once_flag[]>(scene.objects.size());
    m_solid = std::make_unique<uint8_t[]>(scene.objects.size());
    m_solid_bounds = std::make_unique<Aabb[]>(scene.objects.size());
    m_origin = scene.bounds.lo;
    // How far a pixel that counts can reach beyond the emitter's outline on its plane: its
    // centre lies within sqrt(2) / 2 of a pixel of it (a pixel of the band touches the
    // outline), and a window's pixels are at most this large (see find_plane_windows(): K x K
    // over the emitter's area, at most max_window_pixels over its box, at most
    // kMaxWindowResolution along a side; the box lies within the polygon's bounding circle).
    const double k = std::max(params.k, 1);
    for (uint32_t e = 0; e < emitters.count(); ++e) {
        const int poly = static_cast<int>(emitters.polygon_of[e]);
        std::vector<Vec3> vertices;
        for (int i = 0; i < scene.polygons[poly].vertex_count; ++i)
            vertices.push_back(scene.polygon_vertex(poly, i));
        const PlaneFit fit = fit_plane(vertices);
        const double cell =
            std::max({std::sqrt(std::abs(fit.area)) / k,
                      fit.diameter / std::sqrt(static_cast<double>(params.max_window_pixels)),
                      fit.diameter / kMaxWindowResolution});
        m_margin.push_back(0.75 * 1.01 * cell + 1e-6 * diagonal);
    }
}

ShaftCache::~ShaftCache() = default;

bool ShaftCache::solid_apart(int object, const Vec3& lo, const Vec3& hi) const {
    std::call_once(m_solid_once[object], [&] {
        // Closed: every directed edge once, and its reverse too; outward: a positive volume.
        // (Objects of more triangles than kMaxSolidTriangles count as open: their shafts are
        // mostly too full to keep, and the test would cost more than it saves.)
        const Object& o = m_scene.objects[object];
        std::unordered_set<EdgeKey, EdgeKeyHash> edges;
        int triangles = 0;
        for (int p = o.first_polygon; p < o.first_polygon + o.polygon_count; ++p)
            triangles += m_scene.polygons[p].triangle_count;
        bool closed = triangles <= kMaxSolidTriangles;
        double volume = 0.0;
        for (int p = o.first_polygon; p < o.first_polygon + o.polygon_count && closed; ++p) {
            const Polygon& pg = m_scene.polygons[p];
            for (int t = pg.first_triangle; t < pg.first_triangle + pg.triangle_count; ++t) {
                const auto& v = m_scene.triangles[t].v;
                const Vec3 &a = m_scene.positions[v[0]], &b = m_scene.positions[v[1]],
                           &c = m_scene.positions[v[2]];
                volume += glm::dot(a, glm::cross(b, c));
                for (const Vec3* q : {&a, &b, &c})
                    m_solid_bounds[object].extend(*q - m_raster.centre);
                for (const EdgeKey& e : {EdgeKey{a, b}, EdgeKey{b, c}, EdgeKey{c, a}})
                    closed = closed && edges.insert(e).second;
            }
        }
        for (const EdgeKey& e : edges)
            closed = closed && edges.count(EdgeKey{e.b, e.a}) == 1;
        m_solid[object] = closed && volume > 0.0;
    });
    const Aabb& box = m_solid_bounds[object];
    return m_solid[object] != 0 &&
           (glm::any(glm::lessThan(box.hi, lo)) || glm::any(glm::greaterThan(box.lo, hi)));
}

Shaft ShaftCache::build(uint32_t e, const Vec3& lo_world, ShaftLookup& scratch) const {
    const double diagonal = std::max(m_scene.bounds.diagonal(), 1e-300);
    const double tolerance = 1e-9 * diagonal, slack = 1e-7 * diagonal;
    const Vec3 centre = m_raster.centre;
    const int poly = static_cast<int>(m_emitters.polygon_of[e]);
    const Polygon& pg = m_scene.polygons[poly];
    // The cube, a little larger than the eyes it holds, and the emitter's bounding rectangle in
    // its plane (along its longest edge) grown by the margin.
    std::array<Vec3, 12> points;
    const double pad = 1e-6 * m_cube;
    const Vec3 lo = lo_world - centre - pad, hi = lo_world - centre + m_cube + pad;
    for (int i = 0; i < 8; ++i)
        points[i] = Vec3(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z);
    Vec3 along(0.0);
    for (int i = 0; i < pg.vertex_count; ++i) {
        const Vec3 edge = m_scene.polygon_vertex(poly, (i + 1) % pg.vertex_count) -
                          m_scene.polygon_vertex(poly, i);
        if (glm::dot(edge, edge) > glm::dot(along, along)) along = edge;
    }
    const Vec3 u = glm::normalize(along), v = glm::cross(pg.normal, u);
    double u0 = kInfinity, u1 = -kInfinity, v0 = kInfinity, v1 = -kInfinity;
    const Vec3 origin = m_scene.polygon_vertex(poly, 0) - centre;
    for (int i = 0; i < pg.vertex_count; ++i) {
        const Vec3 q = m_scene.polygon_vertex(poly, i) - centre - origin;
        u0 = std::min(u0, glm::dot(u, q));
        u1 = std::max(u1, glm::dot(u, q));
        v0 = std::min(v0, glm::dot(v, q));
        v1 = std::max(v1, glm::dot(v, q));
    }
    const double m = m_margin[e];
    points[8] = origin + (u0 - m) * u + (v0 - m) * v;
    points[9] = origin + (u1 + m) * u + (v0 - m) * v;
    points[10] = origin + (u1 + m) * u + (v1 + m) * v;
    points[11] = origin + (u0 - m) * u + (v1 + m) * v;
    // The hull's supporting planes: the points' bounding box, the cube's faces, the emitter's
    // plane, and the planes through an edge of one and a corner of the other.
    Hull hull;
    for (int a = 0; a < 3; ++a) {
        Vec3 axis(0.0);
        axis[a] = 1.0;
        double top = -kInfinity, bottom = kInfinity;
        for (const Vec3& p : points) {
            top = std::max(top, p[a]);
            bottom = std::min(bottom, p[a]);
        }
        hull.push_back({axis, top});
        hull.push_back({-axis, -bottom});
    }
    for (int a = 0; a < 3; ++a) {
        Vec3 axis(0.0);
        axis[a] = 1.0;
        add_if_supporting(axis, points[0], points, tolerance, hull);
        add_if_supporting(axis, points[7], points, tolerance, hull);
    }
    add_if_supporting(pg.normal, points[8], points, tolerance, hull);
    for (int i = 0; i < 4; ++i) {
        const Vec3& a = points[8 + i];
        const Vec3& b = points[8 + (i + 1) % 4];
        for (int c = 0; c < 8; ++c)
            add_if_supporting(glm::cross(b - a, points[c] - a), a, points, tolerance, hull);
    }
    for (int c = 0; c < 8; ++c) {
        for (int a = 0; a < 3; ++a) {
            if (c & (1 << a)) continue;
            const Vec3& p = points[c];
            const Vec3& q = points[c | (1 << a)];
            for (int b = 8; b < 12; ++b)
                add_if_supporting(glm::cross(q - p, points[b] - p), p, points, tolerance, hull);
        }
    }
    for (HalfSpace& h : hull)
        h.c += slack;
    // Which side of the emitter's plane the cube lies on, if one: then nothing on the far side,
    // nor within half the windows' plane margin of the plane, is drawn for any eye in it
    // (FaceView::far_cull).
    const double plane = glm::dot(pg.normal, origin);
    double near_side = kInfinity, far_side = -kInfinity;
    for (int i = 0; i < 8; ++i) {
        near_side = std::min(near_side, glm::dot(pg.normal, points[i]) - plane);
        far_side = std::max(far_side, glm::dot(pg.normal, points[i]) - plane);
    }
    const double side = near_side > 0.0 ? 1.0 : far_side < 0.0 ? -1.0 : 0.0;
    const double undrawn =
        side == 0.0 ? -kInfinity
                    : 0.5 * std::min(std::abs(near_side), std::abs(far_side)) * kPlaneMargin;
    auto box_outside = [&](const Vec3f& blo, const Vec3f& bhi) {
        const Vec3 c = 0.5 * (Vec3(blo) + Vec3(bhi)), r = 0.5 * (Vec3(bhi) - Vec3(blo));
        for (const HalfSpace& h : hull) {
            if (glm::dot(h.n, c) - glm::dot(glm::abs(h.n), r) > h.c) return true;
        }
        const double reach =
            side * (glm::dot(pg.normal, c) - plane) + glm::dot(glm::abs(pg.normal), r);
        return reach < undrawn;
    };
    auto triangle_outside = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
        for (const HalfSpace& h : hull) {
            if (glm::dot(h.n, a) > h.c && glm::dot(h.n, b) > h.c && glm::dot(h.n, c) > h.c)
                return true;
        }
        if (side * (glm::dot(pg.normal, a) - plane) < undrawn &&
            side * (glm::dot(pg.normal, b) - plane) < undrawn &&
            side * (glm::dot(pg.normal, c) - plane) < undrawn)
            return true;
        const Vec3 normal = glm::cross(b - a, c - a);
        const double length = glm::length(normal);
        if (!(length > 0.0)) return false;
        const double reach = slack * length;
        bool below = true, above = true;
        for (const Vec3& p : points) {
            const double d = glm::dot(normal, p - a);
            below = below && d < -reach;
            above = above && d > reach;
        }
        return below || above;
    };
    // A solid's triangle whose plane has the whole cube behind it (see the header).
    auto faces_away = [&](const Vec3& a, const Vec3& b, const Vec3& c, uint32_t id) {
        const Vec3 normal = glm::cross(b - a, c - a);
        const double reach = slack * glm::length(normal);
        for (int i = 0; i < 8; ++i) {
            if (!(glm::dot(normal, points[i] - a) < -reach)) return false;
        }
        return solid_apart(m_object_of_id[id], lo, hi);
    };
    Shaft shaft;
    std::vector<uint32_t>& triangles = scratch.triangles;
    std::vector<Vec3>& corners = scratch.corners;
    triangles.clear();
    corners.clear();
    const RasterScene& rs = m_raster;
    walk_bvh(
        std::span<const RasterNode>(rs.nodes), [](const RasterNode& n) { return n.leaf; },
        [&](const RasterNode& node) {
            if (box_outside(node.lo, node.hi)) return BvhDescend::none();
            if (!node.leaf) return BvhDescend::both();
            const RasterCluster& cl = rs.clusters[node.first];
            for (uint32_t t = cl.first_triangle; t < cl.first_triangle + cl.triangle_count; ++t) {
                auto at = [&](uint8_t i) {
                    const uint32_t k = cl.first_vertex + i;
                    return Vec3(rs.vx[k], rs.vy[k], rs.vz[k]);
                };
                const Vec3 a = at(rs.i0[t]), b = at(rs.i1[t]), c = at(rs.i2[t]);
                if (triangle_outside(a, b, c) || faces_away(a, b, c, rs.id[t])) continue;
                if (triangles.size() == kMaxShaftTriangles) {
                    shaft.whole_scene = true;
                    return BvhDescend::halt();
                }
                triangles.push_back(t);
                corners.insert(corners.end(), {a, b, c});
            }
            return BvhDescend::none();
        });
    if (shaft.whole_scene || triangles.empty()) return shaft;
    shaft.corners.assign(corners.begin(), corners.end());
    std::sort(triangles.begin(), triangles.end());
    shaft.scene = make_raster_subscene(rs, triangles);
    return shaft;
}

const Shaft& ShaftCache::find(uint32_t e, const Vec3& eye, ShaftLookup& lookup) const {
    const Vec3 g = glm::floor((eye - m_origin) / m_cube);
    // 20 bits per axis: the grid spans about kShaftGridPerDiagonal cubes, and eyes lie on the
    // scene's surfaces.
    HCRT_CHECK(glm::all(glm::lessThan(glm::abs(g), Vec3(524287.0))));
    auto bits = [](double x) { return static_cast<uint64_t>(x + 524288.0); };
    const uint64_t cube = bits(g.x) | bits(g.y) << 20 | bits(g.z) << 40;
    ShaftLookup::Slot& slot = lookup.recent[mix(cube, e) % lookup.recent.size()];
    if (slot.cube == cube && slot.emitter == e) return *slot.shaft;
    const CubeKey key{cube, e};
    const auto it = m_table->map.find(key);
    const Shaft* shaft = nullptr;
    if (it != m_table->map.end()) {
        shaft = it->second.get();
    } else {
        for (const ShaftLookup::Unkept& u : lookup.unkept) {
            if (u.shaft && u.cube == cube && u.emitter == e) {
                slot = {cube, e, u.shaft.get()};
                return *u.shaft;
            }
        }
        auto built = std::make_unique<Shaft>(build(e, m_origin + g * m_cube, lookup));
        ++lookup.builds;
        const size_t bytes = built->bytes();
        if (m_bytes.load(std::memory_order_relaxed) + bytes > m_budget) {
            // Kept by this lookup alone, in place of its oldest such entry (and of the recent
            // slot that named that one).
            ShaftLookup::Unkept& u = lookup.unkept[lookup.next_unkept++ % lookup.unkept.size()];
            if (u.shaft) {
                ShaftLookup::Slot& old =
                    lookup.recent[mix(u.cube, u.emitter) % lookup.recent.size()];
                if (old.shaft == u.shaft.get()) old = ShaftLookup::Slot{};
            }
            u = {cube, e, std::move(built)};
            slot = {cube, e, u.shaft.get()};
            return *u.shaft;
        }
        const auto [at, inserted] = m_table->map.emplace(key, std::move(built));
        if (inserted) {
            m_bytes += bytes;
            ++m_entries;
        }
        shaft = at->second.get();
    }
    slot = {cube, e, shaft};
    return *shaft;
}

bool ShaftCache::reaches_above(const Shaft& shaft, const Vec3& eye, const Vec3& n) const {
    const Vec3 e = eye - m_raster.centre;
    for (const Vec3& c : shaft.corners) {
        if (glm::dot(n, c - e) >= 0.0) return true;
    }
    return false;
}

}  // namespace hcrt
