#include "render/memory_estimate.h"

#include "render/integrator.h"
#include "render/radiosity.h"

namespace hcrt {

MemoryEstimate estimate_memory(const Scene& scene, bool aovs, int threads, double pixels) {
    MemoryEstimate m;
    m.scene = double(scene.positions.capacity()) * sizeof(Vec3) +
              double(scene.polygon_vertices.capacity()) * sizeof(uint32_t) +
              double(scene.triangles.capacity()) * sizeof(Triangle) +
              double(scene.polygons.capacity()) * sizeof(Polygon) +
              double(scene.objects.capacity()) * sizeof(Object) +
              double(scene.materials.capacity()) * sizeof(Material);
    m.render = double(scene.triangles.size()) * kRenderBytesPerTriangle;
    const RenderSettings& r = scene.render;
    if (pixels < 0) pixels = double(scene.camera.width) * scene.camera.height;
    const int channels = aovs ? int(image_channels(true).size()) : 3;
    m.image = pixels * channels * 4 + pixels * 12;  // the image, and RGB for its file
    const int per_pixel = r.adaptive_depth > 0 ? (r.grid << r.adaptive_depth) : r.grid;
    const int box = item_buffer_box_size(r);
    const double lattice = double(box * per_pixel + 1) * (box * per_pixel + 1);
    m.per_thread = lattice * (8 + 25) + 3.0 * r.hemicube * r.hemicube * 8;
    if (r.indirect == IndirectKind::radiosity) {
        m.radiosity = radiosity_bytes_estimate(
            radiosity_patch_count(scene, radiosity_patch_size(scene)), RadiosityParams{}.hemicube);
        m.per_thread += 3.0 * r.gather_hemicube * r.gather_hemicube * 8;
    }
    m.total = m.scene + m.render + m.image + threads * m.per_thread + m.radiosity;
    return m;
}

}  // namespace hcrt
