#pragma once
// The reflection frustum of eq. (5), Meyer 1990: fuzzy reflections.
//
// A frustum of k x k pixels and full opening angle `angle` is centred on the mirror direction;
// pixel (i, j) is the ray along (tan(angle/2) a_i, tan(angle/2) b_j, 1) in the frustum's frame
// (z = mirror direction), a_i = -1 + (i + 1/2) 2/k. Its weight follows a Phong lobe about the
// mirror direction, w_r = cos^e(theta_r), times the pixel's solid angle d(omega)_r, normalized
// so the weights sum to 1: I_s = rho_s sum_r I_r w_r d(omega)_r / sum_r w_r d(omega)_r. A 1 x 1
// frustum is a perfect mirror: its one ray is the mirror direction, with weight 1.

#include <vector>

#include "core/math.h"

namespace hcrt {

struct ReflectionFrustum {
    int k = 1;
    double angle = 0.0;
    double exponent = 0.0;
    std::vector<Vec3> direction;  // per pixel (row-major), unit, in the frustum's frame
    std::vector<double> weight;   // per pixel, normalized: sums to 1
};

ReflectionFrustum make_reflection_frustum(double angle, int k, double exponent);

// The mirror image of `incoming` (pointing at the surface) about unit normal n.
inline Vec3 mirror_direction(const Vec3& incoming, const Vec3& n) {
    return incoming - 2.0 * glm::dot(incoming, n) * n;
}

}  // namespace hcrt
