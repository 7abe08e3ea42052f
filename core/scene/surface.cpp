#include "core/scene/surface.h"

namespace hcrt {
namespace {

// Roots of a t^2 + b t + c = 0 (numerically stable form); false when there are none.
bool solve_quadratic(double a, double b, double c, double* t0, double* t1) {
    const double disc = b * b - 4.0 * a * c;
    if (disc < 0.0 || a == 0.0) return false;
    const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
    *t0 = q / a;
    *t1 = q != 0.0 ? c / q : *t0;
    if (*t0 > *t1) std::swap(*t0, *t1);
    return true;
}

Vec3 transform_point(const Mat4& m, const Vec3& p) {
    return Vec3(m * Vec4(p, 1.0));
}
Vec3 transform_vector(const Mat4& m, const Vec3& v) {
    return Vec3(m * Vec4(v, 0.0));
}

}  // namespace

bool intersect_surface(const Scene& scene, int polygon, const Ray& ray, SurfaceHit* hit) {
    const Polygon& poly = scene.polygons[polygon];
    const double denom = glm::dot(poly.normal, ray.dir);
    if (denom == 0.0) return false;
    const double t_facet = (poly.offset - glm::dot(poly.normal, ray.origin)) / denom;
    hit->polygon = polygon;
    hit->t = t_facet;
    hit->normal = poly.normal;

    if (poly.part == SurfacePart::curved) {
        const Object& obj = scene.objects[poly.object];
        const Vec3 o = transform_point(obj.world_to_object, ray.origin);
        const Vec3 d = transform_vector(obj.world_to_object, ray.dir);
        double a, b, c;
        if (obj.shape == ShapeKind::sphere) {
            a = glm::dot(d, d);
            b = 2.0 * glm::dot(o, d);
            c = glm::dot(o, o) - 1.0;
        } else {
            a = d.x * d.x + d.y * d.y;
            b = 2.0 * (o.x * d.x + o.y * d.y);
            c = o.x * o.x + o.y * o.y - 1.0;
        }
        double t0, t1;
        // Near the silhouette a ray can meet a facet yet graze past the exact surface; then
        // the facet's plane stands in.
        if (solve_quadratic(a, b, c, &t0, &t1)) {
            const double t = std::abs(t0 - t_facet) <= std::abs(t1 - t_facet) ? t0 : t1;
            Vec3 p = o + t * d;
            Vec3 n_obj = obj.shape == ShapeKind::sphere ? p : Vec3(p.x, p.y, 0.0);
            hit->t = t;
            hit->normal = glm::normalize(obj.normal_to_world * n_obj);
        }
    }
    hit->position = ray.origin + hit->t * ray.dir;
    hit->front = glm::dot(hit->normal, ray.dir) < 0.0;
    return true;
}

}  // namespace hcrt
