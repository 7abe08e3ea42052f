#include "render/direct/shaft_cache.h"

#include <tbb/concurrent_unordered_map.h>

#include <array>
#include <bit>
#include <cmath>
#include <limits>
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

// A plane window's projection from the eye onto the emitter's plane, in the window's pixel
// units (coordinates relative to the eye).
struct PlaneProjection {
    Vec3 g;               // the unit normal towards the plane: W = g . l
    Vec3 corner;          // the grid's corner on the plane
    Vec3 s_axis, t_axis;  // step_s / |step_s|^2, step_t / |step_t|^2
    double d = 0.0;       // the plane's distance
    Vec2 operator()(const Vec3& l, double w) const {
        const Vec3 on = l * (d / w) - corner;
        return {glm::dot(s_axis, on), glm::dot(t_axis, on)};
    }
};

// The convex hull of `p`, counter-clockwise, without collinear points (Andrew's monotone
// chain), into `hull`.
void convex_hull(std::span<const Vec2> p, std::vector<Vec2>& sorted, std::vector<Vec2>& hull) {
    sorted.assign(p.begin(), p.end());
    std::sort(sorted.begin(), sorted.end(),
              [](const Vec2& a, const Vec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
    hull.clear();
    for (int pass = 0; pass < 2; ++pass) {
        const size_t base = hull.size();
        for (const Vec2& q : sorted) {
            while (hull.size() >= base + 2 && cross2(hull[hull.size() - 2], hull.back(), q) <= 0.0)
                hull.pop_back();
            hull.push_back(q);
        }
        hull.pop_back();  // the chain's last point starts the other chain
        std::reverse(sorted.begin(), sorted.end());
    }
}

// The polygon whose edges are those of convex polygon `hull` (counter-clockwise, no collinear
// points) moved outward by `margin`, into `out`: it holds every point within `margin` of the
// hull.
void grow_convex(std::span<const Vec2> hull, double margin, std::vector<Vec2>& out) {
    const size_t n = hull.size();
    out.clear();
    for (size_t i = 0; i < n; ++i) {
        // The vertex where edge i - 1's and edge i's moved lines meet.
        const Vec2& a = hull[(i + n - 1) % n];
        const Vec2& b = hull[i];
        const Vec2& c = hull[(i + 1) % n];
        const Vec2 e0 = glm::normalize(b - a), e1 = glm::normalize(c - b);
        const Vec2 n0(e0.y, -e0.x), n1(e1.y, -e1.x);  // outward
        // b + margin * m, with n0 . m = n1 . m = 1
        const double det = n0.x * n1.y - n0.y * n1.x;
        const Vec2 m((n1.y - n0.y) / det, (n0.x - n1.x) / det);
        out.push_back(b + margin * m);
    }
}

// Whether polygon `p` is strictly convex: every other point strictly on the inner side of
// every edge (so no two points coincide and none lies on a line through two others);
// `orientation` is +1 where it turns counter-clockwise, -1 otherwise.
bool strictly_convex(std::span<const Vec2> p, double& orientation) {
    if (p.size() < 3) return false;
    orientation = cross2(p[0], p[1], p[2]) > 0.0 ? 1.0 : -1.0;
    for (size_t i = 0; i < p.size(); ++i) {
        const size_t j = (i + 1) % p.size();
        for (size_t k = 0; k < p.size(); ++k) {
            if (k != i && k != j && !(orientation * cross2(p[i], p[j], p[k]) > 0.0)) return false;
        }
    }
    return true;
}

}  // namespace

struct ShaftCache::Table {
    tbb::concurrent_unordered_map<CubeKey, std::unique_ptr<Shaft>, CubeKeyHash> map;
};

size_t Shaft::bytes() const {
    return sizeof(Shaft) + corners.capacity() * sizeof(Vec3) + ids.capacity() * sizeof(uint32_t) +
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
    // Flat polygons that can settle a window's umbra alone: strictly convex in their plane, of
    // at most kMaxOccluderVertices vertices; their areas.
    m_occluder_area.assign(scene.polygons.size(), 0.0);
    std::vector<Vec3> vertices;
    for (size_t p = 0; p < scene.polygons.size(); ++p) {
        const Polygon& pg = scene.polygons[p];
        if (pg.part != SurfacePart::plane || pg.vertex_count > kMaxOccluderVertices) continue;
        vertices.clear();
        for (int i = 0; i < pg.vertex_count; ++i)
            vertices.push_back(scene.polygon_vertex(static_cast<int>(p), i));
        double orientation = 0.0;
        if (strictly_convex(project_to_plane(vertices, pg.normal), orientation))
            m_occluder_area[p] = fit_plane(vertices).area;
    }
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

namespace {

// The hull's supporting planes of the shaft's points (the cube's 8 corners, then the
// emitter's rectangle's 4): the points' bounding box, the cube's faces, the emitter's plane,
// and the planes through an edge of one and a corner of the other; each moved out by `slack`.
Hull shaft_hull(const std::array<Vec3, 12>& points, const Vec3& normal, double tolerance,
                double slack) {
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
    add_if_supporting(normal, points[8], points, tolerance, hull);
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
    return hull;
}

// What lies outside a shaft: beyond its hull, or on the far side of the emitter's plane from
// the cube (or within half the windows' plane margin of it), where nothing is drawn for any
// eye in the cube (FaceView::far_cull); or a triangle whose plane has every point of the
// shaft on one side.
struct ShaftTest {
    ShaftTest(const std::array<Vec3, 12>& pts, const Vec3& n, double plane_offset, Hull h,
              double slack_)
        : points(pts), normal(n), plane(plane_offset), hull(h), slack(slack_) {
        double near_side = kInfinity, far_side = -kInfinity;
        for (int i = 0; i < 8; ++i) {
            near_side = std::min(near_side, glm::dot(normal, points[i]) - plane);
            far_side = std::max(far_side, glm::dot(normal, points[i]) - plane);
        }
        side = near_side > 0.0 ? 1.0 : far_side < 0.0 ? -1.0 : 0.0;
        undrawn = side == 0.0
                      ? -kInfinity
                      : 0.5 * std::min(std::abs(near_side), std::abs(far_side)) * kPlaneMargin;
    }
    bool box_outside(const Vec3f& blo, const Vec3f& bhi) const {
        const Vec3 c = 0.5 * (Vec3(blo) + Vec3(bhi)), r = 0.5 * (Vec3(bhi) - Vec3(blo));
        for (const HalfSpace& h : hull) {
            if (glm::dot(h.n, c) - glm::dot(glm::abs(h.n), r) > h.c) return true;
        }
        const double reach = side * (glm::dot(normal, c) - plane) + glm::dot(glm::abs(normal), r);
        return reach < undrawn;
    }
    bool triangle_outside(const Vec3& a, const Vec3& b, const Vec3& c) const {
        for (const HalfSpace& h : hull) {
            if (glm::dot(h.n, a) > h.c && glm::dot(h.n, b) > h.c && glm::dot(h.n, c) > h.c)
                return true;
        }
        if (side * (glm::dot(normal, a) - plane) < undrawn &&
            side * (glm::dot(normal, b) - plane) < undrawn &&
            side * (glm::dot(normal, c) - plane) < undrawn)
            return true;
        const Vec3 n = glm::cross(b - a, c - a);
        const double length = glm::length(n);
        if (!(length > 0.0)) return false;
        const double reach = slack * length;
        bool below = true, above = true;
        for (const Vec3& p : points) {
            const double d = glm::dot(n, p - a);
            below = below && d < -reach;
            above = above && d > reach;
        }
        return below || above;
    }
    // Whether triangle abc's plane has the whole cube behind it.
    bool cube_behind(const Vec3& a, const Vec3& b, const Vec3& c) const {
        const Vec3 n = glm::cross(b - a, c - a);
        const double reach = slack * glm::length(n);
        for (int i = 0; i < 8; ++i) {
            if (!(glm::dot(n, points[i] - a) < -reach)) return false;
        }
        return true;
    }

    const std::array<Vec3, 12>& points;
    Vec3 normal;
    double plane;
    Hull hull;
    double slack;
    double side = 0.0, undrawn = 0.0;
};

}  // namespace

std::array<Vec3, 12> ShaftCache::shaft_points(uint32_t e, const Vec3& lo, const Vec3& hi) const {
    const Vec3 centre = m_raster.centre;
    const int poly = static_cast<int>(m_emitters.polygon_of[e]);
    const Polygon& pg = m_scene.polygons[poly];
    std::array<Vec3, 12> points;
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
    return points;
}

Shaft ShaftCache::build(uint32_t e, const Vec3& lo_world, ShaftLookup& scratch) const {
    const double diagonal = std::max(m_scene.bounds.diagonal(), 1e-300);
    const double tolerance = 1e-9 * diagonal, slack = 1e-7 * diagonal;
    const Vec3 centre = m_raster.centre;
    const int poly = static_cast<int>(m_emitters.polygon_of[e]);
    const Polygon& pg = m_scene.polygons[poly];
    // The cube, a little larger than the eyes it holds, and the emitter's bounding rectangle in
    // its plane (along its longest edge) grown by the margin.
    const double pad = 1e-6 * m_cube;
    const Vec3 lo = lo_world - centre - pad, hi = lo_world - centre + m_cube + pad;
    const std::array<Vec3, 12> points = shaft_points(e, lo, hi);
    const Vec3 origin = m_scene.polygon_vertex(poly, 0) - centre;
    const ShaftTest test(points, pg.normal, glm::dot(pg.normal, origin),
                         shaft_hull(points, pg.normal, tolerance, slack), slack);
    // The triangles inside the shaft; a solid's triangle whose plane has the whole cube
    // behind it is not (see the header).
    Shaft shaft;
    std::vector<uint32_t>& triangles = scratch.triangles;
    std::vector<Vec3>& corners = scratch.corners;
    std::vector<uint32_t>& ids = scratch.ids;
    triangles.clear();
    corners.clear();
    ids.clear();
    const RasterScene& rs = m_raster;
    walk_bvh(
        std::span<const RasterNode>(rs.nodes), [](const RasterNode& n) { return n.leaf; },
        [&](const RasterNode& node) {
            if (test.box_outside(node.lo, node.hi)) return BvhDescend::none();
            if (!node.leaf) return BvhDescend::both();
            const RasterCluster& cl = rs.clusters[node.first];
            for (uint32_t t = cl.first_triangle; t < cl.first_triangle + cl.triangle_count; ++t) {
                auto at = [&](uint8_t i) {
                    const uint32_t k = cl.first_vertex + i;
                    return Vec3(rs.vx[k], rs.vy[k], rs.vz[k]);
                };
                const Vec3 a = at(rs.i0[t]), b = at(rs.i1[t]), c = at(rs.i2[t]);
                if (test.triangle_outside(a, b, c)) continue;
                if (test.cube_behind(a, b, c) && solid_apart(m_object_of_id[rs.id[t]], lo, hi))
                    continue;
                if (triangles.size() == kMaxShaftTriangles) {
                    shaft.whole_scene = true;
                    return BvhDescend::halt();
                }
                triangles.push_back(t);
                corners.insert(corners.end(), {a, b, c});
                ids.push_back(rs.id[t]);
            }
            return BvhDescend::none();
        });
    if (shaft.whole_scene || triangles.empty()) return shaft;
    shaft.corners.assign(corners.begin(), corners.end());
    shaft.ids.assign(ids.begin(), ids.end());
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

// A plane window seen from its eye, in world axes relative to the eye (the window's local
// frame turned back once, rather than every vertex turned into it), with the margins the
// outline tests keep above float rounding.
struct SettleView {
    SettleView(const EmitterWindow& w, const Frame& f, const Scene& scene) : frame(f) {
        d = w.plane_distance;
        project.g = frame.to_world(glm::normalize(glm::cross(w.step_s, w.step_t)));
        project.corner = frame.to_world(w.corner);
        project.s_axis = frame.to_world(w.step_s / glm::dot(w.step_s, w.step_s));
        project.t_axis = frame.to_world(w.step_t / glm::dot(w.step_t, w.step_t));
        project.d = d;
        // A rasterized vertex lies within two float ulps of the largest coordinate of its
        // exact position (relative to the raster scene's centre).
        float_reach = 2.5e-7 * scene.bounds.diagonal();
        // Only what lies nearer than the hide distance hides (sum_plane_window()); what lies
        // beyond it by half its slack for float rounding (kPlaneSlack) cannot, and what lies
        // nearer by as much surely does.
        const double slack = 0.5 * kPlaneSlack * scene.bounds.diagonal();
        far_reach = w.hide_distance + slack;
        hides = std::min(w.hide_distance * (1.0 - 1e-4), w.hide_distance - slack);
        cell = std::min(glm::length(w.step_s), glm::length(w.step_t));
        corner_length = glm::length(w.corner);
        step_s = frame.to_world(w.step_s);
        step_t = frame.to_world(w.step_t);
    }
    // An outline point (grid units) on the plane.
    Vec3 lift(const Vec2& q) const { return project.corner + q.x * step_s + q.y * step_t; }

    const Frame& frame;
    PlaneProjection project;
    double d = 0.0, float_reach = 0.0, far_reach = 0.0, hides = 0.0;
    double cell = 0.0, corner_length = 0.0;
    Vec3 step_s{0.0}, step_t{0.0};
};

namespace {

// The pyramid from the eye over the outline's hull grown by 0.75 of a pixel: a pixel that
// counts has its centre within sqrt(2) / 2 of a pixel of the outline, and rasterization snaps
// vertices to 1/256 of one. Its side planes through the eye, normals outward, and its corners
// on the far plane, into scratch.sides and scratch.far_corners; false if the hull has no area.
bool outline_pyramid(std::span<const Vec2> outline, const SettleView& view,
                     ShaftSettleScratch& scratch) {
    double orientation = 0.0;
    if (strictly_convex(outline, orientation)) {
        scratch.hull.assign(outline.begin(), outline.end());
        if (orientation < 0.0) std::reverse(scratch.hull.begin(), scratch.hull.end());
    } else {
        convex_hull(outline, scratch.sorted, scratch.hull);
        if (scratch.hull.size() < 3) return false;
    }
    grow_convex(scratch.hull, 0.75, scratch.grown);
    const size_t sides = scratch.grown.size();
    scratch.sides.clear();
    scratch.far_corners.clear();
    const Vec3 inside = view.lift(scratch.hull[0]);  // inside the grown polygon
    for (size_t i = 0; i < sides; ++i) {
        const Vec3 a = view.lift(scratch.grown[i]), b = view.lift(scratch.grown[(i + 1) % sides]);
        Vec3 normal = glm::cross(a, b);
        if (glm::dot(normal, inside) > 0.0) normal = -normal;
        scratch.sides.push_back(normal / glm::length(normal));
        scratch.far_corners.push_back(a * (view.far_reach / view.d));
    }
    return true;
}

// Whether triangle v (relative to the eye) lies apart from the pyramid, with the vertices'
// rounding to spare: outside one of its side planes, or with the whole pyramid on one side of
// the triangle's plane.
bool apart_from_pyramid(const std::array<Vec3, 3>& v, const ShaftSettleScratch& scratch,
                        double float_reach) {
    for (const Vec3& side : scratch.sides) {
        if (glm::dot(side, v[0]) > float_reach && glm::dot(side, v[1]) > float_reach &&
            glm::dot(side, v[2]) > float_reach)
            return true;
    }
    const Vec3 normal = glm::cross(v[1] - v[0], v[2] - v[0]);
    const double length = glm::length(normal);
    if (!(length > 0.0)) return false;
    const Vec3 unit = normal / length;
    const double reach = 3.0 * float_reach;
    const double at_eye = -glm::dot(unit, v[0]);
    bool above = at_eye > reach, below = at_eye < -reach;
    for (const Vec3& c : scratch.far_corners) {
        const double s = glm::dot(unit, c - v[0]);
        above = above && s > reach;
        below = below && s < -reach;
    }
    return above || below;
}

}  // namespace

bool ShaftCache::covers_outline(int poly, const EmitterWindow& w, std::span<const Vec2> outline,
                                const Vec3& eye, const SettleView& view,
                                std::vector<Vec2>& flat) const {
    const Polygon& pg = m_scene.polygons[poly];
    // Wholly between the tangent plane and the hide distance (by more than the rounding of the
    // rasterizer's tests), and seen under a solid angle at least the outline's: at most its
    // area over the square of its nearest vertex's W, against at least pi times the outline's
    // form factor.
    std::array<Vec3, kMaxOccluderVertices> offsets;
    std::array<double, kMaxOccluderVertices> depths;
    double nearest = kInfinity;
    flat.clear();
    for (int i = 0; i < pg.vertex_count; ++i) {
        const Vec3 r = m_scene.polygon_vertex(poly, i) - eye;
        const double wr = glm::dot(view.project.g, r);
        if (!(glm::dot(view.frame.n, r) > 4.0 * view.float_reach && wr > 0.0 && wr <= view.hides))
            return false;
        nearest = std::min(nearest, wr);
        offsets[i] = r;
        depths[i] = wr;
        flat.push_back(view.project(r, wr));
    }
    if (m_occluder_area[poly] < kPi * w.form_factor * nearest * nearest) return false;
    // (Convex and wholly in front of the eye: so is its projection.) Every outline vertex at
    // least 0.75 of a pixel inside every edge.
    double area = 0.0;
    for (size_t i = 0; i < flat.size(); ++i)
        area += cross2(flat[0], flat[i], flat[(i + 1) % flat.size()]);
    const double turn = area > 0.0 ? 1.0 : -1.0;
    for (size_t i = 0; i < flat.size(); ++i) {
        const Vec2& a = flat[i];
        const Vec2& b = flat[(i + 1) % flat.size()];
        const double length = glm::length(b - a);
        for (const Vec2& q : outline) {
            if (turn * cross2(a, b, q) < 0.75 * length) return false;
        }
    }
    // And far enough from the eye that float moves its projection by at most 1/50 of a pixel:
    // the rounding of a vertex, moved along the ray's grazing angle, and that of its
    // homogeneous coordinates, which the window's view scales by the grid corner's distance
    // over a pixel.
    for (int i = 0; i < pg.vertex_count; ++i) {
        const double length = glm::length(offsets[i]), wr = depths[i];
        const Vec2& q = flat[i];
        const double moved =
            (view.float_reach * view.d * (1.0 + length / wr) +
             4.0 * std::numeric_limits<float>::epsilon() * length *
                 (view.corner_length + view.cell * std::max(std::abs(q.x), std::abs(q.y)))) /
            (wr * view.cell);
        if (!(moved <= 0.02)) return false;
    }
    return true;
}

ShaftVerdict ShaftCache::settle(const Shaft& shaft, const EmitterWindow& w,
                                std::span<const Vec2> outline, const Vec3& eye, const Frame& frame,
                                ShaftSettleScratch& scratch) const {
    if (w.cut || shaft.whole_scene || outline.size() < 3 || shaft.ids.size() > kMaxSettleTriangles)
        return ShaftVerdict::rasterize;
    const SettleView view(w, frame, m_scene);
    if (!outline_pyramid(outline, view, scratch)) return ShaftVerdict::rasterize;
    const Vec3 eye_rel = eye - m_raster.centre;
    std::array<Vec3, 3> v;
    bool clear = true;
    int tested = -1;  // the last polygon tested for umbra
    for (size_t k = 0; k < shaft.ids.size(); ++k) {
        // Until one triangle reaches the pyramid the window may be clear; after that only a
        // polygon that hides the whole outline settles it, and covers_outline() says so
        // whether or not this triangle reaches.
        if (clear) {
            bool beyond = true;
            for (int i = 0; i < 3; ++i) {
                v[i] = shaft.corners[3 * k + i] - eye_rel;
                beyond = beyond && glm::dot(view.project.g, v[i]) >= view.far_reach;
            }
            if (beyond || apart_from_pyramid(v, scratch, view.float_reach)) continue;
            clear = false;
        }
        const int poly = static_cast<int>(m_emitters.polygon_of[shaft.ids[k]]);
        if (poly == tested) continue;
        tested = poly;
        if (m_occluder_area[poly] > 0.0 &&
            covers_outline(poly, w, outline, eye, view, scratch.flat))
            return ShaftVerdict::umbra;
    }
    return clear ? ShaftVerdict::clear : ShaftVerdict::rasterize;
}

}  // namespace hcrt
