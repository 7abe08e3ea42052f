#pragma once
// What bounced light's passes before shading count: the radiosity pre-pass and the
// irradiance cache's records; part of RenderStats (render/render_stats.h).

#include <cstddef>

namespace hcrt {

// The radiosity pre-pass (render/indirect/radiosity.h), once per render.
struct RadiosityStats {
    size_t patches = 0;       // each with two sides
    size_t form_factors = 0;  // non-zero entries of F
    int iterations = 0;
    double residual = 0;  // the last iteration's largest change, over the largest reflected B
    double seconds = 0;
};

// The irradiance cache's placement (render/indirect/irradiance_cache.h), once per render.
struct IrradianceCacheStats {
    size_t records = 0;
    size_t candidates = 0;  // lattice points tried
    int levels = 0;
    double seconds = 0;
};

}  // namespace hcrt
