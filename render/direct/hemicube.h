#pragma once
// The hemi-cube of eq. (4), Meyer 1990: the diffuse light arriving at a point.
//
// The hemi-cube is centred on the shaded point p, its z axis on the shading normal n, turned
// by `angle` about n (orientation jitter), and lifted off the surface by `offset` along n.
// The offset keeps the point's own surface (and coplanar neighbours, up to rounding) below
// the horizon; it is tiny (render.offset, 1e-6 of the scene's diagonal by default), and since
// it moves p along n only, p stays on the visible side of any surface it touches: light
// cannot leak through a contact corner unless an occluder lies within `offset` of p along n.
// Geometry closer than `near` (1e-6 of the offset) along a face's axis is clipped away. The
// rasterizer keeps the eye in extended precision, so walls that close still count; what
// limits contact corners is the float precision of the rasterizer's copy of the geometry
// (about 6e-8 of the scene's size).

#include <array>

#include "core/scene/render_settings.h"
#include "raster/visible_surface_processor.h"
#include "render/direct/delta_form_factors.h"
#include "render/direct/emitters.h"

namespace hcrt {

struct HemicubeParams {
    int n = RenderSettings{}.hemicube;
    double offset = 1e-6;  // absolute, along the normal (render.offset times the diagonal)
    double near = 1e-12;   // absolute
};

// Per-thread memory of hemi-cube rendering.
struct HemicubeState {
    std::array<RasterTarget, kHemicubeFaces> faces;
    RasterScratch scratch;
};

// The sum over hemi-cube pixels q of I_q dF_q (eq. 4 without rho_d).
Rgb hemicube_gather(const VisibleSurfaceProcessor& vsp, const EmitterTable& emitters,
                    const DeltaFormFactors& dff, const HemicubeParams& params, const Vec3& p,
                    const Vec3& n, double angle, HemicubeState& state, RasterStats& stats);

// The same sum over the item buffers of a rendered hemi-cube.
Rgb sum_delta_form_factors(const std::array<RasterTarget, kHemicubeFaces>& faces,
                           const EmitterTable& emitters, const DeltaFormFactors& dff);

}  // namespace hcrt
