#include "render/emitters.h"

namespace hcrt {

EmitterTable make_emitter_table(const Scene& scene) {
    EmitterTable t;
    const size_t n = scene.polygons.size();
    t.is_emitter.assign((n + 63) / 64, 0);
    t.slot.assign(n, -1);
    for (int p : scene.emitters) {
        const Material& m = scene.material_of(p);
        t.slot[p] = static_cast<int32_t>(t.front.size());
        t.front.push_back(m.emission);
        t.back.push_back(m.two_sided ? m.emission : Rgb(0.0));
        t.is_emitter[static_cast<size_t>(p) >> 6] |= uint64_t{1} << (p & 63);
    }
    return t;
}

}  // namespace hcrt
