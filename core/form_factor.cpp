#include "core/form_factor.h"

namespace hcrt {

double polygon_form_factor(const Vec3& p, const Vec3& n, std::span<const Vec3> polygon) {
    const size_t count = polygon.size();
    double sum = 0.0;
    for (size_t i = 0; i < count; ++i) {
        const Vec3 a = polygon[i] - p;
        const Vec3 b = polygon[(i + 1) % count] - p;
        const Vec3 c = glm::cross(a, b);
        const double len = glm::length(c);
        if (!(len > 0.0)) continue;  // an edge through p, or of zero length: contributes nothing
        // The angle from atan2 stays accurate for tiny and for nearly opposite vectors.
        const double gamma = std::atan2(len, glm::dot(a, b));
        sum += gamma * glm::dot(n, c) / len;
    }
    return sum / (2.0 * kPi);
}

std::vector<Vec3> clip_polygon_to_plane(std::span<const Vec3> polygon, const Vec3& normal,
                                        double offset) {
    std::vector<Vec3> out;
    const size_t count = polygon.size();
    for (size_t i = 0; i < count; ++i) {
        const Vec3& a = polygon[i];
        const Vec3& b = polygon[(i + 1) % count];
        const double da = glm::dot(normal, a) - offset, db = glm::dot(normal, b) - offset;
        if (da >= 0.0) out.push_back(a);
        if ((da >= 0.0) != (db >= 0.0)) {
            // From the inside end, so shared edges clip identically.
            const bool a_in = da >= 0.0;
            const Vec3& in = a_in ? a : b;
            const Vec3& outside = a_in ? b : a;
            const double din = a_in ? da : db, dout = a_in ? db : da;
            out.push_back(in + (din / (din - dout)) * (outside - in));
        }
    }
    if (out.size() < 3) out.clear();
    return out;
}

std::vector<Vec3> clip_polygon_to_halfspace(std::span<const Vec3> polygon, const Vec3& p,
                                            const Vec3& n) {
    return clip_polygon_to_plane(polygon, n, glm::dot(n, p));
}

double corner_rectangle_form_factor(double a, double b, double h) {
    const double x = a / h, y = b / h;
    const double sx = std::sqrt(1.0 + x * x), sy = std::sqrt(1.0 + y * y);
    return (x / sx * std::atan(y / sx) + y / sy * std::atan(x / sy)) / (2.0 * kPi);
}

}  // namespace hcrt
