#pragma once
// Delta form factors of the hemi-cube (Cohen & Greenberg 1985).
//
// The delta form factor of a hemi-cube pixel is the fraction of a Lambertian receiver's
// irradiance that arrives through that pixel from a uniform emitter filling it: it carries the
// cosine of eq. (4), Meyer 1990, and the pixels of all five faces sum to 1.
//
// Faces span [-1, 1]^2 (top, at unit height) and [-1, 1] x [0, 1] (sides, at unit distance);
// a pixel has side 2/n. Two rules:
//   centre  the classic formula at the pixel centre: top dA / (pi (x^2 + y^2 + 1)^2), side
//           z dA / (pi (y^2 + z^2 + 1)^2); it overshoots by about 0.54 / n^2 in total;
//   exact   Lambert's contour formula over each pixel's square, summing to 1 to 1e-12.
// Tables are laid out exactly like the faces' RasterTargets (tile-major, zero in the padding),
// in the face order of raster/view.h, so the sum of eq. (4) walks both in step.

#include <array>
#include <vector>

#include "core/render_settings.h"
#include "raster/view.h"

namespace hcrt {

struct DeltaFormFactors {
    int n = 0;
    FormFactorRule rule = FormFactorRule::exact;
    std::array<std::vector<double>, 5> face;  // per face, tile-major

    double face_sum(int f) const;
    double total() const;
    // The value of pixel (i, j) of face f.
    double at(int f, int i, int j) const;
};

DeltaFormFactors make_delta_form_factors(int n, FormFactorRule rule);

// Computed once per resolution and rule, shared by every thread.
const DeltaFormFactors& shared_delta_form_factors(int n, FormFactorRule rule);

}  // namespace hcrt
