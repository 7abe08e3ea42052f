// hcrt info: what a scene holds and about how much memory a render of it takes.

#include <algorithm>
#include <cstdio>
#include <thread>

#include "apps/commands.h"
#include "core/scene/scene_loader.h"
#include "render/integrator.h"
#include "render/memory_estimate.h"

namespace hcrt::app {

int run_info(const InfoArgs& args) {
    std::vector<SceneOverride> overrides;
    if (!args.resolution.empty()) overrides.push_back(resolution_override(args.resolution));
    for (const std::string& set : args.sets)
        overrides.push_back(parse_override(set));
    const Scene scene = load_scene(args.scene, overrides);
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

    // Memory: the scene, what a render builds from it, the bands of the image (with AOVs on
    // --aov) that a render holds, and per thread an item-buffer box, its sample lattice and a
    // hemi-cube.
    const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const MemoryEstimate m = estimate_memory(scene, args.aovs, threads);
    const double mib = 1.0 / (1024 * 1024);
    std::printf(
        "memory       at most about %.0f MiB on %d threads: scene %.0f, render %.0f, image "
        "bands%s %.0f, %.1f per thread",
        m.total * mib, threads, m.scene * mib, m.render * mib, args.aovs ? " with AOVs" : "",
        m.image * mib, m.per_thread * mib);
    if (m.radiosity > 0) std::printf(", radiosity %.0f", m.radiosity * mib);
    if (m.shafts > 0) std::printf(", shafts up to %.0f", m.shafts * mib);
    std::printf("\n");
    return 0;
}

}  // namespace hcrt::app
