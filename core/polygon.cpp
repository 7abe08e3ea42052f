#include "core/polygon.h"

#include <algorithm>
#include <cstdio>

namespace hcrt {
namespace {

std::string format_number(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return buf;
}

// Closed segments ab and cd share a point.
bool segments_touch(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d, double eps) {
    const double d1 = cross2(c, d, a), d2 = cross2(c, d, b);
    const double d3 = cross2(a, b, c), d4 = cross2(a, b, d);
    auto sgn = [eps](double v) { return v > eps ? 1 : (v < -eps ? -1 : 0); };
    const int s1 = sgn(d1), s2 = sgn(d2), s3 = sgn(d3), s4 = sgn(d4);
    if (s1 * s2 < 0 && s3 * s4 < 0) return true;
    auto on_segment = [](const Vec2& p, const Vec2& q, const Vec2& r) {
        return std::min(p.x, q.x) <= r.x && r.x <= std::max(p.x, q.x) &&
               std::min(p.y, q.y) <= r.y && r.y <= std::max(p.y, q.y);
    };
    if (s1 == 0 && on_segment(c, d, a)) return true;
    if (s2 == 0 && on_segment(c, d, b)) return true;
    if (s3 == 0 && on_segment(a, b, c)) return true;
    if (s4 == 0 && on_segment(a, b, d)) return true;
    return false;
}

}  // namespace

std::vector<Vec2> project_to_plane(std::span<const Vec3> vertices, const Vec3& normal) {
    const Frame f = make_frame(normal);
    std::vector<Vec2> p(vertices.size());
    for (size_t i = 0; i < vertices.size(); ++i) {
        const Vec3 v = vertices[i] - vertices[0];
        p[i] = Vec2(glm::dot(v, f.t), glm::dot(v, f.b));
    }
    return p;
}

double cross2(const Vec2& a, const Vec2& b, const Vec2& c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

PlaneFit fit_plane(std::span<const Vec3> vertices) {
    PlaneFit fit;
    const size_t n = vertices.size();
    if (n < 3) return fit;
    Vec3 sum(0.0), centroid(0.0);
    Aabb box;
    for (size_t i = 0; i < n; ++i) {
        const Vec3& a = vertices[i];
        const Vec3& b = vertices[(i + 1) % n];
        // Relative to vertex 0, so large coordinates do not cancel away the area.
        sum += glm::cross(a - vertices[0], b - vertices[0]);
        centroid += a;
        box.extend(a);
    }
    centroid /= static_cast<double>(n);
    fit.diameter = box.diagonal();
    const double len = glm::length(sum);
    fit.area = 0.5 * len;
    if (!(len > 0.0)) return fit;
    fit.normal = sum / len;
    fit.offset = glm::dot(fit.normal, centroid);
    for (size_t i = 0; i < n; ++i) {
        const double dev = std::abs(glm::dot(fit.normal, vertices[i]) - fit.offset);
        if (dev > fit.max_deviation) {
            fit.max_deviation = dev;
            fit.worst_vertex = static_cast<int>(i);
        }
    }
    return fit;
}

std::optional<std::string> validate_polygon(std::span<const Vec3> vertices) {
    const size_t n = vertices.size();
    if (n < 3) return "a polygon needs at least 3 vertices, this one has " + std::to_string(n);
    for (size_t i = 0; i < n; ++i) {
        if (!is_finite(vertices[i])) return "vertex " + std::to_string(i) + " is not finite";
    }
    for (size_t i = 0; i < n; ++i) {
        for (int a = 0; a < 3; ++a) {
            if (std::abs(vertices[i][a]) > kMaxCoordinate) {
                return "vertex " + std::to_string(i) + " has a coordinate of magnitude over " +
                       format_number(kMaxCoordinate) + " (" + format_number(vertices[i][a]) +
                       "): sizes and areas would overflow";
            }
        }
    }
    const PlaneFit fit = fit_plane(vertices);
    for (size_t i = 0; i < n; ++i) {
        const size_t j = (i + 1) % n;
        if (glm::length(vertices[j] - vertices[i]) <= 1e-12 * fit.diameter ||
            vertices[i] == vertices[j]) {
            return "vertices " + std::to_string(i) + " and " + std::to_string(j) + " coincide";
        }
    }
    if (!(fit.area > 1e-12 * fit.diameter * fit.diameter)) {
        // No area, but the vertices span a plane: parts wound opposite ways cancel (a bowtie).
        double spread = 0.0;
        for (size_t i = 1; i < n; ++i) {
            for (size_t j = i + 1; j < n; ++j) {
                spread = std::max(spread, glm::length(glm::cross(vertices[i] - vertices[0],
                                                                 vertices[j] - vertices[0])));
            }
        }
        if (spread > 1e-9 * fit.diameter * fit.diameter) {
            return "the polygon intersects itself: parts of it wind opposite ways and their "
                   "areas cancel (a bowtie); split it into simple polygons";
        }
        return "the polygon has zero area (its vertices are collinear)";
    }
    const double tolerance = kPlanarityTolerance * fit.diameter;
    if (fit.max_deviation > tolerance) {
        return "the polygon is not planar: vertex " + std::to_string(fit.worst_vertex) + " is " +
               format_number(fit.max_deviation) + " off the best-fit plane (tolerance " +
               format_number(tolerance) + ", " + format_number(kPlanarityTolerance) +
               " of the polygon's size); split it into planar polygons or triangles";
    }
    // Simple: no two non-adjacent edges touch, adjacent edges share only their vertex.
    const std::vector<Vec2> p = project_to_plane(vertices, fit.normal);
    const double eps = 1e-12 * fit.diameter * fit.diameter;
    for (size_t i = 0; i < n; ++i) {
        const Vec2 &a = p[i], &b = p[(i + 1) % n];
        for (size_t j = i + 1; j < n; ++j) {
            const Vec2 &c = p[j], &d = p[(j + 1) % n];
            const bool adjacent = (j == i + 1) || (i == 0 && j == n - 1);
            if (adjacent) {
                // Adjacent edges fold back onto each other when they are collinear and overlap.
                const Vec2& shared = (j == i + 1) ? b : a;
                const Vec2& other_i = (j == i + 1) ? a : b;
                const Vec2& other_j = (j == i + 1) ? d : c;
                const Vec2 u = other_i - shared, v = other_j - shared;
                const double cr = u.x * v.y - u.y * v.x;
                if (std::abs(cr) <= eps && glm::dot(u, v) > 0.0) {
                    return "edges " + std::to_string(i) + " and " + std::to_string(j) +
                           " fold back onto each other";
                }
                continue;
            }
            if (segments_touch(a, b, c, d, eps)) {
                return "the polygon intersects itself: edge " + std::to_string(i) + " (vertices " +
                       std::to_string(i) + "-" + std::to_string((i + 1) % n) + ") meets edge " +
                       std::to_string(j) + " (vertices " + std::to_string(j) + "-" +
                       std::to_string((j + 1) % n) + ")";
            }
        }
    }
    return std::nullopt;
}

std::vector<std::array<int, 3>> triangulate_polygon(std::span<const Vec3> vertices) {
    std::vector<std::array<int, 3>> triangles;
    const int n = static_cast<int>(vertices.size());
    if (n < 3) return triangles;
    const PlaneFit fit = fit_plane(vertices);
    if (n == 3) {
        if (fit.area > 0.0) triangles.push_back({0, 1, 2});
        return triangles;
    }
    const std::vector<Vec2> p = project_to_plane(vertices, fit.normal);
    std::vector<int> ring(n);
    for (int i = 0; i < n; ++i)
        ring[i] = i;

    auto inside_or_on = [&](const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& q) {
        return cross2(a, b, q) >= 0.0 && cross2(b, c, q) >= 0.0 && cross2(c, a, q) >= 0.0;
    };
    auto is_ear = [&](int k) {
        const int m = static_cast<int>(ring.size());
        const int ia = ring[(k + m - 1) % m], ib = ring[k], ic = ring[(k + 1) % m];
        const Vec2 &a = p[ia], &b = p[ib], &c = p[ic];
        if (cross2(a, b, c) <= 0.0) return false;  // reflex or collinear
        for (int j = 0; j < m; ++j) {
            const int iq = ring[j];
            if (iq == ia || iq == ib || iq == ic) continue;
            if (p[iq] == a || p[iq] == b || p[iq] == c) continue;
            if (inside_or_on(a, b, c, p[iq])) return false;
        }
        return true;
    };

    while (ring.size() > 3) {
        const int m = static_cast<int>(ring.size());
        int ear = -1;
        for (int k = 0; k < m; ++k) {
            if (is_ear(k)) {
                ear = k;
                break;
            }
        }
        if (ear < 0) {
            // Only collinear runs are left, or rounding hid every ear: drop a vertex whose
            // triangle has the least area so the loop always ends.
            double best = kInfinity;
            for (int k = 0; k < m; ++k) {
                const double area =
                    std::abs(cross2(p[ring[(k + m - 1) % m]], p[ring[k]], p[ring[(k + 1) % m]]));
                if (area < best) {
                    best = area;
                    ear = k;
                }
            }
        }
        const int ia = ring[(ear + m - 1) % m], ib = ring[ear], ic = ring[(ear + 1) % m];
        if (cross2(p[ia], p[ib], p[ic]) > 0.0) triangles.push_back({ia, ib, ic});
        ring.erase(ring.begin() + ear);
    }
    if (cross2(p[ring[0]], p[ring[1]], p[ring[2]]) > 0.0) {
        triangles.push_back({ring[0], ring[1], ring[2]});
    }
    return triangles;
}

}  // namespace hcrt
