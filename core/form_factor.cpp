#include "core/form_factor.h"

namespace hcrt {

// The argument is reduced to t in [0, 1] (atan2 of the octant), then to u = tan(atan(t) - a)
// with a the angle of the nearest of five points tan(j pi / 16) (each point a double, its
// angle atan of that double in two parts), |u| <= tan(pi / 32), where atan's series
// u - u^3 / 3 + ... to u^15 is exact to rounding.
double angle_from(double y, double x) {
    static constexpr double kTan[5] = {0.0, 0x1.975f5e0553158p-3, 0x1.a827999fcef32p-2,
                                       0x1.561b82ab7f99p-1, 1.0};
    static constexpr double kAtanHi[5] = {0.0, 0x1.921fb54442d18p-3, 0x1.921fb54442d18p-2,
                                          0x1.2d97c7f3321d2p-1, 0x1.921fb54442d18p-1};
    static constexpr double kAtanLo[5] = {0.0, 0x1.f9p-58, 0x1.c4p-59, -0x1.9p-58, 0x1.1a8p-55};
    static constexpr double kHalfPi = 0x1.921fb54442d18p+0, kHalfPiLo = 0x1.1a8p-54;
    static constexpr double kPiHi = 0x1.921fb54442d18p+1, kPiLo = 0x1.1a8p-53;
    const double ax = x < 0.0 ? -x : x;
    const bool steep = y > ax;
    const double t = steep ? ax / y : y / ax;
    const int j = (t > 0x1.936bb8c5b2da2p-4) + (t > 0x1.36a08355c63dcp-2) +
                  (t > 0x1.11ab7190834ecp-1) + (t > 0x1.a43002ae4285p-1);
    const double c = kTan[j];
    const double u = (t - c) / (1.0 + t * c);
    const double z = u * u;
    double p = 1.0 / 15.0;
    p = 1.0 / 13.0 - z * p;
    p = 1.0 / 11.0 - z * p;
    p = 1.0 / 9.0 - z * p;
    p = 1.0 / 7.0 - z * p;
    p = 1.0 / 5.0 - z * p;
    p = 1.0 / 3.0 - z * p;
    p = 1.0 - z * p;
    double a = kAtanHi[j] + (u * p + kAtanLo[j]);
    if (steep) a = kHalfPi - (a - kHalfPiLo);
    if (x < 0.0) a = kPiHi - (a - kPiLo);
    return a;
}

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
        const double gamma = angle_from(len, glm::dot(a, b));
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
