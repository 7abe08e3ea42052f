#pragma once
// How much memory a render of a scene takes, before it starts: for `hcrt info`, and for the
// warning (and refusal) that a render of a huge scene gives before any long work.
//
// The scene model is counted from its own arrays; what a render builds per triangle is
// kRenderBytesPerTriangle (core/scene/scene.h, where the loader's estimate reads it too).

#include <cstddef>
#include <cstdint>
#include <optional>

#include "core/scene/scene.h"
#include "render/output/pixel_rect.h"

namespace hcrt {

// Radiosity's second copy of the rasterizer's scene, with triangle IDs: 23 to 37 bytes per
// triangle in the shipped scenes (more for small scenes, whose clusters are part empty).
inline constexpr double kGatherSceneBytesPerTriangle = 40.0;

struct MemoryEstimate {
    double scene = 0;       // the loaded scene model
    double render = 0;      // what the render builds from it
    double image = 0;       // the pixels a streamed render holds, with AOVs if asked
    double per_thread = 0;  // an item-buffer box, its sample lattice and a hemi-cube
    double radiosity = 0;   // render.indirect = radiosity: its scene copy and form factors
    double shafts = 0;      // light-directed windows' shaft cache, at most its budget
    double total = 0;       // all of it, for `threads` threads
};

// `crop`: the pixels rendered, or none for the camera's whole image.
MemoryEstimate estimate_memory(const Scene& scene, bool aovs, int threads,
                               const std::optional<PixelRect>& crop = std::nullopt);

}  // namespace hcrt
