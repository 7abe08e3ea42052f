#include "core/scene/ray_caster.h"

namespace hcrt {
namespace {

// Moller-Trumbore; edges count as inside so that rays through shared edges never slip through.
inline std::optional<double> moller_trumbore(const Vec3& v0, const Vec3& e1, const Vec3& e2,
                                             const Ray& ray) {
    const Vec3 p = glm::cross(ray.dir, e2);
    const double det = glm::dot(e1, p);
    if (det == 0.0) return std::nullopt;
    const double inv = 1.0 / det;
    const Vec3 s = ray.origin - v0;
    const double u = glm::dot(s, p) * inv;
    if (u < 0.0 || u > 1.0) return std::nullopt;
    const Vec3 q = glm::cross(s, e1);
    const double v = glm::dot(ray.dir, q) * inv;
    if (v < 0.0 || u + v > 1.0) return std::nullopt;
    return glm::dot(e2, q) * inv;
}

inline bool slab_test(const Aabb& b, const Vec3& origin, const Vec3& inv_dir, double tmin,
                      double tmax, double* t_enter) {
    for (int a = 0; a < 3; ++a) {
        double t0 = (b.lo[a] - origin[a]) * inv_dir[a];
        double t1 = (b.hi[a] - origin[a]) * inv_dir[a];
        if (t0 > t1) std::swap(t0, t1);
        // NaN (0 * inf on a slab boundary) keeps the node: the comparisons below are false.
        if (t0 > tmin) tmin = t0;
        if (t1 < tmax) tmax = t1;
    }
    // A little slack against rounding in the slab distances.
    *t_enter = tmin;
    return tmin <= tmax * (1.0 + 1e-12) + 1e-300;
}

}  // namespace

RayCaster::RayCaster(const Scene& scene) {
    std::vector<Aabb> bounds(scene.triangles.size());
    for (size_t i = 0; i < scene.triangles.size(); ++i) {
        for (uint32_t v : scene.triangles[i].v)
            bounds[i].extend(scene.positions[v]);
    }
    m_bvh = build_bvh(bounds, BvhBuildParams{.max_leaf_size = 4});
    m_triangles.resize(scene.triangles.size());
    m_triangle_index = m_bvh.order;
    m_slot.resize(scene.triangles.size());
    for (size_t k = 0; k < m_bvh.order.size(); ++k) {
        const Triangle& t = scene.triangles[m_bvh.order[k]];
        const Vec3 a = scene.positions[t.v[0]], b = scene.positions[t.v[1]],
                   c = scene.positions[t.v[2]];
        m_triangles[k] = TriangleData{a, b - a, c - a, t.polygon};
        m_slot[m_bvh.order[k]] = static_cast<uint32_t>(k);
    }
    // Leaves now index m_triangles directly.
    for (size_t k = 0; k < m_bvh.order.size(); ++k)
        m_bvh.order[k] = static_cast<uint32_t>(k);
}

std::optional<double> RayCaster::intersect_triangle(uint32_t triangle, const Ray& ray) const {
    const TriangleData& d = m_triangles[m_slot[triangle]];
    return moller_trumbore(d.v0, d.e1, d.e2, ray);
}

template <bool kAnyHit>
std::optional<RayHit> RayCaster::traverse(const Ray& ray, double tmin, double tmax) const {
    if (m_triangles.empty()) return std::nullopt;
    const Vec3 inv_dir(1.0 / ray.dir.x, 1.0 / ray.dir.y, 1.0 / ray.dir.z);
    RayHit best;
    best.t = tmax;
    bool found = false;
    walk_bvh(m_bvh, [&](const BvhNode& node) {
        double t_enter;
        if (!slab_test(node.bounds, ray.origin, inv_dir, tmin, best.t, &t_enter))
            return BvhDescend::none();
        if (node.is_leaf()) {
            for (uint32_t k = node.first; k < node.first + node.count; ++k) {
                const TriangleData& d = m_triangles[k];
                const auto t = moller_trumbore(d.v0, d.e1, d.e2, ray);
                if (!t || !(*t > tmin)) continue;
                const bool nearer = *t < best.t;
                const bool tie = *t == best.t && found && d.polygon < best.polygon;
                if (nearer || tie) {
                    best.t = *t;
                    best.triangle = m_triangle_index[k];
                    best.polygon = d.polygon;
                    found = true;
                    if constexpr (kAnyHit) return BvhDescend::halt();
                }
            }
            return BvhDescend::none();
        }
        // The children whose boxes the ray meets, the nearer first.
        const BvhNode& a = m_bvh.nodes[node.first];
        const BvhNode& b = m_bvh.nodes[node.first + 1];
        double ta, tb;
        BvhDescend d;
        d.first = slab_test(a.bounds, ray.origin, inv_dir, tmin, best.t, &ta);
        d.second = slab_test(b.bounds, ray.origin, inv_dir, tmin, best.t, &tb);
        d.second_first = d.first && d.second && ta > tb;
        return d;
    });
    if (!found) return std::nullopt;
    return best;
}

std::optional<RayHit> RayCaster::closest_hit(const Ray& ray, double tmin, double tmax) const {
    return traverse<false>(ray, tmin, tmax);
}

bool RayCaster::any_hit(const Ray& ray, double tmin, double tmax) const {
    return traverse<true>(ray, tmin, tmax).has_value();
}

std::optional<RayHit> brute_force_closest_hit(const Scene& scene, const Ray& ray, double tmin,
                                              double tmax) {
    RayHit best;
    best.t = tmax;
    bool found = false;
    for (size_t i = 0; i < scene.triangles.size(); ++i) {
        const Triangle& tri = scene.triangles[i];
        const Vec3 a = scene.positions[tri.v[0]];
        const auto t =
            moller_trumbore(a, scene.positions[tri.v[1]] - a, scene.positions[tri.v[2]] - a, ray);
        if (!t || !(*t > tmin)) continue;
        if (*t < best.t || (*t == best.t && found && tri.polygon < best.polygon)) {
            best.t = *t;
            best.triangle = static_cast<uint32_t>(i);
            best.polygon = tri.polygon;
            found = true;
        }
    }
    if (!found) return std::nullopt;
    return best;
}

}  // namespace hcrt
