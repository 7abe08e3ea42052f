#pragma once
// Planar polygons: plane fit, validation and triangulation.
//
// A polygon is a closed ring of three or more vertices, planar, simple (its edges meet only at
// shared vertices), convex or not. Its front face is given by right-hand winding: seen from the
// front, the vertices run counter-clockwise and the normal points at the viewer.

#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/math.h"

namespace hcrt {

// Coordinates beyond this magnitude are refused: a polygon's size and area (their squares)
// would overflow a double.
inline constexpr double kMaxCoordinate = 1e150;

// A vertex may lie at most this fraction of the polygon's diameter off its best-fit plane.
inline constexpr double kPlanarityTolerance = 1e-4;

struct PlaneFit {
    Vec3 normal{0.0};          // unit, right-hand winding; zero if the polygon has no area
    double offset = 0.0;       // plane: dot(normal, x) = offset
    double area = 0.0;         // the polygon's (vector) area
    double diameter = 0.0;     // largest vertex-to-vertex distance, bounded by the bbox diagonal
    double max_deviation = 0;  // largest distance of a vertex from the plane
    int worst_vertex = -1;     // the vertex that is farthest off the plane
};

// Newell's method: the normal and area are exact for planar polygons and robust for noisy ones.
PlaneFit fit_plane(std::span<const Vec3> vertices);

// Why a polygon cannot be used, or nothing if it can. `what` names the fault in words a user
// can act on (which vertices, by how much).
std::optional<std::string> validate_polygon(std::span<const Vec3> vertices);

// Twice the signed area of triangle (a, b, c): positive where it turns counter-clockwise.
double cross2(const Vec2& a, const Vec2& b, const Vec2& c);

// Vertices projected into the plane with normal `normal` (relative to the first), counter-
// clockwise when the polygon is.
std::vector<Vec2> project_to_plane(std::span<const Vec3> vertices, const Vec3& normal);

// Ear-clipping triangulation of a valid polygon. Returns index triples into `vertices`, each
// wound like the polygon; triangles of zero area (from collinear vertices) are left out, so the
// areas of the triangles sum to the polygon's.
std::vector<std::array<int, 3>> triangulate_polygon(std::span<const Vec3> vertices);

}  // namespace hcrt
