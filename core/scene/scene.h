#pragma once
// The scene model.
//
// Elements refer to each other by index: an object owns a run of polygons, a polygon a run of
// vertex indices and a run of triangles. Triangles are what the rasterizer draws; each keeps
// the polygon it came from, and a polygon's index is what an item buffer stores.
//
// Units are the scene file's (any length unit, used consistently). Polygons are wound
// counter-clockwise seen from their front (right-hand normal); polyhedra, boxes, spheres and
// cylinders have their fronts outside. Curved objects keep their exact geometry in object
// space: a sphere is the unit sphere at the origin, a cylinder has radius 1 and spans
// z in [0, 1] with caps; `object_to_world` places them.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/math.h"
#include "core/scene/render_settings.h"

namespace hcrt {

struct Material {
    std::string name;
    Rgb diffuse{0.0};            // rho_d of eq. (4)
    Rgb specular{0.0};           // rho_s of eq. (5)
    double frustum_angle = 0;    // reflection frustum's full opening angle, radians
    int frustum_resolution = 1;  // k: the frustum has k x k pixels; 1 is a perfect mirror
    double lobe_exponent = 0;    // w_r = cos^e(angle between ray r and the mirror direction)
    Rgb emission{0.0};           // intensity I_q of an emitter
    bool two_sided = false;      // an emitter emits from its back face too

    bool is_emitter() const { return emission != Rgb(0.0); }
    bool is_specular() const { return specular != Rgb(0.0); }
};

enum class ShapeKind : uint8_t { flat, sphere, cylinder };

// Which exact surface of a curved object a facet approximates.
enum class SurfacePart : uint8_t { plane, curved, bottom_cap, top_cap };

struct Object {
    std::string name;  // the scene's name for it, or its JSON path
    ShapeKind shape = ShapeKind::flat;
    int first_polygon = 0;
    int polygon_count = 0;
    Mat4 object_to_world{1.0};
    Mat4 world_to_object{1.0};
    Mat3 normal_to_world{1.0};  // inverse transpose of object_to_world's linear part
};

struct Polygon {
    int object = 0;
    int material = 0;
    SurfacePart part = SurfacePart::plane;
    int first_vertex = 0;  // into Scene::polygon_vertices
    int vertex_count = 0;
    int first_triangle = 0;  // into Scene::triangles
    int triangle_count = 0;
    Vec3 normal{0.0};   // unit, right-hand winding
    double offset = 0;  // plane: dot(normal, x) = offset
};

struct Triangle {
    std::array<uint32_t, 3> v{};  // into Scene::positions, wound like the polygon
    uint32_t polygon = 0;
};

struct Scene {
    std::string file;  // where it was loaded from, for messages
    Camera camera;
    RenderSettings render;
    std::vector<Material> materials;
    std::vector<Object> objects;
    std::vector<Polygon> polygons;
    std::vector<Vec3> positions;
    std::vector<uint32_t> polygon_vertices;
    std::vector<Triangle> triangles;
    std::vector<int> emitters;  // polygons whose material emits
    Aabb bounds;
    // Things a user should hear about that do not stop loading ("mesh.obj: 3 degenerate faces
    // skipped"), one line each; apps/ prints them.
    std::vector<std::string> warnings;

    const Material& material_of(int polygon) const { return materials[polygons[polygon].material]; }
    Vec3 polygon_vertex(int polygon, int i) const {
        return positions[polygon_vertices[polygons[polygon].first_vertex + i]];
    }
};

// What a render builds per scene triangle (the rasterizer's copy, the BVH and ray caster, the
// emitters) and the peak while it builds them: measured, not derived, from peak resident sizes
// of renders of 1 and 3 spheres of 1,047,552 triangles each (docs/benchmarks.md, "Memory").
// It lives here, below the render layer that builds these, because the loader needs it first.
inline constexpr double kRenderBytesPerTriangle = 262.0;
// What a triangle of a tessellated object takes to load (its triangle, its polygon, three
// vertex indices and positions) and then to render.
inline constexpr double kLoadBytesPerTriangle = sizeof(Triangle) + sizeof(Polygon) +
                                                3 * sizeof(uint32_t) + 3 * sizeof(Vec3) +
                                                kRenderBytesPerTriangle;

// Adds a polygon (already in world space) to `scene` with its triangulation; the caller has
// validated it. Returns its index.
int add_polygon(Scene& scene, int object, int material, SurfacePart part,
                const std::vector<Vec3>& vertices);

// Recomputes `bounds` and `emitters` after objects were added.
void finish_scene(Scene& scene);

}  // namespace hcrt
