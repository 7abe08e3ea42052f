#pragma once
// What an item-buffer pixel sees of the emitters: the intensity I_q of eq. (4) per stored ID.
//
// A pixel that sees an emitter's front gets its emission; its back gets the emission only if
// the material is two-sided, else 0; every other surface gives 0 (only light sources
// contribute to the hemi-cube sum, Meyer 1990, section 2.3).

#include <cstdint>
#include <vector>

#include "core/scene.h"
#include "raster/target.h"

namespace hcrt {

struct EmitterTable {
    std::vector<uint64_t> is_emitter;  // bit per polygon
    std::vector<int32_t> slot;         // per polygon: index into front/back, or -1
    std::vector<Rgb> front;
    std::vector<Rgb> back;

    bool empty() const { return front.empty(); }
    // The intensity seen through a pixel with this stored ID (raster/target.h).
    const Rgb* intensity(uint32_t stored) const {
        if (stored == kNoId) return nullptr;
        const uint32_t polygon = decoded_id(stored);
        if (((is_emitter[polygon >> 6] >> (polygon & 63)) & 1u) == 0) return nullptr;
        const int32_t s = slot[polygon];
        return seen_from_back(stored) ? &back[s] : &front[s];
    }
};

EmitterTable make_emitter_table(const Scene& scene);

}  // namespace hcrt
