#pragma once
// What the radiosity pre-pass counts; part of RenderStats (render/render_stats.h).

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

}  // namespace hcrt
