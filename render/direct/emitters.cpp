#include "render/direct/emitters.h"

namespace hcrt {

EmitterTable make_emitter_table(const Scene& scene) {
    EmitterTable t;
    const size_t n = scene.polygons.size();
    t.raster_id.assign(n, 0);
    t.polygon_of.reserve(n);
    for (int p : scene.emitters) {
        const Material& m = scene.material_of(p);
        t.raster_id[p] = static_cast<uint32_t>(t.polygon_of.size());
        t.polygon_of.push_back(static_cast<uint32_t>(p));
        t.intensity.push_back(m.emission);
        t.intensity.push_back(m.two_sided ? m.emission : Rgb(0.0));
    }
    for (size_t p = 0; p < n; ++p) {
        if (scene.materials[scene.polygons[p].material].is_emitter()) continue;
        t.raster_id[p] = static_cast<uint32_t>(t.polygon_of.size());
        t.polygon_of.push_back(static_cast<uint32_t>(p));
    }
    return t;
}

}  // namespace hcrt
