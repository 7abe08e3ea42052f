#include "render/direct/hemicube.h"

#include <bit>

#include "core/check.h"

namespace hcrt {

Rgb sum_delta_form_factors(const std::array<RasterTarget, kHemicubeFaces>& faces,
                           const EmitterTable& emitters, const DeltaFormFactors& dff) {
    // Emitters are the raster IDs below count(): stored IDs below 2 count() (kNoId is above).
    const uint32_t limit = 2 * emitters.count();
    Rgb sum(0.0);
    for (int f = 0; f < kHemicubeFaces; ++f) {
        const uint32_t* ids = faces[f].id.data();
        const double* weights = dff.face[f].data();
        const size_t n = faces[f].id.size();
        HCRT_DCHECK(n == dff.face[f].size() && n % 16 == 0);
        for (size_t i = 0; i < n; i += 16) {
            // Sixteen pixels at a time; almost all of them see no emitter.
            uint32_t hit = 0;
            for (int l = 0; l < 16; ++l)
                hit |= (ids[i + l] < limit ? 1u : 0u) << l;
            for (; hit != 0; hit &= hit - 1) {
                const size_t k = i + static_cast<size_t>(std::countr_zero(hit));
                sum += weights[k] * emitters.intensity[ids[k]];
            }
        }
    }
    return sum;
}

Rgb hemicube_gather(const VisibleSurfaceProcessor& vsp, const EmitterTable& emitters,
                    const DeltaFormFactors& dff, const HemicubeParams& params, const Vec3& p,
                    const Vec3& n, double angle, HemicubeState& state, RasterStats& stats) {
    if (emitters.empty()) return Rgb(0.0);
    const Frame frame = rotate_about_normal(make_frame(n), angle);
    const MultiView view = make_hemicube_view(p + params.offset * n, frame, params.n, params.near);
    vsp.render(view, state.faces, state.scratch, stats);
    return sum_delta_form_factors(state.faces, emitters, dff);
}

}  // namespace hcrt
