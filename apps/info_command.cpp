// hcrt info: what a scene holds and about how much memory a render of it takes.

#include <cstdio>

#include "apps/commands.h"
#include "core/scene_loader.h"
#include "render/integrator.h"

namespace hcrt::app {

int run_info(const InfoArgs& args) {
    const Scene scene = load_scene(args.scene);
    print_warnings(scene.warnings);
    const RenderSettings& r = scene.render;
    size_t curved = 0;
    for (const Object& o : scene.objects)
        curved += o.shape != ShapeKind::flat;
    std::printf("scene        %s\n", args.scene.c_str());
    std::printf("objects      %zu (%zu curved)\n", scene.objects.size(), curved);
    std::printf("polygons     %zu\n", scene.polygons.size());
    std::printf("triangles    %zu\n", scene.triangles.size());
    std::printf("materials    %zu\n", scene.materials.size());
    std::printf("emitters     %zu polygons\n", scene.emitters.size());
    std::printf("bounds       (%g, %g, %g) to (%g, %g, %g)\n", scene.bounds.lo.x, scene.bounds.lo.y,
                scene.bounds.lo.z, scene.bounds.hi.x, scene.bounds.hi.y, scene.bounds.hi.z);
    std::printf("image        %dx%d, hemi-cube n = %d, %s delta form factors\n", scene.camera.width,
                scene.camera.height, r.hemicube,
                r.form_factors == FormFactorRule::exact ? "exact" : "centre-rule");
    std::printf("sampling     grid %d, adaptive depth %d, xy jitter %s, orientation jitter %s\n",
                r.grid, r.adaptive_depth, r.xy_jitter ? "on" : "off",
                r.orientation_jitter ? "on" : "off");

    // Memory: the scene's copies (model, rasterizer, ray caster), the image, and per thread an
    // item-buffer box, its sample lattice and a hemi-cube.
    const double tris = double(scene.triangles.size()), verts = double(scene.positions.size());
    const double model = verts * 24 + tris * 16 + double(scene.polygons.size()) * 80;
    const double raster = verts * 12 + tris * 7 + tris / 16 * 80;
    const double caster = tris * 80 + tris / 2 * 56;
    const double pixels = double(scene.camera.width) * scene.camera.height;
    const double image = pixels * 15 * 4;
    const int per_pixel = r.adaptive_depth > 0 ? (r.grid << r.adaptive_depth) : r.grid;
    const int box = item_buffer_box_size(r);
    const double lattice = double(box * per_pixel + 1) * (box * per_pixel + 1);
    const double per_thread = lattice * (8 + 25) + 3.0 * r.hemicube * r.hemicube * 8;
    const double mib = 1.0 / (1024 * 1024);
    std::printf("memory       about %.0f MiB: scene %.0f, image with AOVs %.0f, %.1f per thread\n",
                (model + raster + caster + image + 16 * per_thread) * mib,
                (model + raster + caster) * mib, image * mib, per_thread * mib);
    return 0;
}

}  // namespace hcrt::app
