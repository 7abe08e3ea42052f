#pragma once
// What a render counts, per thread and summed at the end (RenderStats), and which
// visible-surface processor it uses (VspKind): shared by the integrator's API
// (render/integrator.h) and its internals (render/render_context.h).

#include <cstddef>
#include <cstdint>

#include "raster/stats.h"
#include "render/indirect/indirect_stats.h"

namespace hcrt {

enum class VspKind { raster, embree };

struct RenderStats {
    double wall_seconds = 0;
    double item_buffer_seconds = 0;  // thread-seconds rasterizing item-buffer boxes
    double shading_seconds = 0;      // thread-seconds evaluating samples
    int threads = 0;
    uint64_t pixels = 0;
    uint64_t boxes = 0;
    uint64_t samples = 0;       // primary samples evaluated
    uint64_t subdivisions = 0;  // adaptive cells split
    uint64_t hemicubes = 0;     // full or light-directed
    uint64_t windows = 0;       // light-directed hemi-cubes' windows rasterized
    uint64_t window_pixels = 0;
    uint64_t windows_clear = 0;  // seen whole by their shafts, not rasterized
    // Not rasterized either: their shafts' triangles miss the outline, or one hides all of it
    // (ShaftCache::settle())
    uint64_t windows_outline_clear = 0;
    uint64_t windows_umbra = 0;
    // The shaft cache (render/direct/shaft_cache.h) at the end, once per render: (cube, emitter)
    // entries kept, and their bytes (in an MPI job, summed over its ranks' own caches).
    uint64_t shaft_cubes = 0;
    uint64_t shaft_bytes = 0;
    uint64_t frusta = 0;
    uint64_t primary_item_buffer = 0;  // surface read straight from the item buffer
    uint64_t primary_candidates = 0;   // jittered: settled by a neighbouring ID, checked
    uint64_t primary_ray_cast = 0;     // jittered: needed an exact ray cast
    uint64_t exact_evaluations = 0;    // exact-integrator point evaluations
    uint64_t gathers = 0;              // final-gather hemi-cubes of indirect light
    uint64_t interpolated = 0;         // indirect light from the irradiance cache's records
    RadiosityStats radiosity;          // the pre-pass (render.indirect = radiosity)
    IrradianceCacheStats irradiance;   // the records' placement (render.irradiance_cache)
    bool prepass_restored = false;     // both from a checkpoint, as they were when solved
    RasterStats raster;

    RenderStats& operator+=(const RenderStats& o);
};

}  // namespace hcrt
