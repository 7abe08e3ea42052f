#include "core/scene/scene.h"

#include "core/check.h"
#include "core/polygon.h"

namespace hcrt {

int add_polygon(Scene& scene, int object, int material, SurfacePart part,
                const std::vector<Vec3>& vertices) {
    const PlaneFit fit = fit_plane(vertices);
    HCRT_CHECK(fit.area > 0.0);
    Polygon poly;
    poly.object = object;
    poly.material = material;
    poly.part = part;
    poly.normal = fit.normal;
    poly.offset = fit.offset;
    poly.first_vertex = static_cast<int>(scene.polygon_vertices.size());
    poly.vertex_count = static_cast<int>(vertices.size());
    const uint32_t base = static_cast<uint32_t>(scene.positions.size());
    for (size_t i = 0; i < vertices.size(); ++i) {
        scene.positions.push_back(vertices[i]);
        scene.polygon_vertices.push_back(base + static_cast<uint32_t>(i));
    }
    const int index = static_cast<int>(scene.polygons.size());
    poly.first_triangle = static_cast<int>(scene.triangles.size());
    for (const auto& t : triangulate_polygon(vertices)) {
        Triangle tri;
        for (int k = 0; k < 3; ++k)
            tri.v[k] = base + static_cast<uint32_t>(t[k]);
        tri.polygon = static_cast<uint32_t>(index);
        scene.triangles.push_back(tri);
    }
    poly.triangle_count = static_cast<int>(scene.triangles.size()) - poly.first_triangle;
    scene.polygons.push_back(poly);
    return index;
}

void finish_scene(Scene& scene) {
    scene.bounds = Aabb{};
    for (const Vec3& p : scene.positions)
        scene.bounds.extend(p);
    scene.emitters.clear();
    for (size_t i = 0; i < scene.polygons.size(); ++i) {
        if (scene.materials[scene.polygons[i].material].is_emitter()) {
            scene.emitters.push_back(static_cast<int>(i));
        }
    }
}

}  // namespace hcrt
