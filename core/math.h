#pragma once
// Math types for hcrt, on GLM.
//
// Conventions: right-handed coordinates; scene geometry, hit points and colours are double
// precision (`Vec3`, `Rgb`); the rasterizer works on float copies (`Vec3f`). Angles in the
// scene file are degrees, in code radians. A `Frame` is an orthonormal basis (t, b, n) with
// t x b = n; `to_local` expresses a world vector in it.

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/glm.hpp>

namespace hcrt {

using Vec2 = glm::dvec2;
using Vec3 = glm::dvec3;
using Vec4 = glm::dvec4;
using Mat3 = glm::dmat3;
using Mat4 = glm::dmat4;
using Vec3f = glm::vec3;
using Rgb = glm::dvec3;

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

// v rounded to float and back to double. Through a volatile: GCC 12's SLP vectorizer folds
// double(float(x)) to x when it pairs vector components (glm's Vec3(Vec3f(p)) kept full double
// precision in x and y, and x - double(float(x)) came out 0, at -O2 and -O3).
inline double through_float(double v) {
    volatile float f = static_cast<float>(v);
    return f;
}

inline double radians(double degrees) {
    return degrees * (kPi / 180.0);
}
inline double max_component(const Vec3& v) {
    return std::max({v.x, v.y, v.z});
}
inline bool is_finite(const Vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

struct Ray {
    Vec3 origin{0.0};
    Vec3 dir{0.0, 0.0, 1.0};
};

struct Frame {
    Vec3 t{1, 0, 0};
    Vec3 b{0, 1, 0};
    Vec3 n{0, 0, 1};

    Vec3 to_local(const Vec3& v) const { return {glm::dot(v, t), glm::dot(v, b), glm::dot(v, n)}; }
    Vec3 to_world(const Vec3& v) const { return v.x * t + v.y * b + v.z * n; }
};

// An orthonormal frame around unit vector n (Duff et al. 2017, "Building an orthonormal basis,
// revisited"): continuous except across n.z = 0's sign, and exactly deterministic.
inline Frame make_frame(const Vec3& n) {
    const double sign = std::copysign(1.0, n.z);
    const double a = -1.0 / (sign + n.z);
    const double b = n.x * n.y * a;
    Frame f;
    f.t = Vec3(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    f.b = Vec3(b, sign + n.y * n.y * a, -n.y);
    f.n = n;
    return f;
}

// The frame turned by `angle` radians about its normal (the hemi-cube's orientation jitter).
inline Frame rotate_about_normal(const Frame& f, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    Frame r;
    r.t = c * f.t + s * f.b;
    r.b = -s * f.t + c * f.b;
    r.n = f.n;
    return r;
}

struct Aabb {
    Vec3 lo{kInfinity};
    Vec3 hi{-kInfinity};

    void extend(const Vec3& p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    void extend(const Aabb& b) {
        lo = glm::min(lo, b.lo);
        hi = glm::max(hi, b.hi);
    }
    bool empty() const { return lo.x > hi.x; }
    Vec3 centre() const { return 0.5 * (lo + hi); }
    Vec3 extent() const { return empty() ? Vec3(0.0) : hi - lo; }
    double diagonal() const { return glm::length(extent()); }
    double half_area() const {
        const Vec3 e = extent();
        return e.x * e.y + e.y * e.z + e.z * e.x;
    }
};

}  // namespace hcrt
