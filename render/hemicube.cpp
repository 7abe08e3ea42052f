#include "render/hemicube.h"

#include "core/check.h"

namespace hcrt {

Rgb sum_delta_form_factors(const std::array<RasterTarget, 5>& faces, const EmitterTable& emitters,
                           const DeltaFormFactors& dff) {
    Rgb sum(0.0);
    for (int f = 0; f < 5; ++f) {
        const std::vector<uint32_t>& ids = faces[f].id;
        const std::vector<double>& weights = dff.face[f];
        HCRT_DCHECK(ids.size() == weights.size());
        for (size_t i = 0; i < ids.size(); ++i) {
            if (const Rgb* e = emitters.intensity(ids[i])) sum += weights[i] * *e;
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
