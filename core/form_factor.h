#pragma once
// Analytic point-to-polygon form factors.
//
// Lambert's contour formula (Baum, Rushmeier & Winget 1989): for a receiving point p with unit
// normal n and a polygon with vertices V_i, R_i = V_i - p,
//   F = (1 / 2 pi) sum_i gamma_i n . (R_i x R_{i+1}) / |R_i x R_{i+1}|,
// gamma_i the angle between R_i and R_{i+1}. The sign follows the polygon's orientation as
// seen from p (negative when its right-hand normal faces p); it is valid only for a polygon
// entirely on or above p's tangent plane (clip first). Form factors add over disjoint pieces.

#include <span>
#include <vector>

#include "core/math.h"

namespace hcrt {

// The signed contour sum; |result| is the form factor of a polygon above the tangent plane.
double polygon_form_factor(const Vec3& p, const Vec3& n, std::span<const Vec3> polygon);

// atan2(y, x) for y > 0: the angle in (0, pi), within 3 ulp of the correctly rounded one (2
// where multiplies and adds are fused), in about half std::atan2's time. polygon_form_factor()
// takes each edge's angle from it.
double angle_from(double y, double x);

// The part of a convex planar polygon where dot(normal, x) >= offset (Sutherland-Hodgman);
// empty when less than a triangle is left.
std::vector<Vec3> clip_polygon_to_plane(std::span<const Vec3> polygon, const Vec3& normal,
                                        double offset);

// The part of a convex planar polygon on the positive side of the plane dot(n, x - p) = 0.
std::vector<Vec3> clip_polygon_to_halfspace(std::span<const Vec3> polygon, const Vec3& p,
                                            const Vec3& n);

// Closed form for a rectangle parallel to the receiver with one corner straight above it:
// sides a and b at height h.
double corner_rectangle_form_factor(double a, double b, double h);

}  // namespace hcrt
