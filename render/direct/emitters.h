#pragma once
// What an item-buffer pixel sees of the emitters: the intensity I_q of eq. (4) per stored ID.
//
// A pixel that sees an emitter's front gets its emission; its back gets the emission only if
// the material is two-sided, else 0; every other surface gives 0 (only light sources
// contribute to the hemi-cube sum, Meyer 1990, section 2.3).
//
// The render numbers polygons for the rasterizer with the emitters first (raster ID e is
// emitter e, in polygon order; the other polygons follow in order), so whether a pixel sees
// an emitter is one comparison: decoded_id(stored) < count().

#include <cstdint>
#include <vector>

#include "core/scene/scene.h"
#include "raster/target.h"

namespace hcrt {

struct EmitterTable {
    std::vector<uint32_t> raster_id;   // per polygon
    std::vector<uint32_t> polygon_of;  // per raster ID
    std::vector<Rgb> intensity;        // per stored ID of an emitter: 2 e (front), 2 e + 1 (back)

    uint32_t count() const { return static_cast<uint32_t>(intensity.size() / 2); }
    bool empty() const { return intensity.empty(); }
    // The polygon an item buffer's stored ID names.
    int polygon(uint32_t stored) const { return static_cast<int>(polygon_of[decoded_id(stored)]); }
};

EmitterTable make_emitter_table(const Scene& scene);

}  // namespace hcrt
