#include "render/memory_estimate.h"

#include <algorithm>

#include "render/direct/shaft_cache.h"
#include "render/indirect/radiosity.h"
#include "render/integrator.h"

namespace hcrt {

MemoryEstimate estimate_memory(const Scene& scene, bool aovs, int threads,
                               const std::optional<PixelRect>& crop) {
    MemoryEstimate m;
    m.scene = double(scene.positions.capacity()) * sizeof(Vec3) +
              double(scene.polygon_vertices.capacity()) * sizeof(uint32_t) +
              double(scene.triangles.capacity()) * sizeof(Triangle) +
              double(scene.polygons.capacity()) * sizeof(Polygon) +
              double(scene.objects.capacity()) * sizeof(Object) +
              double(scene.materials.capacity()) * sizeof(Material);
    m.render = double(scene.triangles.size()) * kRenderBytesPerTriangle;
    const RenderSettings& r = scene.render;
    const PixelRect c = crop.value_or(PixelRect{0, 0, scene.camera.width, scene.camera.height});
    const int channels = aovs ? int(image_channels(true).size()) : 3;
    const int box = item_buffer_box_size(r);
    // A streamed render holds a few bands of boxes (or as many tiles), each once as rendered
    // and once converted for its file.
    const double held_rows = std::min<double>(c.y1 - c.y0, bands_held(c, box, threads) * box);
    const double pixels = held_rows * (c.x1 - c.x0);
    m.image = pixels * channels * 4 * 2;
    const int per_pixel = r.adaptive_depth > 0 ? (r.grid << r.adaptive_depth) : r.grid;
    const double lattice = double(box * per_pixel + 1) * (box * per_pixel + 1);
    m.per_thread = lattice * (8 + 25) + 3.0 * r.hemicube * r.hemicube * 8;
    if (r.indirect == IndirectKind::radiosity) {
        m.radiosity =
            radiosity_bytes_estimate(radiosity_patch_count(scene, radiosity_patch_size(scene)),
                                     RadiosityParams{}.hemicube) +
            double(scene.triangles.size()) * kGatherSceneBytesPerTriangle;
        m.per_thread += 3.0 * r.gather_hemicube * r.gather_hemicube * 8;
    }
    if ((r.light_directed || r.integrator == IntegratorKind::automatic) && r.exact_outline &&
        !scene.emitters.empty()) {
        m.shafts = double(kShaftCacheBudget);
        m.per_thread += double(kUnkeptShafts * kMaxShaftBytes);  // built past the budget
    }
    m.total = m.scene + m.render + m.image + threads * m.per_thread + m.radiosity + m.shafts;
    return m;
}

}  // namespace hcrt
