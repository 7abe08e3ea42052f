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

#include "core/scene/render_settings.h"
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

// Exact form factors of any axis-aligned rectangle of a face, in closed form. Each is a sum of
// signed corner terms: the rectangle [a0, a1] x [b0, b1] of the top face (at unit height) has
// top_corner(a1, b1) - top_corner(a0, b1) - top_corner(a1, b0) + top_corner(a0, b0), where
// top_corner(a, b) is the form factor of [0, a] x [0, b] (odd in a and in b); a side face's
// rectangle (a across, b >= 0 up) has side_corner(a1, b0) - side_corner(a0, b0) -
// side_corner(a1, b1) + side_corner(a0, b1). Both come from Lambert's contour integral: on a
// side, the edges of constant a contribute nothing, and an edge at height b spanning a0 .. a1
// contributes (atan(a1 / s) - atan(a0 / s)) / (2 pi s), s = sqrt(1 + b^2).
double top_corner(double a, double b);
double side_corner(double a, double b);
double rectangle_form_factor(bool top, double a0, double a1, double b0, double b1);

// Computed once per resolution and rule, shared by every thread.
const DeltaFormFactors& shared_delta_form_factors(int n, FormFactorRule rule);

}  // namespace hcrt
