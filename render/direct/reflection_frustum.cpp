#include "render/direct/reflection_frustum.h"

#include "core/check.h"

namespace hcrt {

ReflectionFrustum make_reflection_frustum(double angle, int k, double exponent) {
    HCRT_CHECK_GE(k, 1);
    ReflectionFrustum f;
    f.k = k;
    f.angle = angle;
    f.exponent = exponent;
    const double t = std::tan(0.5 * angle);
    const double side = 2.0 * t / k;  // a pixel's side on the plane at unit distance
    double total = 0.0;
    for (int j = 0; j < k; ++j) {
        for (int i = 0; i < k; ++i) {
            const double a = t * (-1.0 + (i + 0.5) * 2.0 / k);
            const double b = t * (-1.0 + (j + 0.5) * 2.0 / k);
            const double q = 1.0 + a * a + b * b;
            const double cos_theta = 1.0 / std::sqrt(q);
            const double solid_angle = side * side / (q * std::sqrt(q));
            const double w = std::pow(cos_theta, exponent) * solid_angle;
            f.direction.push_back(Vec3(a, b, 1.0) * cos_theta);
            f.weight.push_back(w);
            total += w;
        }
    }
    // A zero opening angle (a perfect mirror) leaves no solid angle to weigh: equal weights.
    for (double& w : f.weight)
        w = total > 0.0 ? w / total : 1.0 / (k * k);
    return f;
}

}  // namespace hcrt
