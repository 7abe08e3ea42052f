#include "render/direct/exact_direct_light.h"

#include <clipper.hpp>

#include <array>

#include "core/form_factor.h"

namespace hcrt {
namespace {

namespace cl = ClipperLib;

// The emitter's plane in 2-D, and the fixed-point grid Clipper computes on: coordinates relative
// to `centre`, scaled so the region of interest spans about +-2^40 (exact 64-bit integer
// booleans, 1e-12 of the emitter's size).
struct PlaneGrid {
    Vec3 origin{0.0};
    Frame frame;
    Vec2 centre{0.0};
    double scale = 1.0;

    Vec2 to2d(const Vec3& x) const {
        const Vec3 d = x - origin;
        return Vec2(glm::dot(d, frame.t), glm::dot(d, frame.b));
    }
    Vec3 to3d(const Vec2& q) const { return origin + q.x * frame.t + q.y * frame.b; }
    cl::IntPoint to_grid(const Vec2& q) const {
        return cl::IntPoint(static_cast<cl::cInt>(std::llround((q.x - centre.x) * scale)),
                            static_cast<cl::cInt>(std::llround((q.y - centre.y) * scale)));
    }
    Vec3 from_grid(const cl::IntPoint& p) const {
        return to3d(Vec2(centre.x + static_cast<double>(p.X) / scale,
                         centre.y + static_cast<double>(p.Y) / scale));
    }
    // A 3-D polygon in the plane as a counter-clockwise grid path.
    cl::Path path(const std::vector<Vec3>& poly) const {
        cl::Path out;
        for (const Vec3& x : poly)
            out.push_back(to_grid(to2d(x)));
        if (!cl::Orientation(out)) cl::ReversePath(out);
        return out;
    }
};

}  // namespace

ExactDirectLight::ExactDirectLight(const Scene& scene) : m_scene(scene) {
    m_emitter_of_polygon.assign(scene.polygons.size(), -1);
    for (int poly : scene.emitters) {
        const Polygon& pg = scene.polygons[poly];
        const Material& m = scene.material_of(poly);
        Emitter e;
        e.polygon = poly;
        e.frame = make_frame(pg.normal);
        e.origin = scene.polygon_vertex(poly, 0);
        for (int k = 0; k < pg.vertex_count; ++k) {
            const Vec3 d = scene.polygon_vertex(poly, k) - e.origin;
            e.outline.push_back(Vec2(glm::dot(d, e.frame.t), glm::dot(d, e.frame.b)));
        }
        e.front = m.emission;
        e.back = m.two_sided ? m.emission : Rgb(0.0);
        m_emitter_of_polygon[poly] = static_cast<int>(m_emitters.size());
        m_emitters.push_back(e);
    }
    std::vector<Aabb> bounds(scene.triangles.size());
    for (size_t t = 0; t < scene.triangles.size(); ++t) {
        for (uint32_t v : scene.triangles[t].v)
            bounds[t].extend(scene.positions[v]);
    }
    m_bvh = build_bvh(bounds, BvhBuildParams{.max_leaf_size = 4});
}

Rgb ExactDirectLight::irradiance(const Vec3& p, const Vec3& n) const {
    Rgb sum(0.0);
    for (const Emitter& e : m_emitters) {
        const double side = glm::dot(e.frame.n, p - e.origin);
        const Rgb& intensity = side > 0.0 ? e.front : e.back;
        if (side == 0.0 || intensity == Rgb(0.0)) continue;
        sum += intensity * emitter_form_factor(e, p, n);
    }
    return sum;
}

double ExactDirectLight::visible_form_factor(int polygon, const Vec3& p, const Vec3& n) const {
    const int e = m_emitter_of_polygon.at(polygon);
    return e < 0 ? 0.0 : emitter_form_factor(m_emitters[e], p, n);
}

double ExactDirectLight::visible_form_factor_within(int polygon, const Vec3& p, const Vec3& n,
                                                    size_t budget) const {
    const int e = m_emitter_of_polygon.at(polygon);
    return e < 0 ? 0.0 : emitter_form_factor(m_emitters[e], p, n, budget);
}

// What emitter E looks like from p (normal n): its plane P on p's side, p's tangent plane, the
// grid Clipper computes on, and the pyramid from p through the box of E's part above the
// tangent plane.
struct ExactDirectLight::EmitterView {
    Vec3 plane_n{0.0};        // P's normal towards p
    double sp = 0.0;          // p's distance to P
    double plane_offset = 0;  // P: dot(plane_n, x) = plane_offset
    double horizon = 0;       // the tangent plane: dot(n, x) = horizon
    std::vector<Vec3> outline;
    bool all_above = true;  // E lies wholly above the tangent plane
    PlaneGrid grid;
    Vec2 full_lo{0.0}, full_hi{0.0};  // E's box in the plane, padded
    std::array<Vec3, 4> side_n;       // the pyramid's side planes, inward
};

bool ExactDirectLight::view_emitter(const Emitter& e, const Vec3& p, const Vec3& n,
                                    EmitterView& v) const {
    // Signed distance to the emitter's plane P, positive on p's side.
    double sp = glm::dot(e.frame.n, p - e.origin);
    v.plane_n = sp > 0.0 ? e.frame.n : -e.frame.n;
    v.sp = sp = std::abs(sp);
    if (!(sp > 0.0)) return false;
    v.plane_offset = glm::dot(v.plane_n, e.origin);
    v.horizon = glm::dot(n, p);
    // E against p's tangent plane: the bounding box of its part above (the vertices above and
    // the crossings of its edges), or nothing.
    for (const Vec2& q : e.outline)
        v.outline.push_back(e.origin + q.x * e.frame.t + q.y * e.frame.b);
    Vec2 lo(kInfinity), hi(-kInfinity);
    auto grow = [&](const Vec2& q) {
        lo = glm::min(lo, q);
        hi = glm::max(hi, q);
    };
    PlaneGrid& grid = v.grid;
    grid.origin = e.origin;
    grid.frame = e.frame;
    for (size_t i = 0; i < v.outline.size(); ++i) {
        const Vec3& a = v.outline[i];
        const Vec3& b = v.outline[(i + 1) % v.outline.size()];
        const double da = glm::dot(n, a) - v.horizon, db = glm::dot(n, b) - v.horizon;
        v.all_above &= da >= 0.0;
        if (da >= 0.0) grow(grid.to2d(a));
        if ((da >= 0.0) != (db >= 0.0)) grow(grid.to2d(a + (da / (da - db)) * (b - a)));
    }
    if (!(hi.x >= lo.x)) return false;  // entirely below the horizon
    // The grid spans all of E; the pyramid from p goes through the box of its part above the
    // horizon, padded by a tenth (so that clipped shadow edges never run along E's own): its
    // side planes, inward.
    Vec2 full_lo(kInfinity), full_hi(-kInfinity);
    for (const Vec2& q : e.outline) {
        full_lo = glm::min(full_lo, q);
        full_hi = glm::max(full_hi, q);
    }
    const Vec2 full_pad = 0.1 * (full_hi - full_lo);
    full_lo -= full_pad;
    full_hi += full_pad;
    v.full_lo = full_lo;
    v.full_hi = full_hi;
    grid.centre = 0.5 * (full_lo + full_hi);
    grid.scale = std::ldexp(1.0, 40) / std::max(full_hi.x - full_lo.x, full_hi.y - full_lo.y);
    const Vec2 pad = 0.1 * (hi - lo) + Vec2(1e-9 * (full_hi.x - full_lo.x + full_hi.y - full_lo.y));
    lo -= pad;
    hi += pad;
    const Vec3 corners[4] = {grid.to3d(lo), grid.to3d(Vec2(hi.x, lo.y)), grid.to3d(hi),
                             grid.to3d(Vec2(lo.x, hi.y))};
    const Vec3 centre3 = grid.to3d(0.5 * (lo + hi));
    for (int k = 0; k < 4; ++k) {
        v.side_n[k] = glm::cross(corners[k] - p, corners[(k + 1) % 4] - p);
        if (glm::dot(v.side_n[k], centre3 - p) < 0.0) v.side_n[k] = -v.side_n[k];
    }
    return true;
}

bool ExactDirectLight::hiding_candidates(const Emitter& e, const EmitterView& v, const Vec3& p,
                                         const Vec3& n, size_t budget,
                                         std::vector<uint32_t>& candidates) const {
    candidates.clear();
    bool over_budget = false;
    walk_bvh(m_bvh, [&](const BvhNode& node) {
        const Aabb& b = node.bounds;
        // A box lies outside dot(m, x) >= c when its farthest corner along m does.
        auto outside = [&](const Vec3& m, double c) {
            const Vec3 far(m.x >= 0 ? b.hi.x : b.lo.x, m.y >= 0 ? b.hi.y : b.lo.y,
                           m.z >= 0 ? b.hi.z : b.lo.z);
            return glm::dot(m, far) < c;
        };
        bool culled = outside(v.plane_n, v.plane_offset) ||
                      outside(-v.plane_n, -(v.plane_offset + v.sp)) || outside(n, v.horizon);
        for (int k = 0; k < 4 && !culled; ++k)
            culled = outside(v.side_n[k], glm::dot(v.side_n[k], p));
        if (culled) return BvhDescend::none();
        if (!node.is_leaf()) return BvhDescend::both(/*second_first=*/true);
        for (uint32_t i = node.first; i < node.first + node.count; ++i) {
            if (static_cast<int>(m_scene.triangles[m_bvh.order[i]].polygon) == e.polygon) continue;
            candidates.push_back(m_bvh.order[i]);
        }
        over_budget = candidates.size() > budget;
        return over_budget ? BvhDescend::halt() : BvhDescend::none();
    });
    return !over_budget;
}

void ExactDirectLight::add_shadows(const EmitterView& v, const Vec3& p,
                                   const std::vector<uint32_t>& candidates,
                                   ClipperLib::Paths& hidden) const {
    const double sp = v.sp, plane_offset = v.plane_offset;
    // A triangle that lies in E's plane to rounding (a ceiling E is set into) does not hide
    // it: one whose vertices are all within a billionth of the scene's size of the plane is
    // left out, so that the verdict does not hang on the last bit of the plane's offset.
    const double in_plane = 1e-9 * m_scene.bounds.diagonal();
    for (const uint32_t t : candidates) {
        const Triangle& tri = m_scene.triangles[t];
        std::vector<Vec3> piece = {m_scene.positions[tri.v[0]], m_scene.positions[tri.v[1]],
                                   m_scene.positions[tri.v[2]]};
        bool coplanar = true;
        for (const Vec3& x : piece)
            coplanar = coplanar && std::abs(glm::dot(v.plane_n, x) - plane_offset) <= in_plane;
        if (coplanar) continue;
        // 0 <= s <= sp with s = dot(plane_n, x) - plane_offset; the end planes themselves add
        // nothing (zero-area shadows) and are dropped below.
        piece = clip_polygon_to_plane(piece, v.plane_n, plane_offset);
        if (piece.size() >= 3)
            piece = clip_polygon_to_plane(piece, -v.plane_n, -(plane_offset + sp));
        for (int k = 0; k < 4 && piece.size() >= 3; ++k)
            piece = clip_polygon_to_plane(piece, v.side_n[k], glm::dot(v.side_n[k], p));
        if (piece.size() < 3) continue;
        std::vector<Vec3> shadow;
        for (const Vec3& x : piece) {
            const double sx = glm::dot(v.plane_n, x) - plane_offset;
            if (!(sx < sp)) break;  // at p's own level: seen edge-on, no area
            shadow.push_back(p + (sp / (sp - sx)) * (x - p));
        }
        if (shadow.size() != piece.size()) continue;
        cl::Path path = v.grid.path(shadow);
        if (cl::Area(path) > 0.0) hidden.push_back(std::move(path));
    }
}

double ExactDirectLight::visible_part(const EmitterView& v, const Vec3& p, const Vec3& n,
                                      const ClipperLib::Paths& hidden) const {
    if (hidden.empty()) return std::max(std::abs(polygon_form_factor(p, n, v.outline)), 0.0);
    cl::Clipper clipper;
    clipper.AddPath(v.grid.path(v.outline), cl::ptSubject, true);
    clipper.AddPaths(hidden, cl::ptClip, true);
    cl::Paths visible;
    if (!clipper.Execute(cl::ctDifference, visible, cl::pftNonZero, cl::pftNonZero)) {
        ++m_failures;
        return 0.0;
    }
    double f = 0.0;
    for (const cl::Path& ring : visible) {
        std::vector<Vec3> ring3;
        ring3.reserve(ring.size());
        for (const cl::IntPoint& q : ring)
            ring3.push_back(v.grid.from_grid(q));
        const double ff = std::abs(polygon_form_factor(p, n, ring3));
        f += cl::Orientation(ring) ? ff : -ff;  // holes run clockwise
    }
    return std::max(f, 0.0);
}

double ExactDirectLight::emitter_form_factor(const Emitter& e, const Vec3& p, const Vec3& n,
                                             size_t budget) const {
    // 1. E against p's tangent plane, and the pyramid from p through its part above.
    EmitterView v;
    if (!view_emitter(e, p, n, v)) return 0.0;
    // 2. What hides E: the region below the horizon, and the central projection from p onto P
    // of every triangle's part strictly between p and P inside the pyramid (the triangles
    // whose boxes meet the pyramid's slab, first; beyond the budget, nothing more).
    cl::Paths hidden;
    if (!v.all_above) {
        std::vector<Vec3> below = {
            v.grid.to3d(v.full_lo), v.grid.to3d(Vec2(v.full_hi.x, v.full_lo.y)),
            v.grid.to3d(v.full_hi), v.grid.to3d(Vec2(v.full_lo.x, v.full_hi.y))};
        below = clip_polygon_to_plane(below, -n, -v.horizon);
        if (below.size() >= 3) hidden.push_back(v.grid.path(below));
    }
    thread_local std::vector<uint32_t> candidates;
    if (!hiding_candidates(e, v, p, n, budget, candidates)) return -1.0;
    add_shadows(v, p, candidates, hidden);
    // 3. The visible part, E minus everything that hides it (nonzero winding: the union of the
    // counter-clockwise hidden paths), and Lambert's formula over its rings.
    return visible_part(v, p, n, hidden);
}

}  // namespace hcrt
